"""The sensor models (f3r_env.sensing): camera field of view, quantisation, noise, latency, frame
rate, rate estimate; encoders; gyro noise, bias and bias random walk; configs and randomisation."""

import math

import numpy as np
import pytest
from _randomised import draws_cover_ranges  # tests/_randomised.py: pytest puts tests/ on sys.path

from f3r_env.sensing import (
    SENSED_OBSERVATION_NAMES,
    SENSING_PRESETS,
    CameraConfig,
    CameraSensor,
    EncoderConfig,
    Encoders,
    Gyro,
    GyroConfig,
    SensingConfig,
    Sensors,
    sensing_config,
)

DT = 0.02
FOVY = 60.0
F_PX = 240.0 / math.tan(math.radians(30.0))  # the focal length of a 480-px-high image at 60 deg


def camera(**changes):
    return CameraSensor(CameraConfig.ideal(**changes), DT, FOVY)


def point(x, y, distance=4.0):
    """A target at normalised image point (x, y), ``distance`` along the optical axis (a power of 2: e1/e3 is exactly x)."""
    return (x * distance, y * distance, distance)


def run(sensor, targets, seed=0):
    """Outputs of ``sensor`` over ``targets`` (reset with the first)."""
    rng = np.random.default_rng(seed)
    outputs = [sensor.reset(rng, targets[0])]
    outputs += [sensor.step(rng, e) for e in targets[1:]]
    return np.array(outputs)


def bounds_of_mean(sigma, n, z=4.0):
    return z * sigma / math.sqrt(n)


def bounds_of_std(sigma, n, z=4.0):
    return z * sigma / math.sqrt(2 * (n - 1))


# -- camera: geometry -------------------------------------------------------------------------------

def test_focal_length_and_extents_follow_fovy_and_image_size():
    sensor = camera()
    assert sensor.focal_px == pytest.approx(F_PX, rel=1e-12)
    assert sensor.half_height == pytest.approx(math.tan(math.radians(30.0)), rel=1e-12)
    assert sensor.half_width == pytest.approx(320.0 / F_PX, rel=1e-12)
    assert math.degrees(2 * math.atan(sensor.half_width)) == pytest.approx(75.18, abs=0.01)
    narrow = CameraSensor(CameraConfig.ideal(fovy_deg=20.0, image_width=100, image_height=100), DT, FOVY)
    assert narrow.half_height == pytest.approx(math.tan(math.radians(10.0)), rel=1e-12)
    assert narrow.half_width == narrow.half_height


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_field_of_view_boundary_just_inside_and_just_outside(axis, sign):
    sensor = camera()
    edge = (sensor.half_width, sensor.half_height)[axis]
    for factor, visible in ((1 - 1e-9, True), (1 + 1e-9, False)):
        xy = [0.01, -0.02]
        xy[axis] = sign * edge * factor
        output = run(sensor, [point(*xy)])[0]
        assert output[0] == float(visible), (factor, output)
        if visible:
            assert output[1 + axis] == pytest.approx(sign * edge, rel=1e-6)
        else:
            assert list(output) == [0.0] * 5  # never the true direction


@pytest.mark.parametrize("e", [(0.0, 0.0, -1.0), (0.0, 0.0, 0.0), (0.1, 0.0, 0.0), (1e-3, 0.0, -5.0)])
def test_a_target_behind_or_beside_the_camera_is_not_seen(e):
    # Behind the camera e1/e3 can be tiny (straight behind: 0): the ideal env's tangents would
    # read "centred" there; the camera reports nothing.
    assert list(run(camera(), [e])[0]) == [0.0] * 5


def test_a_centred_target_reads_zero_and_a_visible_one_its_image_point():
    out = run(camera(), [point(0.0, 0.0), point(0.2, -0.3)])
    assert list(out[0]) == [1.0, 0.0, 0.0, 0.0, 0.0]
    assert out[1][:3] == pytest.approx([1.0, 0.2, -0.3], abs=1e-15)


# -- camera: quantisation and noise ---------------------------------------------------------------

@pytest.mark.parametrize("grid", [1.0, 0.5])
def test_quantisation_steps_are_exactly_the_grid(grid):
    sensor = camera(quantisation_px=grid)
    xs = np.linspace(-5.3, 7.9, 4001) / F_PX  # a sweep over about 13 px, 300 samples per pixel
    out = run(sensor, [point(x, 0.5 * x) for x in xs])
    px = out[:, 1] * F_PX
    levels = np.unique(np.round(px, 9))
    assert np.allclose(np.diff(levels), grid, atol=1e-9)  # consecutive levels exactly one step apart
    assert np.allclose(px / grid, np.round(px / grid), atol=1e-9)  # every value on the grid
    assert np.all(np.abs(px - xs * F_PX) <= grid / 2 + 1e-9)  # the nearest grid point
    assert len(levels) == pytest.approx(13.2 / grid, abs=2)


def test_without_quantisation_the_point_is_exact():
    xs = np.linspace(-0.1, 0.1, 7)
    out = run(camera(), [point(x, -x) for x in xs])
    assert np.allclose(out[:, 1], xs, rtol=0, atol=1e-15) and np.allclose(out[:, 2], -xs, rtol=0, atol=1e-15)


def test_centroid_noise_mean_and_std_match_the_config():
    sigma, n = 0.3, 20000
    true = (40.0 / F_PX, -25.0 / F_PX)
    out = run(camera(centroid_noise_px=sigma), [point(*true)] * n, seed=3)
    errors_px = (out[:, 1:3] - true) * F_PX
    assert np.all(out[:, 0] == 1.0)
    for axis in range(2):
        assert abs(errors_px[:, axis].mean()) < bounds_of_mean(sigma, n)
        assert abs(errors_px[:, axis].std(ddof=1) - sigma) < bounds_of_std(sigma, n)
    assert abs(np.corrcoef(errors_px.T)[0, 1]) < 4 / math.sqrt(n)  # the axes independent


def test_noise_and_quantisation_together_stay_unbiased_on_the_pixel_grid():
    # Noise of 0.5 px dithers the 1 px grid: the mean of many frames recovers the sub-pixel point.
    n = 20000
    true_px = 10.3
    out = run(camera(centroid_noise_px=0.5, quantisation_px=1.0), [point(true_px / F_PX, 0.0)] * n, seed=4)
    px = out[:, 1] * F_PX
    assert np.allclose(px, np.round(px), atol=1e-9)
    assert abs(px.mean() - true_px) < 4 * 0.6 / math.sqrt(n)


def test_noise_never_moves_the_point_outside_the_image():
    sensor = camera(centroid_noise_px=5.0)
    edge = sensor.half_width * 0.999
    out = run(sensor, [point(edge, 0.0)] * 2000, seed=5)
    assert np.all(out[:, 1] <= sensor.half_width) and (out[:, 1] == sensor.half_width).any()


# -- camera: timing ---------------------------------------------------------------------------------

@pytest.mark.parametrize("latency", [0, 1, 3])
def test_latency_a_step_change_shows_exactly_n_frames_later(latency):
    jump = 10
    targets = [point(0.1, 0.0)] * jump + [point(-0.2, 0.1)] * 20
    out = run(camera(latency_frames=latency), targets)
    changed = np.flatnonzero(out[:, 1] == -0.2)
    assert changed[0] == jump + latency and np.all(out[jump + latency:, 1] == -0.2)
    assert np.all(out[latency:jump + latency, 1] == 0.1)
    assert np.all(out[:latency, 0] == 0.0)  # before the first frame arrives: nothing


def test_latency_counts_frames_not_control_steps_at_a_lower_frame_rate():
    # 25 fps at a 50 Hz control rate: a frame every 2 steps. A jump before step 10 (frame 5)
    # arrives with frame 7, at step 14, for a latency of 2 frames.
    targets = [point(0.1, 0.0)] * 10 + [point(-0.2, 0.1)] * 10
    out = run(camera(frame_rate=25.0, latency_frames=2), targets)
    assert np.flatnonzero(out[:, 1] == -0.2)[0] == 14
    assert np.flatnonzero(out[:, 0] == 1.0)[0] == 4  # frame 0 arrives with frame 2


@pytest.mark.parametrize("frame_rate, steps", [(50.0, 1), (25.0, 2), (10.0, 5)])
def test_frames_at_a_whole_number_of_steps_are_evenly_spaced(frame_rate, steps):
    # A target moving in the image: the measurement changes only when a frame arrives.
    xs = np.arange(100) * 1e-3
    out = run(camera(frame_rate=frame_rate), [point(x, 0.0) for x in xs])
    arrivals = np.flatnonzero(np.diff(out[:, 1])) + 1
    assert np.all(np.diff(arrivals) == steps) and arrivals[0] == steps
    assert np.allclose(out[arrivals, 1], xs[arrivals], rtol=0, atol=1e-15)  # each frame images its own step


def test_a_frame_rate_between_multiples_keeps_its_mean_rate():
    # 30 fps at 50 Hz: frame k at the first step at or after k / 30 s, 1 or 2 steps apart.
    n = 500  # 10 s
    xs = np.arange(n) * 1e-4
    out = run(camera(frame_rate=30.0), [point(x, 0.0) for x in xs])
    arrivals = np.concatenate([[0], np.flatnonzero(np.diff(out[:, 1])) + 1])
    assert len(arrivals) == 300
    assert set(np.diff(arrivals).tolist()) == {1, 2}
    assert np.array_equal(arrivals, [math.ceil(k * 5 / 3 - 1e-9) for k in range(300)])


def test_a_frame_rate_above_the_control_rate_is_refused():
    with pytest.raises(ValueError, match=r"frame_rate must be in \(0, 50\] Hz"):
        CameraSensor(CameraConfig(frame_rate=60.0), DT, FOVY)
    CameraSensor(CameraConfig(frame_rate=50.0), DT, FOVY)  # equal is fine


# -- camera: rate estimate and loss ---------------------------------------------------------------

@pytest.mark.parametrize("frame_rate", [None, 25.0, 30.0])
def test_rate_estimate_is_the_finite_difference_of_measurements(frame_rate):
    rate_x, rate_y = 0.4, -0.25  # normalised image units per second
    n = 60
    targets = [point(rate_x * k * DT, 0.05 + rate_y * k * DT) for k in range(n)]
    out = run(camera(frame_rate=frame_rate, latency_frames=1), targets)
    seen = out[:, 0] == 1.0
    first_rate = np.flatnonzero(out[:, 3])[0]
    assert np.allclose(out[first_rate:, 3], rate_x, rtol=1e-9) and np.allclose(out[first_rate:, 4], rate_y, rtol=1e-9)
    assert np.all(out[seen][: first_rate - np.flatnonzero(seen)[0], 3] == 0.0)  # one frame: no rate yet


def test_rate_estimate_of_noisy_measurements_is_noisy_not_true():
    # A static target: the true rate is 0; the estimate is the difference of two noisy frames.
    sigma, n = 0.3, 5000
    out = run(camera(centroid_noise_px=sigma), [point(0.05, 0.05)] * n, seed=6)
    rate_px = out[1:, 3] * F_PX
    expected = math.sqrt(2) * sigma / DT
    assert abs(rate_px.std(ddof=1) - expected) < bounds_of_std(expected, n) * 2  # successive rates correlate


@pytest.mark.parametrize("when_lost", ["zeros", "hold"])
def test_a_lost_target_says_so_and_never_gives_the_true_direction(when_lost):
    seen, lost = point(0.1, 0.2), (0.0, 0.0, -3.0)
    out = run(camera(when_lost=when_lost), [seen, point(0.11, 0.2), lost, lost, seen])
    assert list(out[2][:1]) == [0.0] and list(out[3][:1]) == [0.0]
    held = [0.0, 0.11, 0.2, out[1][3], 0.0] if when_lost == "hold" else [0.0] * 5
    assert out[2] == pytest.approx(held) and out[3] == pytest.approx(held)
    assert list(out[4]) == [1.0, 0.1, 0.2, 0.0, 0.0]  # back in view: no rate across the gap


def test_the_same_seed_gives_the_same_noise_and_another_seed_other_noise():
    sensor = camera(centroid_noise_px=0.5)
    targets = [point(0.01, 0.02)] * 50
    assert np.array_equal(run(sensor, targets, seed=7), run(sensor, targets, seed=7))
    assert not np.array_equal(run(sensor, targets, seed=7), run(sensor, targets, seed=8))


def test_camera_state_round_trip_continues_identically():
    sensor = camera(centroid_noise_px=0.5, latency_frames=2, frame_rate=30.0)
    rng = np.random.default_rng(9)
    sensor.reset(rng, point(0.0, 0.0))
    for k in range(7):
        sensor.step(rng, point(0.01 * k, 0.0))
    state, generator = sensor.get_state(), rng.bit_generator.state
    first = [sensor.step(rng, point(0.02 * k, 0.01)) for k in range(10)]
    other = camera(centroid_noise_px=0.5, latency_frames=2, frame_rate=30.0)
    other.set_state(state)
    rng.bit_generator.state = generator
    assert [other.step(rng, point(0.02 * k, 0.01)) for k in range(10)] == first


# -- encoders -----------------------------------------------------------------------------------------

def test_encoder_counts_are_whole_counts_of_the_interval():
    counts = 2 ** 14
    step = 2 * math.pi / counts
    encoders = Encoders(EncoderConfig(counts_per_revolution=counts, noise_deg=0.0), DT)
    rng = np.random.default_rng(0)
    for k, fraction in ((5, 0.4), (5, 0.999), (6, 0.0), (-3, 0.5), (counts + 2, 0.1)):
        readings = encoders.measure(rng, [(k + fraction) * step, 0.0, math.pi])
        assert readings[0] * counts / (2 * math.pi) == pytest.approx(k % counts, abs=1e-6)
        assert readings[0] / step == pytest.approx(round(readings[0] / step), abs=1e-6)
        assert 0.0 <= readings[0] < 2 * math.pi
    # one count changes the reading by exactly one step
    a = encoders.measure(rng, [100.5 * step] * 3)[0]
    b = encoders.measure(rng, [101.5 * step] * 3)[0]
    assert b - a == pytest.approx(step, rel=1e-9)


def test_encoder_noise_statistics():
    sigma_deg, n = 0.06, 20000
    encoders = Encoders(EncoderConfig(counts_per_revolution=None, noise_deg=sigma_deg), DT)
    rng = np.random.default_rng(1)
    errors = np.degrees(np.array([encoders.measure(rng, [0.5, 1.0, 2.0]) for _ in range(n)]) - [0.5, 1.0, 2.0])
    for axis in range(3):
        assert abs(errors[:, axis].mean()) < bounds_of_mean(sigma_deg, n)
        assert abs(errors[:, axis].std(ddof=1) - sigma_deg) < bounds_of_std(sigma_deg, n)


def test_encoder_rate_estimate_is_the_wrapped_finite_difference():
    encoders = Encoders(EncoderConfig.ideal(), DT)
    rng = np.random.default_rng(0)
    rates = (1.5, -0.7, 3.0)
    start = (2 * math.pi - 0.02, 0.01, -math.pi + 0.01)  # joints 1 and 3 cross the wrap, 2 crosses zero
    first = encoders.reset(rng, start)
    assert first[6:] == (0.0, 0.0, 0.0)
    assert first[:3] == pytest.approx(np.sin(start)) and first[3:6] == pytest.approx(np.cos(start))
    for k in range(1, 6):
        out = encoders.step(rng, [s + r * k * DT for s, r in zip(start, rates)])
        assert out[6:] == pytest.approx(rates, rel=1e-9)


def test_encoder_quantisation_shows_in_the_rate_estimate_as_whole_counts_per_step():
    counts = 4096
    encoders = Encoders(EncoderConfig(counts_per_revolution=counts, noise_deg=0.0), DT)
    rng = np.random.default_rng(0)
    encoders.reset(rng, [0.0] * 3)
    quantum = 2 * math.pi / counts / DT
    for k in range(1, 20):
        out = encoders.step(rng, [0.37 * k * DT] * 3)
        assert out[6] / quantum == pytest.approx(round(out[6] / quantum), abs=1e-6)


# -- gyro ----------------------------------------------------------------------------------------------

def test_gyro_white_noise_is_the_density_over_the_root_of_the_step():
    density, n = 0.008, 20000
    gyro = Gyro(GyroConfig(noise_density_deg=density, bias_std_deg=0.0, bias_walk_deg=0.0), DT)
    rng = np.random.default_rng(2)
    omega = (0.1, -0.2, 0.3)
    gyro.reset(rng, omega)
    errors = np.array([gyro.step(rng, omega) for _ in range(n)]) - omega
    sigma = math.radians(density) / math.sqrt(DT)
    assert sigma == pytest.approx(9.87e-4, rel=1e-3)  # the ADIS16470 class at 50 Hz: about 1e-3 rad/s
    for axis in range(3):
        assert abs(errors[:, axis].mean()) < bounds_of_mean(sigma, n)
        assert abs(errors[:, axis].std(ddof=1) - sigma) < bounds_of_std(sigma, n)


def test_gyro_turn_on_bias_is_drawn_per_reset_and_constant_without_walk():
    bias_deg, n = 0.05, 4000
    gyro = Gyro(GyroConfig(noise_density_deg=0.0, bias_std_deg=bias_deg, bias_walk_deg=0.0), DT)
    rng = np.random.default_rng(3)
    biases = np.array([gyro.reset(rng, (0.0, 0.0, 0.0)) for _ in range(n)])
    sigma = math.radians(bias_deg)
    assert abs(biases.std(ddof=1) - sigma) < bounds_of_std(sigma, 3 * n) * 1.5
    assert np.all(np.abs(biases.mean(axis=0)) < bounds_of_mean(sigma, n))
    reading = gyro.reset(rng, (1.0, 2.0, 3.0))
    assert gyro.step(rng, (1.0, 2.0, 3.0)) == reading  # a bias, not noise


def test_gyro_bias_random_walk_variance_grows_linearly_in_time():
    walk_deg, gyros, steps = 0.01, 1500, 200
    gyro = Gyro(GyroConfig(noise_density_deg=0.0, bias_std_deg=0.0, bias_walk_deg=walk_deg), DT)
    rng = np.random.default_rng(4)
    checkpoints = (25, 50, 100, 200)
    biases = {k: [] for k in checkpoints}
    for _ in range(gyros):
        gyro.reset(rng, (0.0, 0.0, 0.0))
        for k in range(1, steps + 1):
            reading = gyro.step(rng, (0.0, 0.0, 0.0))
            if k in biases:
                biases[k].append(reading)
    slope = math.radians(walk_deg) ** 2  # rad^2/s^2 per second
    for k in checkpoints:
        values = np.array(biases[k])  # gyros x 3 axes, independent
        variance, expected = values.var(ddof=1), slope * k * DT
        assert abs(variance - expected) < 4 * expected * math.sqrt(2 / (values.size - 1)), k
    # and not a constant: the variance at 200 steps is about 8 times that at 25
    assert np.array(biases[200]).var() / np.array(biases[25]).var() == pytest.approx(8, rel=0.2)


def test_gyro_defaults_are_the_stated_part_class():
    config = GyroConfig()
    assert (config.noise_density_deg, config.bias_walk_deg) == (0.008, 2.2e-4)
    assert config.bias_walk_deg * math.sqrt(100.0) == pytest.approx(8.0 / 3600.0, rel=0.01)  # 8 deg/h in ~100 s


# -- the bundle, presets and randomisation -------------------------------------------------------------

def test_sensors_layout_and_bounds():
    sensors = Sensors(SensingConfig(), DT, FOVY)
    rng = np.random.default_rng(0)
    first = sensors.reset(rng, point(0.1, 0.1), (0.1, 0.2, 0.3), (0.0, 0.0, 0.0))
    assert len(first) == len(SENSED_OBSERVATION_NAMES) == 17
    low, high = sensors.observation_bounds()
    assert low.shape == high.shape == (17,) and low.dtype == np.float32
    assert (low[0], high[0]) == (0.0, 1.0)
    assert high[1] == pytest.approx(320 / F_PX) and high[2] == pytest.approx(240 / F_PX)
    for _ in range(30):
        out = np.array(sensors.step(rng, point(0.1, 0.1), (0.1, 0.2, 0.3), (0.0, 0.0, 0.0)), dtype=np.float32)
        assert np.all(out >= low) and np.all(out <= high)


def test_presets_and_the_keyword_forms():
    assert sensing_config(None) is None
    assert sensing_config("camera") == SensingConfig()
    assert sensing_config({"camera": {"latency_frames": 2}}).camera.latency_frames == 2
    assert SENSING_PRESETS["camera-randomised"].randomise
    with pytest.raises(ValueError, match="sensing must be None, one of"):
        sensing_config("webcam")
    with pytest.raises(ValueError, match="sensing must be None"):
        sensing_config(3)


def test_ideal_configs_are_perfect():
    config = SensingConfig.ideal()
    assert config.camera.frame_rate is None and config.camera.latency_frames == 0
    assert config.camera.centroid_noise_px == config.camera.quantisation_px == 0.0
    assert config.encoders.counts_per_revolution is None and config.encoders.noise_deg == 0.0
    assert (config.gyro.noise_density_deg, config.gyro.bias_std_deg, config.gyro.bias_walk_deg) == (0, 0, 0)
    rng = np.random.default_rng(0)
    gyro = Gyro(config.gyro, DT)
    assert gyro.reset(rng, (0.1, 0.2, 0.3)) == (0.1, 0.2, 0.3)
    before = rng.bit_generator.state
    gyro.step(rng, (0.1, 0.2, 0.3))
    assert rng.bit_generator.state == before  # a perfect sensor draws nothing


def test_randomisation_draws_every_range_reproducibly():
    draws = draws_cover_ranges(SENSING_PRESETS["camera-randomised"], repeat_seed=5)
    assert {draw.camera.latency_frames for draw in draws} == {0, 1, 2}
    assert len({draw.camera.centroid_noise_px for draw in draws}) == 300


def test_sensors_reset_draws_the_episode_config_from_the_generator():
    sensors = Sensors(SENSING_PRESETS["camera-randomised"], DT, FOVY)
    episodes = []
    for seed in (1, 2, 1):
        sensors.reset(np.random.default_rng(seed), point(0, 0), (0, 0, 0), (0, 0, 0))
        episodes.append(sensors.episode)
    assert episodes[0] == episodes[2] != episodes[1]
    assert sensors.camera.config == episodes[2].camera


# -- validation --------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind, changes, message", [
    (CameraConfig, {"centroid_noise_px": -0.1}, r"centroid_noise_px must be in \[0.0, 100.0\]"),
    (CameraConfig, {"latency_frames": -1}, r"latency_frames must be an integer in \[0, 100\]"),
    (CameraConfig, {"latency_frames": 1.5}, r"latency_frames must be an integer in \[0, 100\]"),
    (CameraConfig, {"latency_frames": True}, r"latency_frames must be an integer"),
    (CameraConfig, {"latency_frames": "1"}, r"latency_frames must be an integer"),
    (CameraConfig, {"fovy_deg": 0.0}, r"fovy_deg must be a number in \(0, 180\) degrees"),
    (CameraConfig, {"fovy_deg": 180.0}, r"fovy_deg must be a number in \(0, 180\) degrees"),
    (CameraConfig, {"fovy_deg": -10.0}, r"fovy_deg must be a number in \(0, 180\)"),
    (CameraConfig, {"fovy_deg": math.nan}, r"fovy_deg must be a number in \(0, 180\)"),
    (CameraConfig, {"frame_rate": 0.0}, r"frame_rate must be in \(0.0, 1000.0\]"),
    (CameraConfig, {"image_width": 0}, r"image_width must be an integer in \[1, 100000\]"),
    (CameraConfig, {"quantisation_px": -1.0}, r"quantisation_px must be in \[0.0, 100.0\]"),
    (CameraConfig, {"when_lost": "last"}, r"when_lost must be one of"),
    (EncoderConfig, {"counts_per_revolution": 1000.5}, r"counts_per_revolution must be an integer in \[2, "),
    (EncoderConfig, {"noise_deg": -0.01}, r"noise_deg must be in \[0.0, 10.0\]"),
    (GyroConfig, {"noise_density_deg": -1e-3}, r"noise_density_deg must be in \[0.0, 10.0\]"),
    (GyroConfig, {"bias_std_deg": math.inf}, r"bias_std_deg must be finite"),
    (GyroConfig, {"bias_walk_deg": -1.0}, r"bias_walk_deg must be in \[0.0, 10.0\]"),
])
def test_bad_values_raise_naming_the_keyword_and_its_range(kind, changes, message):
    with pytest.raises(ValueError, match=message):
        kind(**changes)


def test_an_integral_float_is_an_integer():
    assert CameraConfig(latency_frames=2.0).latency_frames == 2
    assert type(CameraConfig(latency_frames=2.0).latency_frames) is int


@pytest.mark.parametrize("randomise, message", [
    ({"camera.fovy_deg": (10.0, 20.0)}, r"cannot randomise CameraConfig.fovy_deg"),
    ({"lens.focus": (0, 1)}, r"'lens.focus' is not '<sensor>.<field>'"),
    ({"camera.latency_frames": (0, 1.5)}, r"latency_frames range high must be an integer"),
    ({"camera.centroid_noise_px": (0.5, 0.1)}, r"low <= high"),
    ({"gyro.noise_density_deg": (-1.0, 0.01)}, r"randomise\['gyro.noise_density_deg'\].*noise_density_deg must be"),
    ({"camera.centroid_noise_px": 0.3}, r"must be \(low, high\)"),
])
def test_bad_randomisation_ranges_raise(randomise, message):
    with pytest.raises(ValueError, match=message):
        SensingConfig(randomise=randomise)


def test_sensing_config_refuses_a_wrong_sub_config():
    with pytest.raises(ValueError, match="camera must be an f3r_env.sensing.CameraConfig"):
        SensingConfig(camera=GyroConfig())


def test_a_grid_that_does_not_divide_the_image_keeps_the_point_inside():
    sensor = camera(quantisation_px=0.7)  # 320 px is not a multiple of 0.7 px
    for x in (sensor.half_width, -sensor.half_width):
        out = run(sensor, [point(x, sensor.half_height)])[0]
        assert out[0] == 1.0 and abs(out[1]) <= sensor.half_width and out[2] <= sensor.half_height
        assert np.float32(abs(out[1])) <= np.float32(sensor.half_width)


def test_a_randomised_frame_rate_above_the_control_rate_is_refused_when_built():
    config = SensingConfig(randomise={"camera.frame_rate": (25.0, 60.0)})
    with pytest.raises(ValueError, match=r"frame_rate must be in \(0, 50\] Hz"):
        Sensors(config, DT, FOVY)
    Sensors(config, 1 / 60, FOVY)


# ---------------------------------------------------------------------------------------------
# sensing: configs stored as checked and bounded at both ends, the randomisation ranges (their
# forms, order, messages), the sensor models' noise, bias and quantisation exactly as documented


def test_sensing_configs_store_each_checked_value():
    from f3r_env.sensing import CameraConfig, EncoderConfig, GyroConfig

    camera = CameraConfig(image_width=np.int64(640), image_height=np.int64(480), fovy_deg=np.int64(60),
                          frame_rate=np.int64(30), centroid_noise_px=np.int64(0), quantisation_px=np.int64(1))
    for name, kind in (("image_width", int), ("image_height", int), ("fovy_deg", float), ("frame_rate", float),
                       ("centroid_noise_px", float), ("quantisation_px", float), ("latency_frames", int)):
        assert type(getattr(camera, name)) is kind, name
    encoders = EncoderConfig(counts_per_revolution=np.int64(4096), noise_deg=np.int64(0))
    assert type(encoders.counts_per_revolution) is int and type(encoders.noise_deg) is float
    gyro = GyroConfig(noise_density_deg=np.int64(0), bias_std_deg=np.int64(0), bias_walk_deg=np.int64(0))
    for name in ("noise_density_deg", "bias_std_deg", "bias_walk_deg"):
        assert type(getattr(gyro, name)) is float, name
    assert camera.to_dict() == {"image_width": 640, "image_height": 480, "fovy_deg": 60.0, "frame_rate": 30.0,
                                "latency_frames": 1, "centroid_noise_px": 0.0, "quantisation_px": 1.0,
                                "when_lost": "zeros"}


def test_sensing_config_bounds_at_both_ends():
    from f3r_env.sensing import CameraConfig, EncoderConfig, GyroConfig, check_fovy_deg

    assert CameraConfig(image_height=1).image_height == 1 and CameraConfig(image_height=100_000).image_height == 100_000
    with pytest.raises(ValueError, match=r"image_height must be an integer in \[1, 100000\]"):
        CameraConfig(image_height=100_001)
    assert EncoderConfig(counts_per_revolution=2 ** 32).counts_per_revolution == 2 ** 32
    with pytest.raises(ValueError, match=r"counts_per_revolution must be an integer in \[2, 4294967296\]"):
        EncoderConfig(counts_per_revolution=2 ** 32 + 1)
    assert GyroConfig(bias_std_deg=100.0).bias_std_deg == 100.0
    for bad in (-0.1, 100.5):
        with pytest.raises(ValueError, match=r"bias_std_deg must be in \[0.0, 100.0\]"):
            GyroConfig(bias_std_deg=bad)
    assert check_fovy_deg(0.5) == 0.5  # any angle in (0, 180)
    for bad in ("60", True, 0.0, 180.0):
        with pytest.raises(ValueError, match=r"fovy_deg must be a number in \(0, 180\) degrees"):
            check_fovy_deg(bad)


def test_is_number_takes_real_numbers_but_not_booleans_or_strings():
    from f3r_env.sensing import _is_number

    assert _is_number(1) and _is_number(0.5) and _is_number(np.float32(2)) and _is_number(np.int8(3))
    assert not _is_number(True) and not _is_number(np.bool_(False)) and not _is_number("1") and not _is_number(None)


def test_randomisation_ranges_forms_order_and_messages():
    from f3r_env.actuation import ActuationConfig
    from f3r_env.sensing import SensingConfig

    given = {"gyro.bias_std_deg": (0.0, 0.1), "camera.latency_frames": (2, 2), "encoders.noise_deg": (0.05, 0.0625)}
    config = SensingConfig(randomise=given)
    assert config.randomise == (("camera.latency_frames", 2, 2), ("encoders.noise_deg", 0.05, 0.0625),
                                ("gyro.bias_std_deg", 0.0, 0.1))  # sorted by name (not as given, not by low)
    assert SensingConfig(randomise=config.randomise) == config  # the stored form is accepted as it is
    assert SensingConfig().replace(randomise=given).randomise == config.randomise
    with pytest.raises(ValueError, match=r"SensingConfig\.randomise: each field may have one range, got more for "
                                         r"\['camera\.latency_frames'\]"):
        SensingConfig(randomise=(("camera.latency_frames", 0, 2), ("camera.latency_frames", 1, 1)))
    cases = [({3: (0, 1)}, r"SensingConfig\.randomise: field names must be strings, got 3"),
             ({"camera.latency_frames": (-1, 2)}, r"SensingConfig\.randomise\['camera\.latency_frames'\] = \(-1, 2\): "
                                                  r"latency_frames range low must be an integer"),
             ({"camera.centroid_noise_px": ("a", 1)}, r"SensingConfig\.randomise\[.*\] = .*: centroid_noise_px range low must"),
             ({"camera.centroid_noise_px": (0.1, "b")}, r"SensingConfig\.randomise\[.*\] = .*: centroid_noise_px range high must"),
             ({"camera.a.b": (0, 1)}, r"cannot randomise CameraConfig\.a\.b: randomisable fields are")]
    for randomise, message in cases:
        with pytest.raises(ValueError, match=message):
            SensingConfig(randomise=randomise)
    with pytest.raises(ValueError, match=r"camera must be an f3r_env\.sensing\.CameraConfig or a dict"):
        SensingConfig(camera=5)
    joints = ActuationConfig(randomise={"torque_saturation": ([0.5, 0.6, 0.7], 1.0)}).randomise
    assert joints == (("torque_saturation", (0.5, 0.6, 0.7), (1.0, 1.0, 1.0)),)  # a list end, a scalar end
    for bounds, end in ((("x", 1.0), "low"), ((0.5, [1.0, "y", 1.0]), "high")):
        with pytest.raises(ValueError, match=rf"torque_saturation range {end} must be 3 real numbers"):
            ActuationConfig(randomise={"torque_saturation": bounds})
    assert ActuationConfig(randomise={"delay_steps": (1, 1)}).randomise == (("delay_steps", 1, 1),)  # low == high


def test_an_integer_range_draws_from_its_low_end_up():
    from f3r_env.sensing import SensingConfig

    config = SensingConfig(randomise={"camera.latency_frames": (2, 3)})
    rng = np.random.default_rng(0)
    drawn = {config.sample(rng).camera.latency_frames for _ in range(40)}
    assert drawn == {2, 3}


def _camera(**changes):
    from f3r_env.sensing import CameraConfig, CameraSensor

    return CameraSensor(CameraConfig.ideal(**changes), 0.02, 60.0)


def test_sensor_models_name_ctrl_dt_and_keep_their_config():
    from f3r_env.sensing import CameraConfig, CameraSensor, EncoderConfig, Encoders, Gyro, GyroConfig

    configs = {"camera": CameraConfig(), "encoders": EncoderConfig(), "gyro": GyroConfig()}
    makers = {"camera": lambda dt: CameraSensor(configs["camera"], dt, 60.0),
              "encoders": lambda dt: Encoders(configs["encoders"], dt), "gyro": lambda dt: Gyro(configs["gyro"], dt)}
    for name, make in makers.items():
        assert make(0.02).config is configs[name], name
        for bad in (0.0, -0.02):
            with pytest.raises(ValueError, match=r"ctrl_dt must be in \(0\.0, inf\]"):
                make(bad)
    with pytest.raises(ValueError, match=r"fovy_deg: the camera config has none"):
        CameraSensor(CameraConfig(), 0.02)
    assert CameraSensor(CameraConfig(), 0.02, 60.0).output == (0.0, 0.0, 0.0, 0.0, 0.0)  # nothing before reset
    assert Gyro(GyroConfig(), 0.02).bias == (0.0, 0.0, 0.0)  # no bias before reset draws one


def test_camera_sees_a_near_target_measures_its_rate_from_zero_and_quantises_both_axes():
    rng = np.random.default_rng(0)
    camera = _camera()
    assert camera.in_view(0.0, 0.0, 0.5)  # half a metre ahead, on the axis
    assert camera.reset(rng, (0.0, 0.0, 0.5)) == (1.0, 0.0, 0.0, 0.0, 0.0)
    visible, x, y, rate_x, rate_y = camera.step(rng, (0.01, 0.02, 0.5))
    assert (visible, x, y) == (1.0, 0.02, 0.04)
    assert rate_x == pytest.approx(0.02 / 0.02) and rate_y == pytest.approx(0.04 / 0.02)  # from x = 0 too
    coarse = _camera(quantisation_px=2.0)
    f = coarse.focal_px
    _, x, y, _, _ = coarse.reset(rng, (3.3 / f, 2.9 / f, 1.0))
    assert (x * f, y * f) == pytest.approx((4.0, 2.0))  # 3.3 px and 2.9 px on a 2-pixel grid


def test_camera_noise_is_the_generators_normal_draws_added():
    camera = _camera(centroid_noise_px=0.5)
    f = camera.focal_px
    _, x, y, _, _ = camera.reset(np.random.default_rng(7), (10.0 / f, -20.0 / f, 1.0))
    nx, ny = np.random.default_rng(7).standard_normal(2)
    assert (x * f, y * f) == pytest.approx((10.0 + 0.5 * nx, -20.0 + 0.5 * ny), abs=1e-9)


def test_encoders_add_the_generators_noise_and_count_every_joint_from_zero():
    from f3r_env.sensing import EncoderConfig, Encoders

    noisy = Encoders(EncoderConfig(counts_per_revolution=None, noise_deg=1.0), 0.02)
    reading = noisy.measure(np.random.default_rng(3), (0.1, 0.2, 0.3))
    expected = np.array([0.1, 0.2, 0.3]) + math.radians(1.0) * np.random.default_rng(3).standard_normal(3)
    np.testing.assert_allclose(reading, expected, rtol=0, atol=1e-15)
    counted = Encoders(EncoderConfig(counts_per_revolution=8, noise_deg=0.0), 0.02)
    step = 2 * math.pi / 8
    angles = (-0.1, 7.0, -7.0)  # below zero and beyond a turn: wrapped into [0, 2 pi)
    expected = [(math.floor(a / step) * step) % (2 * math.pi) for a in angles]
    np.testing.assert_allclose(counted.measure(None, angles), expected, rtol=0, atol=1e-12)


def test_gyro_reads_rate_plus_bias_plus_the_generators_noise_and_walks_by_its_draws():
    from f3r_env.sensing import Gyro, GyroConfig

    omega = (0.1, -0.2, 0.3)
    biased = Gyro(GyroConfig(noise_density_deg=0.0, bias_std_deg=1.0, bias_walk_deg=0.0), 0.02)
    reading = biased.reset(np.random.default_rng(5), omega)
    bias = math.radians(1.0) * np.random.default_rng(5).standard_normal(3)
    np.testing.assert_allclose(biased.bias, bias, rtol=0, atol=1e-15)
    np.testing.assert_allclose(reading, np.add(omega, bias), rtol=0, atol=1e-15)
    white = Gyro(GyroConfig(noise_density_deg=1.0, bias_std_deg=0.0, bias_walk_deg=0.0), 0.02)
    reading = white.reset(np.random.default_rng(5), omega)  # no bias drawn: the first draws are the noise
    noise = math.radians(1.0) / math.sqrt(0.02) * np.random.default_rng(5).standard_normal(3)
    np.testing.assert_allclose(reading, np.add(omega, noise), rtol=0, atol=1e-14)
    walking = Gyro(GyroConfig(noise_density_deg=0.0, bias_std_deg=0.0, bias_walk_deg=1.0), 0.02)
    walking.reset(np.random.default_rng(9), omega)
    walking.step(np.random.default_rng(9), omega)
    walk = math.radians(1.0) * math.sqrt(0.02) * np.random.default_rng(9).standard_normal(3)
    np.testing.assert_allclose(walking.bias, walk, rtol=0, atol=1e-15)

def test_gyro_reads_rate_plus_bias_plus_noise_when_both_are_on():
    """Bias and white noise together (each alone is pinned above): the turn-on bias's three draws
    come first, then the reading's noise."""
    from f3r_env.sensing import Gyro, GyroConfig

    omega = (0.1, -0.2, 0.3)
    gyro = Gyro(GyroConfig(noise_density_deg=1.0, bias_std_deg=1.0, bias_walk_deg=0.0), 0.02)
    reading = gyro.reset(np.random.default_rng(5), omega)
    draws = np.random.default_rng(5).standard_normal(6)
    bias = math.radians(1.0) * draws[:3]
    noise = math.radians(1.0) / math.sqrt(0.02) * draws[3:]
    np.testing.assert_allclose(reading, np.add(omega, bias) + noise, rtol=0, atol=1e-14)

"""Three behaviours of the camera model that docs/sensing.md once left open, pinned as the code
settles them (issue 25): the rate estimate divides by the imaged control steps' time difference,
not the exposure times'; ``when_lost="hold"`` holds the rate too; the image point is rounded to
the grid and then clipped to the image."""

import math

import numpy as np
import pytest

from f3r_env.sensing import CameraConfig, CameraSensor

DT = 0.02
FOVY = 60.0


def camera(**changes):
    return CameraSensor(CameraConfig.ideal(**changes), DT, FOVY)


def point(x, y, distance=4.0):
    return (x * distance, y * distance, distance)


def run(sensor, targets):
    rng = np.random.default_rng(0)
    return np.array([sensor.reset(rng, targets[0])] + [sensor.step(rng, e) for e in targets[1:]])


def test_the_rate_divides_by_the_imaged_steps_time_difference_not_the_exposures():
    # 30 fps at 50 Hz: frame k is exposed at k/30 s and images step ceil(5k/3), 1 or 2 steps after
    # the previous frame's. A point moving at 0.3 /s in the image reads 0.3 /s at every frame; over
    # the exposure times' 1/30 s it would read 0.18 or 0.36 /s.
    speed = 0.3
    out = run(camera(frame_rate=30.0), [point(speed * k * DT, 0.0) for k in range(60)])
    arrivals = np.flatnonzero(np.diff(out[:, 1])) + 1
    steps = np.diff(np.concatenate([[0], arrivals]))
    assert set(steps.tolist()) == {1, 2}  # the imaged steps are unevenly spaced
    assert np.allclose(out[arrivals, 3], speed, rtol=1e-9, atol=0)
    over_exposures = np.diff(out[np.concatenate([[0], arrivals]), 1]) * 30.0
    assert not np.allclose(over_exposures, speed, rtol=0.1)


def test_hold_holds_the_rate_while_lost_and_the_first_frame_back_reads_rate_zero():
    speed = 0.5
    visible = [point(0.1 + speed * k * DT, 0.0) for k in range(10)]
    behind = [(0.0, 0.0, -4.0)] * 5  # behind the camera: not seen
    back = [point(0.2 + speed * k * DT, 0.0) for k in range(3)]
    held = run(camera(when_lost="hold"), visible + behind + back)
    lost = held[10:15]
    assert np.all(lost[:, 0] == 0.0)
    assert np.all(lost[:, 1] == held[9, 1]) and np.all(lost[:, 3] == pytest.approx(speed, rel=1e-9))  # not 0
    assert held[15, 0] == 1.0 and held[15, 3] == 0.0  # its predecessor did not see the target
    assert held[16, 3] == pytest.approx(speed, rel=1e-9)
    zeros = run(camera(when_lost="zeros"), visible + behind + back)
    assert np.all(zeros[10:15] == 0.0)


@pytest.mark.parametrize("grid", [0.9, 0.7])
def test_the_point_is_rounded_to_the_grid_and_then_clipped_to_the_image(grid):
    # 320 px and 240 px are no multiples of 0.9 px (nor 240 px of 0.7 px): rounding a point at the
    # edge goes outwards (356 * 0.9 = 320.4, 267 * 0.9 = 240.3, 343 * 0.7 = 240.1), and clipping
    # after the rounding brings it back to the edge, off the grid. Clipping first and rounding after
    # would leave it outside the image.
    sensor = camera(quantisation_px=grid)
    f = sensor.focal_px
    out = run(sensor, [point(sensor.half_width, sensor.half_height)])[0]
    for value, half in ((out[1], 320.0), (out[2], 240.0)):
        on_grid = grid * round(half / grid)
        expected = min(on_grid, half)
        assert value * f == pytest.approx(expected, abs=1e-9)
        if on_grid > half:
            assert not math.isclose((value * f / grid) % 1.0, 0.0, abs_tol=1e-9)  # the edge: off the grid
    inside = run(sensor, [point(100.3 / f, -50.2 / f)])[0]
    assert inside[1] * f == pytest.approx(grid * round(100.3 / grid), abs=1e-9)
    assert inside[2] * f == pytest.approx(grid * round(-50.2 / grid), abs=1e-9)

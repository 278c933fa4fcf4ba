"""Tests written to kill mutants that survived the rest of the suite (docs/mutation.md).

Each asserts a documented behaviour that a surviving mutant changed: boundaries of the metric
windows, the exact bootstrap recipe, error messages naming the parameter, integer inputs computed
in floating point.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from f3r_env import metrics

# ---------------------------------------------------------------------------------------------
# metrics: input checks name the parameter


@pytest.mark.parametrize("call, message", [
    (lambda: metrics.final_value([]), r"^angle must be a non-empty 1-D array"),
    (lambda: metrics.hold_window([[0.0, 1.0]]), r"^time must be a non-empty 1-D array"),
    (lambda: metrics.tracking_window([]), r"^time must be a non-empty 1-D array"),
    (lambda: metrics.success([], angle_deg=[0.0]), r"^time must be a non-empty 1-D array"),
    (lambda: metrics.success([0.0], angle_deg=[]), r"^angle_deg must be a non-empty 1-D array"),
    (lambda: metrics.success([0.0, 1.0], angle_deg=[0.0]), r"^time and angle_deg must have the same shape"),
    (lambda: metrics.settling_time([0.0, 0.0], angle_deg=[0.0, 0.0]), r"^time must be strictly increasing$"),
    (lambda: metrics.control_effort([[1.0]], 0.0), r"^dt must be > 0, got 0.0"),
    (lambda: metrics.control_effort(np.zeros((0, 3)), 1.0), r"^torque must have shape \(n, joints\) with n > 0"),
    (lambda: metrics.peak_torque(np.zeros((2, 2, 2))), r"^torque must have shape \(n, joints\) with n > 0"),
    (lambda: metrics.induced_base_rate(np.zeros((0, 3))), r"^omega must have shape \(n, 3\) with n > 0"),
    (lambda: metrics.induced_base_rate(np.zeros((2, 3, 1))), r"^omega must have shape \(n, 3\) with n > 0"),
    (lambda: metrics.bootstrap_ci([1.0, 2.0], confidence=0.0), r"^confidence must be in \(0, 1\), got 0.0"),
])
def test_metric_input_errors_name_the_parameter(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("confidence", [0.0, 1.0, 1.5, -0.1, math.nan])
def test_bootstrap_confidence_outside_the_open_unit_interval_is_refused(confidence):
    with pytest.raises(ValueError, match="confidence"):
        metrics.bootstrap_ci([1.0, 2.0, 3.0], confidence=confidence)


def test_repeated_sample_times_are_refused():
    # strictly increasing: an equal pair is as wrong as a decreasing one
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.success([0.0, 1.0, 1.0, 2.0], angle_deg=[0.0] * 4)


def test_integer_inputs_are_computed_in_floating_point():
    # unsigned integers would wrap around (decreasing time looks increasing, 16**2 == 0 in uint8)
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.success(np.array([2, 1], dtype=np.uint8), angle_deg=[0.0, 0.0])
    assert metrics.control_effort(np.array([[16]], dtype=np.uint8), 1.0) == 256.0
    assert metrics.induced_base_rate(np.array([[1, 0, 0], [0, 0, 0]], dtype=np.uint8)) == 1.0


# ---------------------------------------------------------------------------------------------
# metrics: window and threshold boundaries


def test_final_window_excludes_a_sample_exactly_at_its_start():
    start = 2.0 - 1.0 + 1e-9  # time[-1] - length + the 1e-9 s tolerance, computed as the module does
    assert metrics.hold_window([0.0, start, 2.0], 1.0).tolist() == [False, False, True]
    assert metrics.tracking_window([0.0, start, 2.0], 1.0).tolist() == [False, False, True]


def test_success_needs_the_angle_strictly_below_the_threshold():
    time = np.arange(0, 100) * 0.02
    assert not metrics.success(time, angle_deg=np.full(100, 0.5), threshold_deg=0.5)
    assert metrics.success(time, angle_deg=np.full(100, np.nextafter(0.5, 0.0)), threshold_deg=0.5)


def test_success_measures_the_episode_length_from_its_first_sample():
    # 0.5 s observed, starting at t = 5 s: shorter than the hold, so no success
    assert not metrics.success([5.0, 5.25, 5.5], angle_deg=[0.0, 0.0, 0.0], hold=1.0)
    # exactly the hold (up to the tolerance) is long enough
    assert metrics.success([0.0, 1.0 - 1e-9], angle_deg=[0.0, 0.0], hold=1.0)


def test_pointing_metrics_are_the_four_single_metrics():
    time = np.arange(0, 400) * 0.02
    angle = np.where(time < 3.0, 10.0, 0.1) + 0.01 * np.sin(time)
    expected = (metrics.final_value(angle), metrics.success(time, angle_deg=angle), metrics.settling_time(time, angle_deg=angle),
                metrics.rms_over_window(time, angle))
    assert metrics.pointing_metrics(time, angle_deg=angle) == expected
    assert expected[0] == pytest.approx(0.1 + 0.01 * math.sin(time[-1]))
    assert expected[1] is True
    assert expected[2] == pytest.approx(3.0)
    assert 0.09 < expected[3] < 0.11


# ---------------------------------------------------------------------------------------------
# metrics: torques and base rate


def test_a_one_dimensional_torque_is_one_joint():
    assert metrics.control_effort([3.0, 4.0], 0.5) == 12.5
    assert metrics.peak_torque([-3.0, 2.0]) == 3.0


def test_a_single_control_interval_is_an_episode():
    assert metrics.control_effort([[1.0, 2.0, 2.0]], 1.0) == 9.0
    assert metrics.peak_torque([[1.0, -2.5, 2.0]]) == 2.5
    assert metrics.induced_base_rate([[1.0, 2.0, 3.0]]) == 0.0


def test_induced_base_rate_is_the_largest_change_from_the_first_sample():
    omega = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [3.0, 0.0, 0.0]]
    assert metrics.induced_base_rate(omega) == 3.0  # per sample, from omega[0], the largest
    assert metrics.induced_base_rate([[0.0, 0.0, 0.0], [0.0, 3.0, 4.0]]) == 5.0


# ---------------------------------------------------------------------------------------------
# metrics: the bootstrap recipe of the docstring, step by step


def _documented_bootstrap(values, statistic, confidence, n_resamples, seed):
    values = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    stats = statistic(values[rng.integers(0, values.size, size=(n_resamples, values.size))], axis=1)
    alpha = (1.0 - confidence) / 2.0
    return (float(np.quantile(stats, alpha, method="lower")), float(np.quantile(stats, 1.0 - alpha, method="higher")))


VALUES = np.random.default_rng(123).normal(size=40)


def test_bootstrap_defaults_are_median_95_percent_2000_resamples_seed_0():
    expected = _documented_bootstrap(VALUES, np.median, 0.95, 2000, 0)
    assert metrics.bootstrap_ci(VALUES) == expected
    summary = metrics.summarize(VALUES)
    assert summary == {"value": float(np.median(VALUES)), "ci_low": expected[0], "ci_high": expected[1], "n": 40}


def test_bootstrap_draws_2000_resamples_by_default():
    # the mean of a resample of 40 normal values is (almost surely) distinct for every resample,
    # so a 2001st resample moves the 2.5 % quantile (the medians of the default tie too often)
    expected = _documented_bootstrap(VALUES, np.mean, 0.95, 2000, 0)
    assert metrics.bootstrap_ci(VALUES, np.mean) == expected
    summary = metrics.summarize(VALUES, np.mean)
    assert (summary["ci_low"], summary["ci_high"]) == expected


def test_the_statistic_sees_the_values_as_floats():
    seen = []

    def statistic(values, axis=None):
        seen.append(values.dtype)
        return np.median(values, axis=axis)

    metrics.summarize(np.array([1, 5, 2, 7], dtype=np.uint8), statistic)
    metrics.bootstrap_ci([True, False, True], statistic)
    assert seen and all(dtype == np.float64 for dtype in seen)


def test_bootstrap_passes_every_argument_through():
    expected = _documented_bootstrap(VALUES, np.mean, 0.8, 500, 7)
    assert metrics.bootstrap_ci(VALUES, np.mean, 0.8, 500, 7) == expected
    summary = metrics.summarize(VALUES, np.mean, 0.8, 500, 7)
    assert (summary["ci_low"], summary["ci_high"]) == expected
    assert summary["value"] == float(np.mean(VALUES))


def test_bootstrap_of_two_values_is_an_interval():
    low, high = metrics.bootstrap_ci([0.0, 1.0], np.mean)
    assert low == 0.0 and high == 1.0  # the 2.5 % and 97.5 % of 2000 resamples reach both ends


def test_bootstrap_with_infinite_values_warns_nothing():
    # numpy's interpolating percentile computes inf - inf when a resample's top values are
    # infinite; bootstrap_ci silences that warning (the resulting interval is not pinned here:
    # see docs/mutation.md, percentile95 gives nan there)
    values = [1.0, 2.0, math.inf, math.inf, 3.0, math.inf]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        interval = metrics.bootstrap_ci(values, metrics.percentile95)
    assert len(interval) == 2 and all(isinstance(bound, float) for bound in interval)


def test_summary_of_one_and_of_no_values():
    assert metrics.summarize([3.0]) == {"value": 3.0, "ci_low": 3.0, "ci_high": 3.0, "n": 1}
    empty = metrics.summarize([])
    assert set(empty) == {"value", "ci_low", "ci_high", "n"} and empty["n"] == 0
    assert all(math.isnan(empty[key]) for key in ("value", "ci_low", "ci_high"))


# ---------------------------------------------------------------------------------------------
# geometry: the line-of-sight rate and the X-Y-Z angles of a quaternion


def test_line_of_sight_rate_is_the_derivative_of_the_line_of_sight():
    from f3r_env import geometry

    e0, e_dot = np.array([0.3, -0.2, 1.7]), np.array([0.5, 0.8, -0.4])
    h = 1e-6
    numeric = (geometry.line_of_sight(e0 + h * e_dot) - geometry.line_of_sight(e0 - h * e_dot)) / (2 * h)
    assert np.allclose(geometry.line_of_sight_rate(e0, e_dot), numeric, atol=1e-8)
    # at |e| = 1 exactly, moving sideways: the rate is the sideways speed
    assert geometry.line_of_sight_rate([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]).tolist() == [1.0, 0.0, 0.0]
    # no direction at e = 0: zero rate
    assert geometry.line_of_sight_rate([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]).tolist() == [0.0, 0.0, 0.0]
    # closer than RATE_DISTANCE_FLOOR: computed as if at that distance
    tiny = geometry.line_of_sight_rate([0.0, 0.0, 1e-9], [1.0, 0.0, 0.0])
    assert tiny.tolist() == [1.0 / geometry.RATE_DISTANCE_FLOOR, 0.0, 0.0]


def _rotation_of(quat):
    import mujoco

    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quat, dtype=float) / np.linalg.norm(quat))
    return rotation.reshape(3, 3)


@pytest.mark.parametrize("angles", [(0.3, math.pi / 3, 0.5), (-2.0, -math.pi / 3, 2.5), (0.3, math.pi / 2 - 1e-8, 0.5)])
def test_xyz_angles_of_a_quaternion_round_trip(angles):
    from f3r_env import geometry

    result = geometry.quat_to_xyz_angles(geometry.xyz_angles_to_quat(angles))
    assert np.allclose(result, angles, atol=1e-6)


@pytest.mark.parametrize("beta", [math.pi / 2, -math.pi / 2])
def test_xyz_angles_at_gimbal_lock_put_the_rotation_in_gamma(beta):
    from f3r_env import geometry

    quat = geometry.xyz_angles_to_quat((0.3, beta, 0.5))
    result = geometry.quat_to_xyz_angles(quat)
    assert result[0] == 0.0 and result[1] == pytest.approx(beta, abs=1e-12)
    assert np.allclose(geometry.xyz_angles_to_matrix(result), _rotation_of(quat), atol=1e-12)


def test_xyz_angles_of_a_quaternion_ignore_its_scale():
    from f3r_env import geometry

    quat = geometry.xyz_angles_to_quat((0.7, -0.4, 1.1))
    assert np.allclose(geometry.quat_to_xyz_angles(3.0 * quat), (0.7, -0.4, 1.1), atol=1e-12)


def test_pointing_errors_floor_e3_by_the_whole_distance():
    from f3r_env import geometry

    # |e| = 1 carried by e2: e3 = 1e-13 is inside the focal-plane floor 1e-12 |e|
    assert geometry.pointing_errors((0.0, 1.0, 1e-13)) == (0.0, 1.0 / geometry.E3_FLOOR)
    assert geometry.pointing_errors((0.0, 1.0, -1e-13)) == (-0.0, -1.0 / geometry.E3_FLOOR)


def test_xyz_angles_to_quat_takes_whole_numbers():
    from f3r_env import geometry

    assert geometry.xyz_angles_to_quat((0, 1, 0)).tolist() == geometry.xyz_angles_to_quat((0.0, 1.0, 0.0)).tolist()


# ---------------------------------------------------------------------------------------------
# observation: the health bound on the line-of-sight rate counts its third component too


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_health_check_bounds_a_line_of_sight_rate_along_the_optical_axis(sign):
    """A target 1 m to the camera's right (x4) moving along the optical axis z4 at v m/s: the rate
    is v 1/s along z4, its third component (the across-the-axis cases are in test_robust_faults)."""
    from f3r_env.env import Floating3REnv
    from f3r_env.observation import RATE_LIMIT

    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    camera = env.data.site_xpos[env.camera_site_id].copy()
    rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3).copy()
    for speed, healthy in ((2.0 * RATE_LIMIT, False), (0.5 * RATE_LIMIT, True)):
        env._target_state[:] = (*(camera + rotation[:, 0]), *(sign * speed * rotation[:, 2]))
        assert (env._observer.observe() is not None) == healthy, (speed, sign)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_velocity_of_exactly_the_limit_is_healthy(sign):
    from f3r_env.env import Floating3REnv
    from f3r_env.observation import VELOCITY_LIMIT

    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    env.data.qvel[6] = sign * VELOCITY_LIMIT  # "beyond this" is unhealthy: the limit itself is not
    assert env._observer.observe() is not None
    env.data.qvel[6] = sign * np.nextafter(VELOCITY_LIMIT, math.inf)
    assert env._observer.observe() is None


# ---------------------------------------------------------------------------------------------
# checks: the messages name what was expected and what was given


def test_vector_messages_for_strings_say_how_many_numbers_were_expected():
    from f3r_env.checks import vector

    with pytest.raises(ValueError, match=r"^x must be a real number, got the string '0.5'$"):
        vector("x", "0.5", 1)
    with pytest.raises(ValueError, match=r"^x must be 2 real numbers, got the string '0.5'$"):
        vector("x", "0.5", 2)


def test_vector_takes_an_object_array_of_numbers():
    """Only strings among the values are refused as strings: an object array of numbers (e.g.
    ``Fraction``s) is numbers (the ``and`` of the dtype and element tests)."""
    from fractions import Fraction

    from f3r_env.checks import vector

    assert vector("x", np.array([Fraction(1, 2), 2], dtype=object), 2) == (0.5, 2.0)
    with pytest.raises(ValueError, match=r"^x must be 2 real numbers, got strings in"):
        vector("x", np.array([1, "2"], dtype=object), 2)


def test_config_message_names_the_type_given():
    from f3r_env.checks import config

    with pytest.raises(ValueError, match=r"^sensing must be None, one of \['a'\], a dict or a dict, got int$"):
        config("sensing", 3, dict, {"a": 1})


# ---------------------------------------------------------------------------------------------
# actuation: the config stores its checked values, the ranges and the messages name their owner


def test_actuation_config_stores_each_checked_value():
    """Every field is stored as its check returns it (floats in tuples, a plain int), not as given."""
    from f3r_env.actuation import ActuationConfig

    config = ActuationConfig.ideal(delay_steps=np.int64(2), torque_saturation=[0.5, 0.6, 0.7],
                                   torque_scale=np.array([1.1, 0.9, 1.0]), viscous_friction=[0, 1, 2],
                                   coulomb_friction=[3, 0, 1])
    assert type(config.delay_steps) is int and config.delay_steps == 2
    for name, value in (("torque_saturation", (0.5, 0.6, 0.7)), ("torque_scale", (1.1, 0.9, 1.0)),
                        ("viscous_friction", (0.0, 1.0, 2.0)), ("coulomb_friction", (3.0, 0.0, 1.0))):
        stored = getattr(config, name)
        assert type(stored) is tuple and stored == value and all(type(x) is float for x in stored), name
    ranged = ActuationConfig.ideal(randomise={"delay_steps": [0, 2]})
    assert ranged.randomise == (("delay_steps", 0, 2),)  # checked and stored as (name, low, high)


def test_actuation_config_coulomb_friction_range_and_owner_in_messages():
    from f3r_env.actuation import ActuationConfig

    assert ActuationConfig.ideal(coulomb_friction=(100.0, 0.0, 0.0)).coulomb_friction[0] == 100.0
    for bad in (-0.1, 100.5):
        with pytest.raises(ValueError, match=r"^coulomb_friction\[0\] must be in \[0.0, 100.0\]"):
            ActuationConfig.ideal(coulomb_friction=(bad, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"^ActuationConfig\.randomise must be a mapping"):
        ActuationConfig.ideal(randomise=5)


def test_ideal_actuation_has_no_friction_and_an_actuator_starts_without_ranges():
    from f3r_env.actuation import ActuationConfig, Actuator

    ideal = ActuationConfig.ideal()
    assert ideal.viscous_friction == ideal.coulomb_friction == (0.0, 0.0, 0.0)
    actuator = Actuator(ActuationConfig.ideal(randomise={"delay_steps": (0, 2)}))
    assert actuator.episode.randomise == ()  # before reset: the config's own values, no ranges


# ---------------------------------------------------------------------------------------------
# params: stored as checked, every bound, the triangle inequality at its boundary, Scenario's checks


def test_params_store_each_checked_value():
    from f3r_env import Params

    params = Params(base_mass=np.int64(20), link_masses=[1, 1, 1], joint_stiffness=[0, 0, 0], joint_damping=[0, 1, 0],
                    gravity=np.int64(0), base_inertia=np.float32(2.0), torque_limits=[1, 1, 0.5],
                    link_inertias=[[1, 1, 1], [1, 1, 1], [1, 1, 1]])
    for name in ("base_mass", "gravity", "base_inertia"):
        assert type(getattr(params, name)) is float, name
    for name in ("link_masses", "joint_stiffness", "joint_damping", "torque_limits"):
        stored = getattr(params, name)
        assert type(stored) is tuple and all(type(x) is float for x in stored), name
    assert params.link_inertias == ((1.0, 1.0, 1.0),) * 3 and all(type(row) is tuple for row in params.link_inertias)


def test_params_bounds_and_the_inertia_triangle_inequality():
    from f3r_env import Params

    with pytest.raises(ValueError, match=r"^joint_damping\[1\] must be in \[0.0, inf\]"):
        Params(joint_damping=(0.0, -0.1, 0.0))
    with pytest.raises(ValueError, match=r"^link_inertias must be a 3x3 array of reals"):
        Params(link_inertias=[[1 + 1j, 1, 1], [1, 1, 1], [1, 1, 1]])  # complex: not reals, as a whole
    for moments in ((1.0, 1.0, 2.0), (2.0, 1.0, 1.0), (1.0, 2.0, 1.0)):  # equality is allowed, each way
        assert Params(link_inertias=(moments, (1.0, 1.0, 1.0), (1.0, 1.0, 1.0))).link_inertias[0] == moments
    message = (r"^link_inertias\[0\] = \(.*\) violates the triangle inequality of principal moments "
               r"\(each moment must be <= the sum of the other two\)$")
    for moments in ((1.0, 1.0, 2.1), (2.1, 1.0, 1.0), (1.0, 2.1, 1.0)):  # each of the three conditions alone
        with pytest.raises(ValueError, match=message):
            Params(link_inertias=(moments, (1.0, 1.0, 1.0), (1.0, 1.0, 1.0)))


def test_scenario_checks_params_and_takes_an_initial_state_as_an_array():
    from f3r_env.params import InitialState, Scenario

    with pytest.raises(ValueError, match=r"^params must be an f3r_env\.Params, got int$"):
        Scenario(params=5)
    scenario = Scenario(initial_state=np.zeros(18), target=[1, 2, 3])
    assert isinstance(scenario.initial_state, InitialState) and scenario.initial_state == InitialState()
    assert type(scenario.target) is tuple and scenario.target == (1.0, 2.0, 3.0)  # stored as checked


# ---------------------------------------------------------------------------------------------
# model: where the XML is found, the drawn robot is the simulated one, the RK4 stability check's
# boundary against an independent computation


def test_find_xml_prefers_the_packaged_copy_then_the_repository_and_names_both(tmp_path, monkeypatch):
    from f3r_env import model

    assert model.find_xml() == model.XML_PATH and model.XML_PATH.is_file()
    package = tmp_path / "site" / "f3r_env"
    (package / "assets").mkdir(parents=True)
    (tmp_path / "site" / "assets").mkdir()
    (tmp_path / "site" / "assets" / "floating3r.xml").write_text("<mujoco/>")
    monkeypatch.setattr(model, "__file__", str(package / "model.py"))
    assert model.find_xml() == (tmp_path / "site" / "assets" / "floating3r.xml").resolve()  # a clone's layout
    (package / "assets" / "floating3r.xml").write_text("<mujoco/>")
    assert model.find_xml() == (package / "assets" / "floating3r.xml").resolve()  # a wheel's copy first
    (package / "assets" / "floating3r.xml").unlink()
    (package / "assets" / "floating3r.xml").mkdir()  # not a file
    (tmp_path / "site" / "assets" / "floating3r.xml").unlink()
    with pytest.raises(FileNotFoundError) as error:
        model.find_xml()
    assert str(error.value) == (f"floating3r.xml not found in {(package / 'assets').resolve()} "
                                f"or {(tmp_path / 'site' / 'assets').resolve()}")


@pytest.mark.parametrize("build", ["build_spec", "build_model"])
def test_model_builders_default_to_the_seeds_params_and_name_a_wrong_type(build):
    import mujoco

    from f3r_env import Params, model

    make = getattr(model, build)
    built = make()
    built = built.compile() if isinstance(built, mujoco.MjSpec) else built
    reference = model.build_spec(Params()).compile()
    np.testing.assert_array_equal(built.body_mass, reference.body_mass)
    with pytest.raises(ValueError, match=r"^params must be an f3r_env\.Params, got str$"):
        make("seed")


def _segment(model, geom: str) -> tuple[np.ndarray, np.ndarray]:
    """A capsule's two end points in its body's frame (MuJoCo keeps a ``fromto`` geom as a centre,
    an orientation whose z axis runs along it and a half length)."""
    import mujoco

    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
    axis = np.zeros(9)
    mujoco.mju_quat2Mat(axis, model.geom_quat[g])
    half = model.geom_size[g, 1] * axis.reshape(3, 3)[:, 2]
    return model.geom_pos[g] - half, model.geom_pos[g] + half


@pytest.mark.parametrize("lengths", [(0.25, 0.25, 0.25), (0.4, 0.3, 0.2), (0.3, 0.2, 0.04)])
def test_the_drawn_links_and_camera_are_where_the_joints_and_the_camera_frame_are(lengths):
    """Each link's capsule runs from its joint to the next one; the camera housing ends 3 cm behind
    the optical centre (at half the last link when that is shorter) and the eye camera sits at the
    camera frame: what a viewer shows is the robot that runs."""
    import mujoco

    from f3r_env import Params
    from f3r_env.model import CAMERA_SITE, EYE_CAMERA, build_model

    l1, l2, l3 = lengths
    model = build_model(Params(link_lengths=lengths))
    housing = max(l3 - 0.03, 0.5 * l3)
    for geom, end in (("link1", (l1, 0, 0)), ("link2", (0, -l2, 0)), ("link3", (0, 0, housing))):
        ends = sorted(_segment(model, geom), key=np.linalg.norm)
        np.testing.assert_allclose(ends[0], 0.0, atol=1e-12, err_msg=geom)
        np.testing.assert_allclose(ends[1], end, atol=1e-12, err_msg=geom)
    camera_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "camera_body")
    np.testing.assert_allclose(model.geom_pos[camera_body], (0, 0, housing), atol=1e-12)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
    eye = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, EYE_CAMERA)
    assert model.cam_bodyid[eye] == model.site_bodyid[site]
    np.testing.assert_allclose(model.cam_pos[eye], model.site_pos[site], atol=1e-12)
    np.testing.assert_allclose(model.site_pos[site], (0, 0, l3), atol=1e-12)


def test_rk4_amplification_is_the_fourth_order_taylor_polynomial_of_exp():
    from f3r_env.model import _rk4_amplification

    for z in (0.3, -2.0, 1.5j, -1.0 + 2.0j, -2.5 - 0.7j, 3.0 + 1.0j):
        assert _rk4_amplification(z) == pytest.approx(abs(sum(z ** k / math.factorial(k) for k in range(5))), rel=1e-14)
    # the stability region's known edges: about -2.785 on the real axis, 2 sqrt(2) on the imaginary one
    assert _rk4_amplification(-2.78) < 1.0 < _rk4_amplification(-2.79)
    assert _rk4_amplification(2.82j) < 1.0 < _rk4_amplification(2.84j)


def _documented_configurations() -> list[np.ndarray]:
    """The joint angles the check documents: theta = 0, then 7 draws of ``default_rng(0).uniform(-pi, pi, 3)``."""
    rng = np.random.default_rng(0)
    return [np.zeros(3)] + [rng.uniform(-np.pi, np.pi, 3) for _ in range(7)]


def _stability_oracle(params, configurations=None) -> float:
    """The largest RK4 amplification of the joints' spring-damper modes over ``configurations``
    (joint angles; default the documented ones), computed independently: the quadratic eigenproblem
    ``(M lambda^2 + C lambda + K) v = 0`` as a generalized eigenproblem (no mass-matrix inverse),
    RK4's R(z) as a Taylor sum."""
    import mujoco
    import scipy.linalg

    from f3r_env.model import build_spec

    model = build_spec(params).compile()  # unchecked
    data = mujoco.MjData(model)
    nv = model.nv
    stiffness = np.diag(np.r_[np.zeros(nv - 3), params.joint_stiffness])
    damping = np.diag(np.r_[np.zeros(nv - 3), params.joint_damping])
    worst = 0.0
    for angles in _documented_configurations() if configurations is None else configurations:
        data.qpos[:] = model.qpos0
        data.qpos[7:10] = angles
        mujoco.mj_forward(model, data)
        mass = np.zeros((nv, nv))
        mujoco.mj_fullM(model, data, mass)
        a = np.block([[np.zeros((nv, nv)), np.eye(nv)], [-stiffness, -damping]])
        b = np.block([[np.eye(nv), np.zeros((nv, nv))], [np.zeros((nv, nv)), mass]])
        eigenvalues = scipy.linalg.eig(a, b, right=False)
        for z in eigenvalues[np.isfinite(eigenvalues)] * model.opt.timestep:
            worst = max(worst, abs(sum(z ** j / math.factorial(j) for j in range(5))))
    return worst


def _joint1_damping_boundary(configurations=None, steps: int = 40) -> float:
    """The largest joint-1 damping [N m s/rad] that RK4 integrates at 5 ms over ``configurations``
    (by bisection on :func:`_stability_oracle`)."""
    from f3r_env import Params

    low, high = 0.0, 100.0
    for _ in range(steps):
        mid = 0.5 * (low + high)
        unstable = _stability_oracle(Params(joint_damping=(mid, 0.0, 0.0)), configurations) > 1.0 + 1e-9
        low, high = (low, mid) if unstable else (mid, high)
    return low


@pytest.mark.slow
def test_the_stability_checks_sample_of_configurations_is_within_half_a_percent():
    """The figures of ``check_joint_stability``'s docstring and docs/mutation.md: for joint-1
    damping the documented 8 configurations give 35.44 N m s/rad (theta = 0 alone would allow 61);
    300 further random configurations find a boundary at most 0.5 % lower (0.4 % measured)."""
    pytest.importorskip("scipy")
    sampled = _joint1_damping_boundary()
    assert 35.4 < sampled < 35.5
    assert 60.0 < _joint1_damping_boundary([np.zeros(3)]) < 62.0
    rng = np.random.default_rng(123)
    dense = _joint1_damping_boundary(_documented_configurations() + [rng.uniform(-np.pi, np.pi, 3) for _ in range(300)],
                                     steps=30)
    assert 0.995 * sampled < dense < sampled
    print(f"joint-1 damping boundary: 8 configurations {sampled:.4f}, 308 configurations {dense:.4f} "
          f"({100 * (1 - dense / sampled):.2f} % lower)")


def test_the_stability_check_refuses_exactly_beyond_the_independent_boundary():
    """Joint-1 damping (its effective inertia varies most with the configuration: the boundary is
    set by one of the random configurations, 35.44 N m s/rad, where theta = 0 alone would allow
    61): the check accepts 0.2 % below the independently computed boundary and refuses 0.2 % above,
    with a message naming the parameters, the timestep and the way out."""
    pytest.importorskip("scipy")
    from f3r_env import Params
    from f3r_env.model import build_model

    low = _joint1_damping_boundary()
    assert 35.0 < low < 36.0
    build_model(Params(joint_damping=(0.998 * low, 0.0, 0.0)))  # accepted
    message = (r"^joint_stiffness = \(0\.0, 0\.0, 0\.0\) and joint_damping = \(35\.5\d*, 0\.0, 0\.0\) are too stiff "
               r"for RK4 at sim_dt = 0\.005 s: a joint mode has lambda \* sim_dt = -2\.79, outside RK4's stability "
               r"region \(\|lambda \* sim_dt\| must stay below about 2\.78 on the real axis\); lower "
               r"joint_stiffness/joint_damping, raise the link inertias, or lower sim_dt$")
    with pytest.raises(ValueError, match=message):
        build_model(Params(joint_damping=(1.002 * low, 0.0, 0.0)))


def test_the_stability_check_damps_and_springs_the_joints_only_not_the_free_base():
    """A feather-light base (1 mg, 1e-6 kg m^2) with a barely damped joint is accepted: a spring or a
    damper of 1 on the base's own coordinates would have modes far outside RK4's region."""
    from f3r_env import Params
    from f3r_env.model import build_model

    build_model(Params(base_mass=1e-6, base_inertia=1e-6, joint_damping=(1e-6, 0.0, 0.0)))
    build_model(Params(base_mass=1e-6, base_inertia=1e-6, joint_stiffness=(1e-6, 0.0, 0.0)))


def test_the_stability_check_tries_theta_zero_then_seven_seeded_draws(monkeypatch):
    """The configurations the check evaluates, recorded where it takes each mass matrix: the
    documented theta = 0 and 7 draws of ``default_rng(0).uniform(-pi, pi, 3)``, the same on every
    call (a check that depends on luck would accept a model on one run and refuse it on the next)."""
    import mujoco

    from f3r_env import Params
    from f3r_env.model import build_spec, check_joint_stability

    params = Params(joint_damping=(0.1, 0.0, 0.0))
    model = build_spec(params).compile()
    seen = []
    full_mass = mujoco.mj_fullM

    def spy(m, data, mass):
        seen.append(np.array(data.qpos[7:10]))
        return full_mass(m, data, mass)

    monkeypatch.setattr(mujoco, "mj_fullM", spy)
    check_joint_stability(model, params)
    expected = _documented_configurations()
    assert len(seen) == 8
    for got, want in zip(seen, expected):
        np.testing.assert_array_equal(got, want)
    check_joint_stability(model, params)
    np.testing.assert_array_equal(np.array(seen[8:]), np.array(seen[:8]))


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
    with pytest.raises(ValueError, match=r"^image_height must be an integer in \[1, 100000\], got 100001$"):
        CameraConfig(image_height=100_001)
    assert EncoderConfig(counts_per_revolution=2 ** 32).counts_per_revolution == 2 ** 32
    with pytest.raises(ValueError, match=r"^counts_per_revolution must be an integer in \[2, 4294967296\]"):
        EncoderConfig(counts_per_revolution=2 ** 32 + 1)
    assert GyroConfig(bias_std_deg=100.0).bias_std_deg == 100.0
    for bad in (-0.1, 100.5):
        with pytest.raises(ValueError, match=r"^bias_std_deg must be in \[0.0, 100.0\]"):
            GyroConfig(bias_std_deg=bad)
    assert check_fovy_deg(0.5) == 0.5  # any angle in (0, 180)
    for bad in ("60", True, 0.0, 180.0):
        with pytest.raises(ValueError, match=r"^fovy_deg must be a number in \(0, 180\) degrees"):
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
    with pytest.raises(ValueError, match=r"^SensingConfig\.randomise: each field may have one range, got more for "
                                         r"\['camera\.latency_frames'\]$"):
        SensingConfig(randomise=(("camera.latency_frames", 0, 2), ("camera.latency_frames", 1, 1)))
    cases = [({3: (0, 1)}, r"^SensingConfig\.randomise: field names must be strings, got 3$"),
             ({"camera.latency_frames": (-1, 2)}, r"^SensingConfig\.randomise\['camera\.latency_frames'\] = \(-1, 2\): "
                                                  r"latency_frames range low must be an integer"),
             ({"camera.centroid_noise_px": ("a", 1)}, r"^SensingConfig\.randomise\[.*\] = .*: centroid_noise_px range low must"),
             ({"camera.centroid_noise_px": (0.1, "b")}, r"^SensingConfig\.randomise\[.*\] = .*: centroid_noise_px range high must"),
             ({"camera.a.b": (0, 1)}, r"cannot randomise CameraConfig\.a\.b: randomisable fields are")]
    for randomise, message in cases:
        with pytest.raises(ValueError, match=message):
            SensingConfig(randomise=randomise)
    with pytest.raises(ValueError, match=r"^camera must be an f3r_env\.sensing\.CameraConfig or a dict, got int$"):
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
            with pytest.raises(ValueError, match=r"^ctrl_dt must be in \(0\.0, inf\], got"):
                make(bad)
    with pytest.raises(ValueError, match=r"^fovy_deg: the camera config has none, so the MJCF camera's must be given$"):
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


# ---------------------------------------------------------------------------------------------
# env: the action's accepted forms, the divergence and reset messages, reset_model, the target in
# the camera frame, deep copies, human rendering on step, the image-centre cross


def _env(**kwargs):
    import gymnasium

    import f3r_env  # noqa: F401

    return gymnasium.make("Floating3R-v0", **kwargs).unwrapped


def test_actions_as_object_arrays_of_numbers_are_taken_and_booleans_refused():
    env = _env()
    env.reset(seed=0)
    as_objects = np.array([0.5, 0, np.float32(-0.25)], dtype=object)
    assert env._check_action(as_objects) == [0.5, 0.0, -0.25]
    env.step(as_objects)
    np.testing.assert_array_equal(env.data.ctrl, [0.5, 0.0, -0.25])
    for refused in (np.array([True, 0.0, 0.0], dtype=object), np.array([True, False, True])):
        with pytest.raises(ValueError, match=r"^action must be 3 real numbers \(int or float\) in \[-1, 1\], got array"):
            env.step(refused)
    with pytest.raises(ValueError, match=r"^action must be 3 real numbers \(int or float\) in \[-1, 1\], got \[\[1, 2\], 3\]$"):
        env.step([[1, 2], 3])  # ragged: numpy cannot make an array of it


def test_divergence_names_mujocos_warnings_or_the_health_limits():
    import mujoco

    from f3r_env.env import RATE_LIMIT, VELOCITY_LIMIT

    env = _env()
    env.reset(seed=0)
    assert env._divergence() == (f"a velocity beyond {VELOCITY_LIMIT:g}, a line-of-sight rate of {RATE_LIMIT:g} or "
                                 "more (|r1| + |r2| + |r3|), or a non-finite state")
    env.data.warning.number[int(mujoco.mjtWarning.mjWARN_BADQACC)] = 1
    env.data.warning.number[int(mujoco.mjtWarning.mjWARN_BADCTRL)] = 2
    assert env._divergence() == "MuJoCo warning: mjWARN_BADQACC, mjWARN_BADCTRL"


def test_a_step_before_reset_says_what_reset_sets():
    from gymnasium.error import ResetNeeded

    with pytest.raises(ResetNeeded) as error:
        _env().step(np.zeros(3))
    assert str(error.value) == ("Floating3REnv.step() before reset(): call reset() first (it sets the initial state "
                                "and the target)")


@pytest.mark.parametrize("sensing", [None, "camera"])
def test_reset_model_gives_the_observation_of_the_envs_kind(sensing):
    env = _env(sensing=sensing)
    env.reset(seed=0)
    observation = env.reset_model()
    assert observation.shape == env.observation_space.shape == ((18,) if sensing is None else (17,))
    assert np.all(np.isfinite(observation)) and env.observation_space.contains(observation)
    if sensing is not None:
        np.testing.assert_array_equal(observation, env._sensed)


def test_target_in_camera_is_the_target_seen_from_the_camera_site():
    import mujoco

    from f3r_env.model import CAMERA_SITE

    env = _env()
    env.reset(seed=4)
    env.step(np.array([0.3, -0.2, 0.1]))
    site = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
    rotation = env.data.site_xmat[site].reshape(3, 3)
    expected = rotation.T @ (env.target_position - env.data.site_xpos[site])
    np.testing.assert_allclose(env.target_in_camera(), expected, rtol=0, atol=1e-12)
    assert np.linalg.norm(expected) > 0.1


def test_a_deep_copy_keeps_the_keywords_shared_objects_and_the_sensed_observation():
    import copy

    env = _env(precision_weight=0.5, target_motion="linear", sensing="camera")
    env.reset(seed=2)
    env.step(np.array([0.2, 0.1, 0.0]))
    twin, generator = copy.deepcopy([env, env.np_random])
    assert twin.precision_weight == 0.5 and twin.target_motion == "linear"
    assert twin.np_random is generator and generator is not env.np_random  # one copy of a shared object
    np.testing.assert_array_equal(twin._sensed, env._sensed)
    for _ in range(3):
        a, b = env.step(np.array([0.1, 0.0, -0.1])), twin.step(np.array([0.1, 0.0, -0.1]))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]


def test_a_human_render_mode_renders_after_each_step():
    env = _env(render_mode="human")
    calls = []
    env.render = lambda: calls.append(env.data.time)  # no window here: count the calls
    env.reset(seed=0)
    env.step(np.zeros(3))
    env.step(np.zeros(3))
    assert len(calls) == 3 and calls[1] < calls[2]


def _expected_cross(height: int, width: int) -> np.ndarray:
    """The documented cross, pixel by pixel: arms of max(3, min/20) px, a gap of max(2, min/60) px."""
    mask = np.zeros((height, width), bool)
    cy, cx = (height - 1) / 2, (width - 1) / 2
    short = min(height, width)
    arm, gap = max(3, short // 20), max(2, short // 60)
    for r in range(height):
        if gap <= abs(r - cy) <= arm:
            mask[r, int(round(cx))] = True
    for c in range(width):
        if gap <= abs(c - cx) <= arm:
            mask[int(round(cy)), c] = True
    return mask


@pytest.mark.parametrize("size", [(480, 640), (48, 64), (31, 17), (120, 120), (600, 200), (130, 130), (151, 151)])
# (130: an arm of 130 / 20 = 6.5 px would reach the rows 6.5 px from an even image's centre; 151: a gap
# of 151 / 60 = 2.5 px would leave out the rows 2 px from an odd image's centre: the floors decide)
def test_the_image_centre_cross_is_green_where_documented_and_nothing_else(size):
    from f3r_env.env import _mark_image_centre

    image = np.full((*size, 3), 7, np.uint8)
    _mark_image_centre(image)
    mask = _expected_cross(*size)
    np.testing.assert_array_equal(image[mask], np.tile([0, 255, 0], (mask.sum(), 1)))
    np.testing.assert_array_equal(image[~mask], 7)


def test_only_the_eye_cameras_colour_image_gets_the_cross():
    from f3r_env.model import EXTERNAL_CAMERA

    cross = _expected_cross(48, 64)
    eye = _env(render_mode="rgb_array", width=64, height=48)
    eye.reset(seed=0)
    image = eye.render()
    assert np.all(image[cross] == [0, 255, 0])
    external = _env(render_mode="rgb_array", width=64, height=48, camera_name=EXTERNAL_CAMERA)
    external.reset(seed=0)
    assert not np.all(external.render()[cross] == [0, 255, 0])
    depth = _env(render_mode="depth_array", width=64, height=48)
    depth.reset(seed=0)
    assert depth.render().shape == (48, 64)  # a depth image is left as measured


def test_a_reset_draws_angles_rates_and_base_rate_as_documented_and_reports_no_sight_rate_cost():
    from gymnasium.utils import seeding

    env = _env(joint_rate_std=0.1, base_angular_velocity_std=0.05)
    _, info = env.reset(seed=11)
    rng, _ = seeding.np_random(11)
    angles = rng.uniform(-env.joint_angle_range, env.joint_angle_range, size=3)
    rates = rng.normal(0.0, 0.1, size=3)
    omega = rng.normal(0.0, 0.05, size=3)
    np.testing.assert_allclose(env.data.qpos[7:10], angles, rtol=0, atol=1e-15)
    np.testing.assert_allclose(env.data.qvel[6:9], rates, rtol=0, atol=1e-15)
    np.testing.assert_allclose(env.data.qvel[3:6], omega, rtol=0, atol=1e-15)  # the level base: body = earth frame
    assert info["reward_sight_rate"] == 0.0 and info["reward_pointing"] == 0.0


def test_the_marker_is_drawn_on_the_line_of_sight_to_the_target():
    import mujoco

    from f3r_env.model import CAMERA_SITE, TARGET_MARKER

    env = _env()
    env.reset(seed=0, options={"target": (1.0, 2.0, 3.0)})
    site = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
    camera = env.data.site_xpos[site]
    marker = env.model.body_mocapid[mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, TARGET_MARKER)]
    sight = np.array([1.0, 2.0, 3.0]) - camera
    expected = camera + env.marker_distance * sight / np.linalg.norm(sight)
    np.testing.assert_allclose(env.data.mocap_pos[marker], expected, rtol=0, atol=1e-12)


def test_a_target_at_the_camera_stays_put_and_its_marker_is_on_the_optical_axis():
    env = _env(target_motion="linear")
    env.reset(seed=0)
    camera = env._camera_pos.copy()  # the same start again: the same seed
    observation, _ = env.reset(seed=0, options={"target": tuple(camera)})
    assert np.all(np.isfinite(observation)) and np.all(env.target_velocity() == 0.0)
    axis = env._camera_rot.reshape(3, 3)[:, 2]
    marker = env.model.body_mocapid[env.model.body("target_marker").id]
    np.testing.assert_allclose(env.data.mocap_pos[marker], camera + env.marker_distance * axis, rtol=0, atol=1e-12)
    env.step(np.zeros(3))
    assert np.all(np.isfinite(env.target_position))


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.6, 0.0, 0.8)])
def test_a_linear_target_moves_across_the_line_of_sight_at_the_stated_rate_also_along_the_x_axis(direction):
    env = _env(target_motion="linear")
    env.reset(seed=0)
    camera = env._camera_pos.copy()
    env.reset(seed=0, options={"target": tuple(camera + 2.0 * np.array(direction))})
    velocity = env.target_velocity()
    assert np.all(np.isfinite(velocity))
    assert abs(velocity @ direction) < 1e-12  # across the line of sight
    assert np.linalg.norm(velocity) == pytest.approx(env.target_angular_speed * 2.0, rel=1e-12)


def test_the_documented_keyword_defaults_are_the_constructors():
    """The env docstring's table (Parameter | Type | Default | Description) against the signature."""
    import ast
    import inspect

    from f3r_env.env import Floating3REnv

    signature = inspect.signature(Floating3REnv.__init__).parameters
    lines = [line.strip() for line in Floating3REnv.__doc__.splitlines()]
    start = lines.index("| Parameter | Type | Default | Description |") + 2  # after the header and its rule
    documented = {}
    for row in lines[start:]:
        if not row.startswith("| "):
            break
        name, _, default = (cell.strip() for cell in row.strip("|").split("|")[:3])
        documented[name] = ast.literal_eval(default)
    assert len(documented) >= 20 and set(documented) <= set(signature)
    made = Floating3REnv()  # the defaults as the constructor applies them
    for name, default in documented.items():
        assert signature[name].default == default, name
        if name != "params":  # None: the seed's values, Params()
            assert getattr(made, name) == default, name


def test_image_sizes_of_one_pixel_are_whole_numbers():
    from f3r_env.env import _pixels

    assert _pixels("width", 1) == 1 and _pixels("height", 2.0) == 2
    with pytest.raises(ValueError, match=r"^width must be a whole number of pixels >= 1, got 0$"):
        _pixels("width", 0)


def test_reset_options_message_and_a_scenario_given_as_an_object():
    from f3r_env.params import scenario

    env = _env()
    with pytest.raises(ValueError) as error:
        env.reset(options="seed-example-1")
    assert str(error.value) == ("options must be a mapping (None or a dict with keys from ['scenario', 'initial_state', "
                                "'target', 'target_velocity']), got str 'seed-example-1'; e.g. options={'scenario': "
                                "'seed-example-1'}")
    by_name, _ = env.reset(seed=0, options={"scenario": "seed-example-1"})
    as_object, _ = env.reset(seed=0, options={"scenario": scenario("seed-example-1")})
    np.testing.assert_array_equal(by_name, as_object)


def test_a_reset_state_beyond_float32_is_refused_with_the_way_out():
    state = np.zeros(18)
    state[15] = 1e39  # a joint rate beyond float32's range: the observation would be infinite
    with pytest.raises(ValueError) as error:
        _env().reset(seed=0, options={"initial_state": state})
    assert str(error.value) == (
        "the reset state gives a non-finite observation: initial_state velocities must be finite and far below "
        "float32's range (episodes end above VELOCITY_LIMIT = 1e+06), and target / target_velocity must keep the "
        "line-of-sight rate finite")


def test_copies_and_pickles_keep_every_keyword():
    import copy
    import pickle

    from f3r_env import Params

    keywords = dict(params=Params(base_mass=10.0), sim_dt=0.0025, ctrl_dt=0.01, pointing_weight=0.9,
                    ctrl_cost_weight=0.02, precision_weight=0.3, precision_scale_deg=2.0, sight_rate_cost_weight=0.1,
                    target_motion="circular", target_angular_speed=0.2, target_circle_angle=0.05,
                    target_distance_range=(3.0, 30.0), max_initial_pointing_error_deg=90.0, joint_angle_range=1.0,
                    joint_rate_std=0.1, base_angular_velocity_std=0.01, marker_distance=2.0, render_mode="rgb_array",
                    width=64, height=48, camera_name="external", sensing="camera", actuation="realistic")
    env = _env(**keywords)
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        for name in keywords:
            assert getattr(twin, name) == getattr(env, name), name


def test_env_ranges_and_messages_of_the_timesteps_and_params():
    _env(ctrl_dt=10.0)  # the longest control period
    for bad in (10.5, 0.001):  # above 10 s, below sim_dt
        with pytest.raises(ValueError, match=rf"^ctrl_dt must be in \[0\.005, 10\.0\], got {bad}$"):
            _env(ctrl_dt=bad)
    with pytest.raises(ValueError, match=r"^params must be an f3r_env\.Params, a dict or None, got int$"):
        _env(params=5)


_ENV_RANGES = [  # keyword, values accepted at the ends of its range, refused values, the range as the message gives it
    ("pointing_weight", [0.0], [-0.1], r"\[0\.0, inf\]"),
    ("ctrl_cost_weight", [0.0], [-0.1], r"\[0\.0, inf\]"),
    ("precision_weight", [0.0], [-0.1], r"\[0\.0, inf\]"),
    ("precision_scale_deg", [1e-6, 180.0], [0.0, 181.0], r"\(0\.0, 180\.0\]"),
    ("sight_rate_cost_weight", [0.0, 1e6], [-1.0, 2e6], r"\[0\.0, 1000000\.0\]"),
    ("target_angular_speed", [0.0, 100.0], [-0.1, 100.5], r"\[0\.0, 100\.0\]"),
    ("target_circle_angle", [1e-6, 1.0], [0.0, 1.5], r"\(0\.0, 1\.0\]"),
    ("max_initial_pointing_error_deg", [0.0, 180.0], [-1.0, 181.0], r"\[0\.0, 180\.0\]"),
    ("joint_angle_range", [0.0, math.pi], [-0.1, 3.2], r"\[0\.0, 3\.14159\d*\]"),
    ("joint_rate_std", [0.0, 100.0], [-1.0, 100.5], r"\[0\.0, 100\.0\]"),
    ("base_angular_velocity_std", [0.0, 100.0], [-1.0, 100.5], r"\[0\.0, 100\.0\]"),
    ("marker_distance", [1e-6], [0.0], r"\(0\.0, inf\]"),
]


@pytest.mark.parametrize(("name", "accepted", "refused", "accepted_range"), _ENV_RANGES, ids=[r[0] for r in _ENV_RANGES])
def test_env_keyword_ranges_at_both_ends(name, accepted, refused, accepted_range):
    for value in accepted:
        assert getattr(_env(**{name: value}), name) == value
    for value in refused:
        with pytest.raises(ValueError, match=rf"^{name} must be in {accepted_range}, got {value}$"):
            _env(**{name: value})


def test_timesteps_and_the_distance_range_at_their_ends():
    assert _env(sim_dt=1.0, ctrl_dt=1.0).sim_dt == 1.0
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match=rf"^sim_dt must be in \(0\.0, 1\.0\], got {bad}$"):
            _env(sim_dt=bad, ctrl_dt=2.0)
    with pytest.raises(ValueError, match=r"^ctrl_dt must be a whole multiple of sim_dt = 0\.005, got 0\.020000001$"):
        _env(ctrl_dt=0.020000001)  # 5e-8 of a step off: beyond the 1e-9 relative tolerance
    assert _env(target_distance_range=(1.0, 1.0)).target_distance_range == (1.0, 1.0)
    with pytest.raises(ValueError, match=r"^target_distance_range\[0\] must be in \(0\.0, inf\], got 0\.0$"):
        _env(target_distance_range=(0.0, 1.0))
    with pytest.raises(ValueError, match=r"^target_distance_range must be \(low, high\) with low <= high, got \(2\.0, 1\.0\)$"):
        _env(target_distance_range=(2.0, 1.0))


def test_the_spaces_are_float32():
    for env in (_env(), _env(sensing="camera")):
        assert env.observation_space.dtype == np.float32 and env.action_space.dtype == np.float32


def test_the_external_camera_renders_another_view_than_the_eye():
    from f3r_env.model import EXTERNAL_CAMERA

    images = []
    for name in ("eye", EXTERNAL_CAMERA):
        env = _env(render_mode="rgb_array", width=64, height=48, camera_name=name)
        env.reset(seed=0)
        image = env.render()
        image[_expected_cross(48, 64)] = 0  # the eye view's cross aside
        images.append(image.astype(int))
    assert np.abs(images[0] - images[1]).mean() > 5.0


def test_a_model_with_its_joints_elsewhere_is_refused(monkeypatch):
    from f3r_env import env as env_module

    monkeypatch.setattr(env_module, "JOINTS", ("theta2", "theta1", "theta3"))
    with pytest.raises(RuntimeError) as error:
        _env()
    assert str(error.value) == "floating3r.xml: expected the joints at qpos 7..9 after the free joint"


def test_a_diverged_step_earns_the_worst_reward_of_the_weights():
    state = np.zeros(18)
    state[15] = 2e6  # a joint rate above VELOCITY_LIMIT: the first step diverges
    env = _env(pointing_weight=2.0, ctrl_cost_weight=0.01, precision_weight=0.5)
    env.reset(seed=0, options={"initial_state": state})
    _, reward, terminated, _, info = env.step(np.ones(3))
    assert terminated and info["diverged"]
    assert reward == pytest.approx(-4.0 * 2.0 - 3.0 * 0.01 - 0.5, abs=1e-12)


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

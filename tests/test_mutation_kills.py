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
    (lambda: metrics.success([], [0.0]), r"^time must be a non-empty 1-D array"),
    (lambda: metrics.success([0.0], []), r"^angle must be a non-empty 1-D array"),
    (lambda: metrics.success([0.0, 1.0], [0.0]), r"^time and angle must have the same shape"),
    (lambda: metrics.settling_time([0.0, 0.0], [0.0, 0.0]), r"^time must be strictly increasing$"),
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
        metrics.success([0.0, 1.0, 1.0, 2.0], [0.0] * 4)


def test_integer_inputs_are_computed_in_floating_point():
    # unsigned integers would wrap around (decreasing time looks increasing, 16**2 == 0 in uint8)
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.success(np.array([2, 1], dtype=np.uint8), [0.0, 0.0])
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
    assert not metrics.success(time, np.full(100, 0.5), threshold=0.5)
    assert metrics.success(time, np.full(100, np.nextafter(0.5, 0.0)), threshold=0.5)


def test_success_measures_the_episode_length_from_its_first_sample():
    # 0.5 s observed, starting at t = 5 s: shorter than the hold, so no success
    assert not metrics.success([5.0, 5.25, 5.5], [0.0, 0.0, 0.0], hold=1.0)
    # exactly the hold (up to the tolerance) is long enough
    assert metrics.success([0.0, 1.0 - 1e-9], [0.0, 0.0], hold=1.0)


def test_pointing_metrics_are_the_four_single_metrics():
    time = np.arange(0, 400) * 0.02
    angle = np.where(time < 3.0, 10.0, 0.1) + 0.01 * np.sin(time)
    expected = (metrics.final_value(angle), metrics.success(time, angle), metrics.settling_time(time, angle),
                metrics.rms_over_window(time, angle))
    assert metrics.pointing_metrics(time, angle) == expected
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

"""The parameter table: defaults, scenarios, validation."""

import math

import numpy as np
import pytest

from f3r_env import InitialState, Params, Scenario, scenario, scenario_names
from f3r_env.geometry import (
    angle_rates_to_base_angular_velocity,
    base_angular_velocity_to_angle_rates,
    quat_to_xyz_angles,
    xyz_angles_to_matrix,
    xyz_angles_to_quat,
)


def test_defaults_are_the_seed_example_values():
    p = Params()
    assert p.base_mass == 20.0
    assert p.link_masses == (1.0, 1.0, 1.0)
    assert p.link_lengths == (0.25, 0.25, 0.25)
    assert p.joint_stiffness == (0.0, 0.0, 0.0)
    assert p.joint_damping == (0.0, 0.0, 0.0)
    assert p.gravity == 0.0
    assert p.base_inertia == 2.0


def test_seed_scenarios_reproduce_the_tables():
    one, two = scenario("seed-example-1"), scenario("seed-example-2")
    assert one.target == (300.0, 400.0, -900.0)
    assert np.array_equal(one.initial_state.to_array(), np.zeros(18))
    assert two.target == (300.0, 400.0, 5.0)
    expected = np.zeros(18)
    expected[2] = 500.0
    assert np.array_equal(two.initial_state.to_array(), expected)
    assert one.params == Params() and two.params == Params()
    assert scenario_names() == ["seed-example-1", "seed-example-2"]


def test_unknown_scenario_lists_valid_ones():
    with pytest.raises(ValueError, match="seed-example-1, seed-example-2"):
        scenario("seed-example-3")


@pytest.mark.parametrize("field, value, message", [
    ("base_mass", -1.0, r"base_mass must be in \(0.0, inf\]"),
    ("base_mass", 0.0, r"base_mass must be in \(0.0, inf\]"),
    ("base_mass", math.nan, "base_mass must be finite"),
    ("base_mass", math.inf, "base_mass must be finite"),
    ("base_mass", True, "base_mass must be a real number"),
    ("link_masses", (1.0, -2.0, 1.0), r"link_masses\[1\] must be in"),
    ("link_masses", (1.0, 1.0), r"link_masses must have shape \(3,\)"),
    ("link_lengths", (0.25, 0.0, 0.25), r"link_lengths\[1\] must be in \(0.0, inf\]"),
    ("link_lengths", "abc", "link_lengths must be 3 real numbers"),
    ("joint_stiffness", (0.0, -1.0, 0.0), r"joint_stiffness\[1\] must be in \[0.0, inf\]"),
    ("joint_damping", (0.0, 0.0, math.nan), r"joint_damping\[2\] must be finite"),
    ("gravity", -9.81, r"gravity must be in \[0.0, inf\]"),
    ("base_inertia", 0.0, "base_inertia must be in"),
    ("link_inertias", np.ones((3, 2)), r"link_inertias must have shape \(3, 3\)"),
    ("link_inertias", ((1, 1, 1), (1, 1, 1), (1, 1, -1)), r"link_inertias\[2\]\[2\] must be in"),
    ("link_inertias", ((1, 1, 3), (1, 1, 1), (1, 1, 1)), "triangle inequality"),
    ("torque_limits", (1.0, 1.0, 0.0), r"torque_limits\[2\] must be in \(0.0, inf\]"),
])
def test_bad_values_raise_value_error_naming_the_parameter(field, value, message):
    with pytest.raises(ValueError, match=message):
        Params(**{field: value})


def test_unknown_keyword_raises_type_error():
    with pytest.raises(TypeError):
        Params(base_mas=20.0)
    with pytest.raises(TypeError):
        Params.from_dict({"base_mass": 20.0, "wheel_count": 4})
    with pytest.raises(TypeError):
        InitialState(positon=(0, 0, 0))


def test_params_are_frozen_hashable_and_round_trip():
    p = Params(link_lengths=[0.3, 0.2, 0.1])
    assert p.link_lengths == (0.3, 0.2, 0.1)
    with pytest.raises(AttributeError):
        p.base_mass = 3.0  # type: ignore[misc]
    assert hash(p) == hash(Params.from_dict(p.to_dict()))
    assert Params.from_dict(p.to_dict()) == p
    assert p.replace(gravity=9.81).gravity == 9.81


def test_initial_state_validation():
    with pytest.raises(ValueError, match=r"initial_state must have shape \(18,\)"):
        InitialState.from_array(np.zeros(17))
    with pytest.raises(ValueError, match=r"joint_angles\[0\] must be finite"):
        InitialState(joint_angles=(math.inf, 0, 0))
    with pytest.raises(ValueError, match=r"target must have shape \(3,\)"):
        Scenario(target=(1.0, 2.0))


def test_initial_state_array_round_trip():
    values = np.arange(18, dtype=float) / 10
    state = InitialState.from_array(values)
    assert np.array_equal(state.to_array(), values)
    assert state.position == (0.0, 0.1, 0.2) and state.joint_rates == (1.5, 1.6, 1.7)


def test_xyz_angles_quaternion_and_matrix_agree():
    rng = np.random.default_rng(0)
    for _ in range(100):
        angles = rng.uniform([-math.pi, -math.pi / 2 + 0.01, -math.pi], [math.pi, math.pi / 2 - 0.01, math.pi])
        quat = xyz_angles_to_quat(angles)
        import mujoco

        matrix = np.empty(9)
        mujoco.mju_quat2Mat(matrix, quat)
        np.testing.assert_allclose(matrix.reshape(3, 3), xyz_angles_to_matrix(angles), atol=1e-14)
        np.testing.assert_allclose(quat_to_xyz_angles(quat), angles, atol=1e-12)


def test_xyz_matrix_matches_the_seed_closed_form():
    alpha, beta, gamma = 0.3, -0.4, 1.1
    ca, sa, cb, sb, cg, sg = (math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta),
                              math.cos(gamma), math.sin(gamma))
    seed = np.array([
        [ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
        [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
        [-sb, cb * sg, cb * cg],
    ])
    np.testing.assert_allclose(xyz_angles_to_matrix((alpha, beta, gamma)), seed, atol=1e-15)


def test_angle_rates_give_the_base_angular_velocity_by_finite_differences():
    rng = np.random.default_rng(1)
    h = 1e-6
    for _ in range(20):
        angles = rng.uniform(-1.2, 1.2, 3)
        rates = rng.normal(size=3)
        r0 = xyz_angles_to_matrix(angles - h * rates)
        r1 = xyz_angles_to_matrix(angles + h * rates)
        r_dot = (r1 - r0) / (2 * h)
        skew = xyz_angles_to_matrix(angles).T @ r_dot  # [omega]x in the body frame
        omega_fd = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        omega = angle_rates_to_base_angular_velocity(angles, rates)
        np.testing.assert_allclose(omega, omega_fd, atol=1e-8)
        np.testing.assert_allclose(base_angular_velocity_to_angle_rates(angles, omega), rates, atol=1e-10)


def test_initial_state_converts_to_mujoco_qpos_qvel():
    state = InitialState(position=(1, 2, 3), angles=(0.1, 0.2, 0.3), joint_angles=(0.4, 0.5, 0.6),
                         velocity=(1, 0, 0), angle_rates=(0.0, 0.0, 0.7), joint_rates=(1, 2, 3))
    assert state.qpos.shape == (10,) and state.qvel.shape == (9,)
    np.testing.assert_allclose(state.qpos[3:7], xyz_angles_to_quat((0.1, 0.2, 0.3)))
    # d(gamma) alone is a rotation about the base's own x axis.
    np.testing.assert_allclose(state.qvel[3:6], [0.7, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(state.qvel[[0, 1, 2, 6, 7, 8]], [1, 0, 0, 1, 2, 3])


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

    with pytest.raises(ValueError, match=r"joint_damping\[1\] must be in \[0.0, inf\]"):
        Params(joint_damping=(0.0, -0.1, 0.0))
    with pytest.raises(ValueError, match=r"link_inertias must be a 3x3 array of reals"):
        Params(link_inertias=[[1 + 1j, 1, 1], [1, 1, 1], [1, 1, 1]])  # complex: not reals, as a whole
    for moments in ((1.0, 1.0, 2.0), (2.0, 1.0, 1.0), (1.0, 2.0, 1.0)):  # equality is allowed, each way
        assert Params(link_inertias=(moments, (1.0, 1.0, 1.0), (1.0, 1.0, 1.0))).link_inertias[0] == moments
    message = (r"link_inertias\[0\] = \(.*\) violates the triangle inequality of principal moments "
               r"\(each moment must be <= the sum of the other two\)")
    for moments in ((1.0, 1.0, 2.1), (2.1, 1.0, 1.0), (1.0, 2.1, 1.0)):  # each of the three conditions alone
        with pytest.raises(ValueError, match=message):
            Params(link_inertias=(moments, (1.0, 1.0, 1.0), (1.0, 1.0, 1.0)))


def test_scenario_checks_params_and_takes_an_initial_state_as_an_array():
    from f3r_env.params import InitialState, Scenario

    with pytest.raises(ValueError, match=r"params must be an f3r_env\.Params"):
        Scenario(params=5)
    scenario = Scenario(initial_state=np.zeros(18), target=[1, 2, 3])
    assert isinstance(scenario.initial_state, InitialState) and scenario.initial_state == InitialState()
    assert type(scenario.target) is tuple and scenario.target == (1.0, 2.0, 3.0)  # stored as checked

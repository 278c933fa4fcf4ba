"""Geometry edge cases through the whole env: the target at the camera's optical centre, exactly in
its focal plane (e3 = 0), straight behind, exactly on the optical axis, 1 mm and 1e6 m away. The
observation, reward and info are finite and what the env documents; every agent returns finite
actions there and for the steps that follow."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401
from agents import PointingController, SeedPD

REST = np.zeros(18)  # seed state: base at the origin, level, joints at 0, at rest


def camera_frame(env):
    """The camera's position [m] and orientation (columns: x4, y4, z4 in the earth frame): its MuJoCo site."""
    u = env.unwrapped
    return u.data.site_xpos[u.camera_site_id].copy(), u.data.site_xmat[u.camera_site_id].reshape(3, 3).copy()


def reset_with_target_in_camera(env, e_desired, initial_state=REST):
    """Reset so that the target sits at ``e_desired`` in the camera frame (up to rounding)."""
    env.reset(seed=0, options={"initial_state": initial_state})
    p, rotation = camera_frame(env)
    target = p + rotation @ np.asarray(e_desired, dtype=float)
    return env.reset(seed=0, options={"initial_state": initial_state, "target": target})


def assert_finite_and_bounded(env, obs, info, reward=None):
    u = env.unwrapped
    assert obs.dtype == np.float32 and obs.shape == (18,) and np.isfinite(obs).all()
    assert np.linalg.norm(obs[0:3].astype(float)) == pytest.approx(1.0, abs=1e-6)  # a unit line of sight
    assert np.all(np.abs(obs[6:12]) <= 1.0)
    for key in ("error1", "error2", "pointing_angle", "time", "reward_pointing", "reward_ctrl", "reward_precision"):
        assert math.isfinite(info[key]), key
    assert np.isfinite(info["target_in_camera"]).all() and np.isfinite(info["base_angular_velocity"]).all()
    assert 0.0 <= info["pointing_angle"] <= math.pi
    assert -4.0 * u.pointing_weight <= info["reward_pointing"] <= 0.0
    bound = 1e12 * (1 + 1e-12)  # the documented E3_FLOOR bound (1 ulp over: 1e-12 is not exact in binary)
    assert abs(info["error1"]) <= bound and abs(info["error2"]) <= bound
    if reward is not None:
        assert math.isfinite(reward) and reward >= -4.0 * u.pointing_weight - 3.0 * u.ctrl_cost_weight - u.precision_weight


@pytest.fixture
def env():
    return gymnasium.make("Floating3R-v0", precision_weight=1.0)


def test_target_at_the_optical_centre(env):
    env.reset(seed=0, options={"initial_state": REST})
    p, _ = camera_frame(env)
    obs, info = env.reset(seed=0, options={"initial_state": REST, "target": p})
    assert np.array_equal(info["target_in_camera"], np.zeros(3))  # exactly e = 0
    assert_finite_and_bounded(env, obs, info)
    np.testing.assert_array_equal(obs[0:3], [0.0, 0.0, 1.0])  # documented: (0, 0, 1) and rate 0
    np.testing.assert_array_equal(obs[3:6], [0.0, 0.0, 0.0])
    assert (info["error1"], info["error2"], info["pointing_angle"]) == (0.0, 0.0, 0.0)
    obs, reward, *_, info = env.step(np.zeros(3))  # at rest nothing moves: still at the centre
    assert_finite_and_bounded(env, obs, info, reward)
    assert reward == 0.0


def test_target_exactly_in_the_focal_plane(env):
    obs, info = reset_with_target_in_camera(env, (2.0, 0.0, 0.0))
    e = info["target_in_camera"]
    assert e[2] == 0.0 and e[0] > 1.9, e  # the construction really gives e3 = 0 (camera axes exact at rest)
    assert_finite_and_bounded(env, obs, info)
    assert info["error1"] == pytest.approx(1e12) and info["error2"] == 0.0  # e1 / (E3_FLOOR |e|), sign of +0
    assert info["pointing_angle"] == pytest.approx(math.pi / 2)
    obs, reward, *_, info = env.step(np.zeros(3))  # at rest with zero torque nothing moves
    assert_finite_and_bounded(env, obs, info, reward)
    assert info["target_in_camera"][2] == 0.0
    assert info["reward_pointing"] == pytest.approx(-2.0)  # 2 (1 - cos 90 deg)
    np.testing.assert_allclose(obs[0:3], [1.0, 0.0, 0.0], atol=1e-7)


def test_target_in_the_focal_plane_on_the_other_side_and_just_behind_it(env):
    obs, info = reset_with_target_in_camera(env, (0.0, -3.0, 0.0))
    assert info["target_in_camera"][2] == 0.0
    assert_finite_and_bounded(env, obs, info)
    assert info["error2"] == pytest.approx(-1e12) and info["error1"] == 0.0
    obs, info = reset_with_target_in_camera(env, (3.0, 0.0, -1e-13))  # within E3_FLOOR, behind: sign of e3 kept
    assert_finite_and_bounded(env, obs, info)
    assert info["error1"] < -1e11 and info["pointing_angle"] > math.pi / 2


def test_target_straight_behind(env):
    obs, info = reset_with_target_in_camera(env, (0.0, 0.0, -5.0))
    assert_finite_and_bounded(env, obs, info)
    assert info["error1"] == 0.0 and info["error2"] == 0.0  # the seed formula, documented for e3 < 0
    assert info["pointing_angle"] == pytest.approx(math.pi)
    obs, reward, *_, info = env.step(np.zeros(3))
    assert_finite_and_bounded(env, obs, info, reward)
    assert info["reward_pointing"] == pytest.approx(-4.0)  # the worst
    assert info["reward_precision"] == pytest.approx(-1.0)
    np.testing.assert_allclose(obs[0:3], [0.0, 0.0, -1.0], atol=1e-7)


def test_target_exactly_on_the_optical_axis(env):
    obs, info = reset_with_target_in_camera(env, (0.0, 0.0, 5.0))
    e = info["target_in_camera"]
    assert e[0] == 0.0 and e[1] == 0.0 and e[2] > 0.0  # exactly on the axis
    assert_finite_and_bounded(env, obs, info)
    assert (info["error1"], info["error2"], info["pointing_angle"]) == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(obs[0:3], [0.0, 0.0, 1.0])
    obs, reward, *_, info = env.step(np.zeros(3))
    assert info["reward_pointing"] == 0.0 and info["reward_precision"] == 0.0 and reward == 0.0


@pytest.mark.parametrize("distance", [1e-3, 1e6])
@pytest.mark.parametrize("angle_deg", [0.0, 0.01, 30.0, 90.0, 150.0, 180.0])
def test_target_at_1_mm_and_at_1e6_m(env, distance, angle_deg):
    angle = math.radians(angle_deg)
    direction = np.array([math.sin(angle) * math.cos(0.3), math.sin(angle) * math.sin(0.3), math.cos(angle)])
    state = REST.copy()
    state[6:9] = [0.4, 1.1, -0.7]  # a generic pose: camera axes not aligned with the world's
    obs, info = reset_with_target_in_camera(env, distance * direction, state)
    assert_finite_and_bounded(env, obs, info)
    assert np.linalg.norm(info["target_in_camera"]) == pytest.approx(distance, rel=1e-9)
    assert info["pointing_angle"] == pytest.approx(angle, abs=1e-9)
    np.testing.assert_allclose(obs[0:3], direction, atol=1e-6)
    if 0.0 < angle_deg < 90.0:  # in front: the seed's tangents
        assert info["error1"] == pytest.approx(direction[0] / direction[2], rel=1e-6)
        assert info["error2"] == pytest.approx(direction[1] / direction[2], rel=1e-6)


# -- the agents at the edge cases ---------------------------------------------------------------

def _agents():
    agents = [("seed-pd", SeedPD), ("pointing", PointingController)]
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:  # the learned agents need it
        return agents
    from agents.zoo import camera_rate_agent, ppo_v0_agent

    agents += [("ppo-v0", ppo_v0_agent), ("ppo", camera_rate_agent)]
    return agents


EDGE_TARGETS = {
    "optical centre": None,
    "focal plane": (2.0, 0.0, 0.0),
    "behind": (0.0, 0.0, -5.0),
    "on axis": (0.0, 0.0, 5.0),
    "1 mm": (1e-3 * math.sin(0.5), 0.0, 1e-3 * math.cos(0.5)),
    "1 mm behind": (0.0, 1e-3 * math.sin(3.0), 1e-3 * math.cos(3.0)),
    "1e6 m": (1e6 * math.sin(0.5), 0.0, 1e6 * math.cos(0.5)),
    "1e6 m in the focal plane": (0.0, 1e6, 0.0),
}


def test_the_learned_policies_are_included_when_their_stack_is_installed():
    pytest.importorskip("stable_baselines3")
    names = [name for name, _ in _agents()]
    assert names == ["seed-pd", "pointing", "ppo-v0", "ppo"]  # the policies ship: their edge cases must run


@pytest.mark.parametrize("target", list(EDGE_TARGETS))
@pytest.mark.parametrize("agent_name, factory", _agents(), ids=[name for name, _ in _agents()])
def test_agents_return_finite_actions_at_the_edge_cases(agent_name, factory, target):
    env = gymnasium.make("Floating3R-v0")
    if EDGE_TARGETS[target] is None:
        env.reset(seed=0, options={"initial_state": REST})
        obs, info = env.reset(seed=0, options={"initial_state": REST, "target": camera_frame(env)[0]})
    else:
        obs, info = reset_with_target_in_camera(env, EDGE_TARGETS[target])
    agent = factory()
    agent.reset(env)
    for step in range(25):
        action, _ = agent.predict(obs, deterministic=True)
        action = np.asarray(action)
        assert action.shape == (3,) and np.isfinite(action).all() and np.all(np.abs(action) <= 1.0), (step, action)
        obs, reward, terminated, truncated, info = env.step(action)
        assert_finite_and_bounded(env, obs, info, reward)
        assert not terminated


def test_line_of_sight_stays_a_unit_vector_at_astronomical_distances():
    """Issue 8 finding, fixed in 2cc8d58: sqrt of the squares overflowed beyond |e| ~ 1.3e154 m."""
    from f3r_env import geometry

    u = geometry.line_of_sight(np.array([1e200, 0.0, 1e200]))
    assert np.linalg.norm(u) == pytest.approx(1.0)
    assert geometry.pointing_errors(np.array([1e200, 0.0, 1e200])) == pytest.approx((1.0, 0.0))


def test_rotation_vector_to_matrix_is_scipys_rotvec_and_the_identity_at_zero():
    from scipy.spatial.transform import Rotation

    from f3r_env.geometry import rotation_vector_to_matrix

    rng = np.random.default_rng(7)
    for vector in [*rng.normal(0, 1.5, (20, 3)), np.array([1e-3, 0.0, 0.0]), np.array([0.0, 0.0, math.pi])]:
        np.testing.assert_allclose(rotation_vector_to_matrix(vector), Rotation.from_rotvec(vector).as_matrix(),
                                   atol=1e-12)
    np.testing.assert_array_equal(rotation_vector_to_matrix(np.zeros(3)), np.eye(3))

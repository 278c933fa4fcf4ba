"""Classical agents: the seed's PD law (agents.pd) and the model-based pointing controller
(agents.pointing). Seeds come from f3r_env.seeds.TUNING (10_000+), never the benchmark's."""

import math

import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers Floating3R-v0)
from agents import PointingController, SeedPD
from agents.evaluation import evaluate_agent
from agents.pd import SETTLING_TIME, error_settle_time, run_seed_example
from agents.pointing import MOVING_SEEDS, STATIC_SEEDS, TRACKING_ERROR_DEG
from f3r_env import Params
from f3r_env.env import Floating3REnv
from f3r_eval.seeds import TUNING

LIMITS = np.asarray(Params().torque_limits, dtype=float)


@pytest.mark.parametrize("name", ["seed-example-1", "seed-example-2"])
def test_pd_reproduces_seed_example(name):
    run = run_seed_example(name, duration=10.0)
    t_settle = error_settle_time(run)
    assert t_settle <= SETTLING_TIME, f"{name}: errors below 1e-3 only from {t_settle} s"
    after = run["time"] >= SETTLING_TIME
    assert np.abs(run["error1"][after]).max() < 1e-3
    assert np.abs(run["error2"][after]).max() < 1e-3
    # the start is the seed's: theta = 0 (singular for aiming), errors as in SEED.md
    assert run["error1"][0] == pytest.approx(0.33324 if name.endswith("1") else 0.60617, abs=1e-4)


@pytest.mark.parametrize("name", ["seed-example-1", "seed-example-2"])
def test_pd_law_torques_saturate_within_limits(name):
    """The law's own torques (SeedPD.torques, before predict's division and clip) stay within the
    limits, and the limits are reached: unclipped the same law would exceed them."""
    env = Floating3REnv()
    observation, _ = env.reset(options={"scenario": name})
    agent, unclipped = SeedPD(), SeedPD(torque_limits=(1e9, 1e9, 1e9))
    agent.reset(env)
    torques, raw = [], []
    for _ in range(100):
        torques.append(agent.torques(observation))
        raw.append(unclipped.torques(observation))
        observation, *_ = env.step(agent.predict(observation)[0])
    torques, raw = np.array(torques), np.array(raw)
    assert np.all(np.abs(torques) <= LIMITS)
    assert np.abs(raw[:, :2]).max() > 1.5 * LIMITS[:2].max()  # the law asks for more than the limits
    saturated = np.isclose(np.abs(torques[:, :2]), LIMITS[:2])
    assert saturated.any(axis=0).all(), "tau1 and tau2 should both saturate early on"
    np.testing.assert_allclose(agent.predict(observation)[0] * LIMITS, agent.torques(observation), rtol=1e-6,
                               atol=1e-7)


def test_constructor_validation_names_the_parameter():
    for kwargs, name in (({"kp": (-1.0, 1.0)}, "kp"), ({"kd": (1.0, 1.0, 1.0)}, "kd"), ({"kp3": -0.1}, "kp3"),
                         ({"torque_limits": (1.0, 0.0, 0.1)}, "torque_limits"), ({"kd3": float("nan")}, "kd3")):
        with pytest.raises(ValueError, match=name):
            SeedPD(**kwargs)
    np.testing.assert_array_equal(SeedPD().torque_limits, LIMITS)
    for kwargs, name in (({"k_p": -1.0}, "k_p"), ({"k_v": 0.0}, "k_v"), ({"max_rate": (1.0, 2.0)}, "max_rate"),
                         ({"damping": -0.1}, "damping"), ({"max_accel_ff": float("inf")}, "max_accel_ff"),
                         ({"escape_sin": "x"}, "escape_sin")):
        with pytest.raises(ValueError, match=name):
            PointingController(**kwargs)


def test_pointing_needs_the_envs_ctrl_dt():
    class NoCtrlDt:
        def __init__(self, env):
            self._env = env

        def __getattr__(self, name):
            if name == "ctrl_dt":
                raise AttributeError(name)
            return getattr(self._env, name)

        @property
        def unwrapped(self):
            return self

    env = Floating3REnv()
    env.reset(seed=TUNING[950])
    with pytest.raises(ValueError, match="ctrl_dt"):
        PointingController().reset(NoCtrlDt(env))


@pytest.mark.slow
def test_pointing_default_distribution_success_rate():
    assert STATIC_SEEDS == range(10_000, 10_100) and MOVING_SEEDS[:10] == range(10_500, 10_510)
    result = evaluate_agent(PointingController(), STATIC_SEEDS)
    assert result.healthy.all()
    assert result.max_abs_action.max() <= 1.0
    held = int(result.held.sum())  # f3r_env.metrics.success
    assert held >= 95, f"only {held}/100 episodes held below 0.5 deg over the last 1 s"
    assert (result.final_error_deg < 0.5).sum() >= 95


@pytest.mark.parametrize("motion", ["linear", "circular"])
def test_pointing_tracks_moving_target(motion):
    result = evaluate_agent(PointingController(), MOVING_SEEDS[:10], env_kwargs={"target_motion": motion})
    assert result.held.sum() >= 9
    steady = float(np.median(result.steady_error_deg))  # RMS over the last 5 s (f3r_env.metrics)
    assert steady < TRACKING_ERROR_DEG[motion], f"{motion}: steady error {steady} deg"


def test_los_rate_feedforward_matters_for_circular_target():
    """Without the line-of-sight-rate feed-forward (the acceleration one kept) the target is lost:
    measured RMS ~0.93 deg, 70x the bound, and no episode succeeds."""
    result = evaluate_agent(PointingController(feedforward=False), MOVING_SEEDS[:3],
                            env_kwargs={"target_motion": "circular"})
    assert float(np.median(result.steady_error_deg)) > 10 * TRACKING_ERROR_DEG["circular"]
    assert not result.held.any()


def test_accel_feedforward_matters_for_circular_target():
    """Without the acceleration feed-forward alone (the LOS-rate one kept) the target is still held,
    but the steady error is above the bound (measured RMS ~0.064 deg, 5x)."""
    result = evaluate_agent(PointingController(accel_feedforward=False), MOVING_SEEDS[:3],
                            env_kwargs={"target_motion": "circular"})
    assert float(np.median(result.steady_error_deg)) > 3 * TRACKING_ERROR_DEG["circular"]
    assert result.held.all()


def _actions(agent, seed, steps=60, **kwargs):
    env = Floating3REnv(**kwargs)
    observation, _ = env.reset(seed=seed)
    agent.reset(env)
    out = []
    for _ in range(steps):
        action, _ = agent.predict(observation)
        out.append(action)
        observation, *_ = env.step(action)
    return np.array(out)


@pytest.mark.parametrize("make", [SeedPD, PointingController])
def test_deterministic(make):
    first = _actions(make(), TUNING[900], target_motion="circular")
    second = _actions(make(), TUNING[900], target_motion="circular")
    np.testing.assert_array_equal(first, second)
    agent = make()  # one agent reused across episodes gives the same actions again
    _actions(agent, TUNING[901])
    np.testing.assert_array_equal(_actions(agent, TUNING[900], target_motion="circular"), first)


# Camera at theta = 0: origin (L1, 0, -(L2 + L3)) = (0.25, 0, -0.5), optical axis -Z_E, x4 = X_E.
EDGE_TARGETS = {
    "behind": (0.25, 0.0, 9.5),            # straight behind the camera (e = (0, 0, -10))
    "behind-off-axis": (3.25, 1.0, 9.5),
    "focal-plane": (10.25, 0.0, -0.5),     # e3 = 0
    "at-camera": (0.25, 0.0, -0.5),        # e = 0
    "lost-direction": (0.25, -10.0, -10.5),  # at theta2 = 0: only rotation about x4 helps
}


@pytest.mark.parametrize("make", [SeedPD, PointingController])
@pytest.mark.parametrize("where", sorted(EDGE_TARGETS))
def test_edge_states_finite(make, where):
    env = Floating3REnv()
    for theta2 in (0.0, math.pi):
        state = np.zeros(18)
        state[7] = theta2
        observation, info = env.reset(options={"initial_state": state, "target": EDGE_TARGETS[where]})
        agent = make()
        agent.reset(env)
        for _ in range(50):
            action, _ = agent.predict(observation)
            assert action.shape == (3,) and action.dtype == np.float32
            assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)
            observation, _, terminated, _, info = env.step(action)
            assert not terminated, info


def test_pointing_reaches_edge_targets():
    """From the singular arm (theta = 0): behind the camera and in the lost direction."""
    env = Floating3REnv()
    agent = PointingController()
    for where in ("behind", "behind-off-axis", "lost-direction"):
        observation, info = env.reset(options={"initial_state": np.zeros(18), "target": EDGE_TARGETS[where]})
        agent.reset(env)
        for _ in range(300):
            observation, _, _, _, info = env.step(agent.predict(observation)[0])
        assert math.degrees(info["pointing_angle"]) < 0.5, where


def test_pd_observation_edge_cases():
    agent = SeedPD()
    for u in ([1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [0.6, 0.8, 1e-300]):
        observation = np.zeros(18, dtype=np.float32)
        observation[:3] = u
        observation[3:6] = [1.0, -1.0, 1.0]
        observation[9:12] = 1.0
        action, _ = agent.predict(observation)
        assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)


def test_privilege_labels():
    assert SeedPD.privileged is False
    assert PointingController.privileged is True
    with pytest.raises(ValueError):
        PointingController().reset(None)


def _negative_sin_theta2_starts(count: int = 12):
    """Starts with sin(theta2) < 0 (joint 2 bent the other way), the roll at its held pi/2, the base
    at rest, and the target 15 deg off the optical axis at 100 m: where sigma1 = sign(sin theta2)
    turns tau1's sign round."""
    rng = np.random.default_rng(TUNING[900])
    env = Floating3REnv()
    starts = []
    for _ in range(count):
        joints = (rng.uniform(-math.pi, math.pi), rng.uniform(-2.6, -0.5), math.pi / 2 + rng.uniform(-0.2, 0.2))
        state = np.zeros(18)
        state[6:9] = joints
        env.reset(options={"initial_state": state, "target": (0.0, 0.0, 100.0)})
        position = env.data.site_xpos[env.camera_site_id].copy()
        rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3).copy()
        off = math.radians(15.0)
        azimuth = rng.uniform(0.0, 2 * math.pi)
        direction = np.array([math.sin(off) * math.cos(azimuth), math.sin(off) * math.sin(azimuth), math.cos(off)])
        starts.append((state, tuple(position + 100.0 * rotation @ direction)))
    return starts


def test_pd_points_from_starts_with_joint_2_bent_the_other_way():
    """sigma1 = sign(sin theta2) matters: the law acquires from every start with sin(theta2) < 0
    (with sigma1 = +1 the same law loses several of them, one 180 deg off)."""
    env = Floating3REnv()
    agent = SeedPD()
    for state, target in _negative_sin_theta2_starts():
        observation, _ = env.reset(options={"initial_state": state, "target": target})
        assert observation[7] < 0.0  # sin(theta2)
        agent.reset(env)
        for _ in range(500):
            observation, _, terminated, _, info = env.step(agent.predict(observation)[0])
            assert not terminated
        assert math.degrees(info["pointing_angle"]) < 0.5, (state[6:9], target)

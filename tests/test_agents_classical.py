"""Classical agents: the seed's PD law (agents.pd) and the model-based pointing controller
(agents.pointing). Seeds come from agents.pointing.TUNING_SEEDS (10_000+), never the benchmark's."""

import math

import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers Floating3R-v0)
from agents import PointingController, SeedPD
from agents.pd import SETTLING_TIME, run_seed_example, settle_time
from agents.pointing import TRACKING_ERROR_DEG, evaluate
from f3r_env.env import Floating3REnv

LIMITS = np.array([1.0, 1.0, 0.1])


@pytest.mark.parametrize("name", ["seed-example-1", "seed-example-2"])
def test_pd_reproduces_seed_example(name):
    run = run_seed_example(name, duration=10.0)
    t_settle = settle_time(run)
    assert t_settle <= SETTLING_TIME, f"{name}: errors below 1e-3 only from {t_settle} s"
    after = run["time"] >= SETTLING_TIME
    assert np.abs(run["error1"][after]).max() < 1e-3
    assert np.abs(run["error2"][after]).max() < 1e-3
    assert np.all(np.abs(run["torque"]) <= LIMITS + 1e-12)
    # the start is the seed's: theta = 0 (singular for aiming), errors as in SEED.md
    assert run["error1"][0] == pytest.approx(0.33324 if name.endswith("1") else 0.60617, abs=1e-4)


def test_pointing_default_distribution_success_rate():
    result = evaluate(PointingController(), range(10_000, 10_100))
    assert result["finite"].all()
    assert result["max_abs_action"].max() <= 1.0
    held = int(result["held"].sum())
    assert held >= 95, f"only {held}/100 episodes held below 0.5 deg over the last 1 s"
    assert (result["final_deg"] < 0.5).sum() >= 95


@pytest.mark.parametrize("motion", ["linear", "circular"])
def test_pointing_tracks_moving_target(motion):
    result = evaluate(PointingController(), range(10_500, 10_510), target_motion=motion)
    assert result["held"].sum() >= 9
    steady = float(np.median(result["hold_mean_deg"]))
    assert steady < TRACKING_ERROR_DEG[motion], f"{motion}: steady error {steady} deg"


def test_feedforward_matters_for_circular_target():
    """Without the line-of-sight-rate feed-forward the steady error is far above the documented one."""
    result = evaluate(PointingController(feedforward=False, accel_feedforward=False), range(10_500, 10_503),
                      target_motion="circular")
    assert float(np.median(result["hold_mean_deg"])) > 10 * TRACKING_ERROR_DEG["circular"]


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
    first = _actions(make(), 10_900, target_motion="circular")
    second = _actions(make(), 10_900, target_motion="circular")
    np.testing.assert_array_equal(first, second)
    agent = make()  # one agent reused across episodes gives the same actions again
    _actions(agent, 10_901)
    np.testing.assert_array_equal(_actions(agent, 10_900, target_motion="circular"), first)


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

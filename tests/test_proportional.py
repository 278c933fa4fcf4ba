"""The proportional law on the camera-rate layer (agents.proportional), the camera adapter and the
scripted search (agents.search), and the seed's PD law on the camera sensor (agents.pd)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the envs)
from agents.base import Agent
from agents.evaluation import record_episode
from agents.pd import SeedPD
from agents.pointing import CameraRateLayer
from agents.proportional import TUNED_GAINS, ProportionalPointing, searching_proportional, tune
from agents.search import (
    OUTSIDE_VIEW_MIN_DEG,
    Searching,
    SweepSearch,
    outside_view_target,
    sensed_as_ideal,
)
from f3r_env import geometry
from f3r_eval import metrics
from f3r_eval.seeds import TUNING


def _ideal_observation(seed: int = 3, **kwargs) -> tuple[np.ndarray, object]:
    env = gymnasium.make("Floating3R-v0", joint_rate_std=0.3, **kwargs)
    observation, _ = env.reset(seed=seed)
    for _ in range(3):
        observation, *_ = env.step(np.array([0.2, -0.1, 0.05], dtype=np.float32))
    return observation, env


def test_the_law_is_the_clipped_proportional_command_through_the_layer():
    observation, _ = _ideal_observation()
    for k in (0.5, 6.0, 500.0):
        agent = ProportionalPointing(k)
        action, last = agent.predict(observation, None, True)
        command = np.clip(k * np.array([-observation[1], observation[0]], dtype=float), -1.0, 1.0)
        expected, expected_last = CameraRateLayer().action(observation, command)
        np.testing.assert_array_equal(action, expected)
        np.testing.assert_array_equal(last, expected_last)
    assert abs(np.clip(500.0 * observation[0], -1, 1)) == 1.0  # the large gain saturates: the clip is exercised
    assert ProportionalPointing().gain(18) == TUNED_GAINS["ideal"] and ProportionalPointing().gain(17) == TUNED_GAINS["camera"]
    with pytest.raises(ValueError, match="k"):
        ProportionalPointing(-1.0)


def test_the_tuned_gains_are_the_recorded_choice_on_the_tuning_seeds():
    records = json.loads((Path(__file__).resolve().parent.parent / "results" / "classical"
                          / "proportional_tuning.json").read_text())  # the --tune --json run that chose them
    assert set(records) == set(TUNED_GAINS)
    for kind, record in records.items():
        assert TUNED_GAINS[kind] == record["chosen_k"]
        best = max(record["rows"], key=lambda row: (row["succeeded"], -row["median_final_error_deg"]))
        assert best["k"] == record["chosen_k"]
    from agents.proportional import TUNING_SEEDS

    assert TUNING_SEEDS.start >= TUNING.start and TUNING_SEEDS.stop <= TUNING.stop


def test_sensed_as_ideal_rebuilds_the_line_of_sight_and_its_rate():
    x, y, dx, dy = 0.2, -0.1, 0.5, 0.3
    sensed = np.array([1.0, x, y, dx, dy, *np.sin([0.1, 0.2, 0.3]), *np.cos([0.1, 0.2, 0.3]), 0.4, 0.5, 0.6,
                       0.01, 0.02, 0.03])
    ideal = sensed_as_ideal(sensed)
    p = np.array([x, y, 1.0])
    np.testing.assert_allclose(ideal[0:3], p / np.linalg.norm(p))
    # the rate is d/dt of p/|p| for dp/dt = (dx, dy, 0): check against a finite difference
    h = 1e-7
    p2 = p + h * np.array([dx, dy, 0.0])
    np.testing.assert_allclose(ideal[3:6], (p2 / np.linalg.norm(p2) - p / np.linalg.norm(p)) / h, atol=1e-6)
    np.testing.assert_array_equal(ideal[6:18], sensed[5:17])
    batch = sensed_as_ideal(np.stack([sensed, sensed]))
    np.testing.assert_array_equal(batch[1], ideal)
    omega = np.array([0.3, -0.2, 0.1])  # a target fixed in space: ds/dt = s x omega
    fixed = sensed_as_ideal(sensed, omega)
    np.testing.assert_allclose(fixed[3:6], np.cross(ideal[0:3], omega))
    with pytest.raises(ValueError, match="17"):
        sensed_as_ideal(np.zeros(18))


def test_the_layer_without_sight_feedforward_turns_at_the_command_and_its_camera_rate_is_the_envs():
    observation, env = _ideal_observation(seed=5, base_angular_velocity_std=0.3)
    command = np.array([0.3, -0.2])
    plain = CameraRateLayer(sight_feedforward=False)
    with_ff = CameraRateLayer()
    # with no line-of-sight rate to feed forward the two agree only if the observation's rate is
    # the camera's own rotation of a fixed target, which the fixed-sight rebuild gives
    omega = plain.camera_angular_velocity(observation)
    base = env.unwrapped
    import mujoco

    velocity = np.zeros(6)
    mujoco.mj_objectVelocity(base.model, base.data, mujoco.mjtObj.mjOBJ_SITE, base.camera_site_id, velocity, 1)
    np.testing.assert_allclose(omega, velocity[:3], atol=1e-9)  # the nominal model is the env's model here
    fixed = observation.astype(float).copy()
    fixed[3:6] = np.cross(fixed[0:3], omega)
    np.testing.assert_allclose(plain.action(observation, command)[0], with_ff.action(fixed, command)[0], atol=1e-6)
    assert not np.allclose(plain.action(observation, command)[0], with_ff.action(observation, command)[0])


class _Recording(Agent):
    """A tracker that records what it is given."""

    name, privileged = "recording", False

    def __init__(self):
        self.calls = []

    def reset(self, env=None):
        self.calls.append("reset")

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls.append((np.array(observation), episode_start))
        return np.full(3, 0.25, dtype=np.float32), (0 if state is None else state + 1)


def test_searching_is_the_plain_agent_on_the_ideal_observation_and_searches_only_while_blind():
    inner = _Recording()
    agent = Searching(inner, converts=True)
    observation = np.arange(18, dtype=np.float32) / 20
    action, state = agent.predict(observation, None, True)
    assert np.all(action == 0.25) and state == 0 and inner.calls[-1][1] is True
    np.testing.assert_array_equal(inner.calls[-1][0], observation)

    hidden = np.zeros(17)
    hidden[8:11] = 1.0  # joint angles 0
    seen = hidden.copy()
    seen[0:3] = (1.0, 0.1, -0.05)
    inner.calls.clear()
    action, state = agent.predict(hidden, None, True)
    assert not inner.calls and not np.allclose(action, 0.25)  # the search acted
    assert state[1][0] is not None  # a search is running
    action, state = agent.predict(seen, state, False)
    assert np.all(action == 0.25) and inner.calls[-1][1] is True  # the tracker's first call of the episode
    np.testing.assert_allclose(inner.calls[-1][0], sensed_as_ideal(seen))
    assert state[1][0] is None and np.allclose(state[3][0], (0.1, -0.05))
    action, state = agent.predict(hidden, state, False)  # lost: a search toward where it was seen
    assert len(inner.calls) == 1 and state[1][0] is not None
    assert state[1][0][2] == pytest.approx(math.atan2(0.1, 0.05))
    raw = Searching(_Recording(), converts=False)
    raw.predict(seen, None, True)
    np.testing.assert_array_equal(raw.agent.calls[-1][0], seen)  # given the sensed observation as it is


def test_the_sweep_turns_the_camera_about_axes_fixed_in_space():
    """Without a target to find, three turns sweep great circles: the optical axis stays close to
    the plane perpendicular to each turn's axis (fixed in space), and comes round."""
    env = gymnasium.make("Floating3R-v0", sensing="camera")
    search = SweepSearch()
    observation, _ = env.reset(seed=TUNING[700])
    base = env.unwrapped
    start = base.data.site_xmat[base.camera_site_id].reshape(3, 3).copy()
    state = search.start()
    off, axes, swept = [], [], []
    for _ in range(int(search.turn_time / 0.02)):
        axis = start @ search.axis(state)
        observation, *_ = env.step(search.action(sensed_as_ideal(observation), state).astype(np.float32))
        z = base.data.site_xmat[base.camera_site_id].reshape(3, 3)[:, 2]
        off.append(math.degrees(abs(math.asin(np.clip(axis @ z, -1, 1)))))
        swept.append(math.degrees(math.acos(np.clip(start[:, 2] @ z, -1, 1))))
        axes.append(axis)
    assert np.median(off) < 10.0  # on the great circle, most of the time
    assert max(np.linalg.norm(a - axes[0]) for a in axes[:-1]) < 1e-12  # one axis per turn, fixed in space
    assert max(swept) > 150.0  # it turns round, far from where it began
    turned = [math.degrees(math.acos(np.clip(start[:, 2] @ start @ search.axis([t, np.eye(3), 0.0]), -1, 1)))
              for t in (0.0, search.turn_time, 2 * search.turn_time)]
    assert turned == pytest.approx([90.0, 90.0, 90.0])  # every axis across the starting direction


@pytest.mark.slow  # ~10 s: ten searches
def test_the_search_finds_targets_outside_the_view():
    env = gymnasium.make("Floating3RCamera-v0")
    agent = searching_proportional()
    found, held = 0, 0
    for seed in TUNING[700:710]:
        target = outside_view_target(env, seed)
        observation, info = env.reset(seed=seed, options={"target": target})
        assert math.degrees(info["pointing_angle"]) >= OUTSIDE_VIEW_MIN_DEG - 1e-9 and not info["target_in_view"]
        episode = record_episode(agent, env, seed, options={"target": target})
        found += bool(np.any(episode.angle_deg < 20.0))
        held += metrics.success(episode.time, angle_deg=episode.angle_deg)
    assert found >= 8 and held >= 6, (found, held)


def test_outside_view_targets_follow_the_seed_and_keep_the_start():
    env = gymnasium.make("Floating3RCamera-v0")
    first = outside_view_target(env, 123)
    assert outside_view_target(env, 123) == first and outside_view_target(env, 124) != first
    _, plain = env.reset(seed=123)
    qpos = env.unwrapped.data.qpos.copy()
    _, info = env.reset(seed=123, options={"target": first})
    np.testing.assert_array_equal(env.unwrapped.data.qpos, qpos)  # the same start, another target
    np.testing.assert_allclose(info["target_position"], first)
    e = info["target_in_camera"]
    assert math.degrees(geometry.pointing_angle(e)) >= OUTSIDE_VIEW_MIN_DEG


def test_seed_pd_reads_the_camera_image_point_as_the_seeds_errors():
    pd = SeedPD()
    ideal, _ = _ideal_observation(seed=9, max_initial_pointing_error_deg=20.0)
    sensed = np.zeros(17)
    sensed[0] = 1.0
    u, du = ideal[0:3].astype(float), ideal[3:6].astype(float)
    sensed[1:3] = u[:2] / u[2]
    sensed[3:5] = (du[:2] * u[2] - u[:2] * du[2]) / u[2] ** 2
    sensed[5:17] = ideal[6:18]
    np.testing.assert_allclose(pd.torques(sensed), pd.torques(ideal), atol=1e-6)
    blind = sensed.copy()
    blind[0:5] = 0.0
    tau = pd.torques(blind)
    assert tau[0] == 0.0 and tau[1] == 0.0  # no target seen: only the roll hold acts


@pytest.mark.slow  # ~15 s: a two-gain tuning on two seeds
def test_tune_scores_the_gains_on_the_tuning_seeds_and_picks_the_best():
    result = tune("camera", gains=(1.0, 8.0), seeds=TUNING[600:602], verbose=False)
    assert [row["k"] for row in result["rows"]] == [1.0, 8.0] and result["env_id"] == "Floating3RCamera-v0"
    assert all(row["episodes"] == 2 * len(result["tasks"]) for row in result["rows"])
    best = max(result["rows"], key=lambda row: (row["succeeded"], -row["median_final_error_deg"]))
    assert result["chosen_k"] == best["k"]
    with pytest.raises(ValueError, match="kind"):
        tune("nonsense")

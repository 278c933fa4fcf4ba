"""The v1 ids: the v0 envs' dynamics with the reward and observation of ``f3r_env.V1_DEFAULTS``
(precision term, bounded line-of-sight rate cost, two fine-sight entries), every term a keyword;
the v0 ids unchanged (the recorded reference of tests/env_v0_reference.npz)."""

import math
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import f3r_env
from f3r_env.env import (
    FINE_SIGHT_NAMES,
    OBSERVATION_NAMES,
    SENSED_FINE_SIGHT_NAMES,
    SENSED_OBSERVATION_NAMES,
    observation_names,
    sight_rate_term,
)

REFERENCE = Path(__file__).with_name("env_v0_reference.npz")
V0_OF = {"Floating3R-v1": "Floating3R-v0", "Floating3RJointRate-v1": "Floating3RJointRate-v0",
         "Floating3RCameraRate-v1": "Floating3RCameraRate-v0", "Floating3RCamera-v1": "Floating3RCamera-v0"}
TERMS = ("reward_pointing", "reward_ctrl", "reward_precision", "reward_sight_rate")


def run(env_id, seed, steps=60, **kwargs):
    env = gymnasium.make(env_id, **kwargs)
    obs, info = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    observations, rewards, infos = [obs], [], [info]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(rng.uniform(-1.2, 1.2, env.action_space.shape))
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
    return np.array(observations), np.array(rewards), infos


def test_every_v1_id_is_registered_with_the_v1_keywords_and_the_time_limit():
    assert set(f3r_env.V1_IDS) == set(V0_OF)
    for env_id in V0_OF:
        spec = gymnasium.spec(env_id)
        assert spec.max_episode_steps == f3r_env.MAX_EPISODE_STEPS
        for key, value in f3r_env.V1_DEFAULTS.items():
            assert spec.kwargs[key] == value
    assert gymnasium.spec("Floating3RCamera-v1").kwargs["sensing"] == "camera"
    assert gymnasium.spec("Floating3RCamera-v1").kwargs["actuation"] == "realistic"
    for key in f3r_env.V1_DEFAULTS:  # v0 keeps the class defaults: none of the v1 keywords set
        assert key not in (gymnasium.spec("Floating3R-v0").kwargs or {})


@pytest.mark.parametrize("env_id", sorted(V0_OF))
def test_v1_has_v0s_dynamics_and_its_observation_first(env_id):
    """Same seed, same actions: the v0 observation is v1's first entries and the errors are equal."""
    obs1, _, infos1 = run(env_id, seed=21)
    obs0, _, infos0 = run(V0_OF[env_id], seed=21)
    n0 = obs0.shape[1]
    assert obs1.shape[1] == n0 + 2
    assert np.array_equal(obs1[:, :n0], obs0)
    assert [i.get("error1") for i in infos1] == [i.get("error1") for i in infos0]


@pytest.mark.parametrize("env_id", sorted(V0_OF))
def test_the_fine_sight_entries_magnify_the_pointing_error(env_id):
    observations, _, _ = run(env_id, seed=22)
    sensed = env_id == "Floating3RCamera-v1"
    magnified = observations[:, 1:3] if sensed else observations[:, 0:2]
    expected = np.tanh(magnified.astype(np.float64) / 0.01).astype(np.float32)
    assert np.array_equal(observations[:, -2:], expected)
    env = gymnasium.make(env_id)
    assert env.observation_space.shape == (len(observation_names(sensed, fine_sight=True)),)
    assert np.all(env.observation_space.low[-2:] == -1) and np.all(env.observation_space.high[-2:] == 1)


def test_observation_names_lists_every_layout():
    assert observation_names() == OBSERVATION_NAMES
    assert observation_names(sensed=True) == SENSED_OBSERVATION_NAMES
    assert observation_names(fine_sight=True) == OBSERVATION_NAMES + FINE_SIGHT_NAMES
    assert observation_names(True, True) == SENSED_OBSERVATION_NAMES + SENSED_FINE_SIGHT_NAMES


@pytest.mark.parametrize("env_id", sorted(V0_OF))
def test_the_reward_is_the_sum_of_its_terms_in_info_and_bounded(env_id):
    _, rewards, infos = run(env_id, seed=23, steps=200)
    sums = np.array([sum(info[t] for t in TERMS) for info in infos[1:]])
    assert np.allclose(rewards, sums, rtol=0, atol=1e-12)
    assert all(info["reward_precision"] != 0.0 for info in infos[1:])  # the terms are on
    worst = -4.0 - 3 * 0.01 - 1.0 - 0.05 * 10.0 ** 2
    assert np.all(rewards <= 0.0) and np.all(rewards >= worst)


def test_the_sight_rate_cost_is_bounded_at_its_limit():
    obs = np.zeros(18, dtype=np.float32)
    obs[3:6] = (30.0, 40.0, 0.0)  # |rate| = 50 1/s
    assert sight_rate_term(0.05, obs) == pytest.approx(-0.05 * 2500)
    assert sight_rate_term(0.05, obs, limit=10.0) == pytest.approx(-0.05 * 100)
    obs[3:6] = (3.0, 4.0, 0.0)
    assert sight_rate_term(0.05, obs, limit=10.0) == sight_rate_term(0.05, obs) == pytest.approx(-1.25)


def test_the_precision_term_separates_fine_pointing_where_the_v0_reward_is_flat():
    """At 0.4 and 0.6 degrees v0's reward differs by ~6e-5 a step; v1's by more than 0.1."""
    env = gymnasium.make("Floating3R-v1").unwrapped
    v0 = gymnasium.make("Floating3R-v0").unwrapped
    def reward(e, angle_deg):
        angle = math.radians(angle_deg)
        return e._get_rew(2 * (1 - math.cos(angle)), angle, 0.0)[0]
    assert reward(v0, 0.4) - reward(v0, 0.6) < 1e-4
    assert reward(env, 0.4) - reward(env, 0.6) > 0.1


@pytest.mark.parametrize("env_id", sorted(V0_OF))
def test_each_v1_term_is_a_keyword_and_off_gives_v0s_reward_and_observation(env_id):
    off = {"precision_weight": 0.0, "sight_rate_cost_weight": 0.0, "fine_sight_scale": 0.0}
    obs1, rewards1, _ = run(env_id, seed=24, **off)
    obs0, rewards0, _ = run(V0_OF[env_id], seed=24)
    assert np.array_equal(obs1, obs0) and np.array_equal(rewards1, rewards0)


def test_the_v0_ids_are_unchanged():
    reference = np.load(REFERENCE)
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=11)
    actions = np.random.default_rng(1011).uniform(-1.5, 1.5, (30, 3)).astype(np.float32)
    observations, rewards = [obs], []
    for action in actions:
        obs, reward, *_ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
    assert np.array_equal(np.array(observations), reference["obs_11"][:31])
    assert np.array_equal(np.array(rewards), reference["reward_11"][:30])


@pytest.mark.parametrize("kwargs, message", [
    ({"fine_sight_scale": 2.0}, r"fine_sight_scale must be in \[0.0, 1.0\]"),
    ({"fine_sight_scale": -0.1}, r"fine_sight_scale must be in \[0.0, 1.0\]"),
    ({"sight_rate_limit": 0.0}, r"sight_rate_limit must be in \(0.0, 1000000.0\]"),
    ({"sight_rate_limit": float("nan")}, r"sight_rate_limit must be finite"),
    ({"sight_rate_limit": "10"}, r"sight_rate_limit"),
])
def test_bad_v1_keywords_raise_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make("Floating3R-v1", **kwargs)


@pytest.mark.parametrize("env_id", ["Floating3R-v1", "Floating3RCamera-v1"])
def test_check_env_passes(env_id):
    check_env(gymnasium.make(env_id).unwrapped, skip_render_check=True)


def test_divergence_returns_the_last_observation_with_its_fine_entries():
    env = gymnasium.make("Floating3R-v1")
    obs, _ = env.reset(seed=25)
    env.unwrapped.data.qvel[6] = 1e7  # beyond VELOCITY_LIMIT: the next step diverges
    last, reward, terminated, _, info = env.step(np.zeros(3, np.float32))
    assert terminated and info["diverged"] and last.shape == (20,)
    assert np.array_equal(last, obs)
    assert reward == pytest.approx(sum(info[t] for t in TERMS))

"""Model mismatch drawn by the env (``mismatch_range``, issue 24 item 2): each episode's masses,
inertias and link lengths scaled by factors from ``np_random`` at reset, the simulator running
exactly the episode's parameters; off (the default), the env is unchanged (bit for bit against
the v0 reference: tests/test_env_variants.py)."""

import copy
import pickle

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the ids)
from f3r_env import InitialState, Params
from f3r_env.env import Floating3REnv
from f3r_env.model import build_model
from f3r_eval.wrappers import NominalModelView

FACTORS = ("base_mass", "base_inertia", "link_masses", "link_inertias", "link_lengths")


def _flat(factors):
    return np.concatenate([np.ravel(factors[name]) for name in FACTORS])


def _rollout(env, seed, steps=40, options=None):
    obs, info = env.reset(seed=seed, options=options)
    observations, rewards = [obs], []
    for action in np.random.default_rng(seed).uniform(-1, 1, (steps, 3)):
        obs, reward, *_ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
    return info, np.array(observations), np.array(rewards)


def test_off_by_default_no_factors_and_the_nominal_model():
    env = gymnasium.make("Floating3RCamera-v0")
    _, info = env.reset(seed=0)
    assert env.unwrapped.mismatch_range == 0.0 and "mismatch" not in info
    assert env.unwrapped.episode_params is env.unwrapped.params == Params()


@pytest.mark.parametrize("env_id", ["Floating3R-v0", "Floating3RCamera-v1"])
def test_a_seeded_reset_draws_the_same_mismatch_and_episode(env_id):
    first = _rollout(gymnasium.make(env_id, mismatch_range=0.3), seed=7)
    again = _rollout(gymnasium.make(env_id, mismatch_range=0.3), seed=7)
    assert first[0]["mismatch"] == again[0]["mismatch"]
    assert np.array_equal(first[1], again[1]) and np.array_equal(first[2], again[2])
    other = _rollout(gymnasium.make(env_id, mismatch_range=0.3), seed=8)
    assert not np.array_equal(_flat(first[0]["mismatch"]), _flat(other[0]["mismatch"]))


def test_the_factors_lie_in_the_range_and_change_every_episode():
    env = gymnasium.make("Floating3R-v0", mismatch_range=0.2, params={"base_mass": 30.0})
    env.reset(seed=0)
    drawn = []
    for _ in range(30):
        _, info = env.reset()
        factors = _flat(info["mismatch"])
        assert factors.shape == (11,) and np.all(factors >= 0.8) and np.all(factors <= 1.2)
        assert env.unwrapped.episode_params == Params(base_mass=30.0).scaled(info["mismatch"])
        assert env.unwrapped.params == Params(base_mass=30.0)  # the nominal model stays
        drawn.append(factors)
    drawn = np.array(drawn)
    assert len({tuple(row) for row in drawn}) == 30
    assert drawn.min() < 0.85 and drawn.max() > 1.15  # the whole range is drawn, not a corner of it


def test_the_factors_come_from_np_random_in_the_order_params_mismatched_draws_them():
    env = gymnasium.make("Floating3R-v0", mismatch_range=0.3)
    _, info = env.reset(seed=11)
    expected = Params().mismatched(np.random.default_rng(11), 0.3)  # gymnasium seeds PCG64 from the seed
    assert info["mismatch"] == expected[1] and env.unwrapped.episode_params == expected[0]


def test_the_simulator_runs_the_episode_params_exactly():
    """The model after a mismatched reset is the episode's parameters' model, array for array,
    and the episode is the one an env made with those parameters runs, bit for bit."""
    env = gymnasium.make("Floating3R-v0", mismatch_range=0.3)
    start = {"initial_state": InitialState(joint_angles=(0.3, -0.5, 1.0), angle_rates=(0.02, -0.01, 0.03)),
             "target": (3.0, -2.0, 5.0)}
    info, observations, rewards = _rollout(env, seed=5, options=start)
    episode = env.unwrapped.episode_params
    assert episode != Params()
    built = build_model(episode, sim_dt=env.unwrapped.sim_dt)
    model = env.unwrapped.model
    for name in dir(built):
        value = getattr(built, name)
        if not name.startswith("_") and isinstance(value, np.ndarray):
            assert np.array_equal(getattr(model, name), value, equal_nan=True), name
    assert model.stat.meaninertia == built.stat.meaninertia
    _, same_observations, same_rewards = _rollout(gymnasium.make("Floating3R-v0", params=episode), seed=5,
                                                  options=start)
    assert np.array_equal(observations, same_observations) and np.array_equal(rewards, same_rewards)
    _, nominal, _ = _rollout(gymnasium.make("Floating3R-v0"), seed=5, options=start)
    assert not np.array_equal(observations, nominal)  # the mismatch does change the physics


def test_a_copy_keeps_the_episode_model_and_a_nominal_view_hides_it():
    env = gymnasium.make("Floating3RCamera-v0", mismatch_range=0.3).unwrapped
    env.reset(seed=2)
    twin = copy.deepcopy(env)
    assert twin.episode_params == env.episode_params
    for _ in range(20):
        action = np.full(3, 0.3)
        assert np.array_equal(env.step(action)[0], twin.step(action)[0])
    assert np.array_equal(twin.model.body_mass, env.model.body_mass)
    view = NominalModelView(env)
    assert np.array_equal(view.model.body_mass, build_model(Params()).body_mass)
    assert not np.array_equal(view.model.body_mass, env.model.body_mass)
    assert pickle.loads(pickle.dumps(env)).mismatch_range == 0.3


def test_out_of_range_is_refused_naming_the_keyword_and_an_unstable_lightest_arm_at_make_time():
    for bad in (-0.1, 0.51, 1.0, float("nan"), "0.3", True):
        with pytest.raises(ValueError, match="mismatch_range"):
            Floating3REnv(mismatch_range=bad)
    damped = Params(joint_damping=(0.0, 0.0, 1.0))  # stable on the nominal arm at the default sim_dt
    Floating3REnv(params=damped)
    with pytest.raises(ValueError, match="mismatch_range = 0.5") as refused:
        Floating3REnv(params=damped, mismatch_range=0.5)
    assert "joint_damping" in str(refused.value)  # and the way out: the damping, the range or sim_dt


def test_the_benchmarks_mismatch_draws_the_same_factors_from_its_own_generator():
    """The benchmark's mismatch scenarios (factors from the episode seed) and the env's
    ``mismatch_range`` (from ``np_random``) are one distribution, drawn in one order."""
    from f3r_bench.scenarios import perturbed_params

    for seed in (1_000_000, 1_900_003):
        assert perturbed_params(seed, 0.3) == Params().mismatched(np.random.default_rng([seed, 0x6D69736D]), 0.3)

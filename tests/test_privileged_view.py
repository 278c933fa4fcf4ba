"""On a model-mismatch scenario a privileged agent is shown the nominal model: ``reset(view)``
gets a view whose ``model`` and ``params`` are both the nominal robot's, while the env simulates
the perturbed one (f3r_bench.runner, one episode at a time and in lockstep batches)."""

from __future__ import annotations

import numpy as np
import pytest

from agents.base import Agent
from f3r_bench import runner
from f3r_bench.scenarios import BENCHMARK_SCENARIOS, episode_seeds, perturbed_params
from f3r_env import Params
from f3r_env.model import build_model

SPECS = {spec.name: spec for spec in BENCHMARK_SCENARIOS}


class ViewRecorder(Agent):
    """Privileged; records what ``reset`` is shown (the model's masses and body offsets, the
    params, the simulator data's model sizes) and does nothing."""

    name = "view-recorder"
    privileged = True

    def __init__(self):
        self.seen = []

    def reset(self, env=None):
        view = env.unwrapped
        self.seen.append({"mass": np.array(view.model.body_mass), "pos": np.array(view.model.body_pos),
                          "params": view.params, "nq": view.data.qpos.size, "ctrl_dt": view.ctrl_dt})

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation)
        return np.zeros(observation.shape[:-1] + (3,), dtype=np.float32), state


class BatchedViewRecorder(ViewRecorder):
    batched = True


def _check_nominal(seen, spec, seed):
    nominal, perturbed = build_model(None), build_model(perturbed_params(seed, spec.mismatch)[0])
    assert not np.allclose(perturbed.body_mass, nominal.body_mass)  # the episode's robot is another
    assert seen["params"] == Params()
    np.testing.assert_array_equal(seen["mass"], nominal.body_mass)
    np.testing.assert_array_equal(seen["pos"], nominal.body_pos)
    assert seen["nq"] == nominal.nq and seen["ctrl_dt"] > 0  # the rest is the real env's


@pytest.mark.parametrize("name", ["mismatch", "cam-mismatch", "cam-mixed"])
def test_a_privileged_agent_is_shown_the_nominal_model_and_params(name):
    spec = SPECS[name]
    assert spec.mismatch > 0
    seed = episode_seeds(spec, 1)[0]
    agent = ViewRecorder()
    episode = runner.run_episode(agent, spec, seed)
    assert episode.status == "ok", episode.error
    (seen,) = agent.seen
    _check_nominal(seen, spec, seed)


def test_a_batched_privileged_agent_is_shown_the_nominal_model_in_every_row():
    spec = SPECS["mismatch"]
    seeds = episode_seeds(spec, 2)
    agent = BatchedViewRecorder()
    episodes = runner.run_batch(agent, spec, seeds)
    assert [e.status for e in episodes] == ["ok", "ok"]
    assert len(agent.seen) == 2
    for seen, seed in zip(agent.seen, seeds):
        _check_nominal(seen, spec, seed)


def test_without_mismatch_the_agent_is_shown_the_env_itself():
    spec = SPECS["acquisition"]
    env, shown = runner._make_env(spec, episode_seeds(spec, 1)[0])
    try:
        assert shown is env
    finally:
        env.close()

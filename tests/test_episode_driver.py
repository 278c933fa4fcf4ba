"""The one episode driver (agents.evaluation.run_lockstep): a batched agent's episodes in lockstep
are each one's alone, failures are recorded per episode, and every other loop (record_episode,
rollout, the PD law's seed examples, the cost table) runs through it."""

import numpy as np
import pytest
from _bench_agents import BatchedLOS, LOSAgent, RaisingAgent

import f3r_env  # noqa: F401  (registers the envs)
from agents.cost import measure
from agents.evaluation import make_env, record_episode, rollout, run_lockstep
from agents.pd import SeedPD, run_seed_example

SEEDS = [11, 12, 13]


def _envs(n, **kwargs):
    return [make_env("Floating3R-v0", {"target_motion": "circular", **kwargs}) for _ in range(n)]


def test_lockstep_episodes_are_each_episode_alone():
    """Three episodes stepped together by one batched call per step are, sample for sample, the
    episodes of the same agent run one at a time (a batch of one: one observation per call)."""
    together = run_lockstep(BatchedLOS(), _envs(3), SEEDS, torques=True, base_rate=True, seed_errors=True)
    for seed, episode in zip(SEEDS, together):
        alone = record_episode(BatchedLOS(), _envs(1)[0], seed, torques=True, base_rate=True, seed_errors=True)
        assert episode.status == alone.status == "ok" and episode.seed == seed and episode.steps == alone.steps
        for field in ("time", "angle", "torque", "base_omega", "error1", "error2"):
            np.testing.assert_array_equal(getattr(episode, field), getattr(alone, field))
        assert episode.total_return == alone.total_return


def test_rollout_is_the_driver_with_a_policy_callable():
    agent = BatchedLOS()
    summary = rollout(lambda obs, state, start: agent.predict(obs, state, start), SEEDS,
                      env_kwargs={"target_motion": "circular"})
    direct = run_lockstep(BatchedLOS(), _envs(3), SEEDS)
    assert summary.seeds == SEEDS
    for a, b in zip(summary.episodes, direct):
        np.testing.assert_array_equal(a.angle, b.angle)


class _ResetFails:
    """An env whose reset raises (the rest of the env as the wrapped one)."""

    def __init__(self, env):
        self.env, self.unwrapped = env, env.unwrapped

    def reset(self, **kwargs):
        raise RuntimeError("no reset today")


def test_a_failed_reset_fails_its_episode_only_when_caught():
    envs = _envs(3)
    envs[1] = _ResetFails(envs[1])
    episodes = run_lockstep(BatchedLOS(), envs, SEEDS, catch=True, timed=True)
    assert [e.status for e in episodes] == ["ok", "failed", "ok"]
    assert episodes[1].stage == "reset" and "no reset today" in episodes[1].error and episodes[1].steps == 0
    assert episodes[0].agent_seconds == episodes[2].agent_seconds > 0  # shared among the two that ran
    with pytest.raises(RuntimeError, match="no reset today"):
        run_lockstep(BatchedLOS(), envs, SEEDS)


def test_an_agent_that_raises_fails_the_running_episodes_when_caught():
    episode = record_episode(RaisingAgent(), _envs(1)[0], 5, catch=True)
    assert (episode.status, episode.stage, episode.steps) == ("failed", "episode", 9)
    assert "exploded on purpose" in episode.error
    with pytest.raises(RuntimeError, match="exploded on purpose"):
        record_episode(RaisingAgent(), _envs(1)[0], 5)


def test_max_steps_cuts_the_episodes_and_the_refusals_name_the_argument():
    episodes = run_lockstep(BatchedLOS(), _envs(2), SEEDS[:2], max_steps=7)
    assert [e.steps for e in episodes] == [7, 7] and all(len(e.time) == 8 for e in episodes)
    with pytest.raises(ValueError, match="max_steps must be at least 1"):
        run_lockstep(LOSAgent(), _envs(1), [1], max_steps=0)
    with pytest.raises(ValueError, match="2 envs without batch"):
        run_lockstep(LOSAgent(), _envs(2), [1, 2])
    with pytest.raises(ValueError, match=r"one entry per env \(2\), got 1"):
        run_lockstep(BatchedLOS(), _envs(2), [1])


def test_the_seed_example_runs_through_the_driver():
    """``python -m agents.pd``'s run: unseeded reset from the scenario, ``duration`` of steps, the
    applied torques those of the agent's actions."""
    run = run_seed_example("seed-example-1", duration=1.0)
    assert len(run["time"]) == 51 and run["torque"].shape == (50, 3) and run["time"][-1] == pytest.approx(1.0)
    env = f3r_env.make_env()
    observation, _ = env.reset(options={"scenario": "seed-example-1"})
    agent = SeedPD()
    agent.reset(env)
    action, _ = agent.predict(observation)
    np.testing.assert_array_equal(run["torque"][0], np.asarray(action, dtype=float) * env.unwrapped.params.torque_limits)


def test_the_cost_table_times_exactly_the_steps_asked_across_episodes():
    predict_us, step_us = measure(SeedPD(), steps=503)  # one 500-step episode and 3 steps of the next
    assert predict_us.shape == step_us.shape == (503,) and np.all(predict_us >= 0) and np.all(step_us >= 0)

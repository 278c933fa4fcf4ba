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
from f3r_eval.seeds import HELD_OUT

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


def test_an_agents_episodes_are_the_batched_rollouts():
    pytest.importorskip("stable_baselines3")
    import gymnasium

    import agents
    import agents.zoo
    import f3r_env  # noqa: F401
    from agents.evaluation import evaluate_agent

    agent = agents.zoo.ppo_v0_agent()  # a learned agent with memory: the camera-rate layer's feed-forward
    one = evaluate_agent(agent, [HELD_OUT.start])
    batched = rollout(agent.predict, [HELD_OUT.start])
    np.testing.assert_allclose(one.final_error_deg, batched.final_error_deg, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(one.held, batched.held)
    np.testing.assert_allclose(one.settle_time_s, batched.settle_time_s, rtol=1e-9)
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs)
    assert env.action_space.contains(action) and state is not None


def _episode(t, angle_deg, status="ok"):
    from agents.evaluation import EpisodeResult

    return EpisodeResult(seed=0, time=np.asarray(t, float), angle=np.radians(angle_deg), status=status)


def test_evaluation_summary_and_metrics_agree_on_one_trace():
    """The evaluations' summary (agents.evaluation.summarize_episodes) is f3r_env.metrics: the same
    50-sample hold window, settling time and 5 s RMS on a synthetic trace, and on one recorded
    episode of the one recorder; a diverged episode counts as a failure at 180 deg."""
    import math

    from agents import SeedPD
    from agents.evaluation import evaluate_agent, run_episodes, summarize_episodes
    from f3r_eval import metrics

    t = np.round(np.arange(501) * 0.02, 10)
    for bad_time, held in ((9.0, True), (9.02, False)):  # above 0.5 deg only at t_end - 1 s / the next sample
        angle_deg = np.where(np.isclose(t, bad_time), 2.0, 0.1)
        summary = summarize_episodes([_episode(t, angle_deg)])
        assert bool(summary.held[0]) is held is metrics.success(t, angle_deg=angle_deg)
        assert summary.settle_time_s[0] == pytest.approx(metrics.settling_time(t, angle_deg=angle_deg))
        assert summary.steady_error_deg[0] == pytest.approx(metrics.rms_over_window(t, angle_deg))
    diverged = summarize_episodes([_episode([0.0], [0.1], status="diverged")])
    assert math.isinf(diverged.settle_time_s[0]) and diverged.final_error_deg[0] == 180.0
    assert not diverged.held[0] and diverged.diverged[0]
    with pytest.raises(ValueError, match="no episodes"):
        summarize_episodes([])

    seed = HELD_OUT.start
    episode = run_episodes(SeedPD(), [seed])[0]
    assert episode.time[0] == 0.0 and episode.time.size == 501 and episode.steps == 500
    summary = evaluate_agent(SeedPD(), [seed])
    deg = episode.angle_deg
    assert bool(summary.held[0]) == metrics.success(episode.time, angle_deg=deg)
    assert summary.settle_time_s[0] == metrics.settling_time(episode.time, angle_deg=deg)
    assert summary.steady_error_deg[0] == metrics.rms_over_window(episode.time, deg)
    assert summary.final_error_deg[0] == metrics.final_value(deg)
    assert set(summary.as_dict()) >= {"success_rate", "median_final_error_deg", "p90_settle_time_s", "diverged"}


def test_the_recorder_options_record_what_the_benchmark_needs():
    """Torques (the actuator forces applied), the base's rate, the seed's errors and the agent's
    time are options of the one recorder; the plain recording is the same episode."""
    from agents import SeedPD
    from agents.evaluation import make_env, record_episode

    env = make_env()
    plain = record_episode(SeedPD(), env, 7)
    full = record_episode(SeedPD(), env, 7, torques=True, base_rate=True, seed_errors=True, timed=True)
    np.testing.assert_array_equal(plain.angle, full.angle)
    assert plain.torque is None and plain.base_omega is None and np.isnan(plain.agent_seconds)
    assert full.torque.shape == (500, 3) and full.base_omega.shape == (501, 3) and full.error1.shape == (501,)
    assert np.abs(full.torque).max() <= max(env.unwrapped.params.torque_limits) + 1e-12
    assert full.agent_seconds > 0 and full.ctrl_dt == env.unwrapped.ctrl_dt
    env.close()


def test_a_failing_agent_is_recorded_with_catch_and_raised_without():
    from agents.base import Agent
    from agents.evaluation import make_env, record_episode

    class Raises(Agent):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            raise RuntimeError("broken policy")

    env = make_env()
    with pytest.raises(RuntimeError, match="broken policy"):
        record_episode(Raises(), env, 3)
    failed = record_episode(Raises(), env, 3, catch=True)
    assert failed.status == "failed" and failed.stage == "episode" and "broken policy" in failed.error
    assert failed.time.size == 1  # the reset's sample only
    env.close()

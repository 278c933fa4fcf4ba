"""The shipped PPO policy loads through the agent interface and reaches its documented success rate
on a short seeded set (the documented figures are in agents/policies/ppo_floating3r.json)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from agents.ppo import DEFAULT_POLICY, HELD_OUT_SEED_START, rollout, vecnormalize_path  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
META = DEFAULT_POLICY.with_suffix(".json")


def test_import_agents_stays_free_of_torch():
    code = ("import sys, agents, agents.ppo; assert 'torch' not in sys.modules, 'torch imported';"
            "assert 'stable_baselines3' not in sys.modules; agents.PPOAgent; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr


def test_shipped_policy_files_are_small_and_documented():
    assert DEFAULT_POLICY.exists() and vecnormalize_path(DEFAULT_POLICY).exists()
    assert DEFAULT_POLICY.stat().st_size < 1_000_000
    meta = json.loads(META.read_text())
    for key in ("command", "seed", "versions", "wall_time_s", "machine", "check"):
        assert key in meta, key


def test_shipped_policy_reaches_its_documented_success_rate():
    import agents

    meta = json.loads(META.read_text())["check"]
    agent = agents.PPOAgent()
    assert agent.privileged is False and agent.obs_normalizer is not None
    seeds = range(meta["seed_start"], meta["seed_start"] + meta["episodes"])
    summary = rollout(agent.predict, seeds)
    # Deterministic on one machine; the margin of one episode absorbs float differences elsewhere.
    assert summary.success_rate >= meta["success_rate"] - 1.0 / meta["episodes"] - 1e-9, summary.as_dict()
    assert summary.median_final_error_deg <= 2 * meta["median_final_error_deg"], summary.as_dict()
    assert not summary.diverged.any()


def test_shipped_policy_points_within_2x_of_the_model_based_controller():
    """The issue's precision target on the same seeded set: PPO's median final error at most twice
    the privileged model-based controller's (README, "Results of the shipped policy")."""
    import agents
    from agents.pointing import PointingController
    from agents.ppo import evaluate_agent

    meta = json.loads(META.read_text())["check"]
    seeds = range(meta["seed_start"], meta["seed_start"] + meta["episodes"])
    ppo = rollout(agents.PPOAgent().predict, seeds)
    classical = evaluate_agent(PointingController(), seeds)
    assert ppo.median_final_error_deg <= 2 * classical.median_final_error_deg, (ppo.as_dict(), classical.as_dict())


def test_agent_interface_matches_the_batched_rollout():
    import gymnasium

    import agents
    import f3r_env  # noqa: F401
    from agents.ppo import evaluate_agent

    agent = agents.PPOAgent()
    one = evaluate_agent(agent, [HELD_OUT_SEED_START])
    batched = rollout(agent.predict, [HELD_OUT_SEED_START])
    np.testing.assert_allclose(one.final_error_deg, batched.final_error_deg, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(one.held, batched.held)
    np.testing.assert_allclose(one.settle_time_s, batched.settle_time_s, rtol=1e-9)
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs)
    assert env.action_space.contains(action) and state.shape == (3,)  # the camera_rate interface's command


def test_ppo_evaluation_and_metrics_agree_on_one_trace():
    """agents.ppo.summarize is f3r_env.metrics: the same 50-sample hold window, settling time and
    5 s RMS on a synthetic trace, and on one recorded episode of the shared episode loop."""
    import math

    from agents import SeedPD
    from agents.evaluation import run_episodes
    from agents.ppo import evaluate_agent, summarize
    from f3r_env import metrics

    t = np.round(np.arange(501) * 0.02, 10)
    for bad_time, held in ((9.0, True), (9.02, False)):  # above 0.5 deg only at t_end - 1 s / the next sample
        angle_deg = np.where(np.isclose(t, bad_time), 2.0, 0.1)
        summary = summarize([0], [np.radians(angle_deg)], [0.0], [False], [t])
        assert bool(summary.held[0]) is held is metrics.success(t, angle_deg)
        assert summary.settle_time_s[0] == pytest.approx(metrics.settling_time(t, angle_deg))
        assert summary.steady_error_deg[0] == pytest.approx(metrics.rms_over_window(t, angle_deg))
    assert math.isinf(summarize([0], [[0.1]], [0.0], [True], [[0.0]]).settle_time_s[0])  # diverged

    seed = HELD_OUT_SEED_START
    episode = run_episodes(SeedPD(), [seed])[0]
    assert episode.time[0] == 0.0 and episode.time.size == 501
    summary = evaluate_agent(SeedPD(), [seed])
    deg = episode.angle_deg
    assert bool(summary.held[0]) == metrics.success(episode.time, deg)
    assert summary.settle_time_s[0] == metrics.settling_time(episode.time, deg)
    assert summary.steady_error_deg[0] == metrics.rms_over_window(episode.time, deg)
    assert summary.final_error_deg[0] == metrics.final_value(deg)
    summary.as_dict()  # every field present

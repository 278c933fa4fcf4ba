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
    summary = rollout(lambda obs: agent.predict(obs)[0], seeds)
    # Deterministic on one machine; the margin of one episode absorbs float differences elsewhere.
    assert summary.success_rate >= meta["success_rate"] - 1.0 / meta["episodes"] - 1e-9, summary.as_dict()
    assert summary.median_final_error_deg <= 2 * meta["median_final_error_deg"] + 1e-3, summary.as_dict()
    assert not summary.diverged.any()


def test_agent_interface_matches_the_batched_rollout():
    import gymnasium

    import agents
    import f3r_env  # noqa: F401
    from agents.ppo import evaluate_agent

    agent = agents.PPOAgent()
    one = evaluate_agent(agent, [HELD_OUT_SEED_START])
    batched = rollout(lambda obs: agent.predict(obs)[0], [HELD_OUT_SEED_START])
    np.testing.assert_allclose(one.final_error_deg, batched.final_error_deg, rtol=1e-5, atol=1e-6)
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs)
    assert env.action_space.contains(action) and state is None

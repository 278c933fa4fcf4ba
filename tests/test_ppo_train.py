"""train.py in a subprocess with tiny budgets: it writes a model that loads and acts, the same seed
gives the same run, --resume carries the step count over, SIGTERM saves before exiting."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent
TINY = ["--n-envs", "2", "--n-steps", "128", "--batch-size", "128", "--n-epochs", "2",
        "--net-arch", "32,32", "--no-progress-bar", "--no-tensorboard"]


def _train(run_dir: Path, *args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    return subprocess.run([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run_dir), *TINY, *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout, check=True)


def _losses(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    keys = ("train/loss", "train/policy_gradient_loss", "train/value_loss", "train/approx_kl")
    return [{k: row[k] for k in keys} for row in rows if row.get("train/loss")]


def test_help_documents_every_option():
    out = subprocess.run([sys.executable, str(ROOT / "train.py"), "--help"], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=60).stdout
    import dataclasses

    sys.path.insert(0, str(ROOT))
    from train import Config

    for field in dataclasses.fields(Config):
        assert "--" + field.name.replace("_", "-") in out
        assert field.metadata["help"].split()[0] in out


def test_tiny_run_writes_a_model_that_loads_and_acts(tmp_path):
    run = tmp_path / "run"
    start = time.perf_counter()
    _train(run, "--total-timesteps", "1024", "--eval-freq", "512", "--n-eval-episodes", "2",
           "--checkpoint-freq", "512")
    assert time.perf_counter() - start < 60
    for name in ("final_model.zip", "final_model_vecnormalize.pkl", "run_info.json", "config.json",
                 "evaluations.npz", "checkpoints/ppo_512_steps.zip", "checkpoints/ppo_512_steps_vecnormalize.pkl"):
        assert (run / name).exists(), name
    assert not list(run.rglob("*.tmp*")), "temporary files left behind"
    evals = np.load(run / "evaluations.npz")
    assert list(evals["timesteps"]) == [512, 1024]
    assert evals["errors_deg"].shape == (2, 2) and np.all(evals["errors_deg"] >= 0)
    assert np.all((evals["success_rate"] >= 0) & (evals["success_rate"] <= 1))

    import gymnasium

    import f3r_env  # noqa: F401
    from agents.ppo import PPOAgent

    agent = PPOAgent(run / "final_model.zip")
    assert agent.obs_normalizer is not None
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=3)
    agent.reset(env)
    action, state = agent.predict(obs)
    assert action.shape == (3,) and action.dtype == np.float32 and np.all(np.abs(action) <= 1) and state is None
    obs, *_ = env.step(action)
    batch, _ = agent.predict(np.stack([obs, obs]))
    assert batch.shape == (2, 3)


def test_same_seed_same_first_actions_and_losses(tmp_path):
    runs = [tmp_path / "a", tmp_path / "b", tmp_path / "c"]
    for run, seed in zip(runs, ("7", "7", "8")):
        _train(run, "--total-timesteps", "512", "--eval-freq", "0", "--checkpoint-freq", "0", "--seed", seed)
    first = [np.load(run / "first_actions.npy") for run in runs]
    assert first[0].shape == (2, 3)
    np.testing.assert_array_equal(first[0], first[1])
    assert not np.array_equal(first[0], first[2])
    losses = [_losses(run) for run in runs]
    assert len(losses[0]) == 2 and losses[0] == losses[1]
    assert losses[0] != losses[2]


def test_resume_carries_the_step_count(tmp_path):
    first, second = tmp_path / "first", tmp_path / "second"
    _train(first, "--total-timesteps", "512", "--eval-freq", "0", "--checkpoint-freq", "256")
    checkpoint = first / "checkpoints" / "ppo_512_steps.zip"
    assert checkpoint.exists()
    _train(second, "--total-timesteps", "1024", "--eval-freq", "256", "--n-eval-episodes", "1",
           "--checkpoint-freq", "0", "--resume", str(checkpoint))
    info = json.loads((second / "run_info.json").read_text())
    assert info["start_timesteps"] == 512 and info["num_timesteps"] == 1024
    assert list(np.load(second / "evaluations.npz")["timesteps"]) == [768, 1024]
    with open(second / "progress.csv") as f:
        steps = [int(float(r["time/total_timesteps"])) for r in csv.DictReader(f) if r.get("time/total_timesteps")]
    assert steps and min(steps) > 512 and max(steps) == 1024


def test_sigterm_saves_the_model(tmp_path):
    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run), *TINY,
                             "--total-timesteps", "10000000", "--eval-freq", "0", "--checkpoint-freq", "0"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 50
        while not (run / "first_actions.npy").exists() and time.time() < deadline:
            time.sleep(0.2)
        time.sleep(0.5)
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, proc.stderr.read()[-2000:]
    assert (run / "interrupted_model.zip").exists() and (run / "interrupted_model_vecnormalize.pkl").exists()
    info = json.loads((run / "run_info.json").read_text())
    assert info["interrupted"] and info["num_timesteps"] > 0

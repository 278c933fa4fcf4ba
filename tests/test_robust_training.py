"""Interrupted training: train.py killed with SIGINT and with SIGTERM mid-run leaves its last
checkpoint and the normalization statistics on disk and intact, ``--resume`` continues from them,
and no half-written model file is left where a loader would pick it up.

(tests/test_ppo_train.py already checks that SIGTERM writes interrupted_model.zip; this file
loads what was written, resumes from it, and looks at the write-then-rename path itself.)"""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent
MODEL = ["--n-steps", "64", "--batch-size", "128", "--n-epochs", "1", "--net-arch", "16,16"]  # refused with --resume
TINY = ["--n-envs", "2", "--no-progress-bar", "--no-tensorboard", "--eval-freq", "0"]
ENV = {**os.environ, "PYTHONHASHSEED": "0", "OMP_NUM_THREADS": "1"}


def _train(run_dir: Path, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """train.py with the tiny settings (the PPO ones only for a fresh run: --resume refuses them)."""
    model = [] if "--resume" in args else MODEL
    return subprocess.run([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run_dir), *TINY, *model, *args],
                          cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)


def _checkpoints(run: Path) -> list[Path]:
    found = sorted((run / "checkpoints").glob("ppo_*_steps.zip"), key=lambda p: int(p.name.split("_")[1]))
    return [p for p in found if p.name.count(".") == 1]


def _interrupt(run: Path, signum: int, checkpoints: int = 2) -> subprocess.CompletedProcess:
    """Start a long run, wait for ``checkpoints`` checkpoints, then send ``signum``."""
    proc = subprocess.Popen([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run), *TINY, *MODEL,
                             "--total-timesteps", "10000000", "--checkpoint-freq", "256"],
                            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 90
        while len(_checkpoints(run)) < checkpoints and time.time() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        assert len(_checkpoints(run)) >= checkpoints, "no checkpoints within 90 s"
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    return subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)


def _load(model_path: Path):
    """The model and its statistics, loaded the way PPOAgent and --resume load them."""
    from stable_baselines3 import PPO

    from agents.ppo import vecnormalize_path

    model = PPO.load(model_path, device="cpu")
    with open(vecnormalize_path(model_path), "rb") as f:
        stats = pickle.load(f)
    return model, stats


def _assert_intact(model_path: Path) -> int:
    model, stats = _load(model_path)
    assert zipfile.is_zipfile(model_path) and zipfile.ZipFile(model_path).testzip() is None
    assert model.num_timesteps > 0
    # the default interface (camera_rate) normalizes the reward only: its running return statistics
    assert stats.norm_reward and stats.ret_rms.count > 1
    assert np.isfinite(stats.ret_rms.var).all() and np.all(stats.ret_rms.var > 0)
    assert not stats.norm_obs
    obs = np.zeros(model.observation_space.shape, dtype=np.float32)
    action, _ = model.predict(stats.normalize_obs(obs), deterministic=True)
    assert np.isfinite(action).all()
    return model.num_timesteps


def _assert_no_half_written_files(run: Path) -> None:
    leftovers = [p for p in run.rglob("*") if ".tmp" in p.name]
    assert not leftovers, leftovers
    for path in run.rglob("*.zip"):  # every .zip a loader could pick up is a whole model
        assert zipfile.is_zipfile(path) and zipfile.ZipFile(path).testzip() is None, path


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """One run interrupted by each signal (module scope: each costs a training subprocess)."""
    runs = {}
    for signum in (signal.SIGINT, signal.SIGTERM):
        run = tmp_path_factory.mktemp(signal.Signals(signum).name.lower()) / "run"
        runs[signum] = (run, _interrupt(run, signum))
    return runs


# Guards: SIGINT / SIGTERM mid-run exit 130 leaving whole checkpoints, statistics and run_info.
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_run_leaves_the_checkpoints_and_statistics_intact(interrupted, signum):
    run, result = interrupted[signum]
    assert result.returncode == 130, result.stderr[-2000:]
    assert "interrupted" in result.stdout
    checkpoints = _checkpoints(run)
    assert len(checkpoints) >= 2
    steps = [_assert_intact(p) for p in checkpoints]
    assert steps == sorted(steps) and steps[0] == 256  # a checkpoint every 256 steps, in order
    final_steps = _assert_intact(run / "interrupted_model.zip")
    assert final_steps >= steps[-1]
    info = json.loads((run / "run_info.json").read_text())
    assert info["interrupted"] and info["num_timesteps"] == final_steps and info["model"] == "interrupted_model.zip"
    assert not (run / "final_model.zip").exists()
    _assert_no_half_written_files(run)


# Guards: --resume from what an interrupted run left continues its step count and statistics.
@pytest.mark.parametrize("signum, source", [(signal.SIGINT, "interrupted"), (signal.SIGTERM, "checkpoint")],
                         ids=["SIGINT-interrupted-model", "SIGTERM-last-checkpoint"])
def test_resume_continues_from_what_the_interrupted_run_left(interrupted, signum, source, tmp_path):
    run, _ = interrupted[signum]
    start = run / "interrupted_model.zip" if source == "interrupted" else _checkpoints(run)[-1]
    start_steps, start_stats = _load(start)[0].num_timesteps, _load(start)[1]
    target = start_steps + 256
    resumed = tmp_path / "resumed"
    result = _train(resumed, "--total-timesteps", str(target), "--checkpoint-freq", "0", "--resume", str(start))
    assert result.returncode == 0, result.stderr[-2000:]
    info = json.loads((resumed / "run_info.json").read_text())
    assert info["start_timesteps"] == start_steps and info["num_timesteps"] >= target
    assert not info["interrupted"] and info["resumed_from"] == str(start)
    _, stats = _load(resumed / "final_model.zip")
    # the statistics carried on: more samples on top of the loaded ones, not a fresh start
    assert stats.ret_rms.count > start_stats.ret_rms.count
    _assert_intact(resumed / "final_model.zip")
    _assert_no_half_written_files(resumed)


# -- the write-then-rename path, interrupted at the worst moment ----------------------------------

class _InterruptedWhileSaving:
    """Stands in for a PPO model whose save() is hit by Ctrl-C half-way through the file."""

    def __init__(self, fail_on: str = "model"):
        self.fail_on = fail_on

    def save(self, path):
        Path(path).write_bytes(b"PK\x03\x04 half a zip")
        if self.fail_on == "model":
            raise KeyboardInterrupt

    def get_vec_normalize_env(self):
        model = self

        class Stats:
            def save(self, path):
                Path(path).write_bytes(b"half a pickle")
                if model.fail_on == "stats":
                    raise KeyboardInterrupt

        return Stats()


def _save_atomic():
    sys.path.insert(0, str(ROOT))
    from train import _save_atomic

    return _save_atomic


# Guards: a model or statistics write interrupted half-way leaves the directory as it was (no
# temporary file, no .zip a loader could pick up, no model without its statistics, the old file intact).
@pytest.mark.parametrize("fail_on", ["model", "stats"])
@pytest.mark.parametrize("previous", [False, True], ids=["fresh", "over-a-previous-file"])
def test_an_interrupted_checkpoint_write_leaves_the_directory_as_it_was(tmp_path, fail_on, previous):
    save_atomic = _save_atomic()
    path = tmp_path / "checkpoints" / "ppo_512_steps.zip"
    path.parent.mkdir()
    if previous:
        path.write_bytes(b"the good old model")
    before = {p.name: p.read_bytes() for p in path.parent.iterdir()}
    with pytest.raises(KeyboardInterrupt):
        save_atomic(_InterruptedWhileSaving(fail_on), path)
    assert {p.name: p.read_bytes() for p in path.parent.iterdir()} == before


# Guards: --resume refuses a model without its statistics instead of training on raw observations.
def test_resume_refuses_a_checkpoint_whose_statistics_are_missing(interrupted, tmp_path):
    import shutil

    run, _ = interrupted[signal.SIGINT]
    lonely = tmp_path / "ppo_lonely.zip"
    shutil.copyfile(_checkpoints(run)[-1], lonely)  # the model without its statistics
    result = _train(tmp_path / "resumed", "--total-timesteps", str(_load(_checkpoints(run)[-1])[0].num_timesteps + 256),
                    "--checkpoint-freq", "0", "--resume", str(lonely))
    assert result.returncode != 0 and "vecnormalize" in result.stderr.lower()
    assert "are missing" in result.stderr and "Traceback" not in result.stderr  # a clear refusal, not a crash


# Guards: --no-tensorboard writes no <run>/tb.
def test_no_tensorboard_writes_no_tensorboard_files(interrupted, tmp_path):
    run, _ = interrupted[signal.SIGINT]  # a train.py run with --no-tensorboard (TINY)
    assert (run / "checkpoints").exists() and not (run / "tb").exists()
    sys.path.insert(0, str(ROOT))
    from train import _logger

    _logger(tmp_path, ["csv", "tensorboard"]).close()  # control: written when asked for, where looked for
    assert (tmp_path / "tb").exists()

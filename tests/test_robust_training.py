"""Training under misuse and accidents: train.py interrupted by SIGINT or SIGTERM, or killed by
SIGKILL, mid-run leaves its checkpoints and normalization statistics on disk and intact, and
``--resume`` continues from them (a run never loses more than its last checkpoint); a run
directory is claimed by one run at a time; every numeric option out of its range, a damaged or
foreign checkpoint and an error while writing are refused or reported in one line with exit
status 2, with nothing written before lost or left half-written.

(tests/test_train.py checks the ordinary runs; tests/test_atomic_files.py the writer itself.)"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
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

from _crash import killed_at_move  # noqa: E402  (tests/ is on sys.path)
from _timing import HANG_GUARD  # noqa: E402  (tests/ is on sys.path)
from _train_cli import refused_in_process  # noqa: E402  (tests/ is on sys.path)

from f3r_train.cli import main  # noqa: E402
from f3r_train.config import Config, option_name  # noqa: E402
from f3r_train.rundir import LOCK_NAME, RunDirClaim, RunDirInUse  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
ENV_ID = "Floating3RCameraRate-v1"  # train.py's default env id (its recipe normalizes observations and rewards)
MODEL = ["--hyperparams", "n_envs:2", "n_steps:64", "batch_size:128", "n_epochs:1",
         "policy_kwargs:dict(net_arch=[16, 16])"]  # a resumed run must give the same (it keeps its recipe)
TINY = ["--no-progress-bar", "--no-tensorboard", "--eval-freq", "0"]
ENV = {**os.environ, "PYTHONHASHSEED": "0", "OMP_NUM_THREADS": "1"}


def _train(run_dir: Path, *args: str, timeout: float = HANG_GUARD) -> subprocess.CompletedProcess:
    """train.py with the tiny settings."""
    return subprocess.run([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run_dir), *TINY, *MODEL, *args],
                          cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=timeout)


def _checkpoints(run: Path) -> list[Path]:
    """The checkpoints' model files, by step count (only whole sets: a folder being written is hidden)."""
    found = [p / f"{ENV_ID}.zip" for p in (run / "checkpoints").glob("*_steps")]
    return sorted((p for p in found if p.exists()), key=lambda p: int(p.parent.name.split("_")[0]))


def _interrupt(run: Path, signum: int, checkpoints: int = 2) -> tuple[subprocess.CompletedProcess, subprocess.CompletedProcess]:
    """Start a long run, wait for ``checkpoints`` checkpoints, start a second run into the same
    run directory (``--resume`` its first checkpoint: it must be refused), then send ``signum``
    to the first. Returns both results."""
    proc = subprocess.Popen([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run), *TINY, *MODEL,
                             "--n-timesteps", "10000000", "--checkpoint-freq", "256"],
                            cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + HANG_GUARD
        while len(_checkpoints(run)) < checkpoints and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        assert len(_checkpoints(run)) >= checkpoints, f"no {checkpoints} checkpoints in {HANG_GUARD} s: hung"
        second = _train(run, "--n-timesteps", "100000", "--resume", str(_checkpoints(run)[0]))
        assert proc.poll() is None, "the first run stopped while the second was refused"
        proc.send_signal(signum)
        stdout, stderr = proc.communicate(timeout=HANG_GUARD)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    first = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    first.pid = proc.pid
    return first, second


def _load(model_path: Path):
    """The model and its statistics (``<env id>/vecnormalize.pkl`` beside it), as rl-zoo3 loads them."""
    from stable_baselines3 import PPO

    model = PPO.load(model_path, device="cpu")
    with open(model_path.with_suffix("") / "vecnormalize.pkl", "rb") as f:
        stats = pickle.load(f)
    return model, stats


def _assert_intact(model_path: Path) -> int:
    model, stats = _load(model_path)
    assert zipfile.is_zipfile(model_path) and zipfile.ZipFile(model_path).testzip() is None
    assert model.num_timesteps > 0
    assert stats.norm_reward and stats.norm_obs and stats.obs_rms.count > 1 and stats.ret_rms.count > 1
    assert np.isfinite(stats.obs_rms.var).all() and np.isfinite(stats.ret_rms.var).all()
    obs = np.zeros(model.observation_space.shape, dtype=np.float32)
    action, _ = model.predict(stats.normalize_obs(obs), deterministic=True)
    assert np.isfinite(action).all()
    from agents.zoo import ZooAgent

    assert ZooAgent(model_path).env_id == ENV_ID  # every kept model loads as a user loads it
    return model.num_timesteps


def _assert_no_half_written_files(run: Path) -> None:
    leftovers = [p for p in run.rglob("*") if ".tmp" in p.name or p.name.endswith(".previous")]
    assert not leftovers, leftovers
    for path in run.rglob("*.zip"):  # every .zip a loader could pick up is a whole model
        assert zipfile.is_zipfile(path) and zipfile.ZipFile(path).testzip() is None, path


@pytest.fixture(scope="module")
def interrupted(tmp_path_factory):
    """One run interrupted by each signal, SIGKILL included (module scope: each costs a training
    subprocess); for each, the run directory, its result and the refused second run's."""
    runs = {}
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        run = tmp_path_factory.mktemp(signal.Signals(signum).name.lower()) / "run"
        runs[signum] = (run, *_interrupt(run, signum))
    return runs


# Guards: SIGINT / SIGTERM mid-run exit 130 leaving whole checkpoints, statistics and run_info.
@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_mid_run_leaves_the_checkpoints_and_statistics_intact(interrupted, signum):
    run, result, _ = interrupted[signum]
    assert result.returncode == 130, result.stderr[-2000:]
    assert "interrupted" in result.stdout
    checkpoints = _checkpoints(run)
    assert len(checkpoints) >= 2
    steps = [_assert_intact(p) for p in checkpoints]
    assert steps == sorted(steps) and steps[0] == 256  # a checkpoint every 256 steps, in order
    final_steps = _assert_intact(run / "interrupted" / f"{ENV_ID}.zip")
    assert final_steps >= steps[-1]
    info = json.loads((run / "run_info.json").read_text())
    assert info["interrupted"] and info["num_timesteps"] == final_steps
    assert info["model"] == f"interrupted/{ENV_ID}.zip"
    assert not (run / "final").exists()
    assert not (run / LOCK_NAME).exists()  # the claim is given up
    _assert_no_half_written_files(run)


# Guards: a second train.py into a run directory in use is refused (both used to exit 0, mixing
# progress.csv and checkpoints), and the first run goes on undisturbed.
@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_a_second_run_into_a_run_directory_in_use_is_refused(interrupted, signum):
    run, first, second = interrupted[signum]
    assert second.returncode == 2, second.stderr[-2000:]
    assert "in use" in second.stderr and str(run) in second.stderr
    assert len(second.stderr.strip().splitlines()) == 1 and "Traceback" not in second.stderr
    assert f"pid {first.pid} " in second.stderr  # the holder is named
    assert not (run / "progress-1.csv").exists()  # the second run touched nothing


# Guards: a run killed outright (SIGKILL: no handler, no clean-up) loses at most what it trained
# since its last checkpoint: every checkpoint on disk is whole, its claim is not stale, and a
# resume into the same directory continues from the last checkpoint, keeping the earlier log.
@pytest.mark.slow
def test_a_killed_run_loses_no_more_than_its_last_checkpoint(interrupted):
    run, result, _ = interrupted[signal.SIGKILL]
    assert result.returncode == -signal.SIGKILL
    checkpoints = _checkpoints(run)
    steps = [_assert_intact(p) for p in checkpoints]
    assert len(steps) >= 2 and steps == list(range(256, 256 * len(steps) + 1, 256))
    assert not (run / "interrupted").exists() and not (run / "run_info.json").exists()
    for path in run.rglob("*.zip"):  # a killed writer may leave a hidden temporary file, never a half model
        assert zipfile.is_zipfile(path) and zipfile.ZipFile(path).testzip() is None, path
    assert (run / LOCK_NAME).exists()  # left by the killed run: its lock died with it
    earlier_progress = (run / "progress.csv").read_bytes()
    resumed = _train(run, "--n-timesteps", str(steps[-1] + 256), "--checkpoint-freq", "0",
                     "--resume", str(checkpoints[-1]))
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    info = json.loads((run / "run_info.json").read_text())
    assert info["start_timesteps"] == steps[-1] and info["num_timesteps"] >= steps[-1] + 256
    assert (run / "progress-1.csv").read_bytes() == earlier_progress  # kept, not truncated by SB3's logger
    with open(run / "progress.csv") as f:
        logged = [int(float(r["time/total_timesteps"])) for r in csv.DictReader(f) if r.get("time/total_timesteps")]
    assert logged and min(logged) > steps[-1]
    _assert_intact(run / "final" / f"{ENV_ID}.zip")
    assert not (run / LOCK_NAME).exists()


# Guards: --resume from what an interrupted run left continues its step count and statistics.
@pytest.mark.slow
@pytest.mark.parametrize("signum, source", [(signal.SIGINT, "interrupted"), (signal.SIGTERM, "checkpoint")],
                         ids=["SIGINT-interrupted-model", "SIGTERM-last-checkpoint"])
def test_resume_continues_from_what_the_interrupted_run_left(interrupted, signum, source, tmp_path):
    run, _, _ = interrupted[signum]
    start = run / "interrupted" / f"{ENV_ID}.zip" if source == "interrupted" else _checkpoints(run)[-1]
    start_steps, start_stats = _load(start)[0].num_timesteps, _load(start)[1]
    target = start_steps + 256
    resumed = tmp_path / "resumed"
    result = _train(resumed, "--n-timesteps", str(target), "--checkpoint-freq", "0", "--resume", str(start))
    assert result.returncode == 0, result.stderr[-2000:]
    info = json.loads((resumed / "run_info.json").read_text())
    assert info["start_timesteps"] == start_steps and info["num_timesteps"] >= target
    assert not info["interrupted"] and info["resumed_from"] == str(start)
    _, stats = _load(resumed / "final" / f"{ENV_ID}.zip")
    # the statistics carried on: more samples on top of the loaded ones, not a fresh start
    assert stats.ret_rms.count > start_stats.ret_rms.count and stats.obs_rms.count > start_stats.obs_rms.count
    _assert_intact(resumed / "final" / f"{ENV_ID}.zip")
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


def _save(model, folder: Path) -> Path:
    from f3r_train.checkpoints import save_set

    return save_set(model, folder, ENV_ID, {"normalize": True, "n_timesteps": 256}, {"env": ENV_ID, "algo": "ppo"},
                    normalize=True)


def _contents(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


# Guards: a model or statistics write interrupted half-way leaves the run directory as it was (no
# temporary folder, no .zip a loader could pick up, no model without its statistics, the old set intact).
@pytest.mark.parametrize("fail_on", ["model", "stats"])
@pytest.mark.parametrize("previous", [False, True], ids=["fresh", "over-a-previous-set"])
def test_an_interrupted_checkpoint_write_leaves_the_directory_as_it_was(tmp_path, fail_on, previous):
    folder = tmp_path / "checkpoints" / "512_steps"
    if previous:
        _save(_TaggedModel("old"), folder)
    before = _contents(tmp_path)
    with pytest.raises(KeyboardInterrupt):
        _save(_InterruptedWhileSaving(fail_on), folder)
    assert _contents(tmp_path) == before
    assert sorted(p.name for p in folder.parent.iterdir()) == (["512_steps"] if previous else [])


# Guards: --resume refuses a model without its statistics instead of training on raw observations.
@pytest.mark.slow
def test_resume_refuses_a_checkpoint_whose_statistics_are_missing(interrupted, tmp_path):
    import shutil

    run, _, _ = interrupted[signal.SIGINT]
    lonely = tmp_path / "lonely"
    shutil.copytree(_checkpoints(run)[-1].parent, lonely)
    (lonely / ENV_ID / "vecnormalize.pkl").unlink()  # the model without its statistics
    result = _train(tmp_path / "resumed", "--n-timesteps", str(_load(_checkpoints(run)[-1])[0].num_timesteps + 256),
                    "--checkpoint-freq", "0", "--resume", str(lonely / f"{ENV_ID}.zip"))
    assert result.returncode == 2 and "vecnormalize" in result.stderr.lower()
    assert "are missing" in result.stderr and "Traceback" not in result.stderr  # a clear refusal, not a crash


# Guards: --no-tensorboard writes no <run>/tb.
@pytest.mark.slow
def test_no_tensorboard_writes_no_tensorboard_files(interrupted, tmp_path):
    run, _, _ = interrupted[signal.SIGINT]  # a train.py run with --no-tensorboard (TINY)
    assert (run / "checkpoints").exists() and not (run / "tb").exists()
    from f3r_train.run import _logger

    _logger(tmp_path, ["csv", "tensorboard"]).close()  # control: written when asked for, where looked for
    assert (tmp_path / "tb").exists()


# -- the run directory's claim ---------------------------------------------------------------------

FAST = ["--hyperparams", "n_envs:2", "--no-progress-bar", "--no-tensorboard", "--n-timesteps", "256"]


# Guards: the claim is exclusive, so a fresh run into an empty folder another run has claimed (the
# race the emptiness check alone lets through) is refused, naming the holder; nothing is touched.
def test_a_run_into_a_claimed_run_directory_is_refused_naming_the_holder(tmp_path, capsys):
    run = tmp_path / "run"
    with RunDirClaim(run) as claim:
        assert (run / LOCK_NAME).read_text().startswith(f"pid {os.getpid()} ")
        refused_in_process(capsys, ["--run-dir", str(run), *FAST], "in use", f"pid {os.getpid()} ", str(run))
        with pytest.raises(RunDirInUse):
            RunDirClaim(run).__enter__()
        assert [p.name for p in run.iterdir()] == [LOCK_NAME]
    assert claim.lock_path == run / LOCK_NAME
    assert not run.exists()  # the claim made the folder and nothing was written in it: both gone


# Guards: a claim dies with its process (SIGKILL included): no stale claim blocks the next run, and
# the claim file it left is reused, not counted as content.
def test_a_claim_held_by_a_killed_process_is_not_stale(tmp_path):
    run = tmp_path / "run"
    code = ("import signal, sys\nfrom f3r_train.rundir import RunDirClaim\n"
            "RunDirClaim(sys.argv[1]).__enter__()\nprint('held', flush=True)\nsignal.pause()\n")  # until killed
    holder = subprocess.Popen([sys.executable, "-c", code, str(run)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(RunDirInUse, match=f"pid {holder.pid} "):
            RunDirClaim(run).__enter__()
        holder.kill()
        holder.wait(timeout=HANG_GUARD)
    finally:
        if holder.poll() is None:
            holder.kill()
            holder.wait()
    assert (run / LOCK_NAME).exists()  # the killed holder could not remove its file ...
    with RunDirClaim(run):  # ... but its lock went with it
        assert (run / LOCK_NAME).read_text().startswith(f"pid {os.getpid()} ")
    assert not (run / LOCK_NAME).exists()


def test_a_claim_is_released_when_the_run_fails(tmp_path, capsys, monkeypatch):
    """An error while writing (a full disk, say) is one line with status 2 naming the file; the
    claim is given up and the folder the run made, empty, removed."""
    import f3r_train.run as run_module

    def full_disk(config, recipe, resumed, run_dir, started):
        assert (run_dir / LOCK_NAME).exists()
        raise OSError(28, "No space left on device", str(run_dir / "checkpoints" / "256_steps"))

    monkeypatch.setattr(run_module, "_train_in", full_disk)
    run = tmp_path / "run"
    refused_in_process(capsys, ["--run-dir", str(run), *FAST], "No space left on device", "256_steps")
    assert not run.exists()
    with RunDirClaim(run):  # free again
        pass


# -- every numeric option, out of its range ------------------------------------------------------

def _bad_values(bounds) -> list[str]:
    """Values just outside ``bounds`` on each finite side, and non-numbers."""
    values = ["nan", "inf", "-inf", "x", ""]
    if bounds.integer:
        values.append("1.5")
    if math.isfinite(bounds.low):
        values.append(repr(bounds.low) if bounds.integer is False and not bounds.low_inclusive else
                      str(int(bounds.low) - 1) if bounds.integer else repr(bounds.low - 0.5))
    if math.isfinite(bounds.high):
        values.append(str(int(bounds.high) + 1) if bounds.integer else repr(bounds.high + 0.5))
    return values


BOUNDED = [field for field in dataclasses.fields(Config) if "bounds" in field.metadata]
NAMED_IN_THE_ISSUE = [("n_timesteps", "0"), ("n_timesteps", "-100"), ("eval_freq", "-5"), ("torch_threads", "0")]
RECIPE_VALUES = [("clip_range", "-0.2"), ("gamma", "5"), ("gamma", ".nan"), ("n_steps", "0"), ("learning_rate", "-1"),
                 ("learning_rate", "lin_-1"), ("n_envs", "0"), ("batch_size", "1"), ("ent_coef", "-1")]


def test_every_numeric_option_has_a_range():
    import typing

    hints = typing.get_type_hints(Config)
    numeric = [f.name for f in dataclasses.fields(Config)
               if {int, float} & set(typing.get_args(hints[f.name]) or (hints[f.name],))]
    assert numeric and numeric == [f.name for f in BOUNDED]
    assert {name for name, _ in NAMED_IN_THE_ISSUE} <= set(numeric)


@pytest.mark.parametrize("name, value", NAMED_IN_THE_ISSUE + [
    (field.name, value) for field in BOUNDED for value in _bad_values(field.metadata["bounds"])])
def test_a_numeric_option_out_of_its_range_is_refused_by_the_parser(tmp_path, capsys, name, value):
    run = tmp_path / "run"
    bounds = dataclasses.fields(Config)[[f.name for f in dataclasses.fields(Config)].index(name)].metadata["bounds"]
    err = refused_in_process(capsys, ["--run-dir", str(run), f"{option_name(name)}={value}"],
                              option_name(name), bounds.describe())
    assert "argument" in err  # argparse's own refusal: nothing was imported or written
    assert not run.exists()


def test_the_numeric_ranges_accept_their_edges():
    for field in BOUNDED:
        bounds = field.metadata["bounds"]
        if math.isfinite(bounds.low) and bounds.low_inclusive:
            assert bounds.check(field.name, str(int(bounds.low)) if bounds.integer else repr(bounds.low)) == bounds.low
        if math.isfinite(bounds.high):
            assert bounds.check(field.name, bounds.high) == bounds.high


# The recipe's values are checked as the options are, whether they come from --hyperparams or the file.
@pytest.mark.parametrize("key, value", RECIPE_VALUES)
def test_a_recipe_value_out_of_its_range_is_refused_naming_it(tmp_path, capsys, key, value):
    from f3r_train.config import HYPERPARAMETER_BOUNDS

    run = tmp_path / "run"
    refused_in_process(capsys, ["--run-dir", str(run), "--hyperparams", f"{key}:{value}"],
                       key, HYPERPARAMETER_BOUNDS[key].describe(), "--hyperparams")
    conf = tmp_path / "ppo.yml"
    conf.write_text(f"{ENV_ID}:\n  n_timesteps: 1000\n  {key}: {value}\n")
    refused_in_process(capsys, ["--run-dir", str(run), "--conf-file", str(conf)], key, str(conf))
    assert not run.exists()


# -- --resume a file that is not a checkpoint ------------------------------------------------------

@pytest.fixture(scope="module")
def checkpoints(tmp_path_factory):
    """Small model sets saved without training: a PPO model of the default env id with its
    VecNormalize statistics (``good/``), one of another env's spaces under the same run files, one of
    another algorithm."""
    import gymnasium
    from stable_baselines3 import A2C, PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    import f3r_env  # noqa: F401

    folder = tmp_path_factory.mktemp("checkpoints")
    venv = VecNormalize(DummyVecEnv([lambda: gymnasium.make(ENV_ID)]))
    small = {"n_steps": 64, "batch_size": 64, "policy_kwargs": {"net_arch": [8]}, "device": "cpu"}
    _save(PPO("MlpPolicy", venv, **small), folder / "good")
    _save(PPO("MlpPolicy", VecNormalize(DummyVecEnv([lambda: gymnasium.make("Pendulum-v1")])), **small),
          folder / "other_env")
    _save(A2C("MlpPolicy", venv, n_steps=8, policy_kwargs={"net_arch": [8]}, device="cpu"), folder / "a2c")
    return folder


def _damaged(folder: Path, kind: str, tmp_path: Path) -> Path:
    """A copy of the good set with its model replaced by a damaged file of ``kind``."""
    import shutil

    good = (folder / "good" / f"{ENV_ID}.zip").read_bytes()
    copy = tmp_path / kind
    shutil.copytree(folder / "good", copy)
    path = copy / f"{ENV_ID}.zip"
    if kind == "garbage":
        path.write_bytes(b"this is not a model at all\n" * 10)
    elif kind == "truncated":
        path.write_bytes(good[: len(good) // 2])
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "crc":  # one byte of policy.pth's compressed data flipped
        with zipfile.ZipFile(folder / "good" / f"{ENV_ID}.zip") as archive:
            info = archive.getinfo("policy.pth")
        start = info.header_offset + 30 + len(info.filename) + len(info.extra) + 20
        data = bytearray(good)
        data[start] ^= 0xFF
        path.write_bytes(bytes(data))
    elif kind == "foreign_zip":
        path.unlink()
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("holiday.txt", "photos")
    elif kind == "bad_data":
        path.unlink()
        with zipfile.ZipFile(path, "w") as archive:
            archive.writestr("data", "{not json")
            archive.writestr("policy.pth", b"")
    elif kind == "no_run_files":
        shutil.rmtree(copy / ENV_ID)
    elif kind == "missing":
        path.unlink()
    return path


# Guards: a checkpoint train.py cannot continue from is refused by a message naming the file and
# what is wrong with it, in one line (never an SB3 or pickle traceback).
@pytest.mark.parametrize("kind, words", [
    ("garbage", ["not a zip file"]),
    ("empty", ["not a zip file"]),
    ("truncated", ["not a zip file, or a damaged one"]),
    ("crc", ["damaged zip"]),
    ("foreign_zip", ["not a Stable-Baselines3 model", "data"]),
    ("bad_data", ["no step count"]),
    ("no_run_files", ["no run files beside it", "config.yml"]),
    ("missing", ["no such file"]),
    ("other_env", ["cannot be loaded for", ENV_ID]),
    ("a2c", ["cannot be loaded for"]),
], ids=lambda x: x if isinstance(x, str) else None)
def test_resume_from_a_file_that_is_no_checkpoint_is_refused_naming_it(checkpoints, tmp_path, capsys, kind, words):
    if kind in ("other_env", "a2c"):
        path = checkpoints / kind / f"{ENV_ID}.zip"
    else:
        path = _damaged(checkpoints, kind, tmp_path)
    run = tmp_path / "run"
    conf = tmp_path / "ppo.yml"
    conf.write_text(f"{ENV_ID}:\n  normalize: true\n  n_timesteps: 256\n")  # the fixture's sets' recipe
    recipe = ["--conf-file", str(conf)]
    refused_in_process(capsys, ["--run-dir", str(run), *TINY, *recipe, "--n-timesteps", "512", "--resume", str(path)],
                       f"--resume {path}", *words)
    if kind not in ("other_env", "a2c"):  # refused before the claim; those two once the zoo tries to load them
        assert not run.exists()


def test_the_good_checkpoint_is_accepted_by_the_checks(checkpoints):
    """Control for the refusals above: the undamaged set passes every check."""
    from f3r_train.checkpoints import check_resume, read_set

    found = read_set(checkpoints / "good" / f"{ENV_ID}.zip")
    assert (found["env_id"], found["algo"], found["num_timesteps"]) == (ENV_ID, "ppo", 0)
    check_resume(found, ENV_ID, "ppo", {"normalize": True, "n_timesteps": 512})
    assert read_set(checkpoints / "good")["model"] == checkpoints / "good" / f"{ENV_ID}.zip"  # the folder names it too


# -- a checkpoint save killed at the worst moment --------------------------------------------------

class _TaggedModel:
    """Stands in for a PPO model whose save writes its generation into the model and statistics."""

    def __init__(self, generation: str):
        self.generation = generation

    def save(self, path):
        Path(path).write_text(f"model {self.generation}")

    def get_vec_normalize_env(self):
        generation = self.generation

        class Stats:
            def save(self, path):
                Path(path).write_text(f"stats {generation}")

        return Stats()


# Guards: a model set replaces the old one as a whole: a save of best/ killed before any of its
# moves leaves best/ with the old set or the new one, never a model beside another's statistics;
# the next save (or run) finishes what the kill left.
def test_a_model_save_killed_at_any_move_never_pairs_a_model_with_other_statistics(tmp_path):
    from f3r_eval.files import restore_folder

    def visible(folder):
        model = folder / f"{ENV_ID}.zip"
        stats = folder / ENV_ID / "vecnormalize.pkl"
        return (model.read_text().split()[1] if model.exists() else None,
                stats.read_text().split()[1] if stats.exists() else None)

    seen = []
    for k in range(1, 6):
        folder = tmp_path / f"crash{k}" / "best"
        _save(_TaggedModel("old"), folder)
        killed_at_move(k, lambda folder=folder: _save(_TaggedModel("new"), folder))
        seen.append(visible(folder))
        assert seen[-1] in (("old", "old"), ("new", "new"), (None, None)), (k, seen[-1])
        restore_folder(folder)
        assert visible(folder) in (("old", "old"), ("new", "new")), k
        assert not [p for p in folder.parent.iterdir() if p.name != "best"], k
    assert ("new", "new") in seen and ("old", "old") in seen


def test_a_run_starting_in_a_folder_with_a_killed_save_restores_it_first(tmp_path):
    """What a save killed between its moves left (no best/, the old set aside) is put back when
    the next run claims the folder, before it writes anything."""
    from f3r_eval.files import previous_folder
    from f3r_train.run import _restore_interrupted_saves

    for name in ("best", "checkpoints/256_steps"):
        folder = tmp_path / name
        _save(_TaggedModel("old"), folder)
        killed_at_move(2, lambda folder=folder: _save(_TaggedModel("new"), folder))  # after the old set went aside
        assert not folder.exists() and previous_folder(folder).is_dir()
    killed_at_move(1, lambda: _save(_TaggedModel("new"), tmp_path / "checkpoints" / "512_steps"))  # a first save
    assert [p.name.startswith(".512_steps.") for p in (tmp_path / "checkpoints").iterdir()].count(True) == 1
    _restore_interrupted_saves(tmp_path)
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == ["256_steps"]  # its temporary folder gone
    for name in ("best", "checkpoints/256_steps"):
        folder = tmp_path / name
        assert (folder / f"{ENV_ID}.zip").read_text() == "model old"
        assert (folder / ENV_ID / "vecnormalize.pkl").read_text() == "stats old"
        assert not previous_folder(folder).exists()


def test_ctrl_c_before_the_training_loop_is_one_line_with_status_130(tmp_path, capsys, monkeypatch):
    import f3r_train.run as run_module

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setattr(run_module, "_train_in", interrupted)
    with pytest.raises(SystemExit) as exit_:
        main(["--run-dir", str(tmp_path / "run"), *FAST])
    err = capsys.readouterr().err
    assert exit_.value.code == 130 and len(err.strip().splitlines()) == 1 and "interrupted" in err
    assert not (tmp_path / "run").exists()

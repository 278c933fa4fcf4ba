"""train.py with tiny budgets (in a subprocess, marked slow): it writes a model that loads and acts,
the same seed gives the same run, --resume carries the step count and the checkpoint's interface
and PPO settings over (refusing options that contradict them), SIGTERM saves before exiting;
in-process: the options' help and ranges, invalid options and a non-empty run directory refused
before anything is written, the evaluation's best-so-far survives a resume, --export keeps the
policy JSON's other entries."""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from _crash import killed_at_move  # noqa: E402  (tests/ is on sys.path)
from _timing import HANG_GUARD  # noqa: E402  (tests/ is on sys.path)
from _train_cli import refused_in_process  # noqa: E402  (tests/ is on sys.path)

from f3r_eval import seeds  # noqa: E402
from f3r_train.config import SEED_RULE, Config, UsageError, option_name, resolve  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
MODEL = ["--n-steps", "128", "--batch-size", "128", "--n-epochs", "2", "--net-arch", "32,32"]  # refused with --resume
TINY = ["--n-envs", "2", "--no-progress-bar", "--no-tensorboard"]


def _run(run_dir: Path, *args: str, timeout: float = HANG_GUARD) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    return subprocess.run([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run_dir), *TINY, *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def _train(run_dir: Path, *args: str, timeout: float = HANG_GUARD) -> subprocess.CompletedProcess:
    """A run that must succeed; the tiny PPO settings only for a fresh run (--resume refuses them)."""
    result = _run(run_dir, *([] if "--resume" in args else MODEL), *args, timeout=timeout)
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def _refused(result: subprocess.CompletedProcess, *words: str) -> str:
    """A clear refusal: exit status 2, one line, no traceback, the message naming ``words``."""
    assert result.returncode == 2, result.stderr[-3000:]
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    for word in words:
        assert word in result.stderr, (word, result.stderr[-3000:])
    return result.stderr


def _losses(run_dir: Path) -> list[dict[str, str]]:
    with open(run_dir / "progress.csv") as f:
        rows = list(csv.DictReader(f))
    keys = ("train/loss", "train/policy_gradient_loss", "train/value_loss", "train/approx_kl")
    return [{k: row[k] for k in keys} for row in rows if row.get("train/loss")]


@pytest.mark.slow
def test_help_documents_every_option_and_its_range():
    out = subprocess.run([sys.executable, str(ROOT / "train.py"), "--help"], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=HANG_GUARD).stdout

    def squeeze(text: str) -> str:  # argparse re-wraps at spaces and after hyphens
        return "".join(text.split())

    text = squeeze(out)
    for field in dataclasses.fields(Config):
        assert option_name(field.name) in text
        assert squeeze(field.metadata["help"]) in text, field.name
        for choice in field.metadata.get("choices", ()):
            assert choice in text
        if "bounds" in field.metadata:
            assert squeeze(field.metadata["bounds"].describe()) in text, field.name
    assert "``" not in out and not {"STR", "INT", "FLOAT"} & set(out.split())
    assert text.count(squeeze(SEED_RULE)) == 2  # the description and --seed's help, the same words


def test_the_seed_rule_and_the_evaluation_seeds_come_from_f3r_env_seeds():
    from f3r_train.callbacks import evaluation_seeds

    assert f"{seeds.TRAINING.stop:_}" in SEED_RULE and f"{seeds.EVALUATION.start:_}" in SEED_RULE
    assert evaluation_seeds(3) == [seeds.EVALUATION.start + i for i in range(3)]
    assert resolve(Config(seed=seeds.TRAINING.stop - 4, n_envs=4))  # the last training seeds: allowed
    with pytest.raises(UsageError, match="seed rule"):
        resolve(Config(seed=seeds.TRAINING.stop - 3, n_envs=4))  # env 3 would start from an evaluation seed


@pytest.mark.slow
def test_tiny_run_writes_a_model_that_loads_and_acts(tmp_path):
    run = tmp_path / "run"
    _train(run, "--total-timesteps", "1024", "--eval-freq", "512", "--n-eval-episodes", "2",
           "--checkpoint-freq", "512")
    for name in ("final_model.zip", "final_model_vecnormalize.pkl", "run_info.json", "config.json",
                 "evaluations.npz", "checkpoints/ppo_512_steps.zip", "checkpoints/ppo_512_steps_vecnormalize.pkl",
                 "best_model.zip", "best_model_vecnormalize.pkl"):
        assert (run / name).exists(), name
    assert not list(run.rglob("*.tmp*")), "temporary files left behind"
    assert not list(run.rglob("*.previous")) and not (run / ".train.lock").exists()  # the claim is released
    evals = np.load(run / "evaluations.npz")
    assert list(evals["timesteps"]) == [512, 1024]
    assert evals["errors_deg"].shape == (2, 2) and np.all(evals["errors_deg"] >= 0)
    assert np.all((evals["success_rate"] >= 0) & (evals["success_rate"] <= 1))
    info = json.loads((run / "run_info.json").read_text())
    assert info["command"].startswith("python train.py --run-dir ") and "earlier_runs" not in info
    assert info["training_env_id"] == "Floating3RCameraRate-v0"  # the env variant realised the commands

    import gymnasium

    import f3r_env  # noqa: F401
    from agents.ppo import PPOAgent

    agent = PPOAgent(run / "final_model.zip")
    assert agent.interface["mode"] == "camera_rate"  # the hyperparameter file's interface
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=3)
    agent.reset(env)
    action, state = agent.predict(obs)
    assert action.shape == (3,) and action.dtype == np.float32 and np.all(np.abs(action) <= 1)
    assert state.shape == (3,)  # the interface's last joint-rate command, passed back next step
    obs, *_ = env.step(action)
    batch, batch_state = agent.predict(np.stack([obs, obs]), np.stack([state, state]), [False, True])
    assert batch.shape == (2, 3) and batch_state.shape == (2, 3)
    # (a batched forward pass rounds differently in float32)
    np.testing.assert_allclose(batch[0], agent.predict(obs, state)[0], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(batch[1], agent.predict(obs)[0], rtol=1e-5, atol=1e-6)  # episode_start: afresh
    assert not np.allclose(agent.predict(obs, state)[0], agent.predict(obs)[0])  # the state is used


@pytest.mark.slow
def test_the_joint_rate_interface_still_trains_and_acts(tmp_path):
    run = tmp_path / "run"
    _train(run, "--total-timesteps", "512", "--eval-freq", "0", "--checkpoint-freq", "0", "--action-mode", "rate",
           "--normalize-obs")
    from agents.ppo import PPOAgent

    agent = PPOAgent(run / "final_model.zip")
    assert agent.interface["mode"] == "rate" and agent.obs_normalizer.norm_obs
    assert json.loads((run / "run_info.json").read_text())["training_env_id"] == "Floating3RJointRate-v0"
    action, state = agent.predict(np.zeros(18, np.float32) + np.eye(18, dtype=np.float32)[2])
    assert action.shape == (3,) and state is None


@pytest.mark.slow
def test_same_seed_same_first_actions_and_losses(tmp_path):
    runs = [tmp_path / "a", tmp_path / "b", tmp_path / "c"]
    for run, seed in zip(runs, ("7", "7", "8")):
        _train(run, "--total-timesteps", "512", "--eval-freq", "0", "--checkpoint-freq", "0", "--seed", seed)
    first = [np.load(run / "first_actions.npy") for run in runs]
    assert first[0].shape == (2, 2)  # 2 envs x the camera_rate interface's 2 commands
    np.testing.assert_array_equal(first[0], first[1])
    assert not np.array_equal(first[0], first[2])
    losses = [_losses(run) for run in runs]
    assert len(losses[0]) == 2 and losses[0] == losses[1]
    assert losses[0] != losses[2]


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    """A 512-step run through a non-default interface (rate_max 2.0, fine_scale 0.02)."""
    first = tmp_path_factory.mktemp("first") / "run"
    _train(first, "--total-timesteps", "512", "--eval-freq", "0", "--checkpoint-freq", "256",
           "--rate-max", "2.0", "--fine-scale", "0.02")
    path = first / "checkpoints" / "ppo_512_steps.zip"
    assert path.exists()
    return path


@pytest.mark.slow
def test_resume_carries_the_step_count_interface_and_ppo_settings(checkpoint, tmp_path):
    from f3r_train.checkpoints import checkpoint_interface

    second = tmp_path / "second"
    _train(second, "--total-timesteps", "1024", "--eval-freq", "256", "--n-eval-episodes", "1",
           "--checkpoint-freq", "0", "--resume", str(checkpoint))
    info = json.loads((second / "run_info.json").read_text())
    assert info["start_timesteps"] == 512 and info["num_timesteps"] == 1024
    assert list(np.load(second / "evaluations.npz")["timesteps"]) == [768, 1024]
    with open(second / "progress.csv") as f:
        steps = [int(float(r["time/total_timesteps"])) for r in csv.DictReader(f) if r.get("time/total_timesteps")]
    assert steps and min(steps) > 512 and max(steps) == 1024
    # trained on through the checkpoint's interface, not the hyperparameter file's (1.0 rad/s, 0.1)
    interface = checkpoint_interface(second / "final_model.zip")
    assert interface["mode"] == "camera_rate" and interface["rate_max"] == 2.0 and interface["fine_scale"] == 0.02
    # config.json records what the loaded model trains with, not the file's values
    resolved = json.loads((second / "config.json").read_text())["resolved"]
    assert (resolved["n_steps"], resolved["batch_size"], resolved["n_epochs"], resolved["net_arch"]) == (128, 128, 2, [32, 32])
    assert (resolved["rate_max"], resolved["fine_scale"], resolved["activation"]) == (2.0, 0.02, "tanh")


@pytest.mark.slow
@pytest.mark.parametrize("options, words", [
    (["--rate-max", "1.0"], ["--rate-max 1.0", "interface"]),
    (["--fine-scale", "0.1"], ["--fine-scale 0.1", "interface"]),
    (["--action-mode", "torque"], ["--action-mode torque", "interface"]),
    (["--n-steps", "64", "--net-arch", "16,16"], ["--n-steps", "--net-arch", "cannot be changed on resume"]),
    (["--no-normalize-reward"], ["--normalize-reward", "cannot be changed on resume"]),
], ids=["rate-max", "fine-scale", "action-mode", "ppo-options", "normalization"])
def test_resume_refuses_options_the_checkpoint_contradicts(checkpoint, tmp_path, capsys, options, words):
    run = tmp_path / "resumed"
    refused_in_process(capsys, ["--run-dir", str(run), *TINY, "--total-timesteps", "1024", "--resume", str(checkpoint),
                           *options], *words)
    assert not run.exists()


@pytest.mark.slow
@pytest.mark.parametrize("total", ["64", "512"], ids=["below", "equal"])
def test_resume_refuses_a_target_at_or_below_the_checkpoints_steps(checkpoint, tmp_path, capsys, total):
    """Nothing to train (the total counts the checkpoint's 512 steps): refused before anything is
    written, not a run that 'finishes' at once and rewrites the model and its run information."""
    run = tmp_path / "resumed"
    refused_in_process(capsys, ["--run-dir", str(run), *TINY, "--total-timesteps", total, "--resume", str(checkpoint)],
                       f"--total-timesteps {total}", "512 steps", "give more than 512")
    assert not run.exists()


def test_resume_refuses_a_rollout_smaller_than_the_checkpoints_batch():
    from f3r_train.checkpoints import check_resume_length

    data = {"num_timesteps": 512, "n_steps": 128, "batch_size": 512}
    check_resume_length("ckpt.zip", data, 1024, n_envs=4)  # 128 x 4 = 512 steps: one minibatch a rollout
    with pytest.raises(UsageError, match=r"--n-envs 2 makes a rollout of 256 steps .* batch size 512: give --n-envs "
                                         r"at least 4"):
        check_resume_length("ckpt.zip", data, 1024, n_envs=2)
    with pytest.raises(UsageError, match="--total-timesteps 512 is not above the 512 steps"):
        check_resume_length("ckpt.zip", data, 512, n_envs=4)


def test_the_hyperparameter_files_batch_is_cut_to_a_smaller_rollout_and_an_explicit_one_refused():
    """The file's batch (512) with a rollout made smaller by the options is the rollout (the one
    minibatch SB3 would make of it, without its warning); a --batch-size larger than the rollout is
    refused, naming the rollout's size."""
    assert resolve(Config(n_envs=2, n_steps=8))["batch_size"] == 16
    assert resolve(Config())["batch_size"] == 512  # the file's own rollout, 16 x 128, takes it
    assert resolve(Config(n_envs=2, n_steps=8, batch_size=16))["batch_size"] == 16
    with pytest.raises(UsageError, match=r"--batch-size 17 is larger than a rollout \(--n-steps 8 x --n-envs 2 = 16 "
                                         r"steps\): give at most 16"):
        resolve(Config(n_envs=2, n_steps=8, batch_size=17))


def test_the_progress_bars_total_is_the_steps_the_run_takes(monkeypatch):
    from stable_baselines3.common import callbacks as sb3_callbacks

    from f3r_train.callbacks import RolloutProgressBar, steps_to_run

    assert [steps_to_run(0, total, 2048) for total in (1, 2048, 2049, 5000, 6144)] == [2048, 2048, 4096, 6144, 6144]
    assert steps_to_run(1600, 64, 256) == 0 and steps_to_run(512, 1000, 256) == 512  # a resumed run
    monkeypatch.setattr(sb3_callbacks, "tqdm", lambda total: SimpleNamespace(total=total))
    bar = RolloutProgressBar()
    bar.model = SimpleNamespace(num_timesteps=0, n_steps=128, n_envs=16)
    bar.locals = {"total_timesteps": 5000}
    bar._on_training_start()
    assert bar.pbar.total == 6144  # not 5,000: the bar ends at 6,144/6,144


@pytest.mark.slow
def test_a_real_runs_progress_bar_ends_full(tmp_path, monkeypatch):
    """--total-timesteps 200 with 128-step rollouts: 256 steps run, the one bar's total is 256 and it
    ends there (SB3's own bar, also drawn, would say 256/200)."""
    from stable_baselines3.common import callbacks as sb3_callbacks

    from f3r_train.cli import main

    bars = []

    class Bar:
        def __init__(self, total):
            self.total, self.n = total, 0
            bars.append(self)

        def update(self, n):
            self.n += n

        def refresh(self):
            pass

        def close(self):
            pass

    monkeypatch.setattr(sb3_callbacks, "tqdm", Bar)
    run = tmp_path / "run"
    assert main(["--run-dir", str(run), *TINY, "--progress-bar", "--n-steps", "64", "--batch-size", "64",
                 "--n-epochs", "1", "--net-arch", "8", "--total-timesteps", "200", "--eval-freq", "0",
                 "--checkpoint-freq", "0", "--vec-env", "dummy"]) == 0
    assert json.loads((run / "run_info.json").read_text())["num_timesteps"] == 256
    assert [(bar.total, bar.n) for bar in bars] == [(256, 256)]


@pytest.mark.slow
def test_the_usage_line_names_the_command_that_was_run(monkeypatch, capsys):
    import shutil

    from f3r_train.cli import main

    for command, prog in (([sys.executable, str(ROOT / "train.py")], "train.py"),
                          ([sys.executable, "-m", "f3r_train"], "python -m f3r_train"),
                          ([shutil.which("floating3r-train", path=str(Path(sys.executable).parent))], "floating3r-train")):
        if command[0] is None:
            continue  # not installed
        result = subprocess.run([*command, "--help"], cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD)
        assert result.returncode == 0 and result.stdout.startswith(f"usage: {prog} "), result.stdout[:200]
    for argv0, prog in (("/venv/bin/floating3r-train", "floating3r-train"), ("/somewhere/pytest", "train.py"),
                        (str(ROOT / "f3r_train" / "__main__.py"), "python -m f3r_train"), ("-c", "train.py")):
        monkeypatch.setattr(sys, "argv", [argv0])
        with pytest.raises(SystemExit):
            main(["--seed", "-1"])
        assert capsys.readouterr().err.startswith(f"{prog}: error: argument --seed"), prog


@pytest.mark.slow
def test_resume_accepts_options_equal_to_the_checkpoints_interface(checkpoint, tmp_path):
    from f3r_train.checkpoints import checkpoint_interface

    run = tmp_path / "resumed"
    _train(run, "--total-timesteps", "768", "--eval-freq", "0", "--checkpoint-freq", "0",
           "--resume", str(checkpoint), "--rate-max", "2.0", "--fine-scale", "0.02", "--action-mode", "camera_rate")
    info = json.loads((run / "run_info.json").read_text())
    assert (info["start_timesteps"], info["num_timesteps"], info["model"]) == (512, 768, "final_model.zip")
    interface = checkpoint_interface(run / "final_model.zip")
    assert interface["mode"] == "camera_rate" and interface["rate_max"] == 2.0 and interface["fine_scale"] == 0.02


@pytest.mark.parametrize("options, words", [
    (["--activation", "gelu"], ["invalid choice", "gelu"]),
    (["--vec-env", "threads"], ["invalid choice"]),
    (["--net-arch", "64,x"], ["--net-arch", "64,x"]),
    (["--net-arch", "64,0"], ["--net-arch", "from 1"]),
    (["--env-kwargs", "{precision_weight: 1}"], ["--env-kwargs", "JSON"]),
    (["--env-kwargs", "[1, 2]"], ["--env-kwargs", "dict"]),
    (["--env-kwargs", '{"precision_weight": -1}'], ["--env-kwargs", "precision_weight"]),
    (["--env-kwargs", '{"no_such_keyword": 1}'], ["--env-kwargs", "no_such_keyword"]),
    (["--seed", "-1"], ["--seed", "[0, 499999]"]),
    (["--seed", "499999"], ["seed rule"]),
    (["--n-envs", "1", "--n-steps", "1"], ["--n-steps", "at least 2"]),
    (["--n-envs", "2", "--n-steps", "8", "--batch-size", "512"], ["--batch-size 512", "a rollout", "= 16 steps"]),
    (["--action-mode", "camera_rate", "--normalize-obs"], ["camera_rate", "--no-normalize-obs"]),
    (["--action-mode", "camera_rate", "--no-normalize-obs", "--env-kwargs", '{"sensing": "camera"}'],
     ["training env of --action-mode camera_rate", "sensing must be None"]),
    (["--exp-name", "a/b"], ["--exp-name"]),
    (["--export", "policy.pkl"], ["--export", ".zip"]),
    (["--env-id", "Nope-v0"], ["--env-id", "Nope-v0"]),
    (["--no-such-option"], ["unrecognized arguments"]),
], ids=["activation", "vec-env", "net-arch", "net-arch-zero", "env-kwargs-json", "env-kwargs-list",
        "env-kwargs-range", "env-kwargs-unknown", "negative-seed", "seed-too-big", "one-step-rollout", "batch-over-rollout",
        "camera-rate-normalized", "camera-rate-sensed", "exp-name", "export-suffix", "env-id", "unknown-option"])
def test_invalid_options_are_refused_before_the_run_directory_exists(tmp_path, capsys, options, words):
    run = tmp_path / "run"
    refused_in_process(capsys, ["--run-dir", str(run), *TINY, "--total-timesteps", "256", *options], *words)
    assert not run.exists()


@pytest.mark.slow
def test_an_invalid_option_in_a_real_process_is_one_line_with_status_2(tmp_path):
    run = tmp_path / "run"
    _refused(_run(run, "--gamma", "nan"), "--gamma", "[0, 1]")
    _refused(_run(run, "--env-kwargs", '{"precision_weight": "big"}'), "--env-kwargs", "precision_weight")
    assert not run.exists()


def test_resolve_validates_values_and_the_seed_rule():
    with pytest.raises(UsageError, match="activation"):
        resolve(Config(activation="gelu"))  # Config bypasses argparse's choices
    with pytest.raises(UsageError, match="lr-schedule"):
        resolve(Config(lr_schedule="cosine"))
    with pytest.raises(UsageError, match=r"--gamma must be a finite number in \[0, 1\]"):
        resolve(Config(gamma=5.0))  # ... and its ranges
    with pytest.raises(UsageError, match="--total-timesteps must be an integer >= 1"):
        resolve(Config(total_timesteps=0))
    assert resolve(Config(seed=0, n_envs=4))["n_envs"] == 4
    for steps in (np.int64(2048), 2048.0, "2048"):  # whole numbers in any form, resolved to a Python int
        resolved = resolve(Config(total_timesteps=steps))["total_timesteps"]
        assert resolved == 2048 and type(resolved) is int


@pytest.mark.parametrize("contents", [["evaluations.npz"], ["checkpoints/ppo_256_steps.zip"]])
def test_a_fresh_run_refuses_a_non_empty_run_directory(tmp_path, capsys, contents):
    run = tmp_path / "run"
    for name in contents:
        (run / name).parent.mkdir(parents=True, exist_ok=True)
        (run / name).write_bytes(b"an earlier run's")
    before = {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()}
    refused_in_process(capsys, ["--run-dir", str(run), *TINY, "--total-timesteps", "256"], "not empty", "--resume")
    assert {p.relative_to(run): p.read_bytes() for p in run.rglob("*") if p.is_file()} == before


class _FakeModel:
    """What PointingEvalCallback uses of a PPO model, recording best-model saves."""

    def __init__(self, num_timesteps: int):
        self.num_timesteps, self.saved = num_timesteps, []
        self.logger = SimpleNamespace(record=lambda *a, **k: None, dump=lambda *a, **k: None)

    def get_vec_normalize_env(self):
        return None

    def save(self, path):
        self.saved.append(Path(path).name)
        Path(path).write_bytes(b"model")


def test_a_resume_into_the_same_directory_keeps_the_best_so_far(tmp_path):
    from f3r_train.callbacks import PointingEvalCallback

    # the earlier run's history: its best evaluation was 100 % at a median of 0.05 deg
    np.savez(tmp_path / "evaluations.npz", timesteps=np.array([100, 200]), success_rate=np.array([0.5, 1.0]),
             median_error_deg=np.array([0.9, 0.05]), mean_error_deg=np.array([0.9, 0.05]),
             mean_return=np.array([-200.0, -100.0]), errors_deg=np.array([[0.9], [0.05]]),
             returns=np.array([[-200.0], [-100.0]]))
    evaluation = PointingEvalCallback(tmp_path, "Floating3R-v0", eval_freq=100, seeds=[seeds.EVALUATION.start])
    evaluation.model = model = _FakeModel(200)
    evaluation._init_callback()
    assert evaluation.best_key == (1.0, -0.05)

    def summary(success_rate, median):
        return SimpleNamespace(success_rate=success_rate, median_final_error_deg=median, final_error_deg=[median],
                               mean_return=-100.0, returns=[-100.0])

    for steps, result, best in ((300, summary(1.0, 0.08), False), (400, summary(1.0, 0.03), True)):
        evaluation.evaluate = lambda result=result: result
        evaluation.num_timesteps = model.num_timesteps = steps
        evaluation._on_step()
        assert any(name.startswith(".best_model.zip.") for name in model.saved) == best, steps
    assert (tmp_path / "best_model.zip").read_bytes() == b"model"
    assert list(np.load(tmp_path / "evaluations.npz")["timesteps"]) == [100, 200, 300, 400]


def test_export_keeps_the_documented_entries_and_replaces_the_policy_as_one_set(tmp_path):
    from agents.ppo import vecnormalize_path
    from f3r_train.export import export_policy

    run = tmp_path / "run"
    run.mkdir()
    (run / "final_model.zip").write_bytes(b"new model")
    vecnormalize_path(run / "final_model.zip").write_bytes(b"new statistics")
    export = tmp_path / "policies" / "ppo_floating3r.zip"
    export.parent.mkdir()
    export.write_bytes(b"old model")
    vecnormalize_path(export).write_bytes(b"old statistics")
    export.with_suffix(".json").write_text(json.dumps({"held_out": {"success_rate": 1.0}, "check": [1, 2],
                                                       "command": "old", "wall_time_s": 1.0}))
    kept = export_policy(run / "final_model.zip", {"command": "python train.py", "wall_time_s": 216.0}, export)
    assert kept == ["check", "held_out"]
    assert export.read_bytes() == b"new model"
    assert vecnormalize_path(export).read_bytes() == b"new statistics"
    assert json.loads(export.with_suffix(".json").read_text()) == {
        "held_out": {"success_rate": 1.0}, "check": [1, 2], "command": "python train.py", "wall_time_s": 216.0}
    assert sorted(p.name for p in export.parent.iterdir()) == [
        "ppo_floating3r.json", "ppo_floating3r.zip", "ppo_floating3r_vecnormalize.pkl"]
    # a model without statistics: the old statistics do not stay beside it
    vecnormalize_path(run / "final_model.zip").unlink()
    export_policy(run / "final_model.zip", {"command": "again"}, export)
    assert not vecnormalize_path(export).exists()


def _exported(export: Path) -> tuple[str | None, str, str]:
    """The generations a loader finds at an export: model (None: absent), statistics, JSON."""
    from agents.ppo import vecnormalize_path

    model = export.read_bytes().split()[1].decode() if export.exists() else None
    stats = vecnormalize_path(export).read_bytes().split()[1].decode()
    return model, stats, json.loads(export.with_suffix(".json").read_text())["command"]


def test_export_killed_half_way_leaves_the_previous_policy_or_the_new_one(tmp_path):
    """A kill (no clean-up) before each move of the export: the policy a loader finds is the
    previous one with its statistics and JSON, or the new one with its own, never a mixture."""
    from agents.ppo import vecnormalize_path
    from f3r_eval.files import restore_interrupted
    from f3r_train.export import export_policy

    run = tmp_path / "run"
    run.mkdir()
    (run / "final_model.zip").write_bytes(b"model new")
    vecnormalize_path(run / "final_model.zip").write_bytes(b"stats new")
    complete = {("old",) * 3, ("new",) * 3}
    outcomes = set()
    for k in range(1, 12):
        export = tmp_path / f"crash{k}" / "policy.zip"
        export.parent.mkdir()
        export.write_bytes(b"model old")
        vecnormalize_path(export).write_bytes(b"stats old")
        export.with_suffix(".json").write_text('{"command": "old"}')
        killed_at_move(k, lambda export=export: export_policy(run / "final_model.zip", {"command": "new"}, export))
        if export.exists():
            assert _exported(export) in complete, k
        restore_interrupted([vecnormalize_path(export), export.with_suffix(".json"), export])
        assert _exported(export) in complete, k
        outcomes.add(_exported(export))
        if _exported(export) == ("new",) * 3 and not list(export.parent.glob(".*.tmp")):
            break
    assert outcomes == complete


@pytest.mark.slow
def test_sigterm_saves_the_model(tmp_path):
    run = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run), *TINY, *MODEL,
                             "--total-timesteps", "10000000", "--eval-freq", "0", "--checkpoint-freq", "0"],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + HANG_GUARD
        while not (run / "first_actions.npy").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)  # until the training loop has taken its first step
        assert proc.poll() is None, proc.stderr.read()[-2000:]
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=HANG_GUARD)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, proc.stderr.read()[-2000:]
    assert (run / "interrupted_model.zip").exists() and (run / "interrupted_model_vecnormalize.pkl").exists()
    info = json.loads((run / "run_info.json").read_text())
    assert info["interrupted"] and info["num_timesteps"] > 0


@pytest.mark.slow
def test_a_second_signal_during_the_final_save_does_not_kill_it(tmp_path):
    """SIGTERM arriving while the final model is written (here: sent by the save itself) is ignored
    until the write is done: the model and its statistics land whole, no .tmp file is left."""
    run = tmp_path / "run"
    code = (
        "import os, signal, sys\n"
        "import f3r_train.run as run\n"
        "from f3r_train.cli import main\n"
        "original = run.save_model\n"
        "def save(model, path):\n"
        "    if path.name == 'final_model.zip':\n"
        "        os.kill(os.getpid(), signal.SIGTERM)\n"
        "    original(model, path)\n"
        "run.save_model = save\n"
        "sys.exit(main(sys.argv[1:]))\n")
    result = subprocess.run([sys.executable, "-c", code, "--run-dir", str(run), *TINY, *MODEL,
                             "--total-timesteps", "256", "--eval-freq", "0", "--checkpoint-freq", "0"],
                            cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stderr[-3000:]
    from agents.ppo import PPOAgent

    PPOAgent(run / "final_model.zip")  # loads: written whole
    assert not list(run.rglob("*.tmp*"))

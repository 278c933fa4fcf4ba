"""train.py, the project's one learning path (rl-zoo3's recipe files with a long run's care around
them). In subprocesses, marked slow: it trains what ``python -m rl_zoo3.train`` trains from the same
recipe and seed, bit for bit; a run's model folders load as a user loads them (agents.zoo.ZooAgent);
the same seed gives the same run; --resume carries the step count, statistics and learning-rate
schedule; --export writes a shipped policy's folder and record. In-process: the options' help and
ranges, the earlier options refused with their new home, the recipe's checks, invalid options and
a non-empty run directory refused before anything is written, the evaluation's best-so-far
surviving a resume. (tests/test_robust_training.py: signals, kills, damaged checkpoints.)"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

pytest.importorskip("rl_zoo3")

from _timing import HANG_GUARD  # noqa: E402  (tests/ is on sys.path)
from _train_cli import refused_in_process  # noqa: E402  (tests/ is on sys.path)

from f3r_eval import seeds  # noqa: E402
from f3r_train.config import (  # noqa: E402
    REMOVED_OPTIONS,
    SEED_RULE,
    Config,
    UsageError,
    option_name,
    recipe_file,
    resolve,
)

ROOT = Path(__file__).resolve().parent.parent
ENV_ID = "Floating3RCameraRate-v1"
SMALL = ["--hyperparams", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:2",
         "policy_kwargs:dict(net_arch=[32, 32])"]
TINY = ["--no-progress-bar", "--no-tensorboard"]


def _run(run_dir: Path, *args: str, timeout: float = HANG_GUARD) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONHASHSEED": "0"}
    return subprocess.run([sys.executable, str(ROOT / "train.py"), "--run-dir", str(run_dir), *TINY, *args],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=timeout)


def _train(run_dir: Path, *args: str) -> subprocess.CompletedProcess:
    result = _run(run_dir, *args)
    assert result.returncode == 0, result.stderr[-3000:]
    return result


def _policy(model_zip: Path) -> dict:
    import torch

    with zipfile.ZipFile(model_zip) as archive:
        return torch.load(io.BytesIO(archive.read("policy.pth")), weights_only=True)


def _progress(run_dir: Path, name: str = "progress.csv") -> list[dict[str, str]]:
    with open(run_dir / name) as f:
        return [row for row in csv.DictReader(f) if row.get("train/loss")]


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
    assert not any(flag in out.split() for flag in REMOVED_OPTIONS)  # hidden, only refused


@pytest.mark.parametrize("flag", sorted(REMOVED_OPTIONS))
def test_the_earlier_options_are_refused_naming_where_their_value_lives(tmp_path, capsys, flag):
    run = tmp_path / "run"
    err = refused_in_process(capsys, ["--run-dir", str(run), flag, "1"], f"{flag} is gone")
    moved = REMOVED_OPTIONS[flag]
    if moved is None:
        assert "--run-dir" in err
    elif moved.startswith("--"):
        assert moved in err
    elif moved == "the env id":
        assert "Floating3RJointRate-v1" in err
    else:
        assert f"--hyperparams {moved.split()[0]}:" in err and "--conf-file" in err
    assert not run.exists()


def test_the_recipe_is_the_shipped_yaml_entry_with_the_overrides():
    recipe = resolve(Config(env_id="Floating3RJointRate-v1", hyperparams={"n_steps": 128}, run_dir=None))
    assert recipe.file == recipe_file("ppo") == ROOT / "hyperparams" / "ppo.yml"
    import yaml

    entry = yaml.safe_load((ROOT / "hyperparams" / "ppo.yml").read_text())["Floating3RJointRate-v1"]
    assert recipe.entry == {**entry, "n_steps": 128}
    assert recipe.n_timesteps == int(float(entry["n_timesteps"])) and recipe.n_envs == entry["n_envs"]
    assert resolve(Config(n_timesteps=777)).entry["n_timesteps"] == 777
    assert recipe_file("sac") == ROOT / "hyperparams" / "sac.yml"


@pytest.mark.parametrize("config, words", [
    (Config(env_id="Floating3RWarp-v9"), ["--env Floating3RWarp-v9", "not a registered env id"]),
    (Config(env_id="Pendulum-v1"), ["--env Pendulum-v1", "no entry in", "Floating3RCameraRate-v1"]),
    (Config(algo="dqn"), ["--algo must be one of", "ppo"]),
    (Config(conf_file="/no/such/recipe.yml"), ["--conf-file /no/such/recipe.yml", "no such file"]),
    (Config(hyperparams={"batch_size": 4096}), ["batch_size 4096 is larger than a rollout", "n_steps 256"]),
    (Config(seed=seeds.TRAINING.stop - 7), ["seed rule", "8 envs"]),
    (Config(export="/proc/version"), ["--export /proc/version", "not a folder"]),
], ids=["unknown-id", "no-entry", "algo", "conf-file", "batch", "seed-rule", "export"])
def test_resolve_refuses_what_cannot_run_naming_it(config, words):
    with pytest.raises(UsageError) as refused:
        resolve(config)
    for word in words:
        assert word in str(refused.value), (word, str(refused.value))


def test_the_seed_rule_and_the_evaluation_seeds_come_from_f3r_eval_seeds():
    from f3r_train.callbacks import evaluation_seeds

    assert f"{seeds.TRAINING.stop:_}" in SEED_RULE and f"{seeds.EVALUATION.start:_}" in SEED_RULE
    assert evaluation_seeds(3) == [seeds.EVALUATION.start + i for i in range(3)]
    assert resolve(Config(seed=seeds.TRAINING.stop - 8))  # the last training seeds, 8 envs: allowed
    with pytest.raises(UsageError, match="seed rule"):
        resolve(Config(seed=seeds.TRAINING.stop - 4, hyperparams={"n_envs": 8}))


def test_a_malformed_hyperparams_item_is_one_line(tmp_path, capsys):
    refused_in_process(capsys, ["--run-dir", str(tmp_path / "r"), "--hyperparams", "n_steps=5"],
                       "--hyperparams items are key:value", "n_steps=5")
    refused_in_process(capsys, ["--run-dir", str(tmp_path / "r"), "--hyperparams", "n_steps:[1,"],
                       "its value is not YAML")


# Guards: train.py runs the zoo's path, not a copy of it: the same recipe and seed give the same
# trained policy as python -m rl_zoo3.train, bit for bit.
@pytest.mark.slow
def test_train_py_trains_what_rl_zoo3_trains_from_the_same_recipe_and_seed(tmp_path):
    zoo = subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", ENV_ID, "--gym-packages",
                          "f3r_env", "--conf-file", str(ROOT / "hyperparams" / "ppo.yml"), "--num-threads", "1",
                          "-n", "1024", "--seed", "3", "-f", str(tmp_path / "zoo"), "--eval-freq", "-1",
                          "--hyperparams", "n_envs:2", "n_steps:256", "--log-interval", "-1"],
                         cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD)
    assert zoo.returncode == 0, zoo.stderr[-3000:]
    _train(tmp_path / "ours", "--n-timesteps", "1024", "--seed", "3", "--eval-freq", "0", "--checkpoint-freq", "0",
           "--hyperparams", "n_envs:2", "n_steps:256")
    theirs = _policy(tmp_path / "zoo" / "ppo" / f"{ENV_ID}_1" / f"{ENV_ID}.zip")
    ours = _policy(tmp_path / "ours" / "final" / f"{ENV_ID}.zip")
    assert theirs.keys() == ours.keys()
    assert all(np.array_equal(theirs[k].numpy(), ours[k].numpy()) for k in theirs)
    import pickle

    with open(tmp_path / "zoo" / "ppo" / f"{ENV_ID}_1" / ENV_ID / "vecnormalize.pkl", "rb") as f:
        zoo_stats = pickle.load(f)
    with open(tmp_path / "ours" / "final" / ENV_ID / "vecnormalize.pkl", "rb") as f:
        our_stats = pickle.load(f)
    assert np.array_equal(zoo_stats.obs_rms.mean, our_stats.obs_rms.mean)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """One tiny run with every kind of file: checkpoints, evaluations (best, latest), TensorBoard."""
    run = tmp_path_factory.mktemp("train") / "run"
    _train(run, *SMALL, "--tensorboard", "--n-timesteps", "512", "--eval-freq", "256", "--n-eval-episodes", "2",
           "--checkpoint-freq", "256")
    return run


@pytest.mark.slow
def test_a_tiny_runs_model_folders_load_and_act_as_a_user_loads_them(tiny_run):
    from agents.evaluation import make_env, run_lockstep
    from agents.zoo import ZooAgent

    run = tiny_run
    info = json.loads((run / "run_info.json").read_text())
    assert info["num_timesteps"] == 512 and info["model"] == f"final/{ENV_ID}.zip" and not info["interrupted"]
    assert info["env_id"] == ENV_ID and info["algo"] == "ppo" and info["recipe"].endswith("ppo.yml")
    assert {"rl_zoo3", "stable_baselines3", "torch"} <= set(info["versions"])
    folders = [run / "final", run / "best", run / "latest", run / "checkpoints" / "256_steps",
               run / "checkpoints" / "512_steps"]
    for folder in folders:
        agent = ZooAgent(folder / f"{ENV_ID}.zip")
        assert agent.env_id == ENV_ID and agent.normalizer is not None and agent.camera_rate_env
        env = make_env("Floating3R-v1")
        episode = run_lockstep(agent, [env], [seeds.EVALUATION.start], max_steps=20, torques=True)[0]
        assert episode.steps == 20 and episode.torque.shape == (20, 3) and np.isfinite(episode.torque).all()
        assert np.abs(episode.torque).max() > 0  # the policy acted through its camera-rate layer
        env.close()
    evaluations = np.load(run / "evaluations.npz")
    assert list(evaluations["timesteps"]) == [256, 512] and evaluations["errors_deg"].shape == (2, 2)
    assert (run / "tb").is_dir() and any((run / "tb").iterdir())
    assert len(_progress(run)) == 4  # one row per update: 512 steps in 128-step rollouts
    assert np.load(run / "first_actions.npy").shape == (2, 2)  # 2 envs x the 2 camera-rate values
    import yaml

    args = yaml.unsafe_load((run / "final" / ENV_ID / "args.yml").read_text())
    assert args["env"] == ENV_ID and args["algo"] == "ppo" and args["seed"] == 1


@pytest.mark.slow
def test_same_seed_same_first_actions_and_losses(tiny_run, tmp_path):
    _train(tmp_path / "again", *SMALL, "--tensorboard", "--n-timesteps", "512", "--eval-freq", "256",
           "--n-eval-episodes", "2", "--checkpoint-freq", "256")
    assert np.array_equal(np.load(tiny_run / "first_actions.npy"), np.load(tmp_path / "again" / "first_actions.npy"))
    keys = ("train/loss", "train/value_loss", "train/approx_kl")
    assert [[r[k] for k in keys] for r in _progress(tiny_run)] == [[r[k] for k in keys] for r in _progress(tmp_path / "again")]


@pytest.mark.slow
def test_resume_carries_the_step_count_statistics_and_learning_rate_schedule(tiny_run, tmp_path):
    import shutil

    run = tmp_path / "run"
    shutil.copytree(tiny_run, run)
    start = run / "checkpoints" / "512_steps" / f"{ENV_ID}.zip"
    _train(run, *SMALL, "--n-timesteps", "1024", "--eval-freq", "256", "--n-eval-episodes", "2",
           "--checkpoint-freq", "0", "--resume", str(start))
    info = json.loads((run / "run_info.json").read_text())
    assert info["start_timesteps"] == 512 and info["num_timesteps"] == 1024
    assert info["resumed_from"] == str(start) and len(info["earlier_runs"]) == 1
    rows = _progress(run)
    with open(run / "progress.csv") as f:
        logged = [int(r["time/total_timesteps"]) for r in csv.DictReader(f) if r.get("time/total_timesteps")]
    assert logged and min(logged) > 512 and max(logged) == 1024
    # lin_3e-4 goes on from where it was: the update after the rollout that reached s steps uses
    # 3e-4 (1 - s / 1024), not a schedule restarted at 3e-4
    rates = sorted(float(r["train/learning_rate"]) for r in rows)
    assert np.allclose(rates, sorted(3e-4 * (1 - s / 1024) for s in (640, 768, 896, 1024)), atol=1e-12), rates
    assert _progress(run, "progress-1.csv")  # the earlier log is kept
    assert list(np.load(run / "evaluations.npz")["timesteps"]) == [256, 512, 768, 1024]


@pytest.mark.parametrize("extra, words", [
    (["--env", "Floating3RJointRate-v1"], ["a ppo run of Floating3RCameraRate-v1", "--env Floating3RCameraRate-v1"]),
    (["--hyperparams", "n_envs:2", "n_steps:32"], ["trained with another recipe", "n_steps 64 there, 32 here"]),
    (["--n-timesteps", "512"], ["has 512 steps already"]),
], ids=["env", "recipe", "steps"])
@pytest.mark.slow
def test_resume_refuses_what_contradicts_the_checkpoint(tiny_run, tmp_path, capsys, extra, words):
    start = tiny_run / "checkpoints" / "512_steps" / f"{ENV_ID}.zip"
    argv = ["--run-dir", str(tmp_path / "r"), *SMALL, "--n-timesteps", "2048", "--resume", str(start)]
    refused_in_process(capsys, argv + extra, f"--resume {start}", *words)
    assert not (tmp_path / "r").exists()


@pytest.mark.slow
def test_export_writes_the_shipped_policy_folder_and_its_record(tmp_path):
    from agents.zoo import ZooAgent

    target = tmp_path / "policies" / "my_policy"
    _train(tmp_path / "run", *SMALL, "--n-timesteps", "128", "--eval-freq", "0", "--checkpoint-freq", "0",
           "--export", str(target))
    assert ZooAgent(target / f"{ENV_ID}.zip").env_id == ENV_ID
    record = json.loads(target.with_suffix(".json").read_text())
    assert record["num_timesteps"] == 128 and record["env_id"] == ENV_ID and "machine" in record
    assert sorted(p.name for p in target.iterdir()) == [ENV_ID, f"{ENV_ID}.zip"]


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
    bar.model = SimpleNamespace(num_timesteps=0, n_envs=1)  # an off-policy algorithm: a step at a time
    bar._on_training_start()
    assert bar.pbar.total == 5000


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


@pytest.mark.parametrize("contents", ["a file", "a folder"])
def test_a_fresh_run_refuses_a_non_empty_run_directory(tmp_path, capsys, contents):
    run = tmp_path / "run"
    run.mkdir()
    (run / "old").mkdir() if contents == "a folder" else (run / "progress.csv").write_text("old")
    refused_in_process(capsys, ["--run-dir", str(run), "--n-timesteps", "64"], "is not empty", "--resume")
    assert sorted(p.name for p in run.iterdir()) == ["old" if contents == "a folder" else "progress.csv"]


def test_a_run_the_evaluation_cannot_load_is_refused_unless_it_is_off(tmp_path, capsys):
    refused_in_process(capsys, ["--run-dir", str(tmp_path / "r"), "--env", "Floating3RCameraCameraRate-v1",
                                "--conf-file", str(_conf(tmp_path, "Floating3RCameraCameraRate-v1"))],
                       "--eval-freq", "ZooAgent", "--eval-freq 0")
    assert not (tmp_path / "r").exists()


def _conf(tmp_path: Path, env_id: str) -> Path:
    path = tmp_path / "recipe.yml"
    path.write_text(f"{env_id}:\n  n_timesteps: 64\n  n_envs: 2\n  n_steps: 32\n")
    return path


class _FakeModel:
    """What PointingEvalCallback uses of a model."""

    def __init__(self, num_timesteps: int):
        self.num_timesteps = num_timesteps
        self.logger = SimpleNamespace(record=lambda *a, **k: None, dump=lambda *a, **k: None)


def test_a_resume_into_the_same_directory_keeps_the_best_so_far(tmp_path):
    from f3r_train.callbacks import PointingEvalCallback

    # the earlier run's history: its best evaluation was 100 % at a median of 0.05 deg
    np.savez(tmp_path / "evaluations.npz", timesteps=np.array([100, 200]), success_rate=np.array([0.5, 1.0]),
             median_error_deg=np.array([0.9, 0.05]), mean_error_deg=np.array([0.9, 0.05]),
             errors_deg=np.array([[0.9], [0.05]]))
    saved = []
    evaluation = PointingEvalCallback(tmp_path, ENV_ID, eval_freq=100, seeds=[seeds.EVALUATION.start],
                                      save=lambda model, folder: saved.append(folder.name))
    evaluation.model = model = _FakeModel(200)
    evaluation._init_callback()
    assert evaluation.best_key == (1.0, -0.05)

    def summary(success_rate, median):
        return SimpleNamespace(success_rate=success_rate, median_final_error_deg=median, final_error_deg=[median])

    for steps, result, best in ((300, summary(1.0, 0.08), False), (400, summary(1.0, 0.03), True)):
        evaluation.evaluate = lambda result=result: (result, None)
        evaluation.num_timesteps = model.num_timesteps = steps
        saved.clear()
        evaluation._on_step()
        assert ("best" in saved) == best, steps
    assert list(np.load(tmp_path / "evaluations.npz")["timesteps"]) == [100, 200, 300, 400]
    evaluation._on_training_end()


@pytest.mark.slow
def test_the_learnability_evaluation_reads_a_train_py_model_folder(tiny_run):
    import importlib.util

    spec = importlib.util.spec_from_file_location("learnability", ROOT / "scripts" / "learnability.py")
    learnability = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(learnability)
    result = learnability.evaluate(str(tiny_run / "final"), episodes=2)
    assert result["run"] == str(tiny_run / "final") and 0.0 <= result["success"] <= 1.0
    assert result["seeds"] == f"evaluation {seeds.EVALUATION.start}..{seeds.EVALUATION.start + 1}"

"""One training run: :func:`train` turns a :class:`f3r_train.config.Config` into a run directory.

The run is rl-baselines3-zoo's: its :class:`rl_zoo3.exp_manager.ExperimentManager` reads the
recipe entry (:class:`f3r_train.config.Recipe`) and builds from it what ``python -m rl_zoo3.train``
builds (the env id's vector env with the entry's ``env_wrapper``, ``normalize``, ``frame_stack``,
``callback``; schedules such as ``lin_3e-4``; the algorithm and its policy), seeded as the zoo
seeds (env ``i`` resets from seed + i). This module adds what a long run needs around it:

- everything the user can get wrong is checked before the run directory is created, and the
  directory is claimed (:mod:`f3r_train.rundir`) for the run's lifetime;
- every model is kept as a run folder in the zoo's layout, written as one set
  (:mod:`f3r_train.checkpoints`): ``final/``, periodic ``checkpoints/<steps>_steps/``, the best
  evaluation's ``best/``, on Ctrl-C or SIGTERM ``interrupted/``; each loads with
  :class:`agents.zoo.ZooAgent` and rl-zoo3's own tools;
- ``--resume`` continues a checkpoint with its step count, normalization statistics and optimizer
  state (the zoo's ``--trained-agent`` loading), the learning-rate schedule where it left off;
- the periodic evaluation (:class:`f3r_train.callbacks.PointingEvalCallback`), the progress bar,
  TensorBoard (``tb/``), SB3's ``progress.csv`` and ``run_info.json`` (command, versions, machine,
  times). A run resumed into its own directory keeps the earlier ``progress.csv`` as
  ``progress-<k>.csv`` and the earlier ``run_info.json`` under ``earlier_runs``.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import io
import json
import pickle
import platform
import shlex
import shutil
import signal
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium
import mujoco
import numpy as np

from agents.zoo import ACTS_FOR
from f3r_eval.files import atomic_write_text, replacing_folder, restore_folder
from f3r_eval.machine import machine_info
from f3r_train.checkpoints import check_resume, read_set, save_set
from f3r_train.config import Config, Recipe, UsageError, resolve
from f3r_train.rundir import RunDirClaim, is_empty

__all__ = ["train", "run_directory", "MODEL_SETS"]

MODEL_SETS = ("final", "best", "latest", "interrupted", "checkpoints")
"""The run folders a run directory holds (``checkpoints`` holds one per checkpoint)."""


def run_directory(config: Config, stamp: str | None = None) -> Path:
    """``--run-dir``, or ``runs_dir/<env>__<algo>__<seed>__<time>``."""
    if config.run_dir:
        return Path(config.run_dir)
    stamp = stamp or _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path(config.runs_dir) / f"{config.env_id}__{config.algo}__{config.seed}__{stamp}"


def _versions() -> dict[str, str]:
    import rl_zoo3
    import stable_baselines3
    import torch

    return {"python": platform.python_version(), "mujoco": mujoco.__version__, "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__, "rl_zoo3": rl_zoo3.__version__,
            "torch": torch.__version__, "numpy": np.__version__}


def _logger(run_dir: Path, formats: list[str]):
    """SB3 Logger with CSV (+stdout) in the run directory and TensorBoard in run_dir/tb."""
    from stable_baselines3.common.logger import Logger, make_output_format

    outputs = [make_output_format(f, str(run_dir)) for f in formats if f != "tensorboard"]
    if "tensorboard" in formats:
        outputs.append(make_output_format("tensorboard", str(run_dir / "tb")))
    return Logger(folder=str(run_dir), output_formats=outputs)


def _command() -> str:
    """The command line that started this process, as a shell would take it back."""
    if not sys.argv or not sys.argv[0] or sys.argv[0] == "-c":
        return "train()"
    program = Path(sys.argv[0]).name
    if program.endswith(".py") or program == "__main__.py":
        program = "python " + ("-m f3r_train" if program == "__main__.py" else program)
    return " ".join([program, shlex.join(sys.argv[1:])]).strip()


def _with_earlier(path: Path, record: dict[str, Any]) -> dict[str, Any]:
    """``record`` carrying the record an earlier run left at ``path`` (a resume into its directory)."""
    try:
        earlier = json.loads(path.read_text()) if path.exists() else None
    except (OSError, ValueError):
        earlier = None
    if not isinstance(earlier, dict):
        return record
    runs = earlier.pop("earlier_runs", [])
    return {**record, "earlier_runs": [*runs, earlier]}


def _keep_earlier_progress(run_dir: Path) -> None:
    """An earlier run's ``progress.csv`` (SB3's logger truncates it) kept as ``progress-<k>.csv``."""
    progress = run_dir / "progress.csv"
    if progress.exists():
        k = 1
        while (run_dir / f"progress-{k}.csv").exists():
            k += 1
        progress.rename(run_dir / f"progress-{k}.csv")


def _restore_interrupted_saves(run_dir: Path) -> None:
    """Model sets a killed save left half-replaced in the run directory, put back (f3r_eval.files)."""
    for name in MODEL_SETS[:-1]:
        restore_folder(run_dir / name)
    checkpoints = run_dir / "checkpoints"
    for folder in {*checkpoints.glob("*.previous"), *checkpoints.glob(".*.tmp")}:
        name = folder.name[: -len(".previous")] if folder.name.endswith(".previous") else folder.name[1:].split(".")[0]
        restore_folder(checkpoints / name)


def train(config: Config) -> Path:
    """Run one training; returns the run directory. ``UsageError`` (before anything is written)
    for an invalid option, recipe, path or checkpoint; exits with SystemExit(130) after saving
    ``interrupted/`` on Ctrl-C or SIGTERM."""
    recipe = resolve(config)
    started = time.time()
    run_dir = run_directory(config)
    resumed = None
    if config.resume:
        resumed = read_set(config.resume)
        check_resume(resumed, config.env_id, config.algo, recipe.entry)
    elif run_dir.is_dir() and not is_empty(run_dir):
        raise UsageError(f"run directory {run_dir} is not empty (an earlier run's files would mix with this "
                         "one's): give a new --run-dir, or --resume <checkpoint .zip> to continue a run in it")
    if config.eval_freq and config.env_id not in ACTS_FOR:
        raise UsageError(f"--eval-freq {config.eval_freq}: the evaluation loads the run as agents.zoo.ZooAgent, "
                         f"which acts for runs of {', '.join(ACTS_FOR)}; give --eval-freq 0 for {config.env_id}")
    with RunDirClaim(run_dir):
        if not config.resume and not is_empty(run_dir):  # filled by a run that claimed it meanwhile
            raise UsageError(f"run directory {run_dir} is not empty: another run wrote to it")
        _restore_interrupted_saves(run_dir)
        return _train_in(config, recipe, resumed, run_dir, started)


def _experiment(config: Config, recipe: Recipe, resumed: dict[str, Any] | None, run_dir: Path):
    """rl-zoo3's ExperimentManager for this run, writing into ``run_dir`` (not its own logs/ tree)."""
    from rl_zoo3.exp_manager import ExperimentManager

    args = argparse.Namespace(algo=config.algo, env=config.env_id, seed=config.seed, conf_file=str(recipe.file),
                              hyperparams=config.hyperparams, n_timesteps=recipe.n_timesteps)
    experiment = ExperimentManager(
        args, config.algo, config.env_id, log_folder=str(run_dir), n_timesteps=recipe.n_timesteps,
        eval_freq=-1, save_freq=-1, hyperparams=recipe.entry, trained_agent=str(resumed["model"]) if resumed else "",
        seed=config.seed, verbose=config.verbose, vec_env_type=config.vec_env, device="cpu",
        config=str(recipe.file), tensorboard_log="")
    experiment.save_path = str(run_dir)  # Monitor's CSV files go to the run directory
    experiment.params_path = str(run_dir / config.env_id)
    if resumed is not None:  # a resume into its own directory appends to the episodes' CSV files
        experiment.monitor_kwargs = {"override_existing": False}
    return experiment


def _build(experiment, config: Config):
    """The zoo's steps of ``ExperimentManager.setup_experiment`` without its files (the run folders
    are written as sets here): the processed hyperparameters, the vector env, the model."""
    from rl_zoo3.utils import ALGOS

    unprocessed, _ = experiment.read_hyperparameters()
    hyperparams, experiment.env_wrapper, experiment.callbacks, experiment.vec_env_wrapper = \
        experiment._preprocess_hyperparams(unprocessed)
    env = experiment.create_envs(experiment.n_envs, no_log=False)
    hyperparams = experiment._preprocess_action_noise(hyperparams, {}, env)
    if experiment.continue_training:
        return experiment._load_pretrained_agent(hyperparams, env)
    return ALGOS[config.algo](env=env, seed=config.seed, verbose=config.verbose, device="cpu", **hyperparams)


def _train_in(config: Config, recipe: Recipe, resumed: dict[str, Any] | None, run_dir: Path, started: float) -> Path:
    import torch
    from stable_baselines3.common.utils import set_random_seed

    from f3r_train.callbacks import (  # SB3 and torch come in with them, after every check
        CheckpointCallback,
        FirstActionsCallback,
        PointingEvalCallback,
        RolloutProgressBar,
        evaluation_seeds,
    )

    torch.set_num_threads(config.torch_threads)
    set_random_seed(config.seed)  # random, numpy, torch
    torch.use_deterministic_algorithms(True, warn_only=True)
    experiment = _experiment(config, recipe, resumed, run_dir)
    chatter = io.StringIO()  # the zoo prints its hyperparameters; shown with --verbose
    try:
        with contextlib.redirect_stdout(sys.stdout if config.verbose else chatter):
            model = _build(experiment, config)
    except (ValueError, KeyError, AssertionError, pickle.UnpicklingError, EOFError, AttributeError) as error:
        # what SB3 and pickle raise for a checkpoint that does not fit the env or cannot be read
        if resumed is None:
            raise
        raise UsageError(f"--resume {resumed['model']}: cannot be loaded for {config.env_id} "
                         f"({type(error).__name__}: {' '.join(str(error).split())})") from None
    normalize = bool(experiment.normalize)
    args = {"env": config.env_id, "algo": config.algo, "seed": config.seed, "conf_file": str(recipe.file),
            "hyperparams": config.hyperparams, "n_timesteps": recipe.n_timesteps}

    def save(model_, folder: Path) -> Path:
        return save_set(model_, folder, config.env_id, recipe.entry, args, normalize)

    _keep_earlier_progress(run_dir)
    formats = ["csv"] + (["tensorboard"] if config.tensorboard else []) + (["stdout"] if config.verbose else [])
    model.set_logger(_logger(run_dir, formats))
    callbacks = [*experiment.callbacks, CheckpointCallback(run_dir, config.checkpoint_freq, save),
                 FirstActionsCallback(run_dir, resumed=resumed is not None)]
    if config.eval_freq:
        callbacks.append(PointingEvalCallback(run_dir, config.env_id, config.eval_freq,
                                              evaluation_seeds(config.n_eval_episodes), save))
    if config.progress_bar:
        callbacks.append(RolloutProgressBar())  # last, as SB3 places its own
    start_steps = model.num_timesteps
    remaining = max(recipe.n_timesteps - start_steps, 0)

    def on_signal(signum, frame):
        raise KeyboardInterrupt

    # SIGINT too: a process started in the background by a shell inherits SIGINT ignored.
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}
    interrupted = False
    learn_start = time.time()
    try:
        model.learn(total_timesteps=remaining, callback=callbacks, reset_num_timesteps=False)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        for sig in previous:  # a second signal must not kill the final save half-way
            signal.signal(sig, signal.SIG_IGN)
    try:
        learn_seconds = time.time() - learn_start
        model.logger.dump(model.num_timesteps)  # the last update's losses (SB3 dumps at the next rollout)
        model.logger.close()
        name = "interrupted" if interrupted else "final"
        saved = save(model, run_dir / name)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    steps_done = model.num_timesteps - start_steps
    info = {
        "command": _command(), "env_id": config.env_id, "algo": config.algo, "seed": config.seed,
        "recipe": str(recipe.file), "hyperparams": config.hyperparams,
        "resumed_from": str(resumed["model"]) if resumed else None,
        "start_timesteps": start_steps, "num_timesteps": model.num_timesteps, "interrupted": interrupted,
        "wall_time_s": round(time.time() - started, 1), "learn_time_s": round(learn_seconds, 1),
        "steps_per_s": round(steps_done / learn_seconds, 1) if learn_seconds > 0 else None,
        "date": _dt.datetime.now().isoformat(timespec="seconds"), "versions": _versions(), "machine": machine_info(),
        "torch_threads": config.torch_threads, "model": str(saved.relative_to(run_dir)),
    }
    evals = run_dir / "evaluations.npz"
    if evals.exists():
        with np.load(evals) as data:
            info["last_eval"] = {"timesteps": int(data["timesteps"][-1]),
                                 "success_rate": float(data["success_rate"][-1]),
                                 "median_error_deg": float(data["median_error_deg"][-1])}
    atomic_write_text(run_dir / "run_info.json",
                      json.dumps(_with_earlier(run_dir / "run_info.json", info), indent=2) + "\n")
    if config.export and not interrupted:
        export(run_dir / "final", Path(config.export), info)
        print(f"exported to {config.export} (record: {Path(config.export).with_suffix('.json')})")
    print(f"{'interrupted' if interrupted else 'finished'}: {model.num_timesteps} steps, "
          f"{info['steps_per_s']} steps/s, {info['wall_time_s']} s; model {saved}")
    if interrupted:
        raise SystemExit(130)
    return run_dir


def export(final: Path, folder: Path, info: dict[str, Any]) -> None:
    """The run folder ``final`` copied to ``folder`` (a shipped policy's folder) as one set, and
    its record ``<folder>.json`` (the run's ``run_info``) written beside it."""
    with replacing_folder(folder) as tmp:
        shutil.copytree(final, tmp, dirs_exist_ok=True)
    atomic_write_text(folder.with_suffix(".json"), json.dumps(info, indent=2) + "\n")

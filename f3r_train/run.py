"""One training run: :func:`train` turns a :class:`f3r_train.config.Config` into a run directory.

Everything the user can get wrong (options, paths, the checkpoint to resume, the env keywords) is
checked before the run directory is created; the directory is then claimed
(:mod:`f3r_train.rundir`) for the run's lifetime, and every file the run writes goes through
:mod:`f3r_eval.files` (the SB3 logger's ``progress.csv`` and TensorBoard's event files, which are
appended to as the run goes, excepted). A run resumed into its own directory keeps what the
earlier run wrote there: its ``progress.csv`` as ``progress-<k>.csv``, its ``run_info.json`` and
``config.json`` under ``earlier_runs``, its evaluation history and its best model.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
import json
import platform
import shlex
import signal
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.ppo import TORQUE_MODE, camera_rate_mode, make_training_env, rate_mode, training_env_id
from f3r_eval.files import atomic_write_text
from f3r_eval.machine import machine_info
from f3r_train.checkpoints import (
    check_resume_length,
    check_resume_options,
    check_spaces,
    inspect_checkpoint,
    load_statistics,
    restore_model,
    save_model,
)
from f3r_train.config import Config, UsageError, resolve
from f3r_train.export import export_policy
from f3r_train.rundir import RunDirClaim, is_empty

__all__ = ["train", "run_directory"]


def run_directory(config: Config, stamp: str | None = None) -> Path:
    """``--run-dir``, or ``runs_dir/<env>__<exp>__<seed>__<time>``."""
    if config.run_dir:
        return Path(config.run_dir)
    stamp = stamp or _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    return Path(config.runs_dir) / f"{config.env_id}__{config.exp_name}__{config.seed}__{stamp}"


def _interface(params: dict[str, Any]) -> dict[str, Any]:
    """The policy interface a fresh run trains through (agents.ppo's ``f3r_interface``)."""
    if params["action_mode"] == "camera_rate":
        return camera_rate_mode(rate_max=params["rate_max"], fine_scale=params["fine_scale"])
    if params["action_mode"] == "rate":
        return rate_mode(rate_max=[params["rate_max"]] * 3, fine_scale=params["fine_scale"])
    return TORQUE_MODE


def _probe_env(env_id: str, env_kwargs: dict[str, Any], interface: dict[str, Any]):
    """One training env through the interface (its spaces are what the policy sees and does)."""
    try:
        return make_training_env(interface, env_id, **env_kwargs)
    except ValueError as error:
        raise UsageError(f"the training env of --action-mode {interface.get('mode', 'torque')}: {error}") from None


def _loaded_params(model, interface: dict[str, Any]) -> dict[str, Any]:
    """The values a loaded model actually trains with (they replace the file's in config.json)."""
    kwargs = model.policy_kwargs or {}
    arch = kwargs.get("net_arch")
    if isinstance(arch, dict):
        arch = arch.get("pi")
    activation = kwargs.get("activation_fn")
    actual = {"n_steps": model.n_steps, "batch_size": model.batch_size, "n_epochs": model.n_epochs,
              "gamma": model.gamma, "gae_lambda": model.gae_lambda, "clip_range": float(model.clip_range(1.0)),
              "ent_coef": model.ent_coef, "vf_coef": model.vf_coef, "max_grad_norm": model.max_grad_norm,
              "net_arch": list(arch) if arch is not None else None,
              "activation": getattr(activation, "__name__", str(activation)).lower() if activation else None,
              "log_std_init": kwargs.get("log_std_init"), "ortho_init": kwargs.get("ortho_init"),
              "action_mode": interface.get("mode", "torque")}
    if interface.get("mode") == "rate":
        actual["rate_max"] = interface["rate_max"][0] if len(set(interface["rate_max"])) == 1 else interface["rate_max"]
    if interface.get("mode") in ("rate", "camera_rate"):
        actual["fine_scale"] = interface.get("fine_scale")
    if interface.get("mode") == "camera_rate":
        actual["rate_max"] = interface["rate_max"]
    norm = model.get_vec_normalize_env()
    actual["normalize_obs"] = bool(norm is not None and norm.norm_obs)
    actual["normalize_reward"] = bool(norm is not None and norm.norm_reward)
    if norm is not None:
        actual["clip_obs"] = norm.clip_obs
    return actual


def _versions() -> dict[str, str]:
    import gymnasium
    import mujoco
    import stable_baselines3
    import torch

    return {"python": platform.python_version(), "mujoco": mujoco.__version__, "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__, "numpy": np.__version__}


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
    if not path.exists():
        return record
    try:
        earlier = json.loads(path.read_text())
    except (OSError, ValueError):
        return record
    if not isinstance(earlier, dict):
        return record
    runs = earlier.pop("earlier_runs", [])
    return {**record, "earlier_runs": [*runs, earlier]}


def _write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(data, indent=2) + "\n")


def _keep_earlier_progress(run_dir: Path) -> None:
    """An earlier run's ``progress.csv`` (SB3's logger truncates it) kept as ``progress-<k>.csv``."""
    progress = run_dir / "progress.csv"
    if progress.exists():
        k = 1
        while (run_dir / f"progress-{k}.csv").exists():
            k += 1
        progress.rename(run_dir / f"progress-{k}.csv")


def _restore_interrupted_saves(run_dir: Path) -> None:
    """Sets a killed save left half-moved in the run directory, put back (f3r_env.files)."""
    for aside in [*run_dir.glob("*.zip.previous"), *run_dir.glob("checkpoints/*.zip.previous")]:
        restore_model(aside.with_name(aside.name[: -len(".previous")]))


def train(config: Config) -> Path:
    """Run one training; returns the run directory. ``UsageError`` (before anything is written)
    for an invalid option, path or checkpoint; exits with SystemExit(130) after saving
    ``interrupted_model.zip`` on Ctrl-C or SIGTERM."""
    params = resolve(config)
    started = time.time()
    run_dir = run_directory(config)
    statistics = None
    if config.resume:
        data = inspect_checkpoint(config.resume)
        interface = data["f3r_interface"]  # the checkpoint's, not the options' interface
        check_resume_options(config, interface)
        probe = _probe_env(config.env_id, params["env_kwargs"], interface)
        check_spaces(config.resume, data, probe)
        probe.close()
        statistics = load_statistics(config.resume, data["observation_space"].shape)
        if statistics is None and (params["normalize_obs"] or params["normalize_reward"]):
            raise UsageError(f"--resume {config.resume}: its VecNormalize statistics "
                             f"{Path(config.resume).name[:-4]}_vecnormalize.pkl are missing (the run normalizes "
                             "with them; a checkpoint is saved with its statistics beside it)")
        check_resume_length(config.resume, data, int(params["total_timesteps"]), int(params["n_envs"]))
    else:
        interface = _interface(params)
        _probe_env(config.env_id, params["env_kwargs"], interface).close()  # the variant takes the keywords
        if run_dir.is_dir() and not is_empty(run_dir):
            raise UsageError(f"run directory {run_dir} is not empty (an earlier run's files would mix with this "
                             "one's): give a new --run-dir, or --resume <checkpoint.zip> to continue a run in it")

    with RunDirClaim(run_dir):
        if not config.resume and not is_empty(run_dir):  # filled by a run that claimed it meanwhile
            raise UsageError(f"run directory {run_dir} is not empty: another run wrote to it")
        _restore_interrupted_saves(run_dir)
        return _train_in(config, params, interface, statistics, run_dir, started)


def _train_in(config: Config, params: dict[str, Any], interface: dict[str, Any], statistics,
              run_dir: Path, started: float) -> Path:
    # -- the one seeding block ------------------------------------------------------------------
    import torch
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(int(params["torch_threads"]))
    set_random_seed(config.seed)  # random, numpy, torch
    torch.use_deterministic_algorithms(True, warn_only=True)

    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    import f3r_env  # noqa: F401
    from f3r_train.callbacks import make_callbacks

    vec_cls = SubprocVecEnv if params["vec_env"] == "subproc" else DummyVecEnv
    venv = make_vec_env(make_training_env, n_envs=int(params["n_envs"]), seed=config.seed, vec_env_cls=vec_cls,
                        env_kwargs={"interface": interface, "env_id": config.env_id, **params["env_kwargs"]})
    if statistics is not None:
        statistics.set_venv(venv)
        statistics.training = True
        venv = statistics
    elif not config.resume and (params["normalize_obs"] or params["normalize_reward"]):
        venv = VecNormalize(venv, norm_obs=params["normalize_obs"], norm_reward=params["normalize_reward"],
                            clip_obs=params["clip_obs"], gamma=params["gamma"])

    total = int(params["total_timesteps"])
    lr = float(params["learning_rate"])
    learning_rate = (lambda progress: progress * lr) if params["lr_schedule"] == "linear" else lr
    if config.resume:
        try:
            model = PPO.load(config.resume, env=venv, device="cpu")
        except (ValueError, KeyError) as error:  # what SB3 raises for a model that does not fit the env
            raise UsageError(f"--resume {config.resume}: {' '.join(str(error).split())}") from None
        model.learning_rate = learning_rate
        model._setup_lr_schedule()
        model.set_random_seed(config.seed)
        params.update(_loaded_params(model, interface))  # what the loaded model trains with
    else:
        activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[params["activation"]]
        policy_kwargs = {"net_arch": {"pi": list(params["net_arch"]), "vf": list(params["net_arch"])},
                         "activation_fn": activation, "log_std_init": float(params["log_std_init"]),
                         "ortho_init": bool(params["ortho_init"])}
        policy = "MlpPolicy"
        if interface["mode"] == "camera_rate":
            from agents.ppo_policy import CentredMlpPolicy

            policy = CentredMlpPolicy
            policy_kwargs["centre"] = {int(i): v for i, v in interface["centre"].items()}
        model = PPO(policy, venv, n_steps=int(params["n_steps"]), batch_size=int(params["batch_size"]),
                    n_epochs=int(params["n_epochs"]), learning_rate=learning_rate, gamma=float(params["gamma"]),
                    gae_lambda=float(params["gae_lambda"]), clip_range=float(params["clip_range"]),
                    ent_coef=float(params["ent_coef"]), vf_coef=float(params["vf_coef"]),
                    max_grad_norm=float(params["max_grad_norm"]), policy_kwargs=policy_kwargs,
                    seed=config.seed, device="cpu", verbose=config.verbose)
    model.f3r_interface = interface  # saved in the zip; PPOAgent reads it back
    _write_json(run_dir / "config.json", _with_earlier(run_dir / "config.json",
                                                       {"config": dataclasses.asdict(config), "resolved": params}))
    _keep_earlier_progress(run_dir)
    formats = ["csv"] + (["tensorboard"] if config.tensorboard else []) + (["stdout"] if config.verbose else [])
    model.set_logger(_logger(run_dir, formats))
    start_steps = model.num_timesteps
    remaining = max(total - start_steps, 0)

    def on_signal(signum, frame):
        raise KeyboardInterrupt

    # SIGINT too: a process started in the background by a shell inherits SIGINT ignored.
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGTERM, signal.SIGINT)}
    interrupted = False
    learn_start = time.time()
    try:
        model.learn(total_timesteps=remaining, callback=make_callbacks(config, run_dir),
                    reset_num_timesteps=False)  # the progress bar is among the callbacks
    except KeyboardInterrupt:
        interrupted = True
    finally:
        for sig in previous:  # a second signal must not kill the final save half-way
            signal.signal(sig, signal.SIG_IGN)
    try:
        learn_seconds = time.time() - learn_start
        model.logger.dump(model.num_timesteps)  # the last update's losses (SB3 dumps at the next rollout)
        model.logger.close()
        name = "interrupted_model.zip" if interrupted else "final_model.zip"
        save_model(model, run_dir / name)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    steps_done = model.num_timesteps - start_steps
    info = {
        "command": _command(),
        "seed": config.seed, "env_id": config.env_id, "training_env_id": training_env_id(interface, config.env_id)[0],
        "resumed_from": config.resume,
        "start_timesteps": start_steps, "num_timesteps": model.num_timesteps, "interrupted": interrupted,
        "wall_time_s": round(time.time() - started, 1), "learn_time_s": round(learn_seconds, 1),
        "steps_per_s": round(steps_done / learn_seconds, 1) if learn_seconds > 0 else None,
        "date": _dt.datetime.now().isoformat(timespec="seconds"), "versions": _versions(), "machine": machine_info(),
        "hyperparameters": params, "model": name,
    }
    evals = run_dir / "evaluations.npz"
    if evals.exists():
        with np.load(evals) as data:
            info["last_eval"] = {"timesteps": int(data["timesteps"][-1]),
                                 "success_rate": float(data["success_rate"][-1]),
                                 "median_error_deg": float(data["median_error_deg"][-1])}
    _write_json(run_dir / "run_info.json", _with_earlier(run_dir / "run_info.json", info))
    if config.export and not interrupted:
        kept = export_policy(run_dir / name, info, Path(config.export))
        if kept:
            print(f"exported to {config.export}; kept {', '.join(kept)} in {Path(config.export).with_suffix('.json')}: "
                  "they describe the previous policy until 'python -m agents.ppo --document' is rerun")
    print(f"{'interrupted' if interrupted else 'finished'}: {model.num_timesteps} steps, "
          f"{info['steps_per_s']} steps/s, {info['wall_time_s']} s; run directory {run_dir}")
    if interrupted:
        raise SystemExit(130)
    return run_dir

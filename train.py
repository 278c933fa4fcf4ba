#!/usr/bin/env python
"""Train a PPO pointing policy on Floating3R (Stable-Baselines3; MlpPolicy, or its centred variant
agents.ppo_policy.CentredMlpPolicy for the default camera_rate interface).

``python train.py`` trains with the hyperparameters of ``agents/ppo_hyperparams.py`` for the env id
(rl-baselines3-zoo style); every option below overrides its entry. A run writes to
``runs/<env>__<exp>__<seed>__<time>/``::

    final_model.zip, final_model_vecnormalize.pkl   the policy and its normalization statistics
    checkpoints/ppo_<steps>_steps.zip (+ _vecnormalize.pkl)   periodic, written atomically
    best_model.zip (+ _vecnormalize.pkl)            best periodic evaluation (success, then error)
    evaluations.npz, progress.csv, tb/              evaluation log, SB3 logger, TensorBoard
    config.json, run_info.json                      the resolved config; command, versions, times

A fresh run refuses a non-empty run directory. Every file above is written to a temporary file and
moved into place with os.replace (statistics before their model).

Seeds: training env i starts from reset seed seed + i (SB3's convention) and then continues its own
random stream; the periodic evaluation uses the fixed seeds 500_000 .. on the default task (no
shaping). Seed rule: 0 <= seed and seed + n_envs <= 500_000 (the first evaluation seed).

Ctrl-C or SIGTERM saves interrupted_model.zip (+ statistics) before exiting (a second signal during
that save is ignored until it is done). --resume
<checkpoint.zip> continues a run with its step count, normalization statistics, optimizer state,
policy interface (action mode, rate_max, fine_scale) and PPO settings: options that would change
those are refused; the run length, learning rate, seed, envs and env keywords may be given.

The shipped policy is reproduced in two steps (the second adds the held-out evaluation to the JSON):

    python train.py --export agents/policies/ppo_floating3r.zip && python -m agents.ppo --document

--export merges the run's information into an existing JSON beside the .zip, keeping the entries
that python -m agents.ppo --document wrote (they describe the previous policy until it is rerun).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as _dt
import json
import os
import platform
import signal
import sys
import time
import typing
from pathlib import Path
from typing import Any, Optional

import numpy as np

ROOT = Path(__file__).resolve().parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from agents.ppo import (EVAL_SEED_START, TORQUE_MODE, camera_rate_mode, make_action_wrapper,  # noqa: E402
                        policy_action, rate_mode, rollout, vecnormalize_path)  # noqa: E402  (torch-free)
from agents.ppo_hyperparams import hyperparams_for  # noqa: E402
from f3r_env.machine import machine_info  # noqa: E402

SEED_RULE = "0 <= seed and seed + n_envs <= 500_000 (the first evaluation seed)"
"""The one statement of the seed limit (module docstring, --seed's help, :func:`resolve`)."""
assert EVAL_SEED_START == 500_000, "update SEED_RULE, the docstring and the help texts"

"""Options fixed by a checkpoint's f3r_interface: with --resume they must agree with it."""
MODEL_OPTIONS = ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef", "vf_coef",
                 "max_grad_norm", "net_arch", "activation", "log_std_init", "normalize_obs", "normalize_reward")
"""PPO / network / normalization options a checkpoint carries: PPO.load ignores them, so --resume refuses them."""


def _option(help: str, default: Any = None, choices: tuple[str, ...] | None = None):
    """A :class:`Config` field with its ``--help`` line (and its allowed values)."""
    metadata = {"help": help} if choices is None else {"help": help, "choices": choices}
    return dataclasses.field(default=default, metadata=metadata)


@dataclasses.dataclass
class Config:
    """Every option of ``train.py``; None means "the value from agents/ppo_hyperparams.py"."""

    env_id: str = _option("Gymnasium env id (key into the hyperparameter file)", default="Floating3R-v0")
    exp_name: str = _option("experiment name, part of the run directory's name", default="ppo")
    seed: int = _option("the one seed of the run (torch, numpy, random, env resets seed + i, PPO); " + SEED_RULE, default=1)
    total_timesteps: Optional[int] = _option("env steps to train for, in total (a resumed run counts its earlier steps)")
    n_envs: Optional[int] = _option("parallel training envs")
    vec_env: Optional[str] = _option("dummy (DummyVecEnv, one process) or subproc (SubprocVecEnv)", choices=("dummy", "subproc"))
    torch_threads: Optional[int] = _option("torch.set_num_threads for the optimizer and policy")
    n_steps: Optional[int] = _option("rollout steps per env per update (PPO n_steps)")
    batch_size: Optional[int] = _option("minibatch size")
    n_epochs: Optional[int] = _option("passes over each rollout")
    learning_rate: Optional[float] = _option("Adam learning rate (initial value if the schedule is linear)")
    lr_schedule: Optional[str] = _option("constant or linear (decays to 0 at total_timesteps)", choices=("constant", "linear"))
    gamma: Optional[float] = _option("discount factor")
    gae_lambda: Optional[float] = _option("GAE lambda")
    clip_range: Optional[float] = _option("PPO clip range")
    ent_coef: Optional[float] = _option("entropy bonus coefficient")
    vf_coef: Optional[float] = _option("value loss coefficient")
    max_grad_norm: Optional[float] = _option("gradient clipping norm")
    net_arch: Optional[str] = _option("hidden layer sizes of both the policy and value MLPs, e.g. '128,128'")
    activation: Optional[str] = _option("tanh or relu", choices=("tanh", "relu"))
    log_std_init: Optional[float] = _option("initial log std of the Gaussian policy")
    action_mode: Optional[str] = _option("torque (the policy outputs the env's torques, sees the env's observation), rate (joint-rate commands through a fixed rate loop, plus magnified pointing-error features: agents.ppo.rate_mode) or camera_rate (the camera's angular velocity through the model-based CameraRateLayer, a centred policy: agents.ppo.camera_rate_mode)", choices=("torque", "rate", "camera_rate"))
    fine_scale: Optional[float] = _option("rate and camera_rate modes: scale of the magnified pointing-error features tanh(los_xy / fine_scale) (0: none)")
    rate_max: Optional[float] = _option("rate mode: joint-rate command at |action| = 1 [rad/s]; camera_rate mode: the camera's angular velocity at |action| = 1 [rad/s]")
    normalize_obs: Optional[bool] = _option("VecNormalize the observations")
    normalize_reward: Optional[bool] = _option("VecNormalize the rewards (by the return's std)")
    env_kwargs: Optional[str] = _option("JSON dict of training env keywords (reward shaping), e.g. '{\"precision_weight\": 1.0}'")
    eval_freq: int = _option("evaluate every this many env steps (0: never)", default=50_000)
    n_eval_episodes: int = _option("episodes per evaluation, seeds 500_000 .. 500_000 + n - 1, default task", default=20)
    checkpoint_freq: int = _option("checkpoint every this many env steps (0: never)", default=100_000)
    runs_dir: str = _option("parent folder of the run directories", default="runs")
    run_dir: Optional[str] = _option("exact run directory (default: runs_dir/<env>__<exp>__<seed>__<time>)")
    resume: Optional[str] = _option("checkpoint .zip to continue from (its _vecnormalize.pkl beside it)")
    progress_bar: bool = _option("show a progress bar (tqdm + rich)", default=True)
    tensorboard: bool = _option("write TensorBoard logs to <run>/tb", default=True)
    export: Optional[str] = _option("also copy the final model (+ statistics) to this .zip path and merge run_info into the .json beside it")
    verbose: int = _option("SB3 verbosity (0, 1, 2)", default=0)


def build_parser() -> argparse.ArgumentParser:
    """argparse options made from the fields of :class:`Config`, with their help lines."""
    parser = argparse.ArgumentParser(description=__doc__.replace("``", "").replace("::", ":"),
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    hints = typing.get_type_hints(Config)
    for field in dataclasses.fields(Config):
        kind = hints[field.name]
        inner = [t for t in typing.get_args(kind) if t is not type(None)]
        base = inner[0] if inner else kind
        option = "--" + field.name.replace("_", "-")
        default = field.default
        help_text = f"{field.metadata['help']} (default: {'from the hyperparameter file' if default is None else default})"
        if base is bool:
            parser.add_argument(option, dest=field.name, action=argparse.BooleanOptionalAction, default=default,
                                help=help_text)
        else:
            parser.add_argument(option, dest=field.name, type=base, default=default, help=help_text,
                                choices=field.metadata.get("choices"))
    return parser


def _parse_net_arch(value: str) -> list[int]:
    try:
        sizes = [int(x) for x in str(value).split(",") if x.strip()]
    except ValueError:
        sizes = []
    if not sizes or min(sizes) < 1:
        raise SystemExit(f"--net-arch must be comma-separated positive layer sizes, e.g. '128,128'; got {value!r}")
    return sizes


def _parse_env_kwargs(value: str) -> dict[str, Any]:
    try:
        kwargs = json.loads(value)
    except json.JSONDecodeError as error:
        raise SystemExit(f"--env-kwargs must be a JSON object, e.g. '{{\"precision_weight\": 1.0}}'; "
                         f"got {value!r} ({error})") from None
    if not isinstance(kwargs, dict):
        raise SystemExit(f"--env-kwargs must be a JSON object (a dict), got {value!r}")
    return kwargs


def resolve(config: Config) -> dict[str, Any]:
    """The hyperparameter file's entry for the env, overridden by every option given, validated
    (``SystemExit`` with the reason for an invalid value, before anything is written)."""
    try:
        params = hyperparams_for(config.env_id)
    except KeyError as error:
        raise SystemExit(f"--env-id: {error.args[0]}") from None
    for key in list(params):
        value = getattr(config, key, None)
        if value is None:
            continue
        if key == "net_arch":
            value = _parse_net_arch(value)
        elif key == "env_kwargs":
            value = _parse_env_kwargs(value)
        params[key] = value
    for field in dataclasses.fields(Config):
        choices = field.metadata.get("choices")
        if choices and field.name in params and params[field.name] not in choices:
            raise SystemExit(f"--{field.name.replace('_', '-')} must be one of {', '.join(choices)}; "
                             f"got {params[field.name]!r}")
    n_envs = int(params["n_envs"])
    if n_envs < 1:
        raise SystemExit(f"--n-envs must be at least 1, got {n_envs}")
    if not (0 <= config.seed and config.seed + n_envs <= EVAL_SEED_START):
        raise SystemExit(f"--seed {config.seed} with {n_envs} envs breaks the seed rule: {SEED_RULE}")
    return params


def _write_atomic(path: Path, write) -> None:
    """``write(tmp)`` to ``<name>.tmp`` beside ``path``, then os.replace it onto ``path`` (the
    temporary file is removed if the write fails or is interrupted): ``path`` is never half-written.
    ``write`` may also be a str, written as text."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    try:
        if isinstance(write, str):
            tmp.write_text(write)
        else:
            write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _to_file(save, *args, **kwargs):
    """A ``write(tmp)`` for :func:`_write_atomic` calling ``save(file_object, *args, **kwargs)``
    (numpy appends no suffix to a file object)."""
    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            save(f, *args, **kwargs)
    return write


def _write_json(path: Path, data: Any) -> None:
    _write_atomic(path, json.dumps(data, indent=2) + "\n")


def checkpoint_interface(path: str | Path) -> dict[str, Any]:
    """The policy interface (``f3r_interface``) saved in a model zip, read without building the
    model; TORQUE_MODE for a zip that has none (as PPOAgent reads it)."""
    from stable_baselines3.common.save_util import load_from_zip_file

    data = load_from_zip_file(path, device="cpu", load_data=True)[0] or {}
    return data.get("f3r_interface") or TORQUE_MODE


def _check_resume_options(config: Config, interface: dict[str, Any]) -> None:
    """Explicit options that a checkpoint fixes: the interface ones must agree with it, the PPO ones
    are refused (PPO.load would silently ignore them)."""
    given = [name for name in MODEL_OPTIONS if getattr(config, name) is not None]
    if given:
        raise SystemExit(f"--resume {config.resume}: {', '.join('--' + g.replace('_', '-') for g in given)} "
                         "cannot be changed on resume (the checkpoint carries its PPO, network and normalization "
                         "settings); leave them out")
    mode = interface.get("mode", "torque")
    wrong = []
    if config.action_mode is not None and config.action_mode != mode:
        wrong.append(f"--action-mode {config.action_mode} (checkpoint: {mode})")
    if config.rate_max is not None and not (mode != "torque" and all(
            abs(r - config.rate_max) <= 1e-9 * max(1.0, abs(r)) for r in np.atleast_1d(interface["rate_max"]))):
        wrong.append(f"--rate-max {config.rate_max} (checkpoint: {interface.get('rate_max')})")
    if config.fine_scale is not None and not (
            abs(float(interface.get("fine_scale") or 0.0) - config.fine_scale) <= 1e-12):
        wrong.append(f"--fine-scale {config.fine_scale} (checkpoint: {interface.get('fine_scale')})")
    if wrong:
        raise SystemExit(f"--resume {config.resume}: the checkpoint was trained through another interface: "
                         f"{'; '.join(wrong)}; leave these options out to continue with the checkpoint's")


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


def _save_atomic(model, path: Path) -> None:
    """``model`` to ``path`` (.zip) and its VecNormalize statistics beside it, never half-written:
    both go to ``<name>.tmp`` files first (removed if the write is interrupted), then the
    statistics and last the model are moved into place with os.replace, so a model file on disk
    always has its statistics beside it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp_model = path.with_name(path.name + ".tmp")  # SB3 appends .zip only to a suffix-less path
    venv = model.get_vec_normalize_env()
    norm = vecnormalize_path(path)
    tmp_norm = norm.with_name(norm.name + ".tmp")
    try:
        model.save(tmp_model)
        if venv is not None:
            venv.save(tmp_norm)
            os.replace(tmp_norm, norm)
        os.replace(tmp_model, path)
    except BaseException:
        for tmp in (tmp_model, tmp_norm):
            tmp.unlink(missing_ok=True)
        raise


def _make_callbacks(config: Config, run_dir: Path):
    from stable_baselines3.common.callbacks import BaseCallback

    class CheckpointCallback(BaseCallback):
        """Model + statistics every ``freq`` env steps, atomically, as ``ppo_<steps>_steps.zip``."""

        def __init__(self, freq: int):
            super().__init__()
            self.freq, self.last = freq, None

        def _init_callback(self) -> None:
            self.last = self.model.num_timesteps  # a resumed run starts counting at its steps

        def _on_step(self) -> bool:
            if self.freq and self.num_timesteps - self.last >= self.freq:
                self.last = self.num_timesteps
                _save_atomic(self.model, run_dir / "checkpoints" / f"ppo_{self.num_timesteps}_steps.zip")
            return True

    class FirstActionsCallback(BaseCallback):
        """Records the first rollout step's actions (the reproducibility test compares them)."""

        def __init__(self):
            super().__init__()
            # a resume into the same run directory keeps the original run's first actions
            self.done = bool(config.resume) and (run_dir / "first_actions.npy").exists()

        def _on_step(self) -> bool:
            if not self.done:
                self.done = True
                actions = np.asarray(self.locals["actions"])
                _write_atomic(run_dir / "first_actions.npy", _to_file(np.save, actions))
            return True

    class PointingEvalCallback(BaseCallback):
        """Evaluation on fixed seeds every ``eval_freq`` env steps, logging the pointing error and
        success rate, not only the return; keeps best_model.zip (success, then median error).
        Episodes run in lockstep on plain envs of the default task (no reward shaping), the policy
        seeing observations through the training VecNormalize statistics."""

        def __init__(self, eval_freq: int, seeds: list[int]):
            super().__init__()
            from agents.evaluation import make_env

            self.eval_freq = eval_freq
            self.seeds = seeds
            self.envs = [make_env(config.env_id) for _ in seeds]
            self.history: dict[str, list] = {"timesteps": [], "success_rate": [], "median_error_deg": [],
                                             "mean_error_deg": [], "mean_return": [], "errors_deg": [],
                                             "returns": []}
            self.best_key = None
            self.last = None

        def _init_callback(self) -> None:
            self.last = self.model.num_timesteps  # a resumed run starts counting at its steps
            path = run_dir / "evaluations.npz"
            if path.exists():  # resumed into the same run directory
                data = np.load(path)
                self.history = {k: list(data[k]) for k in self.history}
                # the best so far, so that best_model.zip is replaced only by a better evaluation
                keys = [self._key(s, e) for s, e in zip(self.history["success_rate"], self.history["median_error_deg"])]
                self.best_key = max(keys) if keys else None

        @staticmethod
        def _key(success_rate: float, median_error_deg: float) -> tuple[float, float]:
            return (float(success_rate), -float(median_error_deg))

        def evaluate(self):
            venv, policy = self.model.get_vec_normalize_env(), self.model.policy
            interface = getattr(self.model, "f3r_interface", None)
            return rollout(lambda obs, state, start: policy_action(policy, venv, interface, obs, state, start), self.seeds, env_id=config.env_id,
                           envs=self.envs)

        def _on_step(self) -> bool:
            if not self.eval_freq or self.num_timesteps - self.last < self.eval_freq:
                return True
            self.last = self.num_timesteps
            summary = self.evaluate()
            mean_error = float(np.mean(summary.final_error_deg))
            h = self.history
            h["timesteps"].append(self.num_timesteps)
            h["success_rate"].append(summary.success_rate)
            h["median_error_deg"].append(summary.median_final_error_deg)
            h["mean_error_deg"].append(mean_error)
            h["mean_return"].append(summary.mean_return)
            h["errors_deg"].append(summary.final_error_deg)
            h["returns"].append(summary.returns)
            arrays = {k: np.array(v) for k, v in h.items()}
            # a file object: np.savez appends no suffix
            _write_atomic(run_dir / "evaluations.npz", _to_file(np.savez, **arrays))
            self.logger.record("eval/success_rate", summary.success_rate)
            self.logger.record("eval/median_pointing_error_deg", summary.median_final_error_deg)
            self.logger.record("eval/mean_pointing_error_deg", mean_error)
            self.logger.record("eval/mean_reward", summary.mean_return)
            key = self._key(summary.success_rate, summary.median_final_error_deg)
            if self.best_key is None or key > self.best_key:
                self.best_key = key
                _save_atomic(self.model, run_dir / "best_model.zip")
            self.logger.dump(self.num_timesteps)
            return True

    callbacks = [CheckpointCallback(config.checkpoint_freq), FirstActionsCallback()]
    if config.eval_freq and config.n_eval_episodes:
        seeds = list(range(EVAL_SEED_START, EVAL_SEED_START + config.n_eval_episodes))
        callbacks.append(PointingEvalCallback(config.eval_freq, seeds))
    return callbacks


def _versions() -> dict[str, str]:
    import gymnasium
    import mujoco
    import stable_baselines3
    import torch

    return {"python": platform.python_version(), "mujoco": mujoco.__version__, "gymnasium": gymnasium.__version__,
            "stable_baselines3": stable_baselines3.__version__, "torch": torch.__version__, "numpy": np.__version__}


def train(config: Config) -> Path:
    """Run one training; returns the run directory."""
    params = resolve(config)
    started = time.time()

    # -- the one seeding block ------------------------------------------------------------------
    import torch
    from stable_baselines3.common.utils import set_random_seed

    torch.set_num_threads(int(params["torch_threads"]))
    set_random_seed(config.seed)  # random, numpy, torch
    torch.use_deterministic_algorithms(True, warn_only=True)

    import f3r_env  # noqa: F401
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    run_dir = Path(config.run_dir) if config.run_dir else Path(config.runs_dir) / f"{config.env_id}__{config.exp_name}__{config.seed}__{stamp}"
    if not config.resume and run_dir.is_dir() and any(run_dir.iterdir()):
        raise SystemExit(f"run directory {run_dir} is not empty (an earlier run's files would mix with this one's): "
                         "give a new --run-dir, or --resume <checkpoint.zip> to continue a run in it")

    if config.resume:
        if not Path(config.resume).is_file():
            raise SystemExit(f"--resume {config.resume}: no such checkpoint file")
        action_mode = checkpoint_interface(config.resume)  # the checkpoint's, not the options' interface
        _check_resume_options(config, action_mode)
    else:
        if params["action_mode"] == "camera_rate":
            action_mode = camera_rate_mode(rate_max=params["rate_max"], fine_scale=params["fine_scale"])
        elif params["action_mode"] == "rate":
            action_mode = rate_mode(rate_max=[params["rate_max"]] * 3, fine_scale=params["fine_scale"])
        else:
            action_mode = TORQUE_MODE
        if action_mode["mode"] == "camera_rate" and params["normalize_obs"]:
            raise SystemExit("--action-mode camera_rate needs --no-normalize-obs: its centred policy "
                             "(agents.ppo_policy.CentredMlpPolicy) centres the raw observation")
    run_dir.mkdir(parents=True, exist_ok=True)

    vec_cls = SubprocVecEnv if params["vec_env"] == "subproc" else DummyVecEnv
    venv = make_vec_env(config.env_id, n_envs=int(params["n_envs"]), seed=config.seed,
                        vec_env_cls=vec_cls, env_kwargs=params["env_kwargs"],
                        wrapper_class=make_action_wrapper(action_mode))
    if config.resume:
        norm = vecnormalize_path(config.resume)
        if norm.exists():
            venv = VecNormalize.load(str(norm), venv)
            venv.training = True
        elif params["normalize_obs"] or params["normalize_reward"]:
            raise SystemExit(f"--resume {config.resume}: its VecNormalize statistics {norm} are missing "
                             "(the policy was trained on normalized observations)")
    elif params["normalize_obs"] or params["normalize_reward"]:
        venv = VecNormalize(venv, norm_obs=params["normalize_obs"], norm_reward=params["normalize_reward"],
                            clip_obs=params["clip_obs"], gamma=params["gamma"])

    total = int(params["total_timesteps"])
    lr = float(params["learning_rate"])
    learning_rate = (lambda progress: progress * lr) if params["lr_schedule"] == "linear" else lr
    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[params["activation"]]
    policy_kwargs = {"net_arch": {"pi": list(params["net_arch"]), "vf": list(params["net_arch"])},
                     "activation_fn": activation, "log_std_init": float(params["log_std_init"]),
                     "ortho_init": bool(params["ortho_init"])}
    if config.resume:
        model = PPO.load(config.resume, env=venv, device="cpu")
        model.learning_rate = learning_rate
        model._setup_lr_schedule()
    else:
        policy = "MlpPolicy"
        if action_mode["mode"] == "camera_rate":
            from agents.ppo_policy import CentredMlpPolicy

            policy = CentredMlpPolicy
            policy_kwargs["centre"] = {int(i): v for i, v in action_mode["centre"].items()}
        model = PPO(policy, venv, n_steps=int(params["n_steps"]), batch_size=int(params["batch_size"]),
                    n_epochs=int(params["n_epochs"]), learning_rate=learning_rate, gamma=float(params["gamma"]),
                    gae_lambda=float(params["gae_lambda"]), clip_range=float(params["clip_range"]),
                    ent_coef=float(params["ent_coef"]), vf_coef=float(params["vf_coef"]),
                    max_grad_norm=float(params["max_grad_norm"]), policy_kwargs=policy_kwargs,
                    seed=config.seed, device="cpu", verbose=config.verbose)
    if config.resume:
        model.set_random_seed(config.seed)
        params.update(_loaded_params(model, action_mode))  # what the loaded model trains with
    model.f3r_interface = action_mode  # saved in the zip; PPOAgent reads it back
    _write_json(run_dir / "config.json", {"config": dataclasses.asdict(config), "resolved": params})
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
        model.learn(total_timesteps=remaining, callback=_make_callbacks(config, run_dir),
                    reset_num_timesteps=False, progress_bar=config.progress_bar)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        for sig in previous:  # a second signal must not kill the final save half-way
            signal.signal(sig, signal.SIG_IGN)
    learn_seconds = time.time() - learn_start
    model.logger.dump(model.num_timesteps)  # the last update's losses (SB3 dumps at the next rollout)
    name = "interrupted_model.zip" if interrupted else "final_model.zip"
    try:
        _save_atomic(model, run_dir / name)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    steps_done = model.num_timesteps - start_steps
    info = {
        "command": " ".join(["python"] + [Path(sys.argv[0]).name] + sys.argv[1:]) if sys.argv else "train()",
        "seed": config.seed, "env_id": config.env_id, "resumed_from": config.resume,
        "start_timesteps": start_steps, "num_timesteps": model.num_timesteps, "interrupted": interrupted,
        "wall_time_s": round(time.time() - started, 1), "learn_time_s": round(learn_seconds, 1),
        "steps_per_s": round(steps_done / learn_seconds, 1) if learn_seconds > 0 else None,
        "date": _dt.datetime.now().isoformat(timespec="seconds"), "versions": _versions(), "machine": machine_info(),
        "hyperparameters": params, "model": name,
    }
    evals = run_dir / "evaluations.npz"
    if evals.exists():
        data = np.load(evals)
        info["last_eval"] = {"timesteps": int(data["timesteps"][-1]), "success_rate": float(data["success_rate"][-1]),
                             "median_error_deg": float(data["median_error_deg"][-1])}
    _write_json(run_dir / "run_info.json", info)
    if config.export and not interrupted:
        _export(run_dir / name, info, Path(config.export))
    print(f"{'interrupted' if interrupted else 'finished'}: {model.num_timesteps} steps, "
          f"{info['steps_per_s']} steps/s, {info['wall_time_s']} s; run directory {run_dir}")
    if interrupted:
        raise SystemExit(130)
    return run_dir


def _export(model_path: Path, info: dict[str, Any], export: Path) -> None:
    """The model and its statistics copied to ``export`` (statistics first, the model last, each
    atomically) and ``info`` merged into the JSON beside it: entries that ``python -m agents.ppo
    --document`` added there (held_out, check, ...) are kept."""
    import shutil

    norm = vecnormalize_path(model_path)
    if norm.exists():
        _write_atomic(vecnormalize_path(export), lambda tmp: shutil.copyfile(norm, tmp))
    else:
        vecnormalize_path(export).unlink(missing_ok=True)  # no stale statistics beside the new model
    document = export.with_suffix(".json")
    merged: dict[str, Any] = {}
    if document.exists():
        try:
            merged = json.loads(document.read_text())
        except json.JSONDecodeError:
            merged = {}
    kept = sorted(set(merged) - set(info))
    merged.update(info)
    _write_json(document, merged)
    _write_atomic(export, lambda tmp: shutil.copyfile(model_path, tmp))
    if kept:
        print(f"exported to {export}; kept {', '.join(kept)} in {document}: they describe the previous policy "
              "until 'python -m agents.ppo --document' is rerun")


def _logger(run_dir: Path, formats: list[str]):
    """SB3 Logger with CSV (+stdout) in the run directory and TensorBoard in run_dir/tb."""
    from stable_baselines3.common.logger import Logger, make_output_format

    outputs = [make_output_format(f, str(run_dir)) for f in formats if f != "tensorboard"]
    if "tensorboard" in formats:
        outputs.append(make_output_format("tensorboard", str(run_dir / "tb")))
    return Logger(folder=str(run_dir), output_formats=outputs)


def main(argv: list[str] | None = None) -> None:
    args = build_parser().parse_args(argv)
    train(Config(**vars(args)))


if __name__ == "__main__":
    main()

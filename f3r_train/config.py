"""The options of a training run: :class:`Config`, their command-line parser and their checks.

Every option is a field of :class:`Config` carrying its ``--help`` line and, for a number, the
range it accepts (:class:`Bounds`). The parser refuses a value outside its range at once (exit
status 2, one line naming the option and the range); :func:`resolve` applies the same checks to a
:class:`Config` made in Python and to the hyperparameter file's values, then the checks that
involve several options, the env keywords and the output paths, all before anything is written.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import numbers
import os
import tempfile
import typing
from pathlib import Path
from typing import Any

from agents.ppo_hyperparams import hyperparams_for
from f3r_env import checks
from f3r_eval import seeds
from f3r_eval.cli import ArgumentParser

__all__ = ["Config", "Bounds", "UsageError", "SEED_RULE", "MODEL_OPTIONS", "build_parser",
           "resolve", "option_name", "check_output_path"]


class UsageError(Exception):
    """A problem with what the user asked for (an option, a path, a checkpoint): the command line
    prints its message on one line and exits with status 2."""


SEED_RULE = (f"0 <= seed and seed + n_envs <= {seeds.TRAINING.stop:_} "
             f"(f3r_env.seeds.TRAINING; the first evaluation seed is {seeds.EVALUATION.start:_})")
"""The one statement of the seed limit (the help's description, --seed's help, :func:`resolve`)."""

MODEL_OPTIONS = ("n_steps", "batch_size", "n_epochs", "gamma", "gae_lambda", "clip_range", "ent_coef", "vf_coef",
                 "max_grad_norm", "net_arch", "activation", "log_std_init", "normalize_obs", "normalize_reward")
"""PPO / network / normalization options a checkpoint carries: PPO.load ignores them, so --resume refuses them."""


@dataclasses.dataclass(frozen=True)
class Bounds:
    """The values a numeric option accepts: an integer or a finite real number in [low, high]
    (``(low, high]`` when ``low_inclusive`` is False)."""

    integer: bool
    low: float = -math.inf
    high: float = math.inf
    low_inclusive: bool = True

    def describe(self) -> str:
        kind = "an integer" if self.integer else "a finite number"
        if self.low == -math.inf and self.high == math.inf:
            return kind
        if self.high == math.inf:
            return f"{kind} {'>=' if self.low_inclusive else '>'} {_number(self.low)}"
        return f"{kind} in {'[' if self.low_inclusive else '('}{_number(self.low)}, {_number(self.high)}]"

    def check(self, name: str, value: Any) -> int | float:
        """``value`` (a number or its text) as an int or float in range; ``ValueError`` naming
        ``name`` and the range otherwise."""
        wanted = f"{name} must be {self.describe()}, got {value!r}"
        if isinstance(value, bool):
            raise ValueError(wanted)
        if isinstance(value, str):
            try:
                value = int(value) if self.integer else float(value)
            except ValueError:
                raise ValueError(wanted) from None
        if self.integer:
            if not isinstance(value, numbers.Integral) and not (isinstance(value, float) and value.is_integer()):
                raise ValueError(wanted)
            value = int(value)
        try:
            checks.scalar(name, value, low=self.low, high=self.high, low_inclusive=self.low_inclusive)
        except ValueError:
            raise ValueError(wanted) from None
        return value if self.integer else float(value)


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(x)


def _option(help: str, default: Any = None, choices: tuple[str, ...] | None = None, bounds: Bounds | None = None):
    """A :class:`Config` field with its ``--help`` line and its allowed values (``choices`` or ``bounds``)."""
    metadata: dict[str, Any] = {"help": help}
    if choices is not None:
        metadata["choices"] = choices
    if bounds is not None:
        metadata["bounds"] = bounds
    return dataclasses.field(default=default, metadata=metadata)


POSITIVE_INT = Bounds(integer=True, low=1)
COUNT = Bounds(integer=True, low=0)


@dataclasses.dataclass
class Config:
    """Every option of ``train.py``; None means "the value from agents/ppo_hyperparams.py"."""

    env_id: str = _option("Gymnasium env id (key into the hyperparameter file)", default="Floating3R-v0")
    exp_name: str = _option("experiment name, part of the run directory's name", default="ppo")
    seed: int = _option("the one seed of the run (torch, numpy, random, env resets seed + i, PPO); " + SEED_RULE,
                        default=1, bounds=Bounds(integer=True, low=0, high=seeds.TRAINING.stop - 1))
    total_timesteps: int | None = _option("env steps to train for, in total (a resumed run counts its earlier steps, and must be given more than it has); rounded up to whole rollouts of n_steps x n_envs steps",
                                             bounds=POSITIVE_INT)
    n_envs: int | None = _option("parallel training envs", bounds=Bounds(integer=True, low=1, high=1024))
    vec_env: str | None = _option("dummy (DummyVecEnv, one process) or subproc (SubprocVecEnv)", choices=("dummy", "subproc"))
    torch_threads: int | None = _option("torch.set_num_threads for the optimizer and policy",
                                           bounds=Bounds(integer=True, low=1, high=1024))
    n_steps: int | None = _option("rollout steps per env per update (PPO n_steps)", bounds=POSITIVE_INT)
    batch_size: int | None = _option("minibatch size, at most a rollout (n_steps x n_envs; the hyperparameter file's is cut to the rollout where --n-steps or --n-envs make it smaller)",
                                        bounds=Bounds(integer=True, low=2))
    n_epochs: int | None = _option("passes over each rollout", bounds=POSITIVE_INT)
    learning_rate: float | None = _option("Adam learning rate (initial value if the schedule is linear)",
                                             bounds=Bounds(integer=False, low=0, high=1, low_inclusive=False))
    lr_schedule: str | None = _option("constant or linear (decays to 0 at total_timesteps)", choices=("constant", "linear"))
    gamma: float | None = _option("discount factor", bounds=Bounds(integer=False, low=0, high=1))
    gae_lambda: float | None = _option("GAE lambda", bounds=Bounds(integer=False, low=0, high=1))
    clip_range: float | None = _option("PPO clip range", bounds=Bounds(integer=False, low=0, high=1, low_inclusive=False))
    ent_coef: float | None = _option("entropy bonus coefficient", bounds=Bounds(integer=False, low=0))
    vf_coef: float | None = _option("value loss coefficient", bounds=Bounds(integer=False, low=0, low_inclusive=False))
    max_grad_norm: float | None = _option("gradient clipping norm", bounds=Bounds(integer=False, low=0, low_inclusive=False))
    net_arch: str | None = _option("hidden layer sizes of both the policy and value MLPs, e.g. '128,128'")
    activation: str | None = _option("tanh or relu", choices=("tanh", "relu"))
    log_std_init: float | None = _option("initial log std of the Gaussian policy", bounds=Bounds(integer=False, low=-10, high=2))
    action_mode: str | None = _option("torque (Floating3R-v0: the policy outputs the env's torques, sees the env's observation), rate (Floating3RJointRate-v0: joint-rate commands through the env's joint servo, plus magnified pointing-error features: agents.ppo.rate_mode) or camera_rate (Floating3RCameraRate-v0: the camera's angular velocity through the model-based CameraRateLayer, a centred policy: agents.ppo.camera_rate_mode)", choices=("torque", "rate", "camera_rate"))
    fine_scale: float | None = _option("rate and camera_rate modes: scale of the magnified pointing-error features tanh(los_xy / fine_scale) (0: none)",
                                          bounds=Bounds(integer=False, low=0))
    rate_max: float | None = _option("rate mode: joint-rate command at |action| = 1 [rad/s]; camera_rate mode: the camera's angular velocity at |action| = 1 [rad/s]",
                                        bounds=Bounds(integer=False, low=0, low_inclusive=False))
    normalize_obs: bool | None = _option("VecNormalize the observations")
    normalize_reward: bool | None = _option("VecNormalize the rewards (by the return's std)")
    env_kwargs: str | None = _option("JSON dict of training env keywords (reward shaping), e.g. '{\"precision_weight\": 1.0}'")
    eval_freq: int = _option("evaluate every this many env steps (0: never)", default=50_000, bounds=COUNT)
    n_eval_episodes: int = _option(f"episodes per evaluation, seeds {seeds.EVALUATION.start:_} .. {seeds.EVALUATION.start:_} + n - 1, default task",
                                   default=20, bounds=Bounds(integer=True, low=1, high=len(seeds.EVALUATION)))
    checkpoint_freq: int = _option("checkpoint every this many env steps (0: never)", default=100_000, bounds=COUNT)
    runs_dir: str = _option("parent folder of the run directories", default="runs")
    run_dir: str | None = _option("exact run directory (default: runs_dir/<env>__<exp>__<seed>__<time>)")
    resume: str | None = _option("checkpoint .zip to continue from (its _vecnormalize.pkl beside it)")
    progress_bar: bool = _option("show a progress bar (tqdm + rich; its total: the steps the run takes, in whole rollouts)", default=True)
    tensorboard: bool = _option("write TensorBoard logs to <run>/tb", default=True)
    export: str | None = _option("also copy the final model (+ statistics) to this .zip path and merge run_info into the .json beside it")
    verbose: int = _option("SB3 verbosity (0, 1, 2)", default=0, bounds=Bounds(integer=True, low=0, high=2))


def option_name(field: str) -> str:
    """The command-line spelling of a :class:`Config` field: ``n_steps`` -> ``--n-steps``."""
    return "--" + field.replace("_", "-")


_FIELDS = {field.name: field for field in dataclasses.fields(Config)}


def _parse_bounded(bounds: Bounds):
    def parse(text: str) -> int | float:
        try:
            return bounds.check("value", text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {bounds.describe()}, got {text!r}") from None
    return parse


_NOT_IN_HYPERPARAMETERS = ("run_dir", "resume", "export")
"""Options whose None default means "not given" rather than "the hyperparameter file's value" (their
help says what happens without them)."""


def build_parser(description: str = "", prog: str | None = None) -> argparse.ArgumentParser:
    """argparse options made from the fields of :class:`Config`, with their help lines and ranges."""
    parser = ArgumentParser(prog=prog, description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    hints = typing.get_type_hints(Config)
    for field in dataclasses.fields(Config):
        kind = hints[field.name]
        inner = [t for t in typing.get_args(kind) if t is not type(None)]
        base = inner[0] if inner else kind
        default = field.default
        bounds = field.metadata.get("bounds")
        accepted = f"; {bounds.describe()}" if bounds is not None else ""
        if field.name in _NOT_IN_HYPERPARAMETERS:
            help_text = field.metadata["help"] + (f" ({accepted[2:]})" if accepted else "")
        else:
            default_text = "from the hyperparameter file" if default is None else default
            help_text = f"{field.metadata['help']} (default: {default_text}{accepted})"
        if base is bool:
            parser.add_argument(option_name(field.name), dest=field.name, action=argparse.BooleanOptionalAction,
                                default=default, help=help_text)
        else:
            parse = _parse_bounded(bounds) if bounds is not None else base
            parser.add_argument(option_name(field.name), dest=field.name, type=parse, default=default,
                                help=help_text, choices=field.metadata.get("choices"))
    return parser


def _parse_net_arch(value: Any) -> list[int]:
    if isinstance(value, (list, tuple)):
        sizes = list(value)
    else:
        try:
            sizes = [int(x) for x in str(value).split(",") if x.strip()]
        except ValueError:
            sizes = []
    if not sizes or not all(isinstance(s, int) and not isinstance(s, bool) and 1 <= s <= 65_536 for s in sizes):
        raise UsageError(f"--net-arch must be comma-separated layer sizes from 1 to 65536, e.g. '128,128'; got {value!r}")
    return sizes


def _parse_env_kwargs(value: Any) -> dict[str, Any]:
    if isinstance(value, dict):
        return value
    try:
        kwargs = json.loads(value)
    except (json.JSONDecodeError, TypeError) as error:
        raise UsageError(f"--env-kwargs must be a JSON object, e.g. '{{\"precision_weight\": 1.0}}'; "
                         f"got {value!r} ({error})") from None
    if not isinstance(kwargs, dict):
        raise UsageError(f"--env-kwargs must be a JSON object (a dict), got {value!r}")
    return kwargs


def _check_env(env_id: str, env_kwargs: dict[str, Any]) -> None:
    """One env made with the training keywords: a keyword the env refuses is refused here, before
    the run starts (the env's own ValueError names it)."""
    import gymnasium

    import f3r_env  # noqa: F401  (registers the env)

    try:
        env = gymnasium.make(env_id, **env_kwargs)
    except (TypeError, ValueError) as error:
        message = " ".join(str(error).split())
        raise UsageError(f"--env-kwargs {json.dumps(env_kwargs)}: {message}") from None
    env.close()


def check_output_path(option: str, path: Path, folder: bool) -> None:
    """``path`` can be created as a folder (``folder``) or a file: it is not the other kind, and
    a file can be written in it (a folder) or in its nearest existing parent (tried: a temporary
    file is made and removed); ``UsageError`` naming ``option`` otherwise."""
    path = Path(path)
    if path.exists():
        if folder and not path.is_dir():
            raise UsageError(f"{option} {path}: exists and is not a folder")
        if not folder and path.is_dir():
            raise UsageError(f"{option} {path}: is a folder, not a file")
    parent = path.absolute() if folder and path.is_dir() else path.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"{option} {path}: {parent} is not a folder")
    try:  # a real write: permissions, a read-only filesystem, a pseudo-filesystem
        with tempfile.TemporaryFile(dir=parent):
            pass
    except OSError as error:
        raise UsageError(f"{option} {path}: cannot write in {parent} ({error.strerror or error})") from None


def resolve(config: Config) -> dict[str, Any]:
    """The hyperparameter file's entry for the env, overridden by every option given, validated:
    ``UsageError`` naming the option and what it accepts, before anything is written."""
    for name, field in _FIELDS.items():
        bounds = field.metadata.get("bounds")
        value = getattr(config, name)
        if bounds is not None and value is not None:
            try:
                setattr(config, name, bounds.check(option_name(name), value))
            except ValueError as error:
                raise UsageError(str(error)) from None
    try:
        params = hyperparams_for(config.env_id)
    except KeyError as error:
        raise UsageError(f"--env-id: {error.args[0]}") from None
    for key in list(params):
        value = getattr(config, key, None)
        if value is not None:
            params[key] = value
    params["net_arch"] = _parse_net_arch(params["net_arch"])
    params["env_kwargs"] = _parse_env_kwargs(params["env_kwargs"])
    for name, field in _FIELDS.items():
        if name not in params:
            continue
        choices, bounds = field.metadata.get("choices"), field.metadata.get("bounds")
        if choices and params[name] not in choices:
            raise UsageError(f"{option_name(name)} must be one of {', '.join(choices)}; got {params[name]!r}")
        if bounds is not None:  # the file's values too
            try:
                params[name] = bounds.check(option_name(name), params[name])
            except ValueError as error:
                raise UsageError(f"{error} (agents/ppo_hyperparams.py, {config.env_id})") from None
    n_envs = params["n_envs"]
    if not (0 <= config.seed and config.seed + n_envs <= seeds.TRAINING.stop):
        raise UsageError(f"--seed {config.seed} with {n_envs} envs breaks the seed rule: {SEED_RULE}")
    rollout = params["n_steps"] * n_envs
    if rollout < 2:
        raise UsageError(f"--n-steps {params['n_steps']} x --n-envs {n_envs}: a rollout needs at least 2 steps")
    if not config.resume and params["batch_size"] > rollout:  # a resumed run's batch is its checkpoint's: train()
        if config.batch_size is not None:
            raise UsageError(f"--batch-size {params['batch_size']} is larger than a rollout (--n-steps "
                             f"{params['n_steps']} x --n-envs {n_envs} = {rollout} steps): give at most {rollout}, or a longer rollout")
        params["batch_size"] = rollout  # the file's, for a rollout made smaller: the minibatch SB3 would make of it
    if not config.exp_name or os.sep in config.exp_name or (os.altsep and os.altsep in config.exp_name):
        raise UsageError(f"--exp-name must be a non-empty name without {os.sep!r}, got {config.exp_name!r}")
    if not config.resume and params["action_mode"] == "camera_rate" and params["normalize_obs"]:
        raise UsageError("--action-mode camera_rate needs --no-normalize-obs: its centred policy "
                         "(agents.ppo_policy.CentredMlpPolicy) centres the raw observation")
    if config.run_dir:
        check_output_path("--run-dir", Path(config.run_dir), folder=True)
    else:
        check_output_path("--runs-dir", Path(config.runs_dir), folder=True)
    if config.export:
        if not str(config.export).endswith(".zip"):
            raise UsageError(f"--export must name a .zip file (its statistics and JSON go beside it), got {config.export!r}")
        check_output_path("--export", Path(config.export), folder=False)
    _check_env(config.env_id, params["env_kwargs"])
    return params

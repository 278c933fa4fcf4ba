"""The options of a training run (:class:`Config`), the recipe they select (:class:`Recipe`) and
their checks.

A run trains one env id with one algorithm from a YAML recipe in rl-baselines3-zoo's format
(``hyperparams/<algo>.yml``, keyed by env id; :func:`recipe_file`): hyperparameters live only
there. ``--hyperparams key:value ...`` overrides entries of it for one run, as rl-zoo3's option of
that name does (the values are read as YAML). Every option is a field of :class:`Config` carrying
its ``--help`` line and, for a number, the range it accepts (:class:`Bounds`); the parser refuses a
value outside its range at once (exit status 2, one line naming the option and the range).
:func:`resolve` applies the same checks to a :class:`Config` made in Python, then checks the
recipe's values (:data:`HYPERPARAMETER_BOUNDS`), the seed rule and the output paths, all before
anything is written. Nothing here imports torch, Stable-Baselines3 or rl-zoo3.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import numbers
import tempfile
import typing
from pathlib import Path
from typing import Any

import gymnasium
import yaml

import f3r_env  # noqa: F401  (registers the env ids that --env names)
from f3r_env import checks
from f3r_eval import seeds
from f3r_eval.cli import ArgumentParser

__all__ = ["Config", "Recipe", "Bounds", "UsageError", "SEED_RULE", "ALGORITHMS", "HYPERPARAMETER_BOUNDS",
           "REMOVED_OPTIONS", "build_parser", "resolve", "recipe_file", "option_name", "check_output_path",
           "parse_hyperparams"]


class UsageError(Exception):
    """A problem with what the user asked for (an option, a path, a checkpoint): the command line
    prints its message on one line and exits with status 2."""


SEED_RULE = (f"0 <= seed and seed + n_envs <= {seeds.TRAINING.stop:_} "
             f"(f3r_eval.seeds.TRAINING; the first evaluation seed is {seeds.EVALUATION.start:_})")
"""The one statement of the seed limit (the help's description, --seed's help, :func:`resolve`)."""

ALGORITHMS = ("ppo", "sac", "a2c", "td3", "ppo_lstm", "tqc")
"""The rl-zoo3 algorithm names train.py trains (those :class:`agents.zoo.ZooAgent` loads too)."""

REMOVED_OPTIONS = {
    "--total-timesteps": "--n-timesteps", "--exp-name": None, "--n-steps": "n_steps", "--batch-size": "batch_size",
    "--n-epochs": "n_epochs", "--learning-rate": "learning_rate", "--lr-schedule": "learning_rate (lin_3e-4)",
    "--gamma": "gamma", "--gae-lambda": "gae_lambda", "--clip-range": "clip_range", "--ent-coef": "ent_coef",
    "--vf-coef": "vf_coef", "--max-grad-norm": "max_grad_norm", "--net-arch": "policy_kwargs",
    "--activation": "policy_kwargs", "--log-std-init": "policy_kwargs", "--action-mode": "the env id",
    "--fine-scale": "the env id", "--rate-max": "the env id", "--normalize-obs": "normalize",
    "--no-normalize-obs": "normalize", "--normalize-reward": "normalize", "--no-normalize-reward": "normalize",
    "--env-kwargs": "env_kwargs", "--n-envs": "n_envs",
}
"""Options of the earlier train.py (its own hyperparameter table) -> where their value lives now: a
recipe key (give it with ``--hyperparams key:value`` or in a copy of the recipe, ``--conf-file``),
another option, or the env id (the interface is a registered env id, ``Floating3RCameraRate-v1``)."""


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
        elif not isinstance(value, numbers.Real):
            raise ValueError(wanted)
        try:
            checks.scalar(name, value, low=self.low, high=self.high, low_inclusive=self.low_inclusive)
        except ValueError:
            raise ValueError(wanted) from None
        return value if self.integer else float(value)


def _number(x: float) -> str:
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else repr(x)


POSITIVE_INT = Bounds(integer=True, low=1)
COUNT = Bounds(integer=True, low=0)
UNIT = Bounds(integer=False, low=0, high=1)

HYPERPARAMETER_BOUNDS: dict[str, Bounds] = {
    "n_timesteps": POSITIVE_INT, "n_envs": Bounds(integer=True, low=1, high=1024), "n_steps": POSITIVE_INT,
    "batch_size": Bounds(integer=True, low=2), "n_epochs": POSITIVE_INT, "gamma": UNIT, "gae_lambda": UNIT,
    "clip_range": Bounds(integer=False, low=0, high=1, low_inclusive=False), "ent_coef": Bounds(integer=False, low=0),
    "vf_coef": Bounds(integer=False, low=0, low_inclusive=False),
    "max_grad_norm": Bounds(integer=False, low=0, low_inclusive=False),
    "learning_rate": Bounds(integer=False, low=0, high=1, low_inclusive=False), "buffer_size": POSITIVE_INT,
    "learning_starts": COUNT, "tau": UNIT, "train_freq": POSITIVE_INT, "gradient_steps": Bounds(integer=True, low=-1),
    "frame_stack": POSITIVE_INT,
}
"""The recipe keys whose values are checked, from the file or ``--hyperparams`` alike (``UsageError``
naming the key, the file and the range). A schedule ``lin_<value>`` is checked by its value; an
ent_coef of ``auto`` (SAC) passes."""


def _option(help: str, default: Any = None, choices: tuple[str, ...] | None = None, bounds: Bounds | None = None,
            flags: tuple[str, ...] = ()):
    """A :class:`Config` field with its ``--help`` line, its allowed values (``choices`` or ``bounds``)
    and, in ``flags``, extra spellings of its option."""
    metadata: dict[str, Any] = {"help": help, "flags": flags}
    if choices is not None:
        metadata["choices"] = choices
    if bounds is not None:
        metadata["bounds"] = bounds
    return dataclasses.field(default=default, metadata=metadata)


@dataclasses.dataclass
class Config:
    """Every option of ``train.py``."""

    env_id: str = _option("Gymnasium env id: the recipe's key (an interface is an env id, e.g. Floating3RJointRate-v1)",
                          default="Floating3RCameraRate-v1", flags=("--env",))
    algo: str = _option("rl-zoo3 algorithm name", default="ppo", choices=ALGORITHMS)
    conf_file: str | None = _option("the YAML recipe, rl-zoo3's format (default: hyperparams/<algo>.yml, shipped)")
    hyperparams: dict[str, Any] | None = _option(
        "recipe entries to override for this run, key:value with the value read as YAML "
        "(e.g. --hyperparams n_steps:512 learning_rate:lin_1e-3), as rl-zoo3's option")
    seed: int = _option("the one seed of the run (torch, numpy, random, env resets seed + i, the algorithm); "
                        + SEED_RULE, default=1, bounds=Bounds(integer=True, low=0, high=seeds.TRAINING.stop - 1))
    n_timesteps: int | None = _option(
        "env steps to train for, in total (default: the recipe's n_timesteps; a resumed run counts its earlier "
        "steps and must be given more than it has); PPO rounds it up to whole rollouts of n_steps x n_envs",
        bounds=POSITIVE_INT)
    vec_env: str = _option("dummy (DummyVecEnv, one process) or subproc (SubprocVecEnv)", default="dummy",
                           choices=("dummy", "subproc"))
    torch_threads: int = _option("torch.set_num_threads (one thread is the fastest on small networks)", default=1,
                                 bounds=Bounds(integer=True, low=1, high=1024))
    eval_freq: int = _option("evaluate the policy, loaded as a user loads it (agents.zoo.ZooAgent), every this many "
                             "env steps (0: never)", default=50_000, bounds=COUNT)
    n_eval_episodes: int = _option(f"episodes per evaluation, seeds {seeds.EVALUATION.start:_} .. "
                                   f"{seeds.EVALUATION.start:_} + n - 1, the default task",
                                   default=20, bounds=Bounds(integer=True, low=1, high=len(seeds.EVALUATION)))
    checkpoint_freq: int = _option("checkpoint every this many env steps (0: never)", default=100_000, bounds=COUNT)
    runs_dir: str = _option("parent folder of the run directories", default="runs")
    run_dir: str | None = _option("exact run directory (default: runs_dir/<env>__<algo>__<seed>__<time>)")
    resume: str | None = _option("a checkpoint's model .zip to continue from (a run folder of its own: "
                                 "checkpoints/<steps>_steps/<env>.zip)")
    progress_bar: bool = _option("show a progress bar (tqdm + rich; its total: the steps the run takes)", default=True)
    tensorboard: bool = _option("write TensorBoard logs to <run>/tb", default=True)
    export: str | None = _option("also copy the final run (model, <env>/ folder) to this folder and write its "
                                 "record <folder>.json beside it (how the shipped policies are made)")
    verbose: int = _option("SB3 verbosity (0, 1, 2)", default=0, bounds=Bounds(integer=True, low=0, high=2))


@dataclasses.dataclass(frozen=True)
class Recipe:
    """The resolved recipe of a run: ``entry`` is the YAML entry for the env id with the overrides
    applied (rl-zoo3 processes it: schedules, wrappers, normalization), ``file`` where it was read."""

    file: Path
    entry: dict[str, Any]

    @property
    def n_envs(self) -> int:
        return int(self.entry.get("n_envs", 1))

    @property
    def n_timesteps(self) -> int:
        return int(float(self.entry["n_timesteps"]))


def option_name(field: str) -> str:
    """The command-line spelling of a :class:`Config` field: ``n_eval_episodes`` -> ``--n-eval-episodes``."""
    return "--" + field.replace("_", "-")


_FIELDS = {field.name: field for field in dataclasses.fields(Config)}


def _parse_bounded(bounds: Bounds):
    def parse(text: str) -> int | float:
        try:
            return bounds.check("value", text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be {bounds.describe()}, got {text!r}") from None
    return parse


def parse_hyperparams(items: typing.Sequence[str]) -> dict[str, Any]:
    """``key:value`` items as a dict, each value read as YAML (``UsageError`` naming a bad item)."""
    parsed: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition(":")
        if not (key and sep):
            raise UsageError(f"--hyperparams items are key:value, e.g. n_steps:512; got {item!r}")
        try:
            parsed[key] = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise UsageError(f"--hyperparams {item!r}: its value is not YAML ({' '.join(str(error).split())})") from None
    return parsed


class _StoreHyperparams(argparse.Action):
    def __call__(self, parser, namespace, values, option_string=None):
        try:
            setattr(namespace, self.dest, parse_hyperparams(values))
        except UsageError as error:
            parser.error(str(error))


class _Removed(argparse.Action):
    """An option of the earlier train.py: refused with where its value lives now."""

    def __call__(self, parser, namespace, values, option_string=None):
        moved = REMOVED_OPTIONS[option_string]
        if moved is None:
            where = "the run directory is named <env>__<algo>__<seed>__<time>, or give --run-dir"
        elif moved.startswith("--"):
            where = f"use {moved}"
        elif moved == "the env id":
            where = ("the interface is a registered env id now (--env Floating3RJointRate-v1, "
                     "Floating3RCameraRate-v1, ...)")
        else:
            where = (f"hyperparameters live in the YAML recipe: give --hyperparams {moved.split()[0]}:<value>, "
                     "or edit a copy of the recipe and pass it with --conf-file")
        parser.error(f"{option_string} is gone ({where})")


def build_parser(description: str = "", prog: str | None = None) -> argparse.ArgumentParser:
    """argparse options made from the fields of :class:`Config`, with their help lines and ranges,
    and the earlier options (:data:`REMOVED_OPTIONS`) refused with a pointer to their new home."""
    parser = ArgumentParser(prog=prog, description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    hints = typing.get_type_hints(Config)
    for field in dataclasses.fields(Config):
        kind = hints[field.name]
        inner = [t for t in typing.get_args(kind) if t is not type(None)]
        base = inner[0] if inner else kind
        bounds = field.metadata.get("bounds")
        accepted = f"; {bounds.describe()}" if bounds is not None else ""
        if field.default is None:
            help_text = field.metadata["help"] + (f" ({accepted[2:]})" if accepted else "")
        else:
            help_text = f"{field.metadata['help']} (default: {field.default}{accepted})"
        flags = (option_name(field.name), *field.metadata["flags"])
        if base is bool:
            parser.add_argument(*flags, dest=field.name, action=argparse.BooleanOptionalAction,
                                default=field.default, help=help_text)
        elif field.name == "hyperparams":
            parser.add_argument(*flags, dest=field.name, nargs="+", action=_StoreHyperparams, default=None,
                                metavar="KEY:VALUE", help=help_text)
        else:
            parse = _parse_bounded(bounds) if bounds is not None else str
            parser.add_argument(*flags, dest=field.name, type=parse, default=field.default,
                                help=help_text, choices=field.metadata.get("choices"))
    for flag in REMOVED_OPTIONS:
        parser.add_argument(flag, nargs="?", action=_Removed, default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    return parser


def recipe_file(algo: str, conf_file: str | None = None) -> Path:
    """``conf_file``, or the shipped ``hyperparams/<algo>.yml``: in the installed package (a wheel
    maps ``hyperparams/`` to ``f3r_train/hyperparams``) or, on a clone or an editable install, in
    the repository's ``hyperparams/``."""
    if conf_file is not None:
        return Path(conf_file)
    package = Path(__file__).resolve().parent
    candidates = (package / "hyperparams" / f"{algo}.yml", package.parent / "hyperparams" / f"{algo}.yml")
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise UsageError(f"--algo {algo}: no shipped recipe hyperparams/{algo}.yml; give --conf-file")


def _read_recipe(path: Path, env_id: str) -> dict[str, Any]:
    if not path.is_file():
        raise UsageError(f"--conf-file {path}: no such file")
    try:
        recipes = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise UsageError(f"--conf-file {path}: not a readable YAML recipe ({' '.join(str(error).split())})") from None
    if not isinstance(recipes, dict):
        raise UsageError(f"--conf-file {path}: not a recipe file (a mapping of env id -> hyperparameters)")
    if env_id not in recipes:
        raise UsageError(f"--env {env_id}: no entry in {path}; its env ids are {', '.join(sorted(map(str, recipes)))}")
    entry = recipes[env_id]
    if not isinstance(entry, dict):
        raise UsageError(f"--conf-file {path}: the entry {env_id} is not a mapping of hyperparameters")
    return dict(entry)


def _check_entry(entry: dict[str, Any], where: str) -> None:
    for key, bounds in HYPERPARAMETER_BOUNDS.items():
        if key not in entry:
            continue
        value = entry[key]
        if key == "ent_coef" and isinstance(value, str) and value.startswith("auto"):
            continue
        if isinstance(value, str) and value.startswith("lin_"):
            value = value[len("lin_"):]
        try:
            bounds.check(key, value)
        except ValueError as error:
            raise UsageError(f"{error} ({where})") from None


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


def resolve(config: Config) -> Recipe:
    """The recipe entry for the env id with ``--hyperparams`` applied, validated with the options:
    ``UsageError`` naming the option or recipe key and what it accepts, before anything is written."""
    for name, field in _FIELDS.items():
        value = getattr(config, name)
        bounds, choices = field.metadata.get("bounds"), field.metadata.get("choices")
        if bounds is not None and value is not None:
            try:
                setattr(config, name, bounds.check(option_name(name), value))
            except ValueError as error:
                raise UsageError(str(error)) from None
        if choices is not None and value not in choices:
            raise UsageError(f"{option_name(name)} must be one of {', '.join(choices)}; got {value!r}")
    if config.env_id not in gymnasium.registry:
        known = ", ".join(sorted(k for k in gymnasium.registry if k.startswith("Floating3R")))
        raise UsageError(f"--env {config.env_id}: not a registered env id; the Floating3R ids are {known}")
    path = recipe_file(config.algo, config.conf_file)
    entry = _read_recipe(path, config.env_id)
    entry.update(config.hyperparams or {})
    if config.n_timesteps is not None:
        entry["n_timesteps"] = config.n_timesteps
    if "n_timesteps" not in entry:
        raise UsageError(f"{path}: the entry {config.env_id} has no n_timesteps; give --n-timesteps")
    _check_entry(entry, f"{path}, {config.env_id}" + (", --hyperparams" if config.hyperparams else ""))
    recipe = Recipe(file=path, entry=entry)
    if not (0 <= config.seed and config.seed + recipe.n_envs <= seeds.TRAINING.stop):
        raise UsageError(f"--seed {config.seed} with {recipe.n_envs} envs breaks the seed rule: {SEED_RULE}")
    if "n_steps" in entry and "batch_size" in entry and int(entry["batch_size"]) > int(entry["n_steps"]) * recipe.n_envs:
        raise UsageError(f"batch_size {entry['batch_size']} is larger than a rollout (n_steps {entry['n_steps']} x "
                         f"n_envs {recipe.n_envs}) ({path}, {config.env_id})")
    if config.run_dir:
        check_output_path("--run-dir", Path(config.run_dir), folder=True)
    else:
        check_output_path("--runs-dir", Path(config.runs_dir), folder=True)
    if config.export:
        check_output_path("--export", Path(config.export), folder=True)
    return recipe

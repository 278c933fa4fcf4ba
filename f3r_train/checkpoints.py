"""Models on disk: saving a model with its normalization statistics as one set, and checking a
checkpoint before ``--resume`` continues from it.

A model is saved as ``<name>.zip`` with its VecNormalize statistics ``<name>_vecnormalize.pkl``
beside it (:func:`agents.ppo.vecnormalize_path`), through :func:`f3r_eval.files.replacing_together`:
the statistics move into place first and the model last, the old set moved aside before, so a crash
at any moment leaves the old complete set or the new complete set (or, for the instant between
the moves, no model and the old set in ``<name>.zip.previous/``, restored by the next save or the
next run in that folder). A run therefore never loses more than what it trained since its last
checkpoint.
"""

from __future__ import annotations

import pickle
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np

from agents.ppo import check_interface, vecnormalize_path
from f3r_eval.files import replacing_together, restore_interrupted
from f3r_train.config import MODEL_OPTIONS, Config, UsageError, option_name

__all__ = ["save_model", "restore_model", "checkpoint_interface", "inspect_checkpoint", "load_statistics",
           "check_resume_options", "check_resume_length", "check_spaces"]


def save_model(model, path: str | Path) -> None:
    """``model`` to ``path`` (.zip) and its VecNormalize statistics beside it (none if it has no
    VecNormalize: a stale file of that name goes), as one set (module docstring)."""
    path = Path(path)
    norm = model.get_vec_normalize_env()
    with replacing_together([vecnormalize_path(path), path]) as (tmp_norm, tmp_model):
        model.save(tmp_model)  # the temporary name ends in .tmp: SB3 appends .zip only to a suffix-less one
        if norm is None:
            tmp_norm.unlink()
        else:
            norm.save(tmp_norm)


def restore_model(path: str | Path) -> bool:
    """Put back the set a :func:`save_model` of ``path`` that was killed half-way had moved aside."""
    path = Path(path)
    return restore_interrupted([vecnormalize_path(path), path])


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def inspect_checkpoint(path: str | Path) -> dict[str, Any]:
    """The saved data of the PPO model at ``path`` (its ``f3r_interface`` checked), or a
    ``UsageError`` naming the file and what is wrong with it: missing, not a zip, a damaged
    (e.g. truncated) zip, a zip that is no Stable-Baselines3 model, a model of another algorithm,
    an unknown policy interface."""
    path = Path(path)
    label = f"--resume {path}"
    if not path.exists():
        raise UsageError(f"{label}: no such file")
    if not path.is_file():
        raise UsageError(f"{label}: not a file")
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            broken = archive.testzip()
    except zipfile.BadZipFile:
        with open(path, "rb") as f:
            head = f.read(4)
        if head == b"PK\x03\x04":
            raise UsageError(f"{label}: a damaged zip file (truncated or corrupt: its index cannot be read)") from None
        raise UsageError(f"{label}: not a zip file (train.py's checkpoints are .zip archives of a PPO model)") from None
    except (OSError, EOFError, zlib.error, NotImplementedError, ValueError) as error:
        raise UsageError(f"{label}: a damaged zip file ({_one_line(error)})") from None
    if broken is not None:
        raise UsageError(f"{label}: a damaged zip file ({broken} fails its CRC check)")
    missing = sorted({"data", "policy.pth"} - names)
    if missing:
        raise UsageError(f"{label}: not a Stable-Baselines3 model (no {' or '.join(missing)} in the zip)")

    import warnings

    from stable_baselines3.common.policies import ActorCriticPolicy
    from stable_baselines3.common.save_util import load_from_zip_file

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            data = load_from_zip_file(path, device="cpu", load_data=True)[0] or {}
    except Exception as error:  # anything SB3 or torch raise on a file they cannot read
        raise UsageError(f"{label}: its model data cannot be read ({type(error).__name__}: {_one_line(error)})") from None
    # SB3 only warns about an entry it cannot deserialize, and leaves it out: fatal for the entries needed here
    failed = [_one_line(w.message) for w in caught if "Could not deserialize" in str(w.message)]
    if failed and not all(k in data for k in ("policy_class", "observation_space", "action_space")):
        raise UsageError(f"{label}: its model data cannot be read ({failed[0]})")
    policy_class = data.get("policy_class")
    if not (isinstance(policy_class, type) and issubclass(policy_class, ActorCriticPolicy)):
        name = getattr(policy_class, "__name__", policy_class)
        raise UsageError(f"{label}: not a PPO model (its policy is {name}, not an actor-critic policy); "
                         "train.py continues only PPO checkpoints")
    missing = [key for key in ("n_steps", "clip_range", "n_epochs") if key not in data]
    if missing:
        raise UsageError(f"{label}: not a PPO model (no {', '.join(missing)}: another algorithm's); "
                         "train.py continues only PPO checkpoints")
    for key in ("observation_space", "action_space"):
        if key not in data:
            raise UsageError(f"{label}: not a complete Stable-Baselines3 model (no {key})")
    try:
        data["f3r_interface"] = check_interface(data.get("f3r_interface"), "its f3r_interface")
    except ValueError as error:
        raise UsageError(f"{label}: {_one_line(error)}") from None
    return data


def checkpoint_interface(path: str | Path) -> dict[str, Any]:
    """The policy interface (``f3r_interface``) saved in a model zip, read without building the
    model and checked (:func:`agents.ppo.check_interface`: torques for a zip that has none)."""
    return inspect_checkpoint(path)["f3r_interface"]


def check_spaces(path: str | Path, data: dict[str, Any], env) -> None:
    """The checkpoint's observation and action spaces are those of ``env`` (the training env
    through the checkpoint's interface): a model trained on another env is refused."""
    for key in ("observation_space", "action_space"):
        saved, wanted = data[key], getattr(env, key)
        if getattr(saved, "shape", None) != wanted.shape:
            raise UsageError(f"--resume {path}: trained on another env ({key} of shape "
                             f"{getattr(saved, 'shape', saved)}, this env's is {wanted.shape})")


def load_statistics(path: str | Path, observation_shape: tuple[int, ...]):
    """The VecNormalize statistics beside the checkpoint ``path`` (None if there are none), read
    and checked: ``UsageError`` naming the file if it is unreadable or for another observation."""
    norm = vecnormalize_path(path)
    if not norm.exists():
        return None
    from stable_baselines3.common.vec_env import VecNormalize

    try:
        with open(norm, "rb") as f:
            stats = pickle.load(f)
    except Exception as error:  # unpickling garbage raises almost anything
        raise UsageError(f"--resume {path}: its statistics {norm} cannot be read "
                         f"({type(error).__name__}: {_one_line(error)})") from None
    if not isinstance(stats, VecNormalize):
        raise UsageError(f"--resume {path}: its statistics {norm} are not VecNormalize statistics "
                         f"(a {type(stats).__name__})")
    state = vars(stats)  # an unpickled VecNormalize has no venv yet: its __getattr__ would recurse
    if "norm_obs" not in state:
        raise UsageError(f"--resume {path}: its statistics {norm} are incomplete (no norm_obs)")
    shape = np.shape(getattr(state.get("obs_rms"), "mean", None))
    if state["norm_obs"] and tuple(shape) != tuple(observation_shape):
        raise UsageError(f"--resume {path}: its statistics {norm} are for observations of shape {tuple(shape)}, "
                         f"the model's are {tuple(observation_shape)}")
    return stats


def check_resume_options(config: Config, interface: dict[str, Any]) -> None:
    """Explicit options that a checkpoint fixes: the interface ones must agree with it, the PPO ones
    are refused (PPO.load would silently ignore them)."""
    given = [name for name in MODEL_OPTIONS if getattr(config, name) is not None]
    if given:
        raise UsageError(f"--resume {config.resume}: {', '.join(option_name(g) for g in given)} "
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
        raise UsageError(f"--resume {config.resume}: the checkpoint was trained through another interface: "
                         f"{'; '.join(wrong)}; leave these options out to continue with the checkpoint's")


def check_resume_length(path: str | Path, data: dict[str, Any], total_timesteps: int, n_envs: int) -> None:
    """A resume that has something to train: ``total_timesteps`` (which counts the checkpoint's
    steps) above the steps the checkpoint has, and its minibatch (``batch_size``, which the
    checkpoint fixes) no larger than the rollout the run's ``n_envs`` make of its ``n_steps``.
    ``UsageError`` naming the option otherwise."""
    trained = int(data.get("num_timesteps") or 0)
    if total_timesteps <= trained:
        raise UsageError(f"--total-timesteps {total_timesteps} is not above the {trained} steps --resume {path} has "
                         f"trained (the total counts them): give more than {trained}")
    n_steps, batch = int(data["n_steps"]), int(data.get("batch_size") or 0)
    if batch > n_steps * n_envs:
        raise UsageError(f"--n-envs {n_envs} makes a rollout of {n_steps * n_envs} steps (the checkpoint's n_steps "
                         f"{n_steps} x {n_envs}), smaller than its batch size {batch}: give --n-envs at least "
                         f"{-(-batch // n_steps)}")

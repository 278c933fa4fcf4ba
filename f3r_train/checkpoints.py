"""Models on disk: every model a run keeps is a run folder in rl-zoo3's layout, written as one set.

A model set is a folder holding ``<env id>.zip`` (the model) and ``<env id>/`` with the run's
``config.yml`` (the recipe entry, as rl-zoo3 writes it), ``args.yml`` (``env``, ``algo``, ``seed``)
and, for a recipe that normalizes, ``vecnormalize.pkl``: what :class:`agents.zoo.ZooAgent` and
``python -m rl_zoo3.enjoy`` load. The run writes ``final/``, ``best/``, ``interrupted/`` and
``checkpoints/<steps>_steps/`` so; each goes through :func:`f3r_eval.files.replacing_folder`,
so a crash at any moment leaves the old complete set or the new complete set, and a run never
loses more than what it trained since its last checkpoint. ``--resume`` takes such a set's model.
"""

from __future__ import annotations

import json
import zipfile
import zlib
from collections import OrderedDict
from pathlib import Path
from typing import Any

import yaml

from f3r_eval.files import replacing_folder
from f3r_train.config import UsageError

__all__ = ["save_set", "set_model", "read_set", "check_resume", "saved_config"]


def saved_config(entry: dict[str, Any]) -> OrderedDict:
    """The recipe entry as rl-zoo3 saves it in ``config.yml`` (keys sorted)."""
    return OrderedDict((key, entry[key]) for key in sorted(entry))


def set_model(folder: str | Path, env_id: str) -> Path:
    """The model file of the set ``folder``: ``<folder>/<env id>.zip``."""
    return Path(folder) / f"{env_id}.zip"


def save_set(model, folder: str | Path, env_id: str, entry: dict[str, Any], args: dict[str, Any],
             normalize: bool) -> Path:
    """``model`` as the run folder ``folder`` (module docstring), replacing it as one set; returns
    the model's path. ``normalize``: the recipe normalizes (its statistics are saved with it)."""
    folder = Path(folder)
    with replacing_folder(folder) as tmp:
        files = tmp / env_id
        files.mkdir()
        model.save(set_model(tmp, env_id))
        (files / "config.yml").write_text(yaml.dump(saved_config(entry)))
        (files / "args.yml").write_text(yaml.dump(OrderedDict(sorted(args.items()))))
        norm = model.get_vec_normalize_env()
        if normalize and norm is not None:
            norm.save(str(files / "vecnormalize.pkl"))
    return set_model(folder, env_id)


def _one_line(error: BaseException) -> str:
    return " ".join(str(error).split()) or type(error).__name__


def read_set(path: str | Path) -> dict[str, Any]:
    """The model set of the model zip ``path`` (or of its folder): ``model``, ``env_id``, ``algo``,
    ``config`` (its config.yml entry) and ``num_timesteps``, checked: ``UsageError`` naming the file
    and what is wrong (missing, no zip, a damaged zip, not a model, no run files beside it)."""
    path = Path(path)
    label = f"--resume {path}"
    if path.is_dir():
        models = sorted(path.glob("*.zip"))
        if len(models) != 1:
            raise UsageError(f"{label}: a folder without exactly one model .zip (a checkpoint is "
                             "checkpoints/<steps>_steps/<env>.zip)")
        path = models[0]
    if not path.exists():
        raise UsageError(f"{label}: no such file")
    if not path.is_file():
        raise UsageError(f"{label}: not a file")
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            broken = archive.testzip()
            data = archive.read("data").decode("utf-8") if "data" in names else None
    except zipfile.BadZipFile:
        raise UsageError(f"{label}: not a zip file, or a damaged one (a model is the .zip SB3 saves)") from None
    except (OSError, EOFError, zlib.error, NotImplementedError, ValueError, UnicodeDecodeError) as error:
        raise UsageError(f"{label}: a damaged zip file ({_one_line(error)})") from None
    if broken is not None:
        raise UsageError(f"{label}: a damaged zip file ({broken} fails its CRC check)")
    missing = sorted({"data", "policy.pth"} - names)
    if missing:
        raise UsageError(f"{label}: not a Stable-Baselines3 model (no {' or '.join(missing)} in the zip)")
    files = path.with_suffix("")
    try:
        config = yaml.unsafe_load((files / "config.yml").read_text())  # rl-zoo3 writes an OrderedDict tag
        args = yaml.unsafe_load((files / "args.yml").read_text())
    except FileNotFoundError as error:
        raise UsageError(f"{label}: no run files beside it ({error.filename} is missing; a checkpoint is a "
                         "run folder: <env>.zip and <env>/config.yml, args.yml)") from None
    except (OSError, yaml.YAMLError) as error:
        raise UsageError(f"{label}: its run files cannot be read ({_one_line(error)})") from None
    if not isinstance(config, dict) or not isinstance(args, dict) or "env" not in args or "algo" not in args:
        raise UsageError(f"{label}: its run files are not a run's ({files}/args.yml names no env and algo)")
    try:
        steps = int(json.loads(data)["num_timesteps"])
    except (ValueError, KeyError, TypeError):
        raise UsageError(f"{label}: its model data has no step count (num_timesteps)") from None
    return {"model": path, "env_id": str(args["env"]), "algo": str(args["algo"]), "config": dict(config),
            "num_timesteps": steps, "files": files}


def check_resume(found: dict[str, Any], env_id: str, algo: str, entry: dict[str, Any]) -> None:
    """The checkpoint ``found`` (:func:`read_set`) continues this run: the same env id, algorithm
    and recipe (any key but ``n_timesteps``), and fewer steps than the run is to reach."""
    label = f"--resume {found['model']}"
    if found["env_id"] != env_id or found["algo"] != algo:
        raise UsageError(f"{label}: a {found['algo']} run of {found['env_id']}, not {algo} on {env_id} "
                         f"(give --env {found['env_id']} --algo {found['algo']})")
    differ = sorted(key for key in set(found["config"]) | set(entry) if key != "n_timesteps"
                    and found["config"].get(key) != entry.get(key))
    if differ:
        shown = ", ".join(f"{key} {found['config'].get(key)!r} there, {entry.get(key)!r} here" for key in differ)
        raise UsageError(f"{label}: trained with another recipe ({shown}); a resumed run keeps its recipe")
    if found["config"].get("normalize") and not (found["files"] / "vecnormalize.pkl").is_file():
        raise UsageError(f"{label}: its VecNormalize statistics {found['files'] / 'vecnormalize.pkl'} are missing "
                         "(the recipe normalizes; a checkpoint is saved with its statistics)")
    total = int(float(entry["n_timesteps"]))
    if found["num_timesteps"] >= total:
        raise UsageError(f"{label}: has {found['num_timesteps']} steps already; give --n-timesteps more than that "
                         "(the total the resumed run is to reach)")

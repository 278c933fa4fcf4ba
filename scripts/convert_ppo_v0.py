"""Convert the earlier default PPO (``f3r_train``'s run) into the rl-zoo3 layout that :class:`agents.zoo.ZooAgent` loads.

The source is ``agents/policies/ppo_floating3r.zip`` (its record ``ppo_floating3r.json``; the
benchmark's ``ppo-v0`` through :class:`agents.ppo.PPOAgent`). What it writes:

- ``agents/policies/ppo_v0/Floating3RCameraRate-v0.zip``: the same model zip, every member copied
  byte for byte (the weights ``policy.pth``, the optimizer, ``pytorch_variables.pth``, the versions)
  except ``data``, from which only the ``f3r_interface`` entry is taken out (what it said is now the
  run's ``config.yml``: the env id, its ``max_camera_rate`` and the observation wrappers). The
  policy is still :class:`agents.ppo_policy.CentredMlpPolicy` on the 11-value observation;
- ``agents/policies/ppo_v0/Floating3RCameraRate-v0/config.yml``: the hyperparams entry that
  ``python -m rl_zoo3.train --conf-file`` would take to train it again (the record's
  hyperparameters, the policy class and its keywords read from the zip, the env's keywords, and
  ``env_wrapper``: :class:`f3r_env.interfaces.FineSight` at the interface's ``fine_scale``, then
  :class:`f3r_env.interfaces.KeepObservation` of the interface's ``inputs`` and the two fine-sight
  entries: the observation the policy saw, in its order). ``normalize`` normalizes the reward
  only, as training did (no ``vecnormalize.pkl``: acting, nothing normalizes the observation, as
  PPOAgent did not: the record's ``normalize_obs`` is false);
- ``.../args.yml``: the zoo's arguments of such a run (algorithm, env id, seed, steps, threads);
- ``agents/policies/ppo_v0.json``: the record, the source record's provenance fields copied and
  the conversion described (source and output hashes, this command).

The interface is checked to be the one this layout reproduces (``camera_rate``, the 9 inputs of
``agents.ppo.CAMERA_RATE_INPUTS``, a fine scale, no observation normalization); anything else is
refused. After writing, both zips are loaded and their policies' parameters compared (identical,
or the script fails). The output is a function of the source files only (no dates), so a second
run rewrites the same bytes; ``--check`` compares instead of writing (exit status 1 if anything
differs).

Usage::

    python scripts/convert_ppo_v0.py            # writes agents/policies/ppo_v0/ and ppo_v0.json
    python scripts/convert_ppo_v0.py --check    # the committed files are what it would write
"""

from __future__ import annotations

import argparse
import hashlib
import io
import json
import sys
import zipfile
from collections import OrderedDict
from pathlib import Path
from typing import Any

import yaml

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ROOT / "agents" / "policies"
SOURCE = POLICIES / "ppo_floating3r.zip"
OUT = POLICIES / "ppo_v0"
ENV_ID = "Floating3RCameraRate-v0"
COMMAND = "python scripts/convert_ppo_v0.py"
INPUTS = (0, 1, 2, 6, 7, 8, 9, 10, 11)
"""The env observation entries the policy reads (``agents.ppo.CAMERA_RATE_INPUTS``, copied: this
script does not import agents.ppo, which is to be retired)."""
PROVENANCE = ("command", "seed", "env_id", "resumed_from", "start_timesteps", "num_timesteps", "interrupted",
              "wall_time_s", "learn_time_s", "steps_per_s", "date", "versions", "machine", "hyperparameters",
              "model", "last_eval", "reruns")
"""The source record's fields about how the policy was trained, copied into the new record."""
RESULTS = ("held_out", "check")
"""The source record's evaluation results (measured through PPOAgent), copied as they are."""
HEADER = ("# Written by scripts/convert_ppo_v0.py from agents/policies/ppo_floating3r.zip and its record: {what}\n"
          "# The policy was trained by f3r_train (python train.py), not by rl_zoo3.train.\n")


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _fail(message: str) -> None:
    raise SystemExit(f"convert_ppo_v0: {message}")


def read_source(source: Path) -> tuple[bytes, dict[str, Any], dict[str, Any]]:
    """The source zip's bytes, its ``data`` JSON and its record (``<stem>.json``), checked."""
    raw = source.read_bytes()
    with zipfile.ZipFile(io.BytesIO(raw)) as archive:
        data = json.loads(archive.read("data"))
    record_path = source.with_suffix(".json")
    record = json.loads(record_path.read_text())
    interface = data.get("f3r_interface")
    if not isinstance(interface, dict) or interface.get("mode") != "camera_rate":
        _fail(f"{source}: f3r_interface must be a camera_rate interface, got {interface!r}")
    if tuple(interface.get("inputs") or ()) != INPUTS or not interface.get("fine_scale"):
        _fail(f"{source}: f3r_interface must read the inputs {list(INPUTS)} plus fine-sight entries, got {interface!r}")
    if record.get("hyperparameters", {}).get("normalize_obs") is not False:
        _fail(f"{record_path}: hyperparameters.normalize_obs must be false (this layout has no observation statistics)")
    return raw, data, record


def converted_zip(raw: bytes, data: dict[str, Any]) -> bytes:
    """The model zip with ``f3r_interface`` taken out of ``data``, every other member copied as it is
    (same order, names, dates and compression)."""
    data = {key: value for key, value in data.items() if key != "f3r_interface"}
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(raw)) as source, zipfile.ZipFile(out, "w") as target:
        for info in source.infolist():
            content = source.read(info)
            if info.filename == "data":
                content = json.dumps(data, indent=4).encode()  # SB3's own layout of the member
            target.writestr(info, content, compress_type=info.compress_type)
    return out.getvalue()


def _policy_kwargs_text(policy_kwargs: dict[str, Any]) -> str:
    """The policy keywords as the zoo's ``policy_kwargs`` string (evaluated by rl_zoo3 with ``nn``
    being ``torch.nn``)."""
    parts = []
    for key, value in policy_kwargs.items():
        if isinstance(value, type) and value.__module__.startswith("torch.nn"):
            text = f"nn.{value.__name__}"
        elif isinstance(value, dict) and all(isinstance(k, str) for k in value):
            text = "dict(" + ", ".join(f"{k}={v!r}" for k, v in value.items()) + ")"
        else:
            text = repr(value)
        parts.append(f"{key}={text}")
    return "dict(" + ", ".join(parts) + ")"


def config_entry(record: dict[str, Any], interface: dict[str, Any], policy_kwargs: dict[str, Any],
                 policy_class: str) -> OrderedDict:
    """The zoo's hyperparams entry of the run (keys sorted, as rl_zoo3 saves config.yml)."""
    h = record["hyperparameters"]
    if h.get("lr_schedule") != "linear":
        _fail(f"the record's lr_schedule must be linear (the zoo's lin_<rate>), got {h.get('lr_schedule')!r}")
    if h.get("normalize_reward") is not True:
        _fail(f"the record's normalize_reward must be true, got {h.get('normalize_reward')!r}")
    entry = {
        "batch_size": h["batch_size"], "clip_range": h["clip_range"], "ent_coef": h["ent_coef"],
        "env_kwargs": {**h.get("env_kwargs", {}), "max_camera_rate": float(interface["rate_max"])},
        "env_wrapper": [{"f3r_env.interfaces.FineSight": {"scale": float(interface["fine_scale"])}},
                        {"f3r_env.interfaces.KeepObservation": {"indices": [*INPUTS, 18, 19]}}],  # 18, 19: FineSight's
        "gae_lambda": h["gae_lambda"], "gamma": h["gamma"], "learning_rate": f"lin_{h['learning_rate']:g}",
        "max_grad_norm": h["max_grad_norm"], "n_envs": h["n_envs"], "n_epochs": h["n_epochs"],
        "n_steps": h["n_steps"], "n_timesteps": float(h["total_timesteps"]),
        "normalize": f"{{'norm_obs': False, 'norm_reward': True, 'clip_obs': {float(h['clip_obs'])!r}}}",
        "policy": policy_class, "policy_kwargs": _policy_kwargs_text(policy_kwargs), "vf_coef": h["vf_coef"],
    }
    return OrderedDict(sorted(entry.items()))


def args_entry(record: dict[str, Any]) -> OrderedDict:
    h = record["hyperparameters"]
    return OrderedDict(sorted({
        "algo": "ppo", "env": ENV_ID, "env_kwargs": None, "gym_packages": ["f3r_env"],
        "n_timesteps": int(h["total_timesteps"]), "num_threads": int(h["torch_threads"]), "seed": int(record["seed"]),
        "vec_env": h["vec_env"], "eval_freq": -1, "verbose": 0}.items()))


def _yaml(header: str, entry: OrderedDict) -> bytes:
    return (header + yaml.dump(entry)).encode()


def new_record(record: dict[str, Any], source_raw: bytes, files: dict[str, bytes]) -> dict[str, Any]:
    h = record["hyperparameters"]
    out: dict[str, Any] = {
        "policy": f"agents/policies/ppo_v0/{ENV_ID}.zip",
        "run_files": f"agents/policies/ppo_v0/{ENV_ID}/ (config.yml, args.yml: written by scripts/convert_ppo_v0.py; "
                     "no vecnormalize.pkl: the observation is not normalized)",
        "agent": "agents.zoo:ppo_v0_agent",
        "agent_on_the_camera_sensor": "agents.zoo:searching_ppo_v0",
        "benchmark_name": "ppo-v0",
        "interface": (f"camera-rate commands ({ENV_ID}, max {h['rate_max']:g} rad/s about the camera's x and y axes, "
                      "the sight feed-forward on), realised agent-side as torques by the env's own "
                      "f3r_env.interfaces.CameraRateServo from the observation; acts on Floating3R-v0"),
        "reads": (f"the ideal 18-value observation; the policy sees FineSight (scale {h['fine_scale']:g}) of its line "
                  f"of sight and its entries {list(INPUTS)} (line of sight, joint angles' sin and cos; "
                  "f3r_env.interfaces.KeepObservation), not normalized; on the camera sensor through the search "
                  "wrapper (agents.search.sensed_as_ideal, the line of sight's rate a fixed target's)"),
        "uses_model": "a learned policy on the nominal model's camera-rate layer",
        "privileged": False,
        "algorithm": (f"PPO (stable-baselines3 {record['versions']['stable_baselines3']}, torch "
                      f"{record['versions']['torch']}, gymnasium {record['versions']['gymnasium']}, MuJoCo "
                      f"{record['versions']['mujoco']}), agents.ppo_policy.CentredMlpPolicy {h['net_arch']}, "
                      "trained by f3r_train (train.py), reward normalized (VecNormalize norm_reward), observation not"),
        "command": record["command"],
        "steps": record["num_timesteps"],
        "training_seed": record["seed"],
        "wall_time_s": record["wall_time_s"],
        "machine": record["machine"],
        "converted_from": {
            "policy": "agents/policies/ppo_floating3r.zip",
            "record": "agents/policies/ppo_floating3r.json",
            "sha256": sha256(source_raw),
            "by": COMMAND,
            "what": ("the model zip's members copied byte for byte (policy.pth: the same weights), its data without "
                     "the f3r_interface entry, whose content config.yml now declares: env Floating3RCameraRate-v0 "
                     "with max_camera_rate, FineSight(scale=fine_scale) then KeepObservation(indices=inputs + the two "
                     "fine-sight entries); the parameters of the two zips' policies checked identical"),
            "acts_as": ("agents.zoo:ppo_v0_agent gives agents.ppo.PPOAgent(ppo_floating3r.zip)'s actions bit for "
                        "bit, and agents.zoo:searching_ppo_v0 agents.ppo:searching_ppo's "
                        "(tests/test_zoo_shipped_policies.py)"),
            "sha256_written": {name: sha256(content) for name, content in files.items()},
        },
        "training": {key: record[key] for key in PROVENANCE if key in record},
    }
    for key in RESULTS:
        if key in record:
            out[key] = record[key]
    out["results_measured_by"] = ("held_out and check are the source record's, measured through agents.ppo.PPOAgent "
                                  "(python -m agents.ppo --document), copied: this agent acts the same, bit for bit")
    return out


def convert(source: Path = SOURCE, out: Path = OUT) -> dict[Path, bytes]:
    """Every output file -> its bytes (nothing written)."""
    raw, data, record = read_source(source)
    from stable_baselines3 import PPO  # torch comes in here

    model = PPO.load(source, device="cpu")
    policy_class = f"{model.policy_class.__module__}.{model.policy_class.__qualname__}"
    model_bytes = converted_zip(raw, data)
    run = out / ENV_ID
    config = _yaml(HEADER.format(what="the hyperparams entry that would train it with rl_zoo3.train "
                                      "(the observation wrappers: what the policy saw)"),
                   config_entry(record, data["f3r_interface"], model.policy_kwargs, policy_class))
    args = _yaml(HEADER.format(what="the rl_zoo3.train arguments of such a run"), args_entry(record))
    files = {out / f"{ENV_ID}.zip": model_bytes, run / "config.yml": config, run / "args.yml": args}
    names = {str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path): content
             for path, content in files.items()}
    record_path = out.parent / f"{out.name}.json"
    files[record_path] = (json.dumps(new_record(record, raw, names), indent=1) + "\n").encode()
    converted = PPO.load(io.BytesIO(model_bytes), device="cpu")
    mine, theirs = converted.policy.state_dict(), model.policy.state_dict()
    if mine.keys() != theirs.keys() or any(not (mine[k] == theirs[k]).all() for k in mine):
        _fail("the converted zip's policy parameters differ from the source's")
    if converted.observation_space != model.observation_space or converted.observation_space.shape != (11,):
        _fail(f"the converted zip's observation space is {converted.observation_space}, not the source's 11 values")
    return files


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python scripts/convert_ppo_v0.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare with the files on disk instead of writing")
    args = parser.parse_args(argv)
    files = convert()
    if args.check:
        stale = [str(path) for path, content in files.items() if not path.is_file() or path.read_bytes() != content]
        for path in stale:
            print(f"differs: {path}", file=sys.stderr)
        print("up to date" if not stale else f"{len(stale)} file(s) differ")
        return 1 if stale else 0
    for path, content in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
        print(f"wrote {path.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

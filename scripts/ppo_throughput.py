#!/usr/bin/env python
"""Training throughput of train.py (env steps per second of the whole PPO loop: rollouts + updates).

    python scripts/ppo_throughput.py                 # the grid below, 40k steps each
    python scripts/ppo_throughput.py --steps 20000 --only "n_envs=8,vec_env=dummy,torch_threads=1"

Each setting runs the training command line (``python -m f3r_train``) in its own subprocess (fresh
torch thread pool) without evaluation, checkpoints, TensorBoard or progress bar, and reads steps/s
from its ``run_info.json``. The remaining hyperparameters (the interface among them) are the file's
defaults; the first setting is the file's own (agents/ppo_hyperparams.py, :data:`DEFAULT`), marked
``"default": true`` in the output. On a shared machine the figures move with the other load: run
it when the machine is quiet and compare settings within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from agents.ppo_hyperparams import hyperparams_for
from f3r_eval.cli import ArgumentParser
from f3r_eval.files import atomic_write_text
from f3r_train.config import Config, UsageError, check_output_path, option_name

SETTING_KEYS = ("n_envs", "vec_env", "torch_threads", "n_steps", "batch_size")
DEFAULT = {k: hyperparams_for("Floating3R-v0")[k] for k in SETTING_KEYS}
"""The hyperparameter file's setting: the grid's first row."""
ALTERNATIVES = [
    {"n_envs": 8, "vec_env": "dummy", "torch_threads": 1, "n_steps": 256, "batch_size": 256},
    {"n_envs": 8, "vec_env": "dummy", "torch_threads": 2, "n_steps": 256, "batch_size": 256},
    {"n_envs": 8, "vec_env": "subproc", "torch_threads": 1, "n_steps": 256, "batch_size": 256},
    {"n_envs": 2, "vec_env": "subproc", "torch_threads": 1, "n_steps": 1024, "batch_size": 256},
    {"n_envs": 4, "vec_env": "dummy", "torch_threads": 1, "n_steps": 512, "batch_size": 256},
    {"n_envs": 16, "vec_env": "dummy", "torch_threads": 1, "n_steps": 128, "batch_size": 256},
    {"n_envs": 8, "vec_env": "dummy", "torch_threads": 1, "n_steps": 256, "batch_size": 64},
    {"n_envs": 8, "vec_env": "dummy", "torch_threads": 1, "n_steps": 256, "batch_size": 512},
    {"n_envs": 16, "vec_env": "dummy", "torch_threads": 1, "n_steps": 128, "batch_size": 512},
]
GRID = [DEFAULT] + [setting for setting in ALTERNATIVES if setting != DEFAULT]


def _is_default(setting: dict) -> bool:
    """Whether ``setting`` is the hyperparameter file's entry for Floating3R-v0 (values compared as text)."""
    return all(str(DEFAULT[k]) == str(v) for k, v in setting.items())


def parse_setting(text: str) -> dict[str, str]:
    """``key=value,...`` (train.py option names among :data:`SETTING_KEYS`); UsageError otherwise."""
    setting = {}
    for item in text.split(","):
        key, sep, value = item.partition("=")
        key = key.strip().replace("-", "_")
        if not sep or key not in SETTING_KEYS:
            raise UsageError(f"--only: {item!r} is not key=value with a key among {', '.join(SETTING_KEYS)}")
        setting[key] = value.strip()
    return setting


def measure(setting: dict, steps: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        args = [sys.executable, "-m", "f3r_train", "--run-dir", tmp, "--total-timesteps", str(steps),
                "--eval-freq", "0", "--checkpoint-freq", "0", "--no-tensorboard", "--no-progress-bar"]
        for key, value in setting.items():
            args += [option_name(key), str(value)]
        result = subprocess.run(args, capture_output=True, text=True)
        if result.returncode != 0:
            last = (result.stderr.strip().splitlines() or [f"exit status {result.returncode}"])[-1]
            raise UsageError(f"the run {setting} failed: {last}")
        info = json.loads((Path(tmp) / "run_info.json").read_text())
    return {**setting, "default": _is_default(setting), "steps_per_s": info["steps_per_s"], "learn_time_s": info["learn_time_s"]}


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", default=40_000, help="env steps per setting")
    parser.add_argument("--only", default=None, help="one setting, 'key=value,...' (train.py option names)")
    parser.add_argument("--json", type=Path, default=None, help="also write the results to this JSON file")
    args = parser.parse_args(argv)
    steps_bounds = Config.__dataclass_fields__["total_timesteps"].metadata["bounds"]
    try:
        steps = steps_bounds.check("--steps", args.steps)
        grid = [parse_setting(args.only)] if args.only else GRID
        if args.json is not None:
            check_output_path("--json", args.json, folder=False)
        results = []
        print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}, {steps} steps per setting")
        for setting in grid:
            result = measure(setting, steps)
            results.append(result)
            print("  ".join(f"{k}={v}" for k, v in result.items()), flush=True)
    except (UsageError, ValueError) as error:
        parser.error(str(error))
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    if args.json:
        atomic_write_text(args.json, json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

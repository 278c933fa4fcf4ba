#!/usr/bin/env python
"""Training throughput of train.py (env steps per second of the whole PPO loop: rollouts + updates).

    python scripts/ppo_throughput.py                 # the grid below, 40k steps each
    python scripts/ppo_throughput.py --steps 20000 --only "n_envs=8,vec_env=dummy,torch_threads=1"

Each setting runs ``train.py`` in its own subprocess (fresh torch thread pool) without evaluation,
checkpoints, TensorBoard or progress bar, and reads steps/s from its ``run_info.json``. The
remaining hyperparameters (the interface among them) are the file's defaults; the first setting is
the file's own (agents/ppo_hyperparams.py, :data:`DEFAULT`), marked ``"default": true`` in the output. On a shared machine the figures move with the
other load: run it when the machine is quiet and compare settings within one run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from f3r_env.machine import atomic_write_text

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from agents.ppo_hyperparams import hyperparams_for  # noqa: E402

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


def measure(setting: dict, steps: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        args = [sys.executable, str(ROOT / "train.py"), "--run-dir", tmp, "--total-timesteps", str(steps),
                "--eval-freq", "0", "--checkpoint-freq", "0", "--no-tensorboard", "--no-progress-bar"]
        for key, value in setting.items():
            args += ["--" + key.replace("_", "-"), str(value)]
        subprocess.run(args, cwd=ROOT, check=True, capture_output=True, env={**os.environ})
        info = json.loads((Path(tmp) / "run_info.json").read_text())
    return {**setting, "default": _is_default(setting), "steps_per_s": info["steps_per_s"], "learn_time_s": info["learn_time_s"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=40_000, help="env steps per setting")
    parser.add_argument("--only", default=None, help="one setting, 'key=value,...' (train.py option names)")
    parser.add_argument("--json", default=None, help="also write the results to this JSON file")
    args = parser.parse_args()
    grid = GRID
    if args.only:
        setting = dict(item.split("=", 1) for item in args.only.split(","))
        grid = [setting]
    results = []
    print(f"{os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}, {args.steps} steps per setting")
    for setting in grid:
        result = measure(setting, args.steps)
        results.append(result)
        print("  ".join(f"{k}={v}" for k, v in result.items()), flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    if args.json:
        atomic_write_text(Path(args.json), json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()

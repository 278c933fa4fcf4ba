#!/usr/bin/env python
"""Compare train.py runs: their settings, evaluation history and a held-out evaluation of each.

    python scripts/ppo_variants.py runs/<run> [runs/<run> ...] [--episodes 100] [--json results/ppo/variants.json]

For each run directory: the interface and PPO settings it trained with (``config.json``'s
``resolved``), its steps and whether it was interrupted (``run_info.json``), the periodic
evaluation's success rate and median final error at each evaluation (``evaluations.npz``: 20
episodes, the first seeds of ``f3r_env.seeds.EVALUATION``), and the held-out evaluation of its last
model (``final_model.zip``, else ``interrupted_model.zip``, else the newest checkpoint, for a run
stopped before it wrote either) on the first ``episodes`` seeds of ``f3r_env.seeds.HELD_OUT``
(:func:`agents.evaluation.rollout`, the metrics of ``python -m agents.ppo --evaluate``, and the
seeds of the episodes not held). The runs in ``results/ppo/variants.json`` were made with the
``command`` each entry records (``python train.py`` options; ``docs/ppo.md``).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from agents.evaluation import rollout
from agents.ppo import PPOAgent
from f3r_eval.cli import ArgumentParser, int_in
from f3r_eval.files import atomic_write_text
from f3r_eval.machine import machine_info
from f3r_eval.seeds import HELD_OUT
from f3r_train.config import UsageError, check_output_path

SETTINGS = ("action_mode", "rate_max", "fine_scale", "normalize_obs", "log_std_init", "total_timesteps", "env_kwargs")


def _last_model(run: Path) -> tuple[Path, bool]:
    """The run's last model, and whether the run was stopped before its end."""
    for name, interrupted in (("final_model.zip", False), ("interrupted_model.zip", True)):
        if (run / name).exists():
            return run / name, interrupted
    checkpoints = sorted((run / "checkpoints").glob("ppo_*_steps.zip"), key=lambda p: int(p.stem.split("_")[1]))
    if not checkpoints:
        raise UsageError(f"{run}: no final_model.zip, interrupted_model.zip or checkpoint")
    return checkpoints[-1], True


def check_run(run: Path) -> None:
    """``run`` is a train.py run directory with what :func:`summarize_run` reads."""
    if not run.is_dir():
        raise UsageError(f"{run}: no such run directory")
    for name in ("config.json", "evaluations.npz"):
        if not (run / name).is_file():
            raise UsageError(f"{run}: no {name} (not a train.py run directory, or one run with --eval-freq 0)")
    _last_model(run)


def summarize_run(run: Path, episodes: int) -> dict:
    config = json.loads((run / "config.json").read_text())
    resolved, options = config["resolved"], config["config"]
    model, interrupted = _last_model(run)
    with np.load(run / "evaluations.npz") as evals:
        history = {"timesteps": [int(t) for t in evals["timesteps"]],
                   "success_rate": [float(x) for x in evals["success_rate"]],
                   "median_error_deg": [float(x) for x in evals["median_error_deg"]]}
    agent = PPOAgent(model)
    seeds = HELD_OUT[:episodes]
    start = time.perf_counter()
    summary = rollout(agent.predict, seeds)
    held_out = {**summary.as_dict(), "failed_seeds": [seed for seed, held in zip(summary.seeds, summary.held) if not held]}
    info_path = run / "run_info.json"
    info = json.loads(info_path.read_text()) if info_path.exists() else {}
    return {
        "run": run.name, "command": info.get("command"), "seed": options["seed"],
        "settings": {k: resolved.get(k) for k in SETTINGS},
        "model": model.name, "interrupted": interrupted, "num_timesteps": info.get("num_timesteps"),
        "eval_history": history,
        "held_out": held_out, "held_out_eval_s": round(time.perf_counter() - start, 1),
    }


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", type=Path, help="train.py run directories")
    parser.add_argument("--episodes", type=int_in(1, len(HELD_OUT)), default=100,
                        help=f"held-out episodes per run (1 to {len(HELD_OUT)})")
    parser.add_argument("--json", type=Path, default=None, help="write the comparison here")
    args = parser.parse_args(argv)
    try:  # everything checked before the first (long) evaluation
        if args.json is not None:
            check_output_path("--json", args.json, folder=False)
        for run in args.runs:
            check_run(run)
    except UsageError as error:
        parser.error(str(error))
    rows = []
    for run in args.runs:
        row = summarize_run(run, args.episodes)
        rows.append(row)
        s, h = row["settings"], row["held_out"]
        history = ", ".join(f"{t // 1000}k {100 * r:.0f} %" for t, r in zip(row["eval_history"]["timesteps"],
                                                                            row["eval_history"]["success_rate"]))
        print(f"{row['run']}: {s['action_mode']} rate_max {s['rate_max']} fine {s['fine_scale']} "
              f"log_std {s['log_std_init']} seed {row['seed']} ({row['model']}): held-out success "
              f"{100 * h['success_rate']:.0f} %, median {h['median_final_error_deg']:.3g} deg; eval {history}",
              flush=True)
    if args.json:
        atomic_write_text(args.json, json.dumps({"machine": machine_info(), "episodes": args.episodes,
                                                 "seed_first": HELD_OUT.start, "runs": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

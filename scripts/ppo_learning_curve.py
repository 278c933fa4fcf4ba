#!/usr/bin/env python
"""Learning curve of a train.py run: evaluation pointing error, success rate and return vs steps.

    python scripts/ppo_learning_curve.py runs/<run>  [--out runs/ppo/learning_curve.png]

Reads ``<run>/evaluations.npz`` (written by train.py's evaluation on the first seeds of
``f3r_env.seeds.EVALUATION``) and the run's training log: ``<run>/progress.csv``, preceded by the
``progress-<k>.csv`` that runs resumed into the same directory kept (the training episodes' mean
return, shaped reward included). The committed figure is refreshed with
``--out results/ppo/learning_curve.png``.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

from f3r_eval import metrics
from f3r_eval.cli import ArgumentParser
from f3r_eval.files import atomic_write
from f3r_eval.seeds import EVALUATION
from f3r_train.config import UsageError, check_output_path


def training_log(run: Path) -> list[dict[str, str]]:
    """The rows of the run's SB3 logs that report a training return, oldest first."""
    segments = sorted(run.glob("progress-*.csv"), key=lambda p: int(p.stem.split("-")[1]))
    rows = []
    for path in [*segments, run / "progress.csv"]:
        if path.exists():
            with open(path) as f:
                rows += [r for r in csv.DictReader(f) if r.get("rollout/ep_rew_mean")]
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", type=Path, help="run directory of train.py")
    parser.add_argument("--out", type=Path, default=Path("runs/ppo/learning_curve.png"), help="figure to write (PNG)")
    args = parser.parse_args(argv)
    evaluations = args.run / "evaluations.npz"
    if not evaluations.is_file():
        parser.error(f"{evaluations}: no such file (a run with --eval-freq 0 has no evaluations)")
    try:
        check_output_path("--out", args.out, folder=False)
    except UsageError as error:
        parser.error(str(error))

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with np.load(evaluations) as data:
        steps, errors = data["timesteps"] / 1e6, data["errors_deg"]
        success_rate, mean_return = data["success_rate"], data["mean_return"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    ax = axes[0]
    ax.semilogy(steps, np.median(errors, axis=1), "o-", label="median")
    ax.fill_between(steps, np.percentile(errors, 10, axis=1), np.percentile(errors, 90, axis=1), alpha=0.25,
                    label="10-90 %")
    threshold = metrics.SUCCESS_THRESHOLD_DEG
    ax.axhline(threshold, color="k", ls="--", lw=1, label=f"{threshold:g} deg")
    ax.set(xlabel="env steps [M]", ylabel="final pointing error [deg]", title="evaluation: final pointing error")
    ax.legend()
    ax = axes[1]
    ax.plot(steps, 100 * success_rate, "o-")
    ax.set(xlabel="env steps [M]", ylabel="success [%]", ylim=(-2, 102),
           title=f"evaluation: < {threshold:g} deg over the last {metrics.HOLD_S:g} s")
    ax = axes[2]
    ax.plot(steps, mean_return, "o-", label="evaluation (default reward)")
    rows = training_log(args.run)
    if rows:
        ax.plot([float(r["time/total_timesteps"]) / 1e6 for r in rows],
                [float(r["rollout/ep_rew_mean"]) for r in rows], lw=1, alpha=0.7,
                label="training episodes (shaped reward)")
    ax.set(xlabel="env steps [M]", ylabel="episode return", title="return")
    ax.legend()
    fig.suptitle(f"PPO on Floating3R-v0: {args.run.name} ({len(errors[0])} evaluation episodes, "
                 f"seeds {EVALUATION.start}+)")
    fig.tight_layout()
    atomic_write(args.out, lambda f: fig.savefig(f, dpi=110, format=args.out.suffix.lstrip(".") or "png"))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

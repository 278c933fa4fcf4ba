#!/usr/bin/env python
"""Learning curve of a train.py run: evaluation pointing error, success rate and return vs steps.

    python scripts/ppo_learning_curve.py runs/<run>  [--out results/ppo/learning_curve.png]

Reads ``<run>/evaluations.npz`` (written by train.py's evaluation on seeds 500_000 ..) and
``<run>/progress.csv`` (the training episodes' mean return, shaped reward included).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from f3r_env.machine import atomic_write  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run", type=Path, help="run directory of train.py")
    parser.add_argument("--out", type=Path, default=Path("results/ppo/learning_curve.png"), help="PNG to write")
    args = parser.parse_args()
    data = np.load(args.run / "evaluations.npz")
    steps = data["timesteps"] / 1e6
    errors = data["errors_deg"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    ax = axes[0]
    ax.semilogy(steps, np.median(errors, axis=1), "o-", label="median")
    ax.fill_between(steps, np.percentile(errors, 10, axis=1), np.percentile(errors, 90, axis=1), alpha=0.25,
                    label="10-90 %")
    ax.axhline(0.5, color="k", ls="--", lw=1, label="0.5 deg")
    ax.set(xlabel="env steps [M]", ylabel="final pointing error [deg]", title="evaluation: final pointing error")
    ax.legend()
    ax = axes[1]
    ax.plot(steps, 100 * data["success_rate"], "o-")
    ax.set(xlabel="env steps [M]", ylabel="success [%]", ylim=(-2, 102),
           title="evaluation: < 0.5 deg over the last 1 s")
    ax = axes[2]
    ax.plot(steps, data["mean_return"], "o-", label="evaluation (default reward)")
    progress = args.run / "progress.csv"
    if progress.exists():
        with open(progress) as f:
            rows = [r for r in csv.DictReader(f) if r.get("rollout/ep_rew_mean")]
        if rows:
            ax.plot([float(r["time/total_timesteps"]) / 1e6 for r in rows],
                    [float(r["rollout/ep_rew_mean"]) for r in rows], lw=1, alpha=0.7,
                    label="training episodes (shaped reward)")
    ax.set(xlabel="env steps [M]", ylabel="episode return", title="return")
    ax.legend()
    fig.suptitle(f"PPO on Floating3R-v0: {args.run.name} ({len(errors[0])} evaluation episodes, seeds 500000+)")
    fig.tight_layout()
    atomic_write(args.out, lambda f: fig.savefig(f, dpi=110, format=args.out.suffix.lstrip(".") or "png"))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()

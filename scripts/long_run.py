#!/usr/bin/env python
"""Long run: many env steps across resets, with the process's memory measured at intervals.

Runs ``Floating3R-v0`` under random control for ``--steps`` env steps (default 10^6), resetting at
every episode end (the registered 500-step limit), cycling through the ways an episode can start:
the default random task, a named scenario, an explicit target with a constant target velocity, and
a random task with ``target_motion="circular"`` (a second env, so both envs live the whole run).
Every ``--interval`` steps it records

- the resident set size (RSS, ``psutil``) of the process [MiB], and
- the Python heap as ``tracemalloc`` traces it (current and peak) [MiB] (``--no-tracemalloc`` to
  skip: tracing slows Python allocations down about twofold).

It prints a table, and writes ``runs/long_run.json`` (``--reference``: the committed
``results/long_run.json``; ``--output``: any path), atomically (temporary file, then rename),
with every sample plus the growth after warm-up: last sample minus the first sample at or after
``--warmup`` steps, and a least-squares slope in MiB per 10^6 steps.

Needs the ``dev`` extra (``pip install -e ".[dev]"``: psutil).

Usage::

    nice -n 10 python scripts/long_run.py --reference     # 10^6 steps into results/long_run.json
    python scripts/long_run.py --steps 20000 --interval 2000 --warmup 5000 --output /tmp/lr.json
"""

from __future__ import annotations

import argparse
import datetime as _dt
import gc
import json
import platform
import sys
import time
import tracemalloc
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import psutil

import f3r_env  # noqa: F401  (registers Floating3R-v0)
from f3r_eval.files import atomic_write_text
from f3r_eval.machine import machine_info

ROOT = Path(__file__).resolve().parent.parent

MIB = 1024.0 * 1024.0


def _reset_options(episode: int) -> tuple[int, dict[str, Any] | None]:
    """Which env (0 = default task, 1 = circular target) and which reset options episode ``episode`` uses."""
    kind = episode % 4
    if kind == 1:
        return 0, {"scenario": "seed-example-1"}
    if kind == 2:
        return 0, {"target": [3.0, -2.0, 10.0], "target_velocity": [0.1, 0.0, -0.05]}
    if kind == 3:
        return 1, None
    return 0, None


def run(steps: int = 1_000_000, interval: int = 50_000, warmup: int = 100_000, seed: int = 0,
        trace: bool = True, verbose: bool = True, on_step=None) -> dict[str, Any]:
    """Step the env ``steps`` times; return the samples and the growth figures (see the module doc).
    ``on_step(info)``, if given, is called after every step (the tests use it to plant a leak)."""
    if steps <= 0 or interval <= 0:
        raise ValueError("steps and interval must be positive")
    process = psutil.Process()
    started_tracing = False
    if trace and not tracemalloc.is_tracing():
        tracemalloc.start()
        started_tracing = True
    envs = [gymnasium.make("Floating3R-v0"), gymnasium.make("Floating3R-v0", target_motion="circular")]
    for k, env in enumerate(envs):
        env.action_space.seed(seed + k)
    episode, diverged, nonfinite = 0, 0, 0
    which, options = _reset_options(episode)
    envs[which].reset(seed=seed, options=options)
    samples: list[dict[str, Any]] = []

    def sample(step: int) -> None:
        gc.collect()
        row = {"step": step, "episodes": episode, "elapsed_s": round(time.perf_counter() - start, 2),
               "rss_mib": process.memory_info().rss / MIB}
        if tracemalloc.is_tracing():
            current, peak = tracemalloc.get_traced_memory()
            row.update(traced_mib=current / MIB, traced_peak_mib=peak / MIB)
        samples.append(row)
        if verbose:
            traced = f"{row['traced_mib']:10.3f} {row['traced_peak_mib']:10.3f}" if "traced_mib" in row else ""
            print(f"{step:>9d} {episode:>8d} {row['elapsed_s']:>9.1f} {row['rss_mib']:>9.2f} {traced}", flush=True)

    if verbose:
        print(f"{'step':>9} {'episodes':>8} {'elapsed_s':>9} {'rss_MiB':>9} "
              + (f"{'traced_MiB':>10} {'peak_MiB':>10}" if tracemalloc.is_tracing() else ""), flush=True)
    start = time.perf_counter()
    sample(0)
    for step in range(1, steps + 1):
        env = envs[which]
        observation, reward, terminated, truncated, info = env.step(env.action_space.sample())
        if not (np.isfinite(observation).all() and np.isfinite(reward)):
            nonfinite += 1
        if on_step is not None:
            on_step(info)
        if terminated or truncated:
            diverged += bool(info.get("diverged"))
            episode += 1
            which, options = _reset_options(episode)
            envs[which].reset(seed=seed + episode, options=options)
        if step % interval == 0 or step == steps:
            sample(step)
    elapsed = time.perf_counter() - start
    for env in envs:
        env.close()
    if started_tracing:
        tracemalloc.stop()

    after = [s for s in samples if s["step"] >= warmup] or samples[-1:]
    growth = {}
    for key in ("rss_mib", "traced_mib"):
        if key not in after[0]:
            continue
        x = np.array([s["step"] for s in after], dtype=float)
        y = np.array([s[key] for s in after])
        slope = float(np.polyfit(x, y, 1)[0] * 1e6) if len(after) >= 3 else None
        growth[key] = {"first_after_warmup": float(y[0]), "last": float(y[-1]), "growth": float(y[-1] - y[0]),
                       "max_minus_min": float(y.max() - y.min()), "slope_per_1e6_steps": slope}
    return {
        "steps": steps, "interval": interval, "warmup": warmup, "seed": seed, "tracemalloc": trace,
        "episodes": episode, "diverged_episodes": diverged, "nonfinite_steps": nonfinite,
        "elapsed_s": round(elapsed, 1), "steps_per_s": round(steps / elapsed, 1),
        "growth_after_warmup_mib": growth, "samples": samples,
        "date": _dt.datetime.now().isoformat(timespec="seconds"),
        "machine": {**machine_info(), "python": platform.python_version()},
        "command": " ".join(["python", "scripts/long_run.py", *sys.argv[1:]]),
    }


def write_json(path: Path, result: dict[str, Any]) -> None:
    """``result`` as JSON at ``path``, atomically (``f3r_env.files.atomic_write_text``)."""
    atomic_write_text(path, json.dumps(result, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=1_000_000, help="env steps in total (default 10^6)")
    parser.add_argument("--interval", type=int, default=50_000, help="steps between memory samples")
    parser.add_argument("--warmup", type=int, default=100_000, help="steps before growth is measured")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-tracemalloc", dest="trace", action="store_false", help="RSS only (faster)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--output", type=Path, default=ROOT / "runs" / "long_run.json",
                       help="the JSON record (default: the repository's runs/long_run.json)")
    where.add_argument("--reference", action="store_const", dest="output", const=ROOT / "results" / "long_run.json",
                       help="write the committed reference record, results/long_run.json")
    args = parser.parse_args(argv)
    result = run(args.steps, args.interval, args.warmup, args.seed, args.trace)
    write_json(args.output, result)
    print(f"{result['steps']} steps, {result['episodes']} episodes ({result['diverged_episodes']} diverged, "
          f"{result['nonfinite_steps']} non-finite steps) in {result['elapsed_s']} s "
          f"({result['steps_per_s']} steps/s)")
    for key, g in result["growth_after_warmup_mib"].items():
        slope = "n/a" if g["slope_per_1e6_steps"] is None else f"{g['slope_per_1e6_steps']:+.3f}"
        print(f"{key}: {g['first_after_warmup']:.3f} -> {g['last']:.3f} MiB after warm-up "
              f"(growth {g['growth']:+.3f} MiB, range {g['max_minus_min']:.3f}, slope {slope} MiB/1e6 steps)")
    print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

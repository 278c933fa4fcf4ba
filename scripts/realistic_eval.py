"""Held-out evaluation of zoo-trained realistic-track policies against the proportional baseline.

Every agent runs the same episodes: the benchmark's ``cam-mixed`` scenario (sensing
``camera-randomised``, actuation ``realistic-randomised``, +-30 % model mismatch, starts in view;
:data:`f3r_bench.scenarios.REALISTIC_SCENARIOS`) through the benchmark's own episode runner
(:func:`f3r_bench.runner.run_batch`), but on seeds of :data:`f3r_eval.seeds.HELD_OUT`, which no
training, tuning or benchmark run uses. Each policy is compared with the baseline by the
benchmark's paired test (:func:`f3r_bench.compare.compare_pair`: exact McNemar test on the
discordant successes, paired bootstrap of the final-error ratio, 95 %).

    python scripts/realistic_eval.py --episodes 100 --json runs/realistic_eval.json \
        seed1=logs/ppo/Floating3RCamera-v0_1/Floating3RCamera-v0.zip seed2=... seed3=...
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from agents.proportional import searching_proportional
from agents.zoo import ZooAgent
from f3r_bench.compare import compare_pair
from f3r_bench.runner import run_batch, run_episode
from f3r_bench.scenarios import REALISTIC_SCENARIOS
from f3r_eval.seeds import HELD_OUT

SCENARIO = "cam-mixed"
BATCH = 25


def _row(name: str, episodes) -> dict:
    per_episode = []
    for episode in episodes:
        final, success = (float("nan"), False)
        if episode.status == "ok":
            final, success, _, _ = episode.pointing_metrics()
        per_episode.append({"seed": episode.seed, "status": episode.status, "final_error_deg": float(final),
                            "success": bool(success)})
    finals = [e["final_error_deg"] for e in per_episode]
    return {"agent": name, "scenario": SCENARIO, "per_episode": per_episode,
            "success_rate": float(np.mean([e["success"] for e in per_episode])),
            "median_final_error_deg": float(np.nanmedian(finals)) if per_episode else float("nan")}


def _run(agent, spec, seeds) -> tuple[list, float]:
    start = time.perf_counter()
    if agent.batched:
        episodes = [e for i in range(0, len(seeds), BATCH) for e in run_batch(agent, spec, seeds[i:i + BATCH])]
    else:
        episodes = [run_episode(agent, spec, seed) for seed in seeds]
    return episodes, time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("models", nargs="+", help="label=path/to/model.zip (a zoo run's model)")
    parser.add_argument("--episodes", type=int, default=100, help="held-out episodes (from HELD_OUT's start)")
    parser.add_argument("--first-seed", type=int, default=HELD_OUT.start)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    if seeds[0] not in HELD_OUT or seeds[-1] not in HELD_OUT:
        parser.error(f"seeds must lie in HELD_OUT ({HELD_OUT.start}..{HELD_OUT.stop - 1})")
    spec = next(s for s in REALISTIC_SCENARIOS if s.name == SCENARIO)
    baseline_episodes, seconds = _run(searching_proportional(), spec, seeds)
    baseline = _row("proportional", baseline_episodes)
    print(f"proportional: success {baseline['success_rate']:.1%}, median final {baseline['median_final_error_deg']:.3g} deg"
          f" ({seconds:.0f} s)", flush=True)
    results = {"scenario": SCENARIO, "seeds": [seeds[0], seeds[-1]], "baseline": baseline, "policies": []}
    for item in args.models:
        label, _, path = item.partition("=")
        agent = ZooAgent(path, name=label)
        episodes, seconds = _run(agent, spec, seeds)
        row = _row(label, episodes)
        comparison = compare_pair(row, baseline)
        results["policies"].append({"label": label, "path": path, "row": row, "comparison": comparison})
        s = comparison["success"]
        err = comparison["final_error"]["ratio"]
        print(f"{label}: success {row['success_rate']:.1%}, median final {row['median_final_error_deg']:.3g} deg; vs "
              f"proportional: {s['a_only']} won / {s['b_only']} lost, McNemar p = {s['p_value']:.3g}, better: {s['better']};"
              f" final-error ratio {err['value']:.3g} [{err['ci_low']:.3g}, {err['ci_high']:.3g}] ({seconds:.0f} s)",
              flush=True)
    rates = [p["row"]["success_rate"] for p in results["policies"]]
    medians = [p["row"]["median_final_error_deg"] for p in results["policies"]]
    results["over_seeds"] = {"success_rate_mean": float(np.mean(rates)), "success_rate_std": float(np.std(rates, ddof=1))
                             if len(rates) > 1 else 0.0, "success_rate_min": float(np.min(rates)),
                             "success_rate_max": float(np.max(rates)), "median_final_error_deg_mean": float(np.mean(medians))}
    print(json.dumps(results["over_seeds"]))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(results, handle, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

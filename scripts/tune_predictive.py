#!/usr/bin/env python
"""Tune the predictive pointing law (agents.predictive) on tuning seeds, then compare it with the
proportional law on held-out episodes of the realistic camera arm's stressed conditions.

    python scripts/tune_predictive.py [--json results/classical/predictive_tuning.json]
                                      [--tuning-seeds 20] [--episodes 30] [--skip-tuning]

1. **Tuning** (seeds 10_700 .. + tuning-seeds - 1 of :data:`f3r_env.seeds.TUNING`, disjoint from
   the other classical agents' tuning ranges): the proportional law's own tuning tasks
   (:data:`agents.proportional.TUNING_TASKS` ``["camera"]``: targets starting in view, outside the
   view, and a circular target at 0.3 rad/s, on ``Floating3RCamera-v0`` at its realistic defaults),
   so that no gain was chosen on the stressed conditions below. Stage 1: the grid ``k`` x filter
   (:data:`GAINS`, :data:`FILTERS`: the constant-velocity model at two process noises and the IMM
   of it and a constant-acceleration model) with ``k_i = 0``; stage 2: ``k_i``
   (:data:`INTEGRAL_GAINS`) at stage 1's best; then one row at the chosen settings with the
   camera-rate layer's acceleration feed-forward back on (the choice the module docstring
   explains). Score, as for the proportional law: (1) episodes that succeed
   (:func:`f3r_env.metrics.success`), (2) the median final pointing error, smaller is better.
   (The law's structure, i.e. that layer setting, the filter models offered and the constant-
   acceleration model alone left out, since extrapolating its acceleration over a 100 ms latency
   multiplies the noise, was settled in exploratory runs on tuning seeds 10_700-10_709 of these
   tasks and of the stressed conditions; no held-out episode was run before the choice.)
2. **Held-out comparison** (seeds 900_000 .. + episodes - 1 of :data:`f3r_env.seeds.HELD_OUT`,
   the target starting in view, within 25 deg): every agent runs the same episodes of each
   condition of :data:`CONDITIONS` (realistic defaults; 40 ms command delay; the camera at
   10 frames/s; a camera latency of 3 frames; a circular target at 0.5 rad/s) through the
   benchmark's episode runner (:func:`f3r_bench.runner.run_episode`). Agents: the proportional law
   (the benchmark's ``proportional``, k = 8 /s), the predictive law at the chosen gains, the
   proportional law with the layer's acceleration feed-forward off (to show how much of the
   difference that alone makes), and the privileged model-based controller for reference. The
   predictive law is compared with the proportional law per condition by
   :func:`f3r_bench.compare.compare_pair` (exact McNemar test on the discordant successes,
   :func:`f3r_bench.compare.mcnemar_p`; paired bootstrap of the final-error ratio), with Holm's
   adjustment over the conditions.

The tables are printed and written, with the machine (:func:`f3r_env.machine.machine_info`), to
``--json``. Everything runs in this one process.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # run from a checkout without installing

from agents.predictive import PredictivePointing  # noqa: E402
from agents.proportional import TUNING_TASKS, ProportionalPointing, searching_proportional  # noqa: E402
from f3r_bench.compare import compare_pair, holm_adjusted, mcnemar_p  # noqa: E402
from f3r_bench.runner import run_episode  # noqa: E402
from f3r_bench.scenarios import CAMERA_ENV, IN_VIEW_DEG, ScenarioSpec  # noqa: E402
from f3r_env.seeds import HELD_OUT, TUNING  # noqa: E402

DEFAULT_JSON = Path("results") / "classical" / "predictive_tuning.json"
TUNING_START = 700
"""The tuning episodes start at ``TUNING[700]`` = 10_700 (agents.pointing uses 10_000-10_099 and
10_500-10_519, agents.proportional 10_600-10_619)."""
GAINS = (8.0, 12.0, 16.0)
"""Proportional gains k [1/s] of stage 1 (the proportional law's is 8; from 16 on it no longer settles)."""
FILTERS = ({"model": "cv", "q": 1e-3}, {"model": "cv", "q": 1e-2}, {"model": "imm", "q": 1e-3, "q_turn": 1.0})
"""The filters of stage 1: ``model`` and its process noise spectral densities (``q`` [rad^2/s^3]
of the constant-velocity model, ``q_turn`` [rad^2/s^5] of the constant-acceleration one)."""
INTEGRAL_GAINS = (5.0, 10.0, 20.0)
"""Integral gains k_i [1/s^2] of stage 2."""

_IN_VIEW = {"max_initial_pointing_error_deg": IN_VIEW_DEG}
CONDITIONS: dict[str, dict[str, Any]] = {
    "defaults": {},
    "delay-40ms": {"actuation": {"delay_steps": 2}},
    "camera-10fps": {"sensing": {"camera": {"frame_rate": 10.0}}},
    "latency-3-frames": {"sensing": {"camera": {"latency_frames": 3}}},
    "circular-0.5": {"target_motion": "circular", "target_angular_speed": 0.5},
}
"""The held-out conditions: keywords of ``Floating3RCamera-v0`` on top of its realistic defaults
(a dict for ``sensing`` or ``actuation`` is that config with only these fields changed), the target
starting in view."""


def _spec(name: str, kwargs: dict[str, Any]) -> ScenarioSpec:
    kwargs = dict(kwargs)
    outside = kwargs.pop("outside_view", False)
    return ScenarioSpec(name, name, env_kwargs=kwargs, track="realistic", env_id=CAMERA_ENV,
                        start="outside-view" if outside else None)


def _run(label: str, agent, spec: ScenarioSpec, seeds) -> dict[str, Any]:
    """The row of ``agent``'s episodes of ``spec``: per episode the seed, status, final error and
    success, and the success count and median final error."""
    per_episode = []
    for seed in seeds:
        episode = run_episode(agent, spec, int(seed))
        final, success = float("nan"), False
        if episode.status == "ok":
            final, success, _, _ = episode.pointing_metrics()
        per_episode.append({"seed": int(seed), "status": episode.status, "final_error_deg": float(final),
                            "success": bool(success)})
    finals = [e["final_error_deg"] for e in per_episode]
    return {"agent": label, "scenario": spec.name, "per_episode": per_episode,
            "succeeded": int(sum(e["success"] for e in per_episode)), "episodes": len(per_episode),
            "success_rate": float(np.mean([e["success"] for e in per_episode])),
            "median_final_error_deg": float(np.nanmedian(finals))}


def _settings_row(settings: dict[str, Any], seeds) -> dict[str, Any]:
    """One tuning row: the law at ``settings`` on every tuning task."""
    agent = PredictivePointing(**settings)
    tasks, finals, held = {}, [], 0
    for task, kwargs in TUNING_TASKS["camera"].items():
        row = _run("predictive", agent, _spec(task, kwargs), seeds)
        tasks[task] = {"succeeded": row["succeeded"], "median_final_error_deg": row["median_final_error_deg"]}
        held += row["succeeded"]
        finals += [e["final_error_deg"] for e in row["per_episode"]]
    result = {"settings": settings, "succeeded": held, "episodes": len(finals),
              "median_final_error_deg": float(np.nanmedian(finals)), "tasks": tasks}
    print(f"  {settings}: {held}/{len(finals)} succeeded, median final error {result['median_final_error_deg']:.3g} deg; "
          + ", ".join(f"{t} {v['succeeded']}" for t, v in tasks.items()), flush=True)
    return result


def _best(rows: list[dict[str, Any]]) -> dict[str, Any]:
    return max(rows, key=lambda row: (row["succeeded"], -row["median_final_error_deg"]))


def tune(seeds) -> dict[str, Any]:
    """The two-stage grid (module docstring); returns its rows and the chosen settings."""
    print(f"tuning on seeds {seeds[0]}-{seeds[-1]}, tasks {', '.join(TUNING_TASKS['camera'])}", flush=True)
    print("stage 1: k x filter (k_i = 0)", flush=True)
    stage1 = [_settings_row({"k": k, "k_i": 0.0, **kalman}, seeds) for k in GAINS for kalman in FILTERS]
    best = dict(_best(stage1)["settings"])
    print(f"stage 2: k_i at {best}", flush=True)
    stage2 = [_settings_row({**best, "k_i": k_i}, seeds) for k_i in INTEGRAL_GAINS]
    chosen = dict(_best(stage1 + stage2)["settings"])
    print(f"chosen: {chosen}; with the layer's acceleration feed-forward on:", flush=True)
    layer = _settings_row({**chosen, "layer_accel_feedforward": True}, seeds)
    return {"seeds": [int(seeds[0]), int(seeds[-1])], "tasks": TUNING_TASKS["camera"],
            "score": "episodes that succeed, then the median final error (smaller is better)",
            "stage1": stage1, "stage2": stage2, "chosen": chosen, "layer_accel_feedforward_on": layer}


def _proportional_without_layer_accel_ff():
    """The benchmark's proportional law (k = 8, sweep search) with its camera-rate layer's
    acceleration feed-forward off: an ablation, not an agent of the benchmark."""
    from agents.search import Searching
    from f3r_env.camera_rate import CameraRateLayer

    law = ProportionalPointing()
    law._layers = {on: CameraRateLayer(None, 0.02, sight_feedforward=on, accel_feedforward=False) for on in (True, False)}
    return Searching(law, converts=False)


def compare(chosen: dict[str, Any], seeds) -> dict[str, Any]:
    """The held-out comparison (module docstring)."""
    from agents.pointing import PointingController

    agents = {"proportional": searching_proportional(), "predictive": PredictivePointing(**chosen),
              "proportional-no-layer-accel-ff": _proportional_without_layer_accel_ff(),
              "pointing (privileged)": PointingController()}
    print(f"held-out comparison on seeds {seeds[0]}-{seeds[-1]}, targets starting within {IN_VIEW_DEG:g} deg", flush=True)
    conditions = {}
    for name, kwargs in CONDITIONS.items():
        spec = _spec(name, {**_IN_VIEW, **kwargs})
        rows = {label: _run(label, agent, spec, seeds) for label, agent in agents.items()}
        pair = compare_pair(rows["predictive"], rows["proportional"])
        success = pair["success"]
        assert success["p_value"] == mcnemar_p(success["a_only"], success["b_only"])
        conditions[name] = {
            "env_kwargs": {**_IN_VIEW, **kwargs},
            "agents": {label: {k: row[k] for k in ("succeeded", "episodes", "success_rate", "median_final_error_deg")}
                       for label, row in rows.items()},
            "predictive_vs_proportional": {
                "predictive_only": success["a_only"], "proportional_only": success["b_only"],
                "mcnemar_p": mcnemar_p(success["a_only"], success["b_only"]), "better_at_95": success["better"],
                "final_error_ratio": pair["final_error"]["ratio"], "final_error_better": pair["final_error"]["better"]},
            "per_episode": {label: row["per_episode"] for label, row in rows.items()},
        }
        line = ", ".join(f"{label} {row['succeeded']}/{row['episodes']} ({row['median_final_error_deg']:.3g} deg)"
                         for label, row in rows.items())
        ratio = pair["final_error"]["ratio"]
        print(f"  {name}: {line}; predictive vs proportional: {success['a_only']} won / {success['b_only']} lost, "
              f"McNemar p = {success['p_value']:.3g}; final-error ratio {ratio['value']:.3g} "
              f"[{ratio['ci_low']:.3g}, {ratio['ci_high']:.3g}]", flush=True)
    names = list(conditions)
    for name, adjusted in zip(names, holm_adjusted([conditions[n]["predictive_vs_proportional"]["mcnemar_p"]
                                                     for n in names])):
        conditions[name]["predictive_vs_proportional"]["mcnemar_p_holm"] = adjusted
    return {"seeds": [int(seeds[0]), int(seeds[-1])], "episodes": len(seeds), "conditions": conditions}


def main(argv=None) -> int:
    from f3r_env.cli import ArgumentParser, check_output_file, int_in
    from f3r_env.files import atomic_write_text
    from f3r_env.machine import machine_info

    parser = ArgumentParser(prog="scripts/tune_predictive.py", description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=str(DEFAULT_JSON), help=f"the results file (default {DEFAULT_JSON})")
    parser.add_argument("--tuning-seeds", type=int_in(1, len(TUNING) - TUNING_START), default=20,
                        help="tuning seeds per task, from 10_700")
    parser.add_argument("--episodes", type=int_in(1, len(HELD_OUT)), default=30,
                        help="held-out episodes per condition, from 900_000")
    parser.add_argument("--skip-tuning", action="store_true",
                        help="compare at agents.predictive.TUNED without tuning")
    args = parser.parse_args(argv)
    try:
        path = check_output_file("--json", args.json)
    except ValueError as error:
        parser.error(str(error))
    started = time.perf_counter()
    results: dict[str, Any] = {"machine": machine_info(), "command": " ".join(["scripts/tune_predictive.py",
                                                                              *(argv or sys.argv[1:])])}
    if args.skip_tuning:
        from agents.predictive import TUNED

        chosen = dict(TUNED)
    else:
        results["tuning"] = tune(TUNING[TUNING_START:TUNING_START + args.tuning_seeds])
        chosen = results["tuning"]["chosen"]
    results["comparison"] = compare(chosen, HELD_OUT[:args.episodes])
    results["seconds"] = round(time.perf_counter() - started, 1)
    atomic_write_text(path, json.dumps(results, indent=1) + "\n")
    print(f"wrote {path} ({results['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

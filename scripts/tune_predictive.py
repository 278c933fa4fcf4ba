#!/usr/bin/env python
"""Tune the predictive pointing law (agents.predictive) and, on the same tasks, the proportional
law's gain, on tuning seeds; then compare them on held-out episodes of the realistic camera arm.

    python scripts/tune_predictive.py [--json results/classical/predictive_tuning.json]
                                      [--tuning-seeds 10] [--episodes 30] [--skip-tuning]

1. **Tuning** (seeds 10_700 .. + tuning-seeds - 1 of :data:`f3r_eval.seeds.TUNING`, disjoint from
   the other classical agents' tuning ranges), on ``Floating3RCamera-v0`` (:data:`TASKS`): the
   proportional law's own tuning tasks (:data:`agents.proportional.TUNING_TASKS` ``["camera"]``:
   targets starting in view, outside the view, a circular target at 0.3 rad/s, at the realistic
   defaults) and the stressed conditions of :data:`CONDITIONS` (40 ms command delay, the camera at
   10 frames/s, a camera latency of 3 frames, a circular target at 0.5 rad/s; the target starting
   in view). Stage 1: the grid ``k`` x filter x the camera-rate layer's acceleration feed-forward
   (:data:`GAINS`, :data:`FILTERS`, off and on) with ``k_i = 0``; stage 2: ``k_i``
   (:data:`INTEGRAL_GAINS`) at stage 1's best. Score, as for the proportional law's tuning: (1)
   the episodes that succeed (:func:`f3r_eval.metrics.success`), (2) the median final pointing
   error, smaller is better. The proportional law (the benchmark's agent, with its sweep search)
   is tuned on the same tasks and seeds by the same score, over ``k`` (:data:`PROPORTIONAL_GAINS`)
   and the same layer setting, so that the comparison also shows what tuning alone buys it.
2. **Held-out comparison** (:data:`HELD_OUT_START` .. + episodes - 1 of
   :data:`f3r_eval.seeds.HELD_OUT`, the target starting in view, within 25 deg): every agent runs
   the same episodes of each condition of :data:`CONDITIONS` (the realistic defaults and the four
   stressed ones) through the benchmark's episode runner (:func:`f3r_bench.runner.run_episode`):
   the proportional law as the benchmark runs it (``proportional``, k = 8 /s), the predictive law
   at the chosen settings, the proportional law at the settings chosen here, and the privileged
   model-based controller for reference. The predictive law is compared with the benchmark's
   proportional law per condition by :func:`f3r_bench.compare.compare_pair` (exact McNemar test on
   the discordant successes, :func:`f3r_bench.compare.mcnemar_p`; paired bootstrap of the
   final-error ratio), with Holm's adjustment over the conditions, and in the same way with the
   retuned proportional law.

The tables are printed and written, with the machine (:func:`f3r_eval.machine.machine_info`), to
``--json``. Everything runs in this one process.

History: a first run of this script (commit 3ce6e5b) tuned on the proportional law's three tasks
only and compared on held-out seeds 900_000-900_029; its result (worse than the proportional law
on the 0.5 rad/s circular target, and a higher tuning score with the layer's feed-forward on) led
to this procedure, so those held-out seeds have been looked at, and the comparison here uses the
fresh block from :data:`HELD_OUT_START`.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agents.predictive import PredictivePointing
from agents.proportional import TUNING_TASKS, searching_proportional
from f3r_bench.compare import compare_pair, holm_adjusted, mcnemar_p
from f3r_bench.runner import run_episode
from f3r_bench.scenarios import CAMERA_ENV, IN_VIEW_DEG, ScenarioSpec
from f3r_eval.seeds import HELD_OUT, TUNING

DEFAULT_JSON = Path("results") / "classical" / "predictive_tuning.json"
TUNING_START = 700
"""The tuning episodes start at ``TUNING[700]`` = 10_700 (agents.pointing uses 10_000-10_099 and
10_500-10_519, agents.proportional 10_600-10_619)."""
HELD_OUT_START = 1000
"""The comparison's episodes start at ``HELD_OUT[1000]`` = 901_000 (the first run's 900_000-900_029
have been looked at: module docstring)."""
GAINS = (8.0, 12.0)
"""The predictive law's gains k [1/s] of stage 1."""
FILTERS = ({"model": "cv", "q": 1e-3}, {"model": "imm", "q": 1e-3, "q_turn": 1.0})
"""The filters of stage 1: the constant-velocity model, and the IMM of it and a constant-acceleration
model (``q`` [rad^2/s^3], ``q_turn`` [rad^2/s^5]: the exploratory runs' values on tuning seeds)."""
INTEGRAL_GAINS = (5.0, 10.0)
"""Integral gains k_i [1/s^2] of stage 2."""
PROPORTIONAL_GAINS = (4.0, 6.0, 8.0)
"""The proportional law's gains k [1/s] tried on the same tasks (its own tuning: 8 is best at the
defaults, above 12 it no longer settles on the camera)."""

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

TASKS: dict[str, dict[str, Any]] = {**TUNING_TASKS["camera"],
                                    **{name: {**_IN_VIEW, **kwargs} for name, kwargs in CONDITIONS.items()
                                       if name != "defaults"}}
"""The tuning's tasks: env keywords (``outside_view``: a start outside the view)."""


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


def proportional(k: float = 8.0, layer_accel_feedforward: bool = True):
    """The benchmark's proportional law (:func:`agents.proportional.searching_proportional`: the
    sweep search while the target is out of view) at gain ``k``; with ``layer_accel_feedforward``
    False its camera-rate layer is built without the joint-acceleration feed-forward, as the
    predictive law's is by default."""
    agent = searching_proportional(k)
    if not layer_accel_feedforward:
        from f3r_env.camera_rate import CameraRateLayer

        law = agent.agent  # the ProportionalPointing inside the search wrapper; its two layers rebuilt
        law._layers = {on: CameraRateLayer(None, 0.02, sight_feedforward=on, accel_feedforward=False)
                       for on in (True, False)}
    return agent


def _settings_row(label: str, build, settings: dict[str, Any], seeds) -> dict[str, Any]:
    """One tuning row: ``build(**settings)`` on every task of :data:`TASKS`."""
    agent = build(**settings)
    tasks, finals, held = {}, [], 0
    for task, kwargs in TASKS.items():
        row = _run(label, agent, _spec(task, kwargs), seeds)
        tasks[task] = {"succeeded": row["succeeded"], "median_final_error_deg": row["median_final_error_deg"]}
        held += row["succeeded"]
        finals += [e["final_error_deg"] for e in row["per_episode"]]
    result = {"settings": settings, "succeeded": held, "episodes": len(finals),
              "median_final_error_deg": float(np.nanmedian(finals)), "tasks": tasks}
    print(f"  {label} {settings}: {held}/{len(finals)} succeeded, median final error "
          f"{result['median_final_error_deg']:.3g} deg; " + ", ".join(f"{t} {v['succeeded']}" for t, v in tasks.items()),
          flush=True)
    return result


def _best(rows: list[dict[str, Any]]) -> dict[str, Any]:
    return max(rows, key=lambda row: (row["succeeded"], -row["median_final_error_deg"]))


def tune(seeds) -> dict[str, Any]:
    """The predictive law's two-stage grid and the proportional law's (module docstring); returns
    the rows and the chosen settings."""
    print(f"tuning on seeds {seeds[0]}-{seeds[-1]}, tasks {', '.join(TASKS)}", flush=True)
    print("predictive, stage 1: k x filter x layer acceleration feed-forward (k_i = 0)", flush=True)
    stage1 = [_settings_row("predictive", PredictivePointing,
                            {"k": k, "k_i": 0.0, **kalman, "layer_accel_feedforward": layer}, seeds)
              for k in GAINS for kalman in FILTERS for layer in (False, True)]
    best = dict(_best(stage1)["settings"])
    print(f"predictive, stage 2: k_i at {best}", flush=True)
    stage2 = [_settings_row("predictive", PredictivePointing, {**best, "k_i": k_i}, seeds) for k_i in INTEGRAL_GAINS]
    chosen = dict(_best(stage1 + stage2)["settings"])
    print(f"predictive: chosen {chosen}", flush=True)
    print("proportional: k x layer acceleration feed-forward", flush=True)
    rows = [_settings_row("proportional", proportional, {"k": k, "layer_accel_feedforward": layer}, seeds)
            for k in PROPORTIONAL_GAINS for layer in (True, False)]
    retuned = dict(_best(rows)["settings"])
    print(f"proportional: chosen {retuned}", flush=True)
    return {"seeds": [int(seeds[0]), int(seeds[-1])], "tasks": TASKS,
            "score": "episodes that succeed, then the median final error (smaller is better)",
            "predictive": {"stage1": stage1, "stage2": stage2, "chosen": chosen},
            "proportional": {"rows": rows, "chosen": retuned}}


def _pair(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """``a`` against ``b`` on the same episodes: the discordant successes, the exact McNemar p-value
    and the paired final-error ratio (:func:`f3r_bench.compare.compare_pair`)."""
    pair = compare_pair(a, b)
    success = pair["success"]
    p = mcnemar_p(success["a_only"], success["b_only"])
    assert p == success["p_value"]
    return {"a": a["agent"], "b": b["agent"], "a_only": success["a_only"], "b_only": success["b_only"],
            "mcnemar_p": p, "better_at_95": success["better"], "final_error_ratio": pair["final_error"]["ratio"],
            "final_error_better_at_95": pair["final_error"]["better"]}


def compare(chosen: dict[str, Any], retuned: dict[str, Any] | None, seeds) -> dict[str, Any]:
    """The held-out comparison (module docstring)."""
    from agents.pointing import PointingController

    agents = {"proportional": proportional(), "predictive": PredictivePointing(**chosen)}
    if retuned is not None:
        agents["proportional (retuned)"] = proportional(**retuned)
    agents["pointing (privileged)"] = PointingController()
    baselines = [label for label in agents if label.startswith("proportional")]
    print(f"held-out comparison on seeds {seeds[0]}-{seeds[-1]}, targets starting within {IN_VIEW_DEG:g} deg", flush=True)
    conditions = {}
    for name, kwargs in CONDITIONS.items():
        spec = _spec(name, {**_IN_VIEW, **kwargs})
        rows = {label: _run(label, agent, spec, seeds) for label, agent in agents.items()}
        pairs = {f"predictive vs {label}": _pair(rows["predictive"], rows[label]) for label in baselines}
        conditions[name] = {
            "env_kwargs": {**_IN_VIEW, **kwargs},
            "agents": {label: {k: row[k] for k in ("succeeded", "episodes", "success_rate", "median_final_error_deg")}
                       for label, row in rows.items()},
            "comparisons": pairs,
            "per_episode": {label: row["per_episode"] for label, row in rows.items()},
        }
        print(f"  {name}: " + ", ".join(f"{label} {row['succeeded']}/{row['episodes']} "
                                        f"({row['median_final_error_deg']:.3g} deg)" for label, row in rows.items()),
              flush=True)
        for label, pair in pairs.items():
            ratio = pair["final_error_ratio"]
            print(f"    {label}: {pair['a_only']} won / {pair['b_only']} lost, McNemar p = {pair['mcnemar_p']:.3g}; "
                  f"final-error ratio {ratio['value']:.3g} [{ratio['ci_low']:.3g}, {ratio['ci_high']:.3g}]", flush=True)
    names = list(conditions)
    for label in (f"predictive vs {b}" for b in baselines):
        adjusted = holm_adjusted([conditions[n]["comparisons"][label]["mcnemar_p"] for n in names])
        for name, value in zip(names, adjusted):
            conditions[name]["comparisons"][label]["mcnemar_p_holm"] = value
    return {"seeds": [int(seeds[0]), int(seeds[-1])], "episodes": len(seeds), "agents": {
        "proportional": "the benchmark's proportional agent (k = 8 /s, agents.proportional.TUNED_GAINS)",
        "predictive": chosen, "proportional (retuned)": retuned,
        "pointing (privileged)": "agents.pointing.PointingController (reads the simulator state)"},
        "conditions": conditions}


def main(argv=None) -> int:
    from f3r_eval.cli import ArgumentParser, check_output_file, int_in
    from f3r_eval.files import atomic_write_text
    from f3r_eval.machine import machine_info

    parser = ArgumentParser(prog="scripts/tune_predictive.py", description=__doc__.splitlines()[0])
    parser.add_argument("--json", default=str(DEFAULT_JSON), help=f"the results file (default {DEFAULT_JSON})")
    parser.add_argument("--tuning-seeds", type=int_in(1, len(TUNING) - TUNING_START), default=10,
                        help="tuning seeds per task, from 10_700")
    parser.add_argument("--episodes", type=int_in(1, len(HELD_OUT) - HELD_OUT_START), default=30,
                        help="held-out episodes per condition, from 901_000")
    parser.add_argument("--skip-tuning", action="store_true",
                        help="compare agents.predictive.TUNED with the proportional law (k = 8) without tuning")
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

        chosen, retuned = dict(TUNED), None
    else:
        results["tuning"] = tune(TUNING[TUNING_START:TUNING_START + args.tuning_seeds])
        chosen = results["tuning"]["predictive"]["chosen"]
        retuned = results["tuning"]["proportional"]["chosen"]
    results["comparison"] = compare(chosen, retuned, HELD_OUT[HELD_OUT_START:HELD_OUT_START + args.episodes])
    results["seconds"] = round(time.perf_counter() - started, 1)
    atomic_write_text(path, json.dumps(results, indent=1) + "\n")
    print(f"wrote {path} ({results['seconds']:.0f} s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

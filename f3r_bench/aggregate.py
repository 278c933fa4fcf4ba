"""Statistics over episodes: each episode's metrics, each (agent, scenario)'s summary with its
bootstrap confidence intervals, and the check that every agent got the same episodes.

Metrics are defined in :mod:`f3r_eval.metrics`; a result row's ``metrics`` maps each key of
:data:`STATISTICS` to :func:`f3r_eval.metrics.summarize` (value, 95 % interval, count).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.evaluation import EpisodeResult
from f3r_bench.scenarios import PIXELS_PER_RAD, ScenarioSpec, perturbed_params
from f3r_eval import metrics

__all__ = ["STATISTICS", "episode_metrics", "error_in_pixels", "aggregate", "unequal_episodes"]

STATISTICS = {
    # metric key: (per-episode field, statistic over episodes)
    "success_rate": ("success", np.mean),
    "final_error_median_deg": ("final_error_deg", np.median),
    "final_error_p95_deg": ("final_error_deg", metrics.percentile95),
    "final_error_median_px": ("final_error_px", np.median),
    "settling_time_median_s": ("settling_time_s", np.median),
    "rms_tracking_median_deg": ("rms_tracking_deg", np.median),
    "effort_median": ("effort", np.median),
    "peak_torque_median": ("peak_torque", np.median),
    "base_rate_median_deg_s": ("base_rate_deg_s", np.median),
}


def episode_metrics(episode: EpisodeResult) -> dict[str, Any]:
    """The benchmark's per-episode metrics of a completed episode (:mod:`f3r_eval.metrics`)."""
    final_deg, success, settling_time, rms_deg = episode.pointing_metrics()
    return {
        "final_error_deg": final_deg,
        "final_error_px": error_in_pixels(final_deg),
        "success": success,
        "settling_time_s": settling_time,
        "rms_tracking_deg": rms_deg,
        "effort": metrics.control_effort(episode.torque, episode.ctrl_dt),
        "peak_torque": metrics.peak_torque(episode.torque),
        "base_rate_deg_s": math.degrees(metrics.induced_base_rate(episode.base_omega)),
    }


def error_in_pixels(angle_deg: float) -> float:
    """A pointing error [deg] as the target's distance from the image centre in the realistic
    camera's image [px] (:data:`f3r_bench.scenarios.PIXELS_PER_RAD` tan(angle)); inf from 90 deg
    on (the target beside or behind the camera)."""
    if not angle_deg < 90.0:
        return math.inf
    return PIXELS_PER_RAD * math.tan(math.radians(angle_deg))


def aggregate(label: str, spec: ScenarioSpec, episodes: Sequence[EpisodeResult], bootstrap: int) -> dict[str, Any]:
    """Summary statistics with bootstrap CIs over the episodes of one agent on one scenario, and
    every episode's seed, status and metrics (``per_episode``).

    Success counts every episode (a failed or diverged one is not a success); the other metrics
    are over the episodes that completed. The resamples are seeded by scenario and metric, the
    same for every agent."""
    episodes = sorted(episodes, key=lambda e: e.seed)
    ok = [e for e in episodes if e.status == "ok"]
    failed = [e for e in episodes if e.status == "failed"]
    diverged = [e for e in episodes if e.status == "diverged"]
    errors = sorted({e.error for e in failed + diverged if e.error})
    status = "ok" if not failed else ("failed" if not ok and not diverged else "partial")
    row: dict[str, Any] = {
        "agent": label, "scenario": spec.name, "status": status, "episodes": len(episodes),
        "completed": len(ok), "failed": len(failed), "diverged": len(diverged), "errors": errors[:5],
        "metrics": {},
    }
    measured = {id(e): episode_metrics(e) for e in ok}
    for key, (field, statistic) in STATISTICS.items():
        seed = zlib.crc32(f"{spec.name}/{key}".encode())  # the same resamples for every agent
        if key == "success_rate":
            values = [float(measured[id(e)]["success"]) if e.status == "ok" else 0.0 for e in episodes]
        else:
            values = [measured[id(e)][field] for e in ok]
        row["metrics"][key] = metrics.summarize(values, statistic, n_resamples=bootstrap, seed=seed)
    row["per_episode"] = [
        {"seed": e.seed, "status": e.status, **({"error": e.error} if e.error else {}), **measured.get(id(e), {}),
         **({"param_factors": perturbed_params(e.seed, spec.mismatch)[1]} if spec.mismatch > 0 else {})}
        for e in episodes
    ]
    times = [1000.0 * e.agent_seconds / max(e.steps, 1) for e in ok if math.isfinite(e.agent_seconds)]
    row["agent_ms_per_step"] = float(np.mean(times)) if times else math.nan
    return row


def unequal_episodes(results: Sequence[dict[str, Any]], scenarios: dict[str, dict[str, Any]] | None = None) -> list[str]:
    """The fairness check: for each scenario, every agent's ``per_episode`` seeds must be the
    same list and, given the report's ``scenarios`` (their ``seeds``: first and last), the whole
    documented range in order. Returns one line per scenario where they are not (empty: fair).
    A row whose aggregation failed (no episodes listed) is left out."""
    seeds_by_scenario: dict[str, dict[str, list[int]]] = {}
    for row in results:
        if row.get("errors") and str(row["errors"][0]).startswith("aggregation:"):
            continue
        seeds_by_scenario.setdefault(row["scenario"], {})[row["agent"]] = [e["seed"] for e in row["per_episode"]]
    problems = []
    for scenario, by_agent in seeds_by_scenario.items():
        groups = "; ".join(f"{agent}: {_span(seeds)}" for agent, seeds in by_agent.items())
        if len({tuple(seeds) for seeds in by_agent.values()}) > 1:
            problems.append(f"unequal episodes on {scenario}: the agents were not given the same seeds ({groups})")
            continue
        documented = (scenarios or {}).get(scenario, {}).get("seeds")
        if documented:
            expected = list(range(documented[0], documented[-1] + 1))
            if any(seeds != expected for seeds in by_agent.values()):
                problems.append(f"unequal episodes on {scenario}: the seeds run are not the documented "
                                f"{_span(expected)} ({groups})")
    return problems


def _span(seeds: list[int]) -> str:
    if not seeds:
        return "none"
    return f"{len(seeds)} episode(s), seeds {seeds[0]}..{seeds[-1]}"

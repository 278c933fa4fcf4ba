"""Statistics that compare agents on the same episodes, and the margins of the sweeps.

**Paired comparisons** (:func:`paired_comparisons`). Every agent runs the same episodes (the same
seeds, :func:`f3r_bench.aggregate.unequal_episodes` checks it), so two agents are compared episode
by episode:

- **success**: the exact McNemar test. Of the episodes where exactly one of A and B succeeds
  (the discordant pairs: ``a_only`` where only A does, ``b_only`` where only B does), under the
  null hypothesis of equal success rates each is A's with probability 1/2; the two-sided p-value
  is ``scipy.stats.binomtest(a_only, a_only + b_only, 0.5).pvalue`` (1 when there are none).
  Beside it the difference of the success rates, ``(a_only - b_only) / n``, with a paired
  bootstrap interval (episodes resampled, both agents' outcomes kept together).
- **final error**: the median over episodes of the paired ``log10(error_A / error_B)`` (final
  pointing errors, an episode that failed or diverged counted at 180 deg, errors floored at
  1e-12 deg), with a paired-bootstrap interval: below 0 A points more finely. Reported as the
  ratio ``10^median`` with its interval.

A claim "A beats B" is **decided at 95 %** when the McNemar p-value is below 0.05 (success) or
the error interval excludes 0 with at least :data:`MIN_ERROR_PAIRS` shared episodes (error); the
report also gives the Holm-adjusted decision (and p-value) over all
success tests of the run (many pairs and scenarios are tested at once).

**Margins** (:func:`margins`). For each agent and sweep, the success rate at each setting, and the
margin: the largest delay (smallest saturation) such that the agent succeeds in at least
:data:`f3r_bench.scenarios.MARGIN_SUCCESS` of the episodes there and at every milder setting of
the sweep (None if not even at the mildest).

**Learned against the best observation-only classical law** (:func:`against_best_classical`). The
agents declare themselves learned or classical and privileged or observation-only
(:class:`agents.base.Agent`'s ``learned``, ``privileged``; the report's ``agents``). Per scenario of
the realistic track and per margin setting, the best observation-only classical law is the one of
highest success there (:func:`best_classical`), and each learned agent is compared with it on the
same episodes: the exact McNemar test, with Holm's correction over that agent's tests on the
track (or on one sweep's settings).
"""

from __future__ import annotations

import itertools
import math
import zlib
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.evaluation import FAILED_ANGLE_DEG
from f3r_bench.scenarios import MARGIN_SUCCESS

__all__ = ["CONFIDENCE", "MIN_ERROR_PAIRS", "ERROR_FLOOR_DEG", "mcnemar_p", "paired_bootstrap", "compare_pair", "paired_comparisons",
           "holm", "holm_adjusted", "margins", "margin_of", "observation_only_classical", "learned_agents",
           "best_classical", "against_best_classical"]

CONFIDENCE = 0.95
MIN_ERROR_PAIRS = 10
"""Fewest shared episodes for an error claim: a bootstrap interval of fewer says little."""
ERROR_FLOOR_DEG = 1e-12
"""Final errors are floored here before their logarithm (an exact zero has none)."""


def mcnemar_p(a_only: int, b_only: int) -> float:
    """The exact (binomial) two-sided McNemar p-value of ``a_only`` and ``b_only`` discordant pairs;
    1.0 when there are none."""
    from scipy.stats import binomtest

    a_only, b_only = int(a_only), int(b_only)
    if a_only < 0 or b_only < 0:
        raise ValueError(f"discordant counts must be >= 0, got {a_only}, {b_only}")
    if a_only + b_only == 0:
        return 1.0
    return float(binomtest(a_only, a_only + b_only, 0.5).pvalue)


def paired_bootstrap(differences: Sequence[float], statistic=np.median, n_resamples: int = 2000,
                     seed: int = 0, confidence: float = CONFIDENCE) -> dict[str, float]:
    """``{"value", "ci_low", "ci_high", "n"}``: ``statistic`` of the per-episode paired
    ``differences`` and its percentile-bootstrap interval (episodes resampled with replacement,
    from ``numpy.random.default_rng(seed)``)."""
    from f3r_eval.metrics import summarize

    return summarize(np.asarray(differences, dtype=float), statistic, confidence, n_resamples, seed)


def _final_error(episode: dict[str, Any]) -> float:
    value = episode.get("final_error_deg") if episode.get("status") == "ok" else None
    return FAILED_ANGLE_DEG if value is None or not math.isfinite(value) else float(value)


def _success(episode: dict[str, Any]) -> bool:
    return episode.get("status") == "ok" and bool(episode.get("success"))


def compare_pair(a: dict[str, Any], b: dict[str, Any], bootstrap: int = 2000, seed: int = 0) -> dict[str, Any] | None:
    """The paired comparison of two result rows (``per_episode`` lists) of one scenario, matched by
    seed; None if they share no episode."""
    by_seed_b = {e["seed"]: e for e in b["per_episode"]}
    pairs = [(e, by_seed_b[e["seed"]]) for e in a["per_episode"] if e["seed"] in by_seed_b]
    if not pairs:
        return None
    success_a = np.array([_success(x) for x, _ in pairs])
    success_b = np.array([_success(y) for _, y in pairs])
    a_only, b_only = int(np.sum(success_a & ~success_b)), int(np.sum(~success_a & success_b))
    p = mcnemar_p(a_only, b_only)
    success_difference = paired_bootstrap(success_a.astype(float) - success_b.astype(float), np.mean, bootstrap, seed)
    log_ratio = [math.log10(max(_final_error(x), ERROR_FLOOR_DEG) / max(_final_error(y), ERROR_FLOOR_DEG))
                 for x, y in pairs]
    error = paired_bootstrap(log_ratio, np.median, bootstrap, seed + 1)
    error_decided = error["n"] >= MIN_ERROR_PAIRS and (error["ci_low"] > 0 or error["ci_high"] < 0)
    return {
        "a": a["agent"], "b": b["agent"], "scenario": a["scenario"], "episodes": len(pairs),
        "success": {"a_rate": float(success_a.mean()), "b_rate": float(success_b.mean()), "a_only": a_only,
                    "b_only": b_only, "difference": success_difference, "p_value": p,
                    "decided": p < 1 - CONFIDENCE, "better": _better(a_only - b_only, p < 1 - CONFIDENCE, a, b)},
        "final_error": {"log10_ratio": error, "ratio": {k: (10.0 ** error[k] if k != "n" else error[k])
                                                        for k in ("value", "ci_low", "ci_high", "n")},
                        "decided": bool(error_decided),
                        "better": _better(-error["value"], error_decided, a, b)},
    }


def _better(sign: float, decided: bool, a: dict[str, Any], b: dict[str, Any]) -> str | None:
    """The agent the test favours (None if undecided)."""
    if not decided or sign == 0:
        return None
    return a["agent"] if sign > 0 else b["agent"]


def holm(p_values: Sequence[float], alpha: float = 1 - CONFIDENCE) -> list[bool]:
    """Holm's step-down decisions (True: rejected at family-wise level ``alpha``) for ``p_values``,
    in their order: the smallest p-values are tested first, against ``alpha / m``, ``alpha / (m - 1)``,
    ..., up to the first that is not below its threshold (it and every larger one are not rejected)."""
    order = sorted(range(len(p_values)), key=lambda i: p_values[i])
    decided = [False] * len(p_values)
    for rank, i in enumerate(order):
        if p_values[i] > alpha / (len(p_values) - rank):
            break
        decided[i] = True
    return decided


def holm_adjusted(p_values: Sequence[float]) -> list[float]:
    """Holm's adjusted p-values, in the order of ``p_values``: the ``k``-th smallest becomes
    ``min(1, max over j <= k of (m - j + 1) p_(j))``, so they never decrease in the sorted order,
    and a test is rejected by :func:`holm` at ``alpha`` exactly when its adjusted p-value is
    ``<= alpha`` (up to rounding at the threshold)."""
    order = sorted(range(len(p_values)), key=lambda i: p_values[i])
    adjusted = [1.0] * len(p_values)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(p_values) - rank) * float(p_values[i])))
        adjusted[i] = running
    return adjusted


def paired_comparisons(rows: Sequence[dict[str, Any]], agents: Sequence[str], bootstrap: int = 2000) -> list[dict[str, Any]]:
    """Every pair of ``agents`` (in that order) on every scenario of ``rows`` where both have
    episodes; each success test's Holm-adjusted decision and p-value over the whole list are added
    (``success.decided_holm``, ``success.p_value_holm``)."""
    by_key = {(row["scenario"], row["agent"]): row for row in rows if row.get("per_episode")}
    scenarios = list(dict.fromkeys(row["scenario"] for row in rows))
    out = []
    for scenario in scenarios:
        seed = zlib.crc32(f"paired/{scenario}".encode())
        for a, b in itertools.combinations(agents, 2):
            if (scenario, a) in by_key and (scenario, b) in by_key:
                result = compare_pair(by_key[(scenario, a)], by_key[(scenario, b)], bootstrap, seed)
                if result is not None:
                    out.append(result)
    p_values = [r["success"]["p_value"] for r in out]
    for result, decided, adjusted in zip(out, holm(p_values), holm_adjusted(p_values)):
        result["success"]["decided_holm"] = decided
        result["success"]["p_value_holm"] = adjusted
    return out


def margin_of(values: Sequence[float], rates: Sequence[float], mildest_first: bool = True,
              threshold: float = MARGIN_SUCCESS) -> float | None:
    """The margin of one sweep: ``values`` ordered from the mildest setting on, ``rates`` the
    success rates there; the last value before the first rate below ``threshold`` (None if the
    mildest is already below)."""
    if not mildest_first:
        values, rates = list(reversed(values)), list(reversed(rates))
    margin = None
    for value, rate in zip(values, rates):
        if rate is None or not rate >= threshold - 1e-12:  # None: not run (the sweep had stopped)
            break
        margin = value
    return margin


def margins(rows: Sequence[dict[str, Any]], specs: Sequence[Any], agents: Sequence[str]) -> dict[str, Any]:
    """Per sweep (``"delay"``, ``"saturation"``) and agent: the settings, the success rates there
    (with their intervals; None where the sweep had stopped, after two settings below the margin's
    rate) and the margin (:func:`margin_of`). ``specs``: the margin settings
    (:func:`f3r_bench.scenarios.margin_scenarios`, mildest first within each sweep)."""
    by_key = {(row["scenario"], row["agent"]): row for row in rows}
    sweeps: dict[str, Any] = {}
    for quantity in dict.fromkeys(spec.sweep[0] for spec in specs):
        settings = [spec for spec in specs if spec.sweep[0] == quantity]
        result = {"values": [spec.sweep[1] for spec in settings], "scenarios": [spec.name for spec in settings],
                  "agents": {}}
        for agent in agents:
            cells = [by_key.get((spec.name, agent)) for spec in settings]
            cells = [cell if cell is not None and cell.get("metrics") else None for cell in cells]
            if all(cell is None for cell in cells):
                continue
            rates = [None if cell is None else cell["metrics"]["success_rate"]["value"] for cell in cells]
            result["agents"][agent] = {
                "success_rate": rates,
                "success_ci": [None if cell is None else [cell["metrics"]["success_rate"]["ci_low"],
                                                          cell["metrics"]["success_rate"]["ci_high"]] for cell in cells],
                "episodes": [0 if cell is None else cell["episodes"] for cell in cells],
                "margin": margin_of(result["values"], rates),
            }
        sweeps[quantity] = result
    return sweeps


def observation_only_classical(agents: dict[str, dict[str, Any]]) -> list[str]:
    """The labels of ``agents`` (the report's ``agents``: each with ``learned`` and ``privileged``,
    as :class:`agents.base.Agent` declares them) that are classical and read only the observation,
    in their order; an agent that never loaded (its marks unknown) is not one."""
    return [label for label, info in agents.items()
            if info.get("learned") is False and info.get("privileged") is False]


def learned_agents(agents: dict[str, dict[str, Any]]) -> list[str]:
    """The labels of ``agents`` marked ``learned`` (privileged or not), in their order."""
    return [label for label, info in agents.items() if info.get("learned") is True]


def _success_rate(row: dict[str, Any] | None) -> float | None:
    if not row or not row.get("metrics") or not row.get("per_episode"):
        return None
    return row["metrics"]["success_rate"]["value"]


def best_classical(rows: Sequence[dict[str, Any]], agents: dict[str, dict[str, Any]],
                   scenarios: Sequence[str]) -> dict[str, dict[str, Any]]:
    """Per scenario of ``scenarios``: the best observation-only classical law
    (:func:`observation_only_classical`) by success rate on it, ties going to the smaller median
    final error [deg], then to the earlier agent. ``{scenario: {"agent", "success_rate",
    "candidates": {label: success rate}}}``; a scenario where none of them has a result is left out."""
    by_key = {(row["scenario"], row["agent"]): row for row in rows}
    classical = observation_only_classical(agents)
    best: dict[str, dict[str, Any]] = {}
    for scenario in scenarios:
        rates = {label: _success_rate(by_key.get((scenario, label))) for label in classical}
        rates = {label: rate for label, rate in rates.items() if rate is not None}
        if not rates:
            continue

        def median_error(label: str, scenario: str = scenario) -> float:
            error = (by_key[(scenario, label)]["metrics"].get("final_error_median_deg") or {}).get("value")
            return math.inf if error is None or not math.isfinite(error) else float(error)

        winner = min(rates, key=lambda label, rates=rates: (-rates[label], median_error(label), classical.index(label)))
        best[scenario] = {"agent": winner, "success_rate": rates[winner], "candidates": rates}
    return best


def against_best_classical(rows: Sequence[dict[str, Any]], agents: dict[str, dict[str, Any]],
                           families: dict[str, Sequence[str]], bootstrap: int = 2000) -> dict[str, Any]:
    """Each learned agent (:func:`learned_agents`) against the best observation-only classical law
    of each scenario (:func:`best_classical`), paired on the same episodes (:func:`compare_pair`,
    A the learned agent, B the classical law: the exact McNemar test on success, the paired error
    ratio). ``families``: name -> its scenarios (the realistic track's; each margin sweep's
    settings); Holm's correction runs over one learned agent's tests within one family
    (``success.decided_holm``, ``success.p_value_holm``).

    Returns ``{"best": {family: best_classical(...)}, "comparisons": [compare_pair result with
    "family" and "best_classical" added]}``; a scenario where the learned agent or every classical
    law has no result has no comparison."""
    by_key = {(row["scenario"], row["agent"]): row for row in rows if row.get("per_episode")}
    best = {family: best_classical(rows, agents, scenarios) for family, scenarios in families.items()}
    out: list[dict[str, Any]] = []
    for family, scenarios in families.items():
        for learned in learned_agents(agents):
            tests = []
            for scenario in scenarios:
                chosen = best[family].get(scenario)
                if chosen is None or (scenario, learned) not in by_key or learned == chosen["agent"]:
                    continue
                seed = zlib.crc32(f"learned-vs-classical/{scenario}".encode())
                result = compare_pair(by_key[(scenario, learned)], by_key[(scenario, chosen["agent"])], bootstrap,
                                      seed)
                if result is not None:
                    tests.append({"family": family, "best_classical": chosen["agent"], **result})
            p_values = [t["success"]["p_value"] for t in tests]
            for test, decided, adjusted in zip(tests, holm(p_values), holm_adjusted(p_values)):
                test["success"]["decided_holm"] = decided
                test["success"]["p_value_holm"] = adjusted
            out.extend(tests)
    return {"best": best, "comparisons": out}

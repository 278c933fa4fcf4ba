"""The benchmark's paired statistics (f3r_bench.compare, f3r_bench.aggregate) on inputs where the
pairing and the order matter: p-values out of order, final errors spread over decades, discordant
pairs both ways, two agents' bootstrap resamples."""

from __future__ import annotations

import math

import numpy as np
import pytest

from agents.evaluation import EpisodeResult
from f3r_bench.compare import compare_pair, holm, holm_adjusted, mcnemar_p, paired_comparisons

# -- Holm's correction, p-values out of order ------------------------------------------------------


def test_holm_maps_its_decisions_and_adjusted_p_values_back_to_the_input_order():
    """Unsorted p-values (sorted: 0.004, 0.01, 0.03, 0.035, 0.045; thresholds 0.05/5 ... 0.05/1):
    0.004 <= 0.01 and 0.01 <= 0.0125 are rejected, 0.03 > 0.05/3 stops the step-down, so 0.045 is
    not rejected although it is below its own threshold 0.05/1 (a step-down, not each on its own)."""
    p = [0.045, 0.03, 0.01, 0.035, 0.004]
    assert holm(p) == [False, False, True, False, True]
    adjusted = holm_adjusted(p)
    # sorted: 5 x 0.004, 4 x 0.01, 3 x 0.03, then max(0.09, 2 x 0.035), max(0.09, 0.045); each at its own position
    assert adjusted == pytest.approx([0.09, 0.09, 0.04, 0.09, 0.02], rel=1e-12)
    order = np.argsort(p)
    assert all(np.diff(np.asarray(adjusted)[order]) >= 0)  # monotone in the sorted order
    assert [a <= 0.05 for a in adjusted] == holm(p)  # the same decisions
    assert holm_adjusted([0.7, 0.3, 0.6]) == pytest.approx([1.0, 0.9, 1.0])  # 2 x 0.6 capped at 1
    assert holm_adjusted([]) == [] and holm([]) == []


def test_holm_of_a_permutation_is_the_permutation_of_holm():
    rng = np.random.default_rng(3)
    p = list(10 ** rng.uniform(-4, 0, 12))
    decided, adjusted = holm(p), holm_adjusted(p)
    assert 0 < sum(decided) < len(p)  # some decided, some not: the mapping matters
    for _ in range(5):
        perm = rng.permutation(len(p))
        shuffled = [p[i] for i in perm]
        assert holm(shuffled) == [decided[i] for i in perm]
        assert holm_adjusted(shuffled) == [adjusted[i] for i in perm]


def test_paired_comparisons_give_each_test_its_own_holm_result():
    """Three scenarios whose McNemar p-values are not in the order of the list: each comparison gets
    its own Holm decision and adjusted p-value."""
    rows = []
    for scenario, b_fails in (("weak", 5), ("none", 0), ("strong", 12)):  # A succeeds everywhere
        rows.append(_row("A", [True] * 20, [0.1] * 20, scenario))
        rows.append(_row("B", [True] * (20 - b_fails) + [False] * b_fails, [0.1] * 20, scenario))
    result = paired_comparisons(rows, ["A", "B"], bootstrap=200)
    assert [r["scenario"] for r in result] == ["weak", "none", "strong"]
    p = [r["success"]["p_value"] for r in result]
    assert p == pytest.approx([mcnemar_p(5, 0), 1.0, mcnemar_p(12, 0)])
    # sorted: 2^-11 x 3 = 0.0015 rejected; 2^-4 x 2 = 0.125 not; 1
    assert [r["success"]["decided_holm"] for r in result] == [False, False, True]
    assert [r["success"]["p_value_holm"] for r in result] == pytest.approx([2 * mcnemar_p(5, 0), 1.0,
                                                                             3 * mcnemar_p(12, 0)])


# -- the paired bootstrap of the final-error ratio, errors over decades ----------------------------

def _row(agent, successes, errors, scenario="s", first_seed=100):
    return {"agent": agent, "scenario": scenario,
            "per_episode": [{"seed": first_seed + i, "status": "ok", "success": bool(ok), "final_error_deg": float(err)}
                            for i, (ok, err) in enumerate(zip(successes, errors))]}


def _independent_interval(a, b, statistic, n_resamples=2000, seed=0):
    """The interval of ``statistic(a) - statistic(b)`` with A's and B's episodes resampled apart
    (as if the episodes were not shared): what the paired bootstrap must not be."""
    rng = np.random.default_rng(seed)
    a, b = np.asarray(a, float), np.asarray(b, float)
    stats = (statistic(a[rng.integers(0, a.size, (n_resamples, a.size))], axis=1)
             - statistic(b[rng.integers(0, b.size, (n_resamples, b.size))], axis=1))
    return float(np.quantile(stats, 0.025, method="lower")), float(np.quantile(stats, 0.975, method="higher"))


def test_the_error_ratio_resamples_pairs_jointly_when_errors_spread_over_decades():
    """B's final errors spread over 5.5 decades, A's half of B's in every episode (within ~12 %):
    the paired interval of the ratio is tight around 0.5 and decides for A; resampling A's and B's
    episodes apart gives an interval over two decades wide that includes 1. B's episodes are listed
    in reverse: the seeds pair them."""
    rng = np.random.default_rng(7)
    b_errors = 10 ** rng.uniform(-4, 1.5, 40)
    a_errors = b_errors * 10 ** (-0.3 + rng.normal(0, 0.05, 40))
    a = _row("A", [False] * 40, a_errors)
    b = _row("B", [False] * 40, b_errors)
    b["per_episode"].reverse()
    error = compare_pair(a, b, bootstrap=2000)["final_error"]
    log_ratios = np.log10(a_errors / b_errors)
    assert error["log10_ratio"]["value"] == pytest.approx(float(np.median(log_ratios)), rel=1e-12)
    assert error["ratio"]["value"] == pytest.approx(10 ** float(np.median(log_ratios)), rel=1e-12)
    ratio = error["ratio"]
    assert 0.45 < ratio["ci_low"] <= ratio["value"] <= ratio["ci_high"] < 0.56, ratio
    assert error["decided"] and error["better"] == "A" and ratio["n"] == 40
    low, high = _independent_interval(np.log10(a_errors), np.log10(b_errors), np.median)
    assert 10 ** low < 0.1 and 10 ** high > 5.0  # unpaired, the same data decide nothing
    # the other way round: the reciprocal ratio, for B
    reverse = compare_pair(b, a, bootstrap=2000)["final_error"]
    assert reverse["ratio"]["value"] == pytest.approx(1 / ratio["value"], rel=1e-9) and reverse["better"] == "A"


# -- the paired success difference, discordant pairs both ways -------------------------------------

def test_the_success_difference_with_discordant_pairs_both_ways():
    """40 episodes: 15 both succeed, 15 both fail, 6 only A, 4 only B. The difference is
    (6 - 4) / 40 = +0.05, its paired interval straddles 0 and is about the normal-theory one of the
    per-episode differences (sd 0.497), narrower than resampling A and B apart gives (sd 0.706);
    swapping A and B mirrors it exactly."""
    a_success = [True] * 15 + [False] * 15 + [True] * 6 + [False] * 4
    b_success = [True] * 15 + [False] * 15 + [False] * 6 + [True] * 4
    order = np.random.default_rng(4).permutation(40)  # the discordant pairs spread among the others
    a_success = [a_success[i] for i in order]
    b_success = [b_success[i] for i in order]
    a = _row("A", a_success, [0.1] * 40)
    b = _row("B", b_success, [0.1] * 40)
    s = compare_pair(a, b, bootstrap=4000)["success"]
    assert (s["a_only"], s["b_only"]) == (6, 4) and (s["a_rate"], s["b_rate"]) == (21 / 40, 19 / 40)
    assert s["p_value"] == pytest.approx(mcnemar_p(6, 4)) and not s["decided"] and s["better"] is None
    difference = s["difference"]
    assert difference["value"] == pytest.approx(0.05, abs=1e-15) and difference["n"] == 40
    assert difference["ci_low"] < 0 < difference["ci_high"]
    d = np.asarray(a_success, float) - np.asarray(b_success, float)
    normal_width = 2 * 1.96 * d.std() / math.sqrt(40)
    width = difference["ci_high"] - difference["ci_low"]
    assert width == pytest.approx(normal_width, rel=0.15)
    low, high = _independent_interval(a_success, b_success, np.mean, n_resamples=4000)
    assert width < 0.85 * (high - low)
    mirrored = compare_pair(b, a, bootstrap=4000)["success"]
    assert (mirrored["a_only"], mirrored["b_only"]) == (4, 6) and mirrored["p_value"] == s["p_value"]
    m = mirrored["difference"]
    assert (m["value"], m["ci_low"], m["ci_high"]) == (-difference["value"], -difference["ci_high"],
                                                        -difference["ci_low"])


# -- aggregate: the same resamples for every agent -------------------------------------------------

T = np.round(np.arange(501) * 0.02, 10)


def _episode(seed: int, final_deg: float) -> EpisodeResult:
    """A 10 s episode held at ``final_deg`` throughout (no torque, a still base)."""
    return EpisodeResult(seed=seed, time=T, angle=np.full(T.shape, math.radians(final_deg)), steps=500, ctrl_dt=0.02,
                         torque=np.zeros((500, 3)), base_omega=np.zeros((501, 3)), agent_seconds=0.01)


def test_aggregate_resamples_the_same_episodes_for_every_agent():
    """Agent B's final error is agent A's plus 1 deg in every episode (B's episodes given in
    another order): with the same resample indices for both, B's interval of the median is A's
    shifted by exactly 1 deg, and B's success interval (B succeeds where A fails) is A's reflected
    about 1/2. Resampled apart, the intervals would differ by far more than rounding."""
    from f3r_bench.aggregate import aggregate
    from f3r_bench.scenarios import ScenarioSpec

    spec = ScenarioSpec("paired-check", "constructed")
    rng = np.random.default_rng(11)
    errors = 10 ** rng.uniform(-2, 1, 30)  # 0.01-10 deg: some below the 0.5 deg success threshold
    a = [_episode(2000 + i, e) for i, e in enumerate(errors)]
    b = [_episode(2000 + i, e + 1.0) for i, e in enumerate(errors)][::-1]
    row_a, row_b = aggregate("A", spec, a, bootstrap=500), aggregate("B", spec, b, bootstrap=500)
    for key in ("final_error_median_deg", "final_error_p95_deg", "rms_tracking_median_deg"):
        ma, mb = row_a["metrics"][key], row_b["metrics"][key]
        assert ma["ci_high"] - ma["ci_low"] > 0.1  # a wide interval: another resample would move it
        for field in ("value", "ci_low", "ci_high"):
            assert mb[field] == pytest.approx(ma[field] + 1.0, rel=1e-12, abs=1e-12), (key, field)
    success_a = row_a["metrics"]["success_rate"]
    assert 0.2 < success_a["value"] < 0.8 and row_b["metrics"]["success_rate"]["value"] == 0.0
    c = [_episode(2000 + i, 0.1 if e >= 0.5 else 5.0) for i, e in enumerate(errors)]  # succeeds where A fails
    success_c = aggregate("C", spec, c, bootstrap=500)["metrics"]["success_rate"]
    assert success_c["value"] == pytest.approx(1 - success_a["value"])
    assert success_c["ci_low"] == pytest.approx(1 - success_a["ci_high"], abs=1e-12)
    assert success_c["ci_high"] == pytest.approx(1 - success_a["ci_low"], abs=1e-12)

"""The benchmark's metrics (f3r_env.metrics) on synthetic trajectories with known answers."""

import math
import warnings

import numpy as np
import pytest

from f3r_eval import metrics

DT = 0.02
T = np.round(np.arange(501) * DT, 10)  # 0, 0.02, ..., 10 s: an episode's sample times


def test_settling_time_of_an_exponential_decay():
    angle = 10.0 * np.exp(-T)  # crosses 0.5 deg at ln(20) = 2.9957 s; first sample below: 3.00 s
    assert metrics.settling_time(T, angle_deg=angle) == pytest.approx(3.0)


def test_settling_time_restarts_after_a_late_excursion():
    angle = 10.0 * np.exp(-T)
    angle[T == 5.0] = 1.0  # one sample back above the threshold at 5 s
    assert metrics.settling_time(T, angle_deg=angle) == pytest.approx(5.02)


def test_settling_time_never_and_immediately():
    assert metrics.settling_time(T, angle_deg=np.full_like(T, 0.6)) == math.inf
    angle = np.full_like(T, 0.1)
    angle[-1] = 0.5  # the threshold itself is not "below"
    assert metrics.settling_time(T, angle_deg=angle) == math.inf
    assert metrics.settling_time(T, angle_deg=np.full_like(T, 0.49)) == 0.0
    angle = np.full_like(T, 0.1)
    angle[100] = np.nan  # NaN counts as outside
    assert metrics.settling_time(T, angle_deg=angle) == pytest.approx(T[101])
    assert metrics.settling_time(T + 7.0, angle_deg=10.0 * np.exp(-T)) == pytest.approx(3.0)  # measured from time[0]


def test_success_hold_window_is_the_last_50_samples():
    """The hold window is half-open, t > t_end - 1 s: at 0.02 s steps exactly 50 samples."""
    assert int(metrics.hold_window(T).sum()) == 50
    assert T[metrics.hold_window(T)][0] == pytest.approx(9.02)
    rounded = np.cumsum(np.full(500, DT))  # times by repeated addition (as the simulator's), t = 0 left out
    assert int(metrics.hold_window(np.concatenate([[0.0], rounded])).sum()) == 50
    angle = np.where(T > 9.0, 0.1, 5.0)  # above up to and including t = t_end - 1 s exactly
    assert metrics.success(T, angle_deg=angle)
    assert metrics.success(T, angle_deg=np.where(np.isclose(T, 9.0), 5.0, 0.1))  # above only at t_end - 1 s
    assert not metrics.success(T, angle_deg=np.where(np.isclose(T, 9.02), 5.0, 0.1))  # above only at the next sample
    angle = np.where(T > 9.02, 0.1, 5.0)  # the next sample (the window's first) is above
    assert not metrics.success(T, angle_deg=angle)
    assert not metrics.success(T, angle_deg=np.full_like(T, 0.1) + (T == 10.0))  # the final sample above
    assert not metrics.success(T[:30], angle_deg=np.zeros(30))  # 0.58 s long: the hold was never observed
    assert metrics.success(T[:51], angle_deg=np.zeros(51))  # exactly 1 s observed


def test_final_value():
    assert metrics.final_value([3.0, 2.0, 0.25]) == 0.25


def test_rms_over_the_final_window():
    angle = np.where(T > 5.0, 2.0, 100.0)  # the window is (5, 10]: 250 samples
    assert metrics.rms_over_window(T, angle) == pytest.approx(2.0)
    assert int(metrics.tracking_window(T).sum()) == 250
    angle = np.where(T > 5.02, 2.0, 100.0)  # the window's first sample, 5.02 s, counts
    assert metrics.rms_over_window(T, angle) > 2.0
    amplitude = 3.0
    sine = amplitude * np.sin(2 * np.pi * 1.0 * T)  # five whole periods of 50 samples in the window
    assert metrics.rms_over_window(T, sine) == pytest.approx(amplitude / math.sqrt(2), rel=1e-12)
    assert metrics.rms_over_window(T, sine, window=10.0 + 1e-6) == pytest.approx(
        math.sqrt(np.mean(sine ** 2)))


def test_control_effort_and_peak_torque():
    torque = np.tile([1.0, -0.5, 0.1], (500, 1))
    assert metrics.control_effort(torque, DT) == pytest.approx((1.0 + 0.25 + 0.01) * 10.0)
    ramp = np.linspace(0.0, 1.0, 1001)[:-1, None]  # tau = t on [0, 1): integral t^2 dt -> 1/3
    assert metrics.control_effort(ramp, 1e-3) == pytest.approx(1.0 / 3.0, abs=1e-3)
    assert metrics.peak_torque(torque) == 1.0
    torque[17, 1] = -2.5
    assert metrics.peak_torque(torque) == 2.5
    with pytest.raises(ValueError):
        metrics.control_effort(torque, 0.0)


def test_induced_base_rate():
    omega = np.tile([0.1, -0.2, 0.3], (50, 1))
    assert metrics.induced_base_rate(omega) == 0.0  # a steady tumble is not induced
    omega[20] += [0.0, 0.3, 0.4]
    assert metrics.induced_base_rate(omega) == pytest.approx(0.5)


def test_bootstrap_ci_is_reproducible_and_about_right():
    rng = np.random.default_rng(1)
    values = rng.normal(3.0, 1.0, 400)
    low, high = metrics.bootstrap_ci(values, np.mean, seed=5)
    assert (low, high) == metrics.bootstrap_ci(values, np.mean, seed=5)
    assert low < values.mean() < high
    half_width = 1.96 * values.std(ddof=1) / math.sqrt(values.size)  # the normal-theory interval
    assert (high - low) / 2 == pytest.approx(half_width, rel=0.15)


def test_bootstrap_ci_coverage_is_near_95_percent():
    rng = np.random.default_rng(2)
    covered = 0
    trials = 300
    for k in range(trials):
        values = rng.exponential(1.0, 60)  # true median ln 2
        low, high = metrics.bootstrap_ci(values, np.median, n_resamples=500, seed=k)
        covered += low <= math.log(2) <= high
    assert 0.89 <= covered / trials <= 0.99


def test_bootstrap_ci_edge_cases():
    assert metrics.bootstrap_ci([4.0]) == (4.0, 4.0)
    low, high = metrics.bootstrap_ci([])
    assert math.isnan(low) and math.isnan(high)
    assert metrics.bootstrap_ci([2.0] * 10) == (2.0, 2.0)
    # a median settling time when most episodes never settle is infinite, with its interval
    low, high = metrics.bootstrap_ci([1.0, math.inf, math.inf, math.inf, math.inf, math.inf, 2.0], np.median)
    assert high == math.inf
    summary = metrics.summarize([1.0, 2.0, 3.0, 4.0], np.mean, seed=0)
    assert summary["value"] == 2.5 and summary["n"] == 4 and summary["ci_low"] <= 2.5 <= summary["ci_high"]
    with pytest.raises(ValueError):
        metrics.bootstrap_ci([1.0, 2.0], confidence=1.5)


def test_percentile95():
    values = np.arange(101.0)
    assert metrics.percentile95(values) == 95.0
    assert metrics.percentile95(np.stack([values, 2 * values]), axis=1).tolist() == [95.0, 190.0]


def test_bad_inputs_raise():
    with pytest.raises(ValueError):
        metrics.settling_time([0.0, 1.0], angle_deg=[1.0])
    with pytest.raises(ValueError):
        metrics.settling_time([1.0, 0.0], angle_deg=[1.0, 1.0])
    with pytest.raises(ValueError):
        metrics.final_value([])
    with pytest.raises(ValueError):
        metrics.induced_base_rate(np.zeros(3))


# -- paired comparisons and margins (f3r_bench.compare) on constructed data -------------------------

def _row(agent, successes, errors, scenario="s"):
    return {"agent": agent, "scenario": scenario,
            "per_episode": [{"seed": 100 + i, "status": "ok", "success": bool(ok), "final_error_deg": err}
                            for i, (ok, err) in enumerate(zip(successes, errors))]}


@pytest.mark.parametrize("a_only, b_only, p", [
    (0, 6, 2 * 0.5 ** 6),                      # all six discordant pairs one way: 0.03125
    (1, 9, 2 * (1 + 10) / 2 ** 10),            # P(X <= 1 | n = 10) doubled: 0.021484375
    (3, 3, 1.0),                               # balanced
    (0, 5, 2 * 0.5 ** 5),                      # 0.0625: five is not enough at 95 %
    (0, 0, 1.0),                               # no discordant pair
    (7, 2, 2 * sum(math.comb(9, k) for k in range(3)) / 2 ** 9),  # 0.1796875
])
def test_mcnemar_is_the_exact_binomial_p_value(a_only, b_only, p):
    from f3r_bench.compare import mcnemar_p

    assert mcnemar_p(a_only, b_only) == pytest.approx(p, rel=1e-12)
    assert mcnemar_p(b_only, a_only) == pytest.approx(p, rel=1e-12)  # two-sided: symmetric


def test_a_paired_comparison_counts_the_discordant_episodes_by_seed():
    from f3r_bench.compare import compare_pair

    # 20 shared episodes: A succeeds in all, B in the first 13 -> 7 discordant, all A's: p = 2/2^7
    a = _row("A", [True] * 20, [0.01] * 20)
    b = _row("B", [True] * 13 + [False] * 7, [0.1] * 20)
    b["per_episode"].append({"seed": 999, "status": "ok", "success": True, "final_error_deg": 0.1})  # not shared
    result = compare_pair(a, b, bootstrap=500)
    s = result["success"]
    assert result["episodes"] == 20 and (s["a_only"], s["b_only"]) == (7, 0)
    assert s["p_value"] == pytest.approx(2 / 2 ** 7) and s["decided"] and s["better"] == "A"
    assert s["difference"]["value"] == pytest.approx(7 / 20) and s["difference"]["ci_low"] > 0
    e = result["final_error"]
    assert e["ratio"]["value"] == pytest.approx(0.1) and e["decided"] and e["better"] == "A"  # A 10x finer
    # the seeds, not the order, pair the episodes
    b_shuffled = {**b, "per_episode": list(reversed(b["per_episode"]))}
    assert compare_pair(a, b_shuffled, bootstrap=500)["success"] == s


def test_undecided_differences_are_not_claimed():
    from f3r_bench.compare import compare_pair

    a = _row("A", [True] * 15 + [False] * 5, np.linspace(0.1, 1.0, 20))
    b = _row("B", [True] * 12 + [False] * 3 + [True] * 2 + [False] * 3, np.linspace(0.1, 1.0, 20)[::-1])
    result = compare_pair(a, b, bootstrap=500)
    assert (result["success"]["a_only"], result["success"]["b_only"]) == (3, 2)
    assert not result["success"]["decided"] and result["success"]["better"] is None
    assert not result["final_error"]["decided"] and result["final_error"]["better"] is None
    few = compare_pair(_row("A", [True] * 5, [0.01] * 5), _row("B", [True] * 5, [1.0] * 5), bootstrap=500)
    assert not few["final_error"]["decided"]  # 100x finer, but five episodes are too few to claim it
    failed = _row("C", [False] * 20, [0.01] * 20)
    failed["per_episode"][0]["status"] = "failed"  # a failed episode counts at 180 deg, not its stale value
    assert compare_pair(failed, a, bootstrap=500)["final_error"]["log10_ratio"]["n"] == 20


def test_holm_decides_step_down():
    from f3r_bench.compare import holm

    assert holm([0.01, 0.04, 0.03, 0.5]) == [True, False, False, False]  # 0.01 <= 0.05/4; 0.03 > 0.05/3
    assert holm([0.001, 0.012, 0.02]) == [True, True, True]  # 0.001 <= 0.05/3, 0.012 <= 0.025, 0.02 <= 0.05
    assert holm([]) == []


def test_paired_comparisons_cover_every_pair_and_scenario_once():
    from f3r_bench.compare import paired_comparisons

    rows = [_row(agent, [True] * 10, [0.1] * 10, scenario) for scenario in ("x", "y") for agent in ("A", "B", "C")]
    result = paired_comparisons(rows, ["A", "B", "C"], bootstrap=200)
    assert [(c["scenario"], c["a"], c["b"]) for c in result] == [
        (s, a, b) for s in ("x", "y") for a, b in (("A", "B"), ("A", "C"), ("B", "C"))]
    assert all("decided_holm" in c["success"] for c in result)


def test_the_margin_is_the_last_setting_before_the_first_failure():
    from f3r_bench.compare import margin_of

    delays = [0, 1, 2, 3, 4, 6, 8]
    assert margin_of(delays, [1.0, 1.0, 0.9, 0.8, 1.0, 0.0, 0.0]) == 2  # 4 holds again, but 3 did not
    assert margin_of(delays, [1.0] * 7) == 8
    assert margin_of(delays, [0.85] + [1.0] * 6) is None
    assert margin_of([1.0, 0.5, 0.1], [1.0, 0.95, 0.5]) == 0.5


def test_margins_read_the_sweep_rows():
    from f3r_bench.compare import margins
    from f3r_bench.scenarios import MARGIN_DELAYS, margin_scenarios

    specs = margin_scenarios()
    rates = {f"delay-{d}": 1.0 if d <= 3 else 0.5 for d in MARGIN_DELAYS}
    rows = [{"agent": "A", "scenario": spec.name, "episodes": 10,
             "metrics": {"success_rate": {"value": rates.get(spec.name, 1.0), "ci_low": 0.0, "ci_high": 1.0, "n": 10}}}
            for spec in specs]
    result = margins(rows, specs, ["A", "missing"])
    assert result["delay"]["agents"]["A"]["margin"] == 3 and "missing" not in result["delay"]["agents"]
    assert result["saturation"]["agents"]["A"]["margin"] == min(s.sweep[1] for s in specs if s.sweep[0] == "saturation")


def _summarised(agent, successes, error, scenario):
    """A result row with its per-episode outcomes and the two summaries best_classical reads."""
    row = _row(agent, successes, [error] * len(successes), scenario)
    row["metrics"] = {"success_rate": {"value": float(np.mean(successes))},
                      "final_error_median_deg": {"value": error}}
    return row


MARKS = {"prop": {"learned": False, "privileged": False}, "pd": {"learned": False, "privileged": False},
         "priv": {"learned": False, "privileged": True}, "ppo": {"learned": True, "privileged": False},
         "gone": {"learned": None, "privileged": None}}


def test_the_best_observation_only_classical_law_is_chosen_per_scenario_by_success():
    """Among the classical, non-privileged agents (the privileged one is better, the learned one
    too, an unloaded one has no marks): the highest success, ties to the smaller median error,
    then to the earlier agent; a scenario none of them ran is left out."""
    from f3r_bench.compare import best_classical, learned_agents, observation_only_classical

    assert observation_only_classical(MARKS) == ["prop", "pd"] and learned_agents(MARKS) == ["ppo"]
    rows = [_summarised("prop", [True] * 6 + [False] * 4, 0.2, "x"), _summarised("pd", [True] * 8 + [False] * 2, 0.3, "x"),
            _summarised("priv", [True] * 10, 0.01, "x"), _summarised("ppo", [True] * 10, 0.01, "x"),
            _summarised("prop", [True] * 5 + [False] * 5, 0.4, "y"), _summarised("pd", [True] * 5 + [False] * 5, 0.2, "y"),
            _summarised("prop", [False] * 10, 5.0, "z"), _summarised("pd", [False] * 10, 5.0, "z"),
            _summarised("ppo", [True] * 10, 0.01, "w")]
    best = best_classical(rows, MARKS, ["x", "y", "z", "w"])
    assert {name: entry["agent"] for name, entry in best.items()} == {"x": "pd", "y": "pd", "z": "prop"}
    assert best["x"]["success_rate"] == 0.8 and best["x"]["candidates"] == {"prop": 0.6, "pd": 0.8}


def test_each_learned_agent_is_paired_with_the_best_classical_law_and_holm_runs_per_family():
    """The learned agent against each scenario's best classical law on the same episodes (McNemar
    of the discordant episodes), Holm over that agent's tests within one family: the realistic
    track's two scenarios together, the sweep's one setting alone."""
    from f3r_bench.compare import against_best_classical

    rows = [  # x: ppo wins 7 discordant episodes (p = 2/2^7); y: 5 (p = 2/2^5); s1: 7 again
        _summarised("ppo", [True] * 20, 0.01, "x"), _summarised("prop", [True] * 13 + [False] * 7, 0.1, "x"),
        _summarised("pd", [True] * 10 + [False] * 10, 0.1, "x"),
        _summarised("ppo", [True] * 20, 0.01, "y"), _summarised("pd", [True] * 15 + [False] * 5, 0.1, "y"),
        _summarised("ppo", [True] * 20, 0.01, "s1"), _summarised("prop", [True] * 13 + [False] * 7, 0.1, "s1"),
    ]
    found = against_best_classical(rows, MARKS, {"realistic": ["x", "y"], "margins/latency": ["s1", "s2"]},
                                   bootstrap=200)
    assert {family: {name: entry["agent"] for name, entry in best.items()} for family, best in found["best"].items()} \
        == {"realistic": {"x": "prop", "y": "pd"}, "margins/latency": {"s1": "prop"}}
    tests = {(c["family"], c["scenario"]): c for c in found["comparisons"]}
    assert list(tests) == [("realistic", "x"), ("realistic", "y"), ("margins/latency", "s1")]
    x, y, s1 = tests.values()
    assert (x["a"], x["b"], x["best_classical"]) == ("ppo", "prop", "prop") and y["b"] == "pd"
    assert (x["success"]["a_only"], x["success"]["b_only"]) == (7, 0) and x["success"]["p_value"] == pytest.approx(2 / 2 ** 7)
    assert y["success"]["p_value"] == pytest.approx(2 / 2 ** 5)
    # Holm over the realistic pair: 2/128 * 2 and max(that, 2/32 * 1) = 0.0625; the sweep's single test: unadjusted
    assert x["success"]["p_value_holm"] == pytest.approx(4 / 128) and x["success"]["decided_holm"]
    assert y["success"]["p_value_holm"] == pytest.approx(2 / 32) and not y["success"]["decided_holm"]
    assert s1["success"]["p_value_holm"] == pytest.approx(2 / 128) and s1["success"]["decided_holm"]
    assert x["success"]["better"] == "ppo"
    none = against_best_classical(rows, {k: v for k, v in MARKS.items() if k != "ppo"}, {"realistic": ["x"]})
    assert none["comparisons"] == [] and none["best"]["realistic"]["x"]["agent"] == "prop"
    # the report's table: a row per realistic scenario, the count of decided ones, a row per sweep
    from f3r_bench.report import _learned_section

    report = {"agents": MARKS, "learned_vs_classical": found,
              "margins": {"latency": {"values": [1.0, 2.0], "agents": {"ppo": {"margin": 2.0}, "prop": {"margin": 1.0},
                                                                        "pd": {"margin": None}}}}}
    text = "\n".join(_learned_section(report, {label: label for label in MARKS}))
    assert "| x | prop | ppo | 100 / 65 | 7 / 0 | 0.016 | 0.031 | **ppo** |" in text
    assert "| y | pd | ppo | 100 / 75 | 5 / 0 | 0.062 | 0.062 | no |" in text
    assert "**ppo** on the realistic track: decided better than the best observation-only classical law in 1 of 2 " \
           "scenarios, decided worse in 0 (Holm)." in text
    assert "| latency sweep | ppo | 1 | s1 | none | 2 | 1 (prop) |" in text


# ---------------------------------------------------------------------------------------------
# metrics: input checks name the parameter


@pytest.mark.parametrize("call, message", [
    (lambda: metrics.final_value([]), r"angle must be a non-empty 1-D array"),
    (lambda: metrics.hold_window([[0.0, 1.0]]), r"time must be a non-empty 1-D array"),
    (lambda: metrics.tracking_window([]), r"time must be a non-empty 1-D array"),
    (lambda: metrics.success([], angle_deg=[0.0]), r"time must be a non-empty 1-D array"),
    (lambda: metrics.success([0.0], angle_deg=[]), r"angle_deg must be a non-empty 1-D array"),
    (lambda: metrics.success([0.0, 1.0], angle_deg=[0.0]), r"time and angle_deg must have the same shape"),
    (lambda: metrics.settling_time([0.0, 0.0], angle_deg=[0.0, 0.0]), r"time must be strictly increasing"),
    (lambda: metrics.control_effort([[1.0]], 0.0), r"dt must be > 0, got 0.0"),
    (lambda: metrics.control_effort(np.zeros((0, 3)), 1.0), r"torque must have shape \(n, joints\) with n > 0"),
    (lambda: metrics.peak_torque(np.zeros((2, 2, 2))), r"torque must have shape \(n, joints\) with n > 0"),
    (lambda: metrics.induced_base_rate(np.zeros((0, 3))), r"omega must have shape \(n, 3\) with n > 0"),
    (lambda: metrics.induced_base_rate(np.zeros((2, 3, 1))), r"omega must have shape \(n, 3\) with n > 0"),
    (lambda: metrics.bootstrap_ci([1.0, 2.0], confidence=0.0), r"confidence must be in \(0, 1\), got 0.0"),
])
def test_metric_input_errors_name_the_parameter(call, message):
    with pytest.raises(ValueError, match=message):
        call()


@pytest.mark.parametrize("confidence", [0.0, 1.0, 1.5, -0.1, math.nan])
def test_bootstrap_confidence_outside_the_open_unit_interval_is_refused(confidence):
    with pytest.raises(ValueError, match="confidence"):
        metrics.bootstrap_ci([1.0, 2.0, 3.0], confidence=confidence)


def test_repeated_sample_times_are_refused():
    # strictly increasing: an equal pair is as wrong as a decreasing one
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.success([0.0, 1.0, 1.0, 2.0], angle_deg=[0.0] * 4)


def test_integer_inputs_are_computed_in_floating_point():
    # unsigned integers would wrap around (decreasing time looks increasing, 16**2 == 0 in uint8)
    with pytest.raises(ValueError, match="strictly increasing"):
        metrics.success(np.array([2, 1], dtype=np.uint8), angle_deg=[0.0, 0.0])
    assert metrics.control_effort(np.array([[16]], dtype=np.uint8), 1.0) == 256.0
    assert metrics.induced_base_rate(np.array([[1, 0, 0], [0, 0, 0]], dtype=np.uint8)) == 1.0


# ---------------------------------------------------------------------------------------------
# metrics: window and threshold boundaries


def test_final_window_excludes_a_sample_exactly_at_its_start():
    start = 2.0 - 1.0 + 1e-9  # time[-1] - length + the 1e-9 s tolerance, computed as the module does
    assert metrics.hold_window([0.0, start, 2.0], 1.0).tolist() == [False, False, True]
    assert metrics.tracking_window([0.0, start, 2.0], 1.0).tolist() == [False, False, True]


def test_success_needs_the_angle_strictly_below_the_threshold():
    time = np.arange(0, 100) * 0.02
    assert not metrics.success(time, angle_deg=np.full(100, 0.5), threshold_deg=0.5)
    assert metrics.success(time, angle_deg=np.full(100, np.nextafter(0.5, 0.0)), threshold_deg=0.5)


def test_success_measures_the_episode_length_from_its_first_sample():
    # 0.5 s observed, starting at t = 5 s: shorter than the hold, so no success
    assert not metrics.success([5.0, 5.25, 5.5], angle_deg=[0.0, 0.0, 0.0], hold=1.0)
    # exactly the hold (up to the tolerance) is long enough
    assert metrics.success([0.0, 1.0 - 1e-9], angle_deg=[0.0, 0.0], hold=1.0)


def test_pointing_metrics_are_the_four_single_metrics():
    time = np.arange(0, 400) * 0.02
    angle = np.where(time < 3.0, 10.0, 0.1) + 0.01 * np.sin(time)
    expected = (metrics.final_value(angle), metrics.success(time, angle_deg=angle), metrics.settling_time(time, angle_deg=angle),
                metrics.rms_over_window(time, angle))
    assert metrics.pointing_metrics(time, angle_deg=angle) == expected
    assert expected[0] == pytest.approx(0.1 + 0.01 * math.sin(time[-1]))
    assert expected[1] is True
    assert expected[2] == pytest.approx(3.0)
    assert 0.09 < expected[3] < 0.11


# ---------------------------------------------------------------------------------------------
# metrics: torques and base rate


def test_a_one_dimensional_torque_is_one_joint():
    assert metrics.control_effort([3.0, 4.0], 0.5) == 12.5
    assert metrics.peak_torque([-3.0, 2.0]) == 3.0


def test_a_single_control_interval_is_an_episode():
    assert metrics.control_effort([[1.0, 2.0, 2.0]], 1.0) == 9.0
    assert metrics.peak_torque([[1.0, -2.5, 2.0]]) == 2.5
    assert metrics.induced_base_rate([[1.0, 2.0, 3.0]]) == 0.0


def test_induced_base_rate_is_the_largest_change_from_the_first_sample():
    omega = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [3.0, 0.0, 0.0]]
    assert metrics.induced_base_rate(omega) == 3.0  # per sample, from omega[0], the largest
    assert metrics.induced_base_rate([[0.0, 0.0, 0.0], [0.0, 3.0, 4.0]]) == 5.0


# ---------------------------------------------------------------------------------------------
# metrics: the bootstrap recipe of the docstring, step by step


def _documented_bootstrap(values, statistic, confidence, n_resamples, seed):
    values = np.asarray(values, dtype=float)
    rng = np.random.default_rng(seed)
    stats = statistic(values[rng.integers(0, values.size, size=(n_resamples, values.size))], axis=1)
    alpha = (1.0 - confidence) / 2.0
    return (float(np.quantile(stats, alpha, method="lower")), float(np.quantile(stats, 1.0 - alpha, method="higher")))


VALUES = np.random.default_rng(123).normal(size=40)


def test_bootstrap_defaults_are_median_95_percent_2000_resamples_seed_0():
    expected = _documented_bootstrap(VALUES, np.median, 0.95, 2000, 0)
    assert metrics.bootstrap_ci(VALUES) == expected
    summary = metrics.summarize(VALUES)
    assert summary == {"value": float(np.median(VALUES)), "ci_low": expected[0], "ci_high": expected[1], "n": 40}


def test_bootstrap_draws_2000_resamples_by_default():
    # the mean of a resample of 40 normal values is (almost surely) distinct for every resample,
    # so a 2001st resample moves the 2.5 % quantile (the medians of the default tie too often)
    expected = _documented_bootstrap(VALUES, np.mean, 0.95, 2000, 0)
    assert metrics.bootstrap_ci(VALUES, np.mean) == expected
    summary = metrics.summarize(VALUES, np.mean)
    assert (summary["ci_low"], summary["ci_high"]) == expected


def test_the_statistic_sees_the_values_as_floats():
    seen = []

    def statistic(values, axis=None):
        seen.append(values.dtype)
        return np.median(values, axis=axis)

    metrics.summarize(np.array([1, 5, 2, 7], dtype=np.uint8), statistic)
    metrics.bootstrap_ci([True, False, True], statistic)
    assert seen and all(dtype == np.float64 for dtype in seen)


def test_bootstrap_passes_every_argument_through():
    expected = _documented_bootstrap(VALUES, np.mean, 0.8, 500, 7)
    assert metrics.bootstrap_ci(VALUES, np.mean, 0.8, 500, 7) == expected
    summary = metrics.summarize(VALUES, np.mean, 0.8, 500, 7)
    assert (summary["ci_low"], summary["ci_high"]) == expected
    assert summary["value"] == float(np.mean(VALUES))


def test_bootstrap_of_two_values_is_an_interval():
    low, high = metrics.bootstrap_ci([0.0, 1.0], np.mean)
    assert low == 0.0 and high == 1.0  # the 2.5 % and 97.5 % of 2000 resamples reach both ends


def test_bootstrap_with_infinite_values_warns_nothing():
    # numpy's interpolating percentile computes inf - inf when a resample's top values are
    # infinite; bootstrap_ci silences that warning (the resulting interval is not pinned here:
    # percentile95 gives nan there)
    values = [1.0, 2.0, math.inf, math.inf, 3.0, math.inf]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        interval = metrics.bootstrap_ci(values, metrics.percentile95)
    assert len(interval) == 2 and all(isinstance(bound, float) for bound in interval)


def test_summary_of_one_and_of_no_values():
    assert metrics.summarize([3.0]) == {"value": 3.0, "ci_low": 3.0, "ci_high": 3.0, "n": 1}
    empty = metrics.summarize([])
    assert set(empty) == {"value", "ci_low", "ci_high", "n"} and empty["n"] == 0
    assert all(math.isnan(empty[key]) for key in ("value", "ci_low", "ci_high"))

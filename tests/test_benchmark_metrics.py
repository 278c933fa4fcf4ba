"""The benchmark's metrics (f3r_env.metrics) on synthetic trajectories with known answers."""

import math

import numpy as np
import pytest

from f3r_env import metrics

DT = 0.02
T = np.round(np.arange(501) * DT, 10)  # 0, 0.02, ..., 10 s: an episode's sample times


def test_settling_time_of_an_exponential_decay():
    angle = 10.0 * np.exp(-T)  # crosses 0.5 deg at ln(20) = 2.9957 s; first sample below: 3.00 s
    assert metrics.settling_time(T, angle) == pytest.approx(3.0)


def test_settling_time_restarts_after_a_late_excursion():
    angle = 10.0 * np.exp(-T)
    angle[T == 5.0] = 1.0  # one sample back above the threshold at 5 s
    assert metrics.settling_time(T, angle) == pytest.approx(5.02)


def test_settling_time_never_and_immediately():
    assert metrics.settling_time(T, np.full_like(T, 0.6)) == math.inf
    angle = np.full_like(T, 0.1)
    angle[-1] = 0.5  # the threshold itself is not "below"
    assert metrics.settling_time(T, angle) == math.inf
    assert metrics.settling_time(T, np.full_like(T, 0.49)) == 0.0
    angle = np.full_like(T, 0.1)
    angle[100] = np.nan  # NaN counts as outside
    assert metrics.settling_time(T, angle) == pytest.approx(T[101])
    assert metrics.settling_time(T + 7.0, 10.0 * np.exp(-T)) == pytest.approx(3.0)  # measured from time[0]


def test_success_hold_window_is_the_last_50_samples():
    """The hold window is half-open, t > t_end - 1 s: at 0.02 s steps exactly 50 samples."""
    assert int(metrics.hold_window(T).sum()) == 50
    assert T[metrics.hold_window(T)][0] == pytest.approx(9.02)
    rounded = np.cumsum(np.full(500, DT))  # times by repeated addition (as the simulator's), t = 0 left out
    assert int(metrics.hold_window(np.concatenate([[0.0], rounded])).sum()) == 50
    angle = np.where(T > 9.0, 0.1, 5.0)  # above up to and including t = t_end - 1 s exactly
    assert metrics.success(T, angle)
    assert metrics.success(T, np.where(np.isclose(T, 9.0), 5.0, 0.1))  # above only at t_end - 1 s
    assert not metrics.success(T, np.where(np.isclose(T, 9.02), 5.0, 0.1))  # above only at the next sample
    angle = np.where(T > 9.02, 0.1, 5.0)  # the next sample (the window's first) is above
    assert not metrics.success(T, angle)
    assert not metrics.success(T, np.full_like(T, 0.1) + (T == 10.0))  # the final sample above
    assert not metrics.success(T[:30], np.zeros(30))  # 0.58 s long: the hold was never observed
    assert metrics.success(T[:51], np.zeros(51))  # exactly 1 s observed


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
        metrics.settling_time([0.0, 1.0], [1.0])
    with pytest.raises(ValueError):
        metrics.settling_time([1.0, 0.0], [1.0, 1.0])
    with pytest.raises(ValueError):
        metrics.final_value([])
    with pytest.raises(ValueError):
        metrics.induced_base_rate(np.zeros(3))

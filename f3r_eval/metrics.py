"""Episode metrics of the benchmark, as pure numpy functions of recorded trajectories.

Every function takes plain arrays (no env, no MuJoCo), so each can be checked on synthetic
trajectories with known answers. Conventions:

* ``time``: sample times [s], increasing; ``angle_deg``: the pointing angle at those times
  (:func:`f3r_env.geometry.pointing_angle`) in **degrees**, as the thresholds are. The env's
  ``info["pointing_angle"]`` is in radians: pass ``angle_deg=np.degrees(angles)``. The functions
  with a threshold take the angle only as the keyword ``angle_deg`` and the threshold as
  ``threshold_deg``, so that every call names the unit (a positional angle raises ``TypeError``);
  :func:`final_value` and :func:`rms_over_window` return the unit they are given;
* ``torque``: the joint torques applied over each control interval [N m], shape (n, 3), held
  constant over an interval of length ``dt`` (zero-order hold, as the env applies them);
* a trajectory's last sample is the end of the episode.

The definitions (also in ``docs/benchmark.md``, "Metrics"):

* **success**: the pointing angle is below ``threshold_deg`` (0.5 deg) at every sample of the final
  ``hold`` seconds (1 s), the half-open window ``time > time[-1] - hold`` (:func:`hold_window`:
  exactly 50 samples at 0.02 s steps) -- "reached and held";
* **settling time**: the earliest sample time from which the angle stays below ``threshold_deg``
  up to the end; ``inf`` if the final sample is not below it;
* **RMS tracking error**: the root mean square of the angle over the samples of the final
  ``window`` seconds, the same half-open convention ``time > time[-1] - window`` (5 s: 250
  samples at 0.02 s; the first half of an episode is left for acquisition);
* **control effort**: ``integral |tau|^2 dt = sum_k |tau_k|^2 dt`` [N^2 m^2 s];
* **peak torque**: ``max_k max_i |tau_k,i|`` [N m];
* **induced base rate**: ``max_t |omega(t) - omega(0)|``, the largest change of the base's angular
  velocity (earth frame) from its initial value [rad/s, or the unit given].

Sample times are compared with a tolerance of 1e-9 s (times accumulate by repeated addition of
the step), so a sample at ``time[-1] - hold`` up to rounding is outside the window.

This is the single definition of these metrics: the benchmark (``benchmark.py``), the learning
scripts' held-out evaluations, training's periodic evaluation and the classical controller's tuning (``agents.pointing``) all call
these functions with these constants.

This module imports only numpy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

__all__ = [
    "SUCCESS_THRESHOLD_DEG",
    "HOLD_S",
    "TRACKING_WINDOW_S",
    "final_value",
    "hold_window",
    "tracking_window",
    "success",
    "settling_time",
    "rms_over_window",
    "pointing_metrics",
    "control_effort",
    "peak_torque",
    "induced_base_rate",
    "bootstrap_ci",
    "percentile95",
    "summarize",
]

SUCCESS_THRESHOLD_DEG = 0.5
"""Pointing angle [deg] below which the target counts as centred."""
HOLD_S = 1.0
"""How long [s] the angle must stay below the threshold at the end of an episode."""
TRACKING_WINDOW_S = 5.0
"""Final window [s] over which the RMS tracking error is taken."""

# Sample times are multiples of ctrl_dt computed by repeated addition: compare with a tolerance.
_TIME_TOL = 1e-9


def _as_1d(name: str, values) -> np.ndarray:
    array = np.asarray(values, dtype=float)
    if array.ndim != 1 or array.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D array, got shape {array.shape}")
    return array


def _time_and_angle(time, angle, name: str = "angle") -> tuple[np.ndarray, np.ndarray]:
    time, angle = _as_1d("time", time), _as_1d(name, angle)
    if time.shape != angle.shape:
        raise ValueError(f"time and {name} must have the same shape, got {time.shape} and {angle.shape}")
    if time.size > 1 and np.any(np.diff(time) <= 0):
        raise ValueError("time must be strictly increasing")
    return time, angle


def final_value(angle) -> float:
    """The last sample (the final pointing error), in the unit of ``angle``."""
    return float(_as_1d("angle", angle)[-1])


def _final_window(time: np.ndarray, length: float) -> np.ndarray:
    return time > time[-1] - length + _TIME_TOL


def hold_window(time, hold: float = HOLD_S) -> np.ndarray:
    """Boolean mask of the samples in the final hold window ``time > time[-1] - hold`` (half-open:
    ``(t_end - hold, t_end]``; 50 samples for a 1 s hold at 0.02 s steps)."""
    return _final_window(_as_1d("time", time), hold)


def tracking_window(time, window: float = TRACKING_WINDOW_S) -> np.ndarray:
    """Boolean mask of the samples in the final tracking window ``time > time[-1] - window``
    (half-open, as :func:`hold_window`; 250 samples for 5 s at 0.02 s steps)."""
    return _final_window(_as_1d("time", time), window)


def success(time, *, angle_deg, threshold_deg: float = SUCCESS_THRESHOLD_DEG, hold: float = HOLD_S) -> bool:
    """True if ``angle_deg < threshold_deg`` at every sample with ``time > time[-1] - hold``
    (:func:`hold_window`); both angles in degrees, ``time`` and ``hold`` in seconds.

    An episode shorter than ``hold`` cannot succeed (the hold was not observed)."""
    time, angle_deg = _time_and_angle(time, angle_deg, "angle_deg")
    if time[-1] - time[0] < hold - _TIME_TOL:
        return False
    return bool(np.all(angle_deg[_final_window(time, hold)] < threshold_deg))


def settling_time(time, *, angle_deg, threshold_deg: float = SUCCESS_THRESHOLD_DEG) -> float:
    """Earliest ``time[k]`` [s] such that ``angle_deg[j] < threshold_deg`` for every ``j >= k``
    (both in degrees), measured from ``time[0]``; ``inf`` if the last sample is not below the
    threshold."""
    time, angle_deg = _time_and_angle(time, angle_deg, "angle_deg")
    outside = np.flatnonzero(~(angle_deg < threshold_deg))  # NaN counts as outside
    if outside.size == 0:
        return 0.0
    last = outside[-1]
    if last == angle_deg.size - 1:
        return math.inf
    return float(time[last + 1] - time[0])


def rms_over_window(time, angle, window: float = TRACKING_WINDOW_S) -> float:
    """Root mean square of ``angle`` over the samples with ``time > time[-1] - window``
    (:func:`tracking_window`; with ``window`` = 5 s and 0.02 s steps: the final 250 samples), in
    the unit of ``angle``."""
    time, angle = _time_and_angle(time, angle)
    chosen = angle[_final_window(time, window)]
    return float(np.sqrt(np.mean(chosen * chosen)))


def pointing_metrics(time, *, angle_deg) -> tuple[float, bool, float, float]:
    """One episode's (final value [deg], success, settling time [s], RMS over the tracking window
    [deg]) of its pointing angle ``angle_deg`` [deg] at the sample times ``time`` [s], with this
    module's constants."""
    return (final_value(angle_deg), success(time, angle_deg=angle_deg), settling_time(time, angle_deg=angle_deg),
            rms_over_window(time, angle_deg))


def _torques(torque) -> np.ndarray:
    torque = np.asarray(torque, dtype=float)
    if torque.ndim == 1:
        torque = torque[:, None]
    if torque.ndim != 2 or torque.shape[0] == 0:
        raise ValueError(f"torque must have shape (n, joints) with n > 0, got {torque.shape}")
    return torque


def control_effort(torque, dt: float) -> float:
    """``integral |tau|^2 dt`` of a zero-order-hold torque sequence: ``sum_k |tau_k|^2 dt``."""
    if not dt > 0:
        raise ValueError(f"dt must be > 0, got {dt}")
    torque = _torques(torque)
    return float(np.sum(torque * torque) * dt)


def peak_torque(torque) -> float:
    """Largest absolute joint torque over the episode."""
    return float(np.max(np.abs(_torques(torque))))


def induced_base_rate(omega) -> float:
    """``max_t |omega(t) - omega(0)|`` for angular velocities ``omega`` of shape (n, 3)."""
    omega = np.asarray(omega, dtype=float)
    if omega.ndim != 2 or omega.shape[0] == 0:
        raise ValueError(f"omega must have shape (n, 3) with n > 0, got {omega.shape}")
    return float(np.max(np.linalg.norm(omega - omega[0], axis=1)))


def bootstrap_ci(values, statistic: Callable[[np.ndarray], float] = np.median, confidence: float = 0.95,
                 n_resamples: int = 2000, seed: int = 0) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of ``statistic`` over ``values`` (episodes).

    ``n_resamples`` resamples of the episodes with replacement, drawn from
    ``numpy.random.default_rng(seed)`` (so the interval is reproducible); the interval is the
    ``(1 - confidence)/2`` and ``(1 + confidence)/2`` quantiles of the resampled statistic.
    ``statistic`` must accept an ``axis`` keyword (numpy reductions do) and may return ``inf``
    (e.g. a median settling time when most episodes never settle). One value gives a zero-width
    interval; no values give ``(nan, nan)``.
    """
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        return math.nan, math.nan
    if values.size == 1:
        value = float(statistic(values))
        return value, value
    rng = np.random.default_rng(seed)
    samples = values[rng.integers(0, values.size, size=(n_resamples, values.size))]
    with np.errstate(invalid="ignore"):  # inf - inf in interpolation between two infinite samples
        stats = np.asarray(statistic(samples, axis=1), dtype=float)
        alpha = (1.0 - confidence) / 2.0
        # 'lower'/'higher' quantiles (no interpolation): exact with infinite statistics too.
        low = np.quantile(stats, alpha, method="lower")
        high = np.quantile(stats, 1.0 - alpha, method="higher")
    return float(low), float(high)


def summarize(values, statistic: Callable[..., float] = np.median, confidence: float = 0.95,
              n_resamples: int = 2000, seed: int = 0) -> dict[str, float]:
    """``{"value", "ci_low", "ci_high", "n"}``: the statistic over episodes and its bootstrap CI."""
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        return {"value": math.nan, "ci_low": math.nan, "ci_high": math.nan, "n": 0}
    low, high = bootstrap_ci(values, statistic, confidence, n_resamples, seed)
    return {"value": float(statistic(values)), "ci_low": low, "ci_high": high, "n": int(values.size)}


def percentile95(values, axis=None):
    """95th percentile (numpy's linear interpolation), usable as a bootstrap statistic. Finite
    values only: where the interpolation reaches an ``inf`` numpy returns NaN (``inf - inf``)."""
    return np.percentile(values, 95, axis=axis)

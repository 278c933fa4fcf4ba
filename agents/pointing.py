"""A model-based pointing controller for Floating3R (privileged: it reads the simulator state).

The law, in two loops, recomputed every control step (``ctrl_dt`` = 0.02 s) from the current
MuJoCo state:

**Outer loop: the camera's angular velocity (task space, earth frame).**

* Pointing error on the sphere, valid everywhere: with ``z`` the optical axis and ``s`` the unit
  line of sight to the target (both in {E}; ``s`` is :func:`f3r_env.geometry.line_of_sight` of
  the seed's ``e``, rotated to {E}), the rotation vector that turns ``z`` onto ``s`` is
  ``phi = angle * (z x s) / |z x s|`` with ``angle`` = :func:`f3r_env.geometry.pointing_angle`
  in [0, pi]. Unlike the seed's tangents it does not flip sign behind the camera. Straight
  behind (``z x s`` = 0, ``angle`` = pi) the axis is taken as joint 2's axis, which is always
  perpendicular to the optical axis.
* Desired camera angular velocity ``w_des = sat(k_p phi) + w_los``: ``w_los = r x (v_t - v_c)
  / |r|^2`` is the line of sight's own angular velocity (``r`` camera-to-target, ``v_t`` the
  target's velocity, ``v_c`` the camera's), a feed-forward that lets the camera follow a moving
  target (and the camera's own translation) without a steady lag. ``sat`` caps the commanded
  slew rate at ``max_rate`` rad/s so that a target behind the camera is approached along the
  great circle without overshoot.

**Generalized Jacobian, singular arm, inner loop (computed torque with the base's reaction).**
``w_des`` is realised by :class:`f3r_env.camera_rate.ComputedTorque`, which this controller is (its
module docstring gives the math): the generalized Jacobian from momentum conservation, damped least
squares across the optical axis with the singularity escape at sin theta2 = 0, and computed torque
with the free-floating inertia, the base's reaction and the clipped acceleration feed-forward
(left out on the first step after :meth:`PointingController.reset`). ``ctrl_dt`` is the env's
(``env.unwrapped.ctrl_dt``). The observation-only :class:`CameraRateLayer` drives the same
realisation from the 18 observed values; it lives in :mod:`f3r_env.camera_rate` and is
re-exported here.

The controller keeps its own ``MjData`` (the env's state is copied in and ``mj_forward`` run on
the copy), so the env's data is never written. It reads ``env.unwrapped``'s ``model``,
``data``, ``ctrl_dt``, ``camera_site_id``, ``target_position`` and ``target_velocity()``: it is
**privileged** (``privileged = True``); the observation passed to :meth:`predict` is not used.

**Tuning** (``python -m agents.pointing --tune``): on seeds 10_000-10_999 only
(:data:`f3r_eval.seeds.TUNING`, the classical agents' range; the benchmark and the PPO work use
other ranges). Procedure: the structure (sphere error, feed-forwards, escape) was fixed first from
the physics; then a grid over ``k_p`` in {2, 4, 6} x ``k_v`` in {10, 15, 25} (the other
parameters at their defaults) on 20 default episodes (seeds 10_000-10_019) and 10 circular-target
episodes (seeds 10_500-10_509), scored by (1) the number of episodes that succeed
(:func:`f3r_eval.metrics.success`: below 0.5 degrees over the last 1 s), (2) the mean time to first
reach 0.5 degrees. ``k_p = 6``,
``k_v = 15`` were chosen; the singular-arm escape and the damped least squares were checked by
hand-built starts at theta = 0 with targets in the lost direction. ``python -m agents.pointing``
(:func:`main`, through :func:`agents.evaluation.evaluate_agent`) reports the success rate on
seeds 10_000-10_099 (what the tests check) and the tracking errors, the RMS angle over the
last 5 s (:func:`f3r_eval.metrics.rms_over_window`; ``docs/agents.md``). All of these
metrics are :mod:`f3r_eval.metrics`' (the benchmark's), from the episode recorder of
:mod:`agents.evaluation`.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from agents.base import Agent
from agents.evaluation import evaluate_agent
from f3r_env import geometry
from f3r_env.camera_rate import CameraRateLayer, ComputedTorque
from f3r_env.checks import scalar
from f3r_eval import metrics
from f3r_eval.cli import ArgumentParser, int_in
from f3r_eval.seeds import TUNING

__all__ = ["PointingController", "CameraRateLayer", "TRACKING_ERROR_DEG", "STATIC_SEEDS", "MOVING_SEEDS", "tune",
           "main"]


class PointingController(Agent, ComputedTorque):
    """Model-based pointing: sphere error, LOS-rate feed-forward, generalized Jacobian, computed
    torque with the free base's reaction, saturation. See the module docstring; the realisation of
    the camera rate (``_bind``, ``_realise``) is :class:`f3r_env.camera_rate.ComputedTorque`'s.

    Args:
        k_p: outer-loop gain [1/s] on the pointing rotation vector.
        k_v: inner-loop joint-rate gain [1/s].
        max_rate: cap on the feedback part of the commanded camera rate [rad/s].
        sigma_min: singular value of ``P J*`` below which damping is added.
        damping: damped-least-squares factor at a singular ``P J*``.
        escape_sin: ``|sin theta2|`` below which the singularity escape acts.
        escape_gain: joint-2 rate per unit unachievable command at ``sin theta2 = 0``.
        feedforward: include the line-of-sight rate feed-forward ``w_los``.
        accel_feedforward: add the joint-acceleration feed-forward, the clipped rate of change of
            ``dtheta_des`` over one control period (module docstring, inner loop).
        max_accel_ff: clip of that feed-forward [rad/s^2], elementwise.

    Raises:
        ValueError: a gain, rate, threshold or clip that is negative, not finite, or zero where
            it must be positive (``k_p``, ``k_v``, ``max_rate``, ``sigma_min``, ``escape_sin``),
            naming the parameter.
    """

    name = "pointing"
    privileged = True
    learned = False
    reads = "privileged: the true state (joint and base state, target position and velocity)"
    uses_model = "the nominal model (generalized Jacobian, computed torque)"

    def __init__(self, k_p: float = 6.0, k_v: float = 15.0, max_rate: float = 2.5,
                 sigma_min: float = 0.2, damping: float = 0.1, escape_sin: float = 0.2,
                 escape_gain: float = 1.0,
                 feedforward: bool = True, accel_feedforward: bool = True, max_accel_ff: float = 2.0):
        positive = {"k_p": k_p, "k_v": k_v, "max_rate": max_rate, "sigma_min": sigma_min, "escape_sin": escape_sin}
        non_negative = {"damping": damping, "escape_gain": escape_gain, "max_accel_ff": max_accel_ff}
        for name, value in {**positive, **non_negative}.items():  # every setting, in this order
            scalar(name, value, low=0.0, low_inclusive=name not in positive)
        ComputedTorque.__init__(self, k_v=k_v, sigma_min=sigma_min, damping=damping, escape_sin=escape_sin,
                                escape_gain=escape_gain, accel_feedforward=accel_feedforward,
                                max_accel_ff=max_accel_ff)
        self.k_p = float(k_p)
        self.max_rate = float(max_rate)
        self.feedforward = bool(feedforward)
        self._env = None

    # -- interface ----------------------------------------------------------------------------

    def reset(self, env: Any = None) -> None:
        """Bind to ``env`` (required: this agent reads the simulator state)."""
        if env is None:
            raise ValueError("PointingController is privileged: reset(env) needs the env")
        base = env.unwrapped
        ctrl_dt = getattr(base, "ctrl_dt", None)
        if ctrl_dt is None or not float(ctrl_dt) > 0:
            raise ValueError(f"PointingController needs env.unwrapped.ctrl_dt > 0 (the control period), got {ctrl_dt!r}")
        self._bind(base.model, float(ctrl_dt), base.camera_site_id)
        self._env = base
        self._last_dtheta_des = None

    def predict(self, observation: np.ndarray = None, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        if self._env is None:
            raise RuntimeError("call reset(env) before predict()")
        if episode_start is not None and np.any(episode_start):  # a new episode: no feed-forward memory
            self._last_dtheta_des = None
        env = self._env
        return self.action(env.data.qpos, env.data.qvel, env.target_position, env.target_velocity()), state

    # -- the law ------------------------------------------------------------------------------

    def action(self, qpos: np.ndarray, qvel: np.ndarray, target: np.ndarray,
               target_velocity: np.ndarray) -> np.ndarray:
        """The normalized action (float32, in [-1, 1]) for a full state and the target."""
        model, data = self._model, self._data
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        data.ctrl[:] = 0.0
        mujoco.mj_forward(model, data)  # what _realise reads: the factorised inertia, bias and passive forces
        mujoco.mj_jacSite(model, data, self._jacp, self._jacr, self._site)
        qv = np.asarray(qvel, dtype=float)

        rotation = data.site_xmat[self._site].reshape(3, 3)
        cam = data.site_xpos[self._site]
        r = np.asarray(target, dtype=float) - cam
        e = geometry.target_in_camera(cam, rotation, target)  # the seed's e
        angle = geometry.pointing_angle(e)
        sight = rotation @ geometry.line_of_sight(e)
        z = rotation[:, 2]
        axis2 = data.xmat[self._joint2_body].reshape(3, 3)[:, 2]  # joint 2's axis, always _|_ z

        # Pointing error on the sphere (rotation vector turning z onto the line of sight).
        cross = np.cross(z, sight)
        norm = math.sqrt(cross @ cross)
        if norm > 1e-9:
            phi = (angle / norm) * cross
        elif angle > 1.0:  # straight behind: turn about joint 2's axis
            phi = angle * axis2
        else:
            phi = np.zeros(3)

        w_fb = self.k_p * phi
        rate = math.sqrt(w_fb @ w_fb)
        if rate > self.max_rate:
            w_fb *= self.max_rate / rate
        w_des = w_fb
        if self.feedforward:
            dist2 = float(r @ r)
            if dist2 > 1e-12:
                v_cam = self._jacp @ qv
                w_des = w_des + np.cross(r, np.asarray(target_velocity, dtype=float) - v_cam) / dist2

        action, self._last_dtheta_des = self._realise(w_des, qpos, qv, self._last_dtheta_des)
        return action

# -- evaluation and tuning (seeds of this module's own range) -------------------------------------

TRACKING_ERROR_DEG = {"linear": 3e-4, "circular": 0.013}
"""Documented steady tracking error of a moving target (default 0.1 rad/s apparent speed): the
median over episodes of the RMS pointing angle over the last 5 s
(:func:`f3r_eval.metrics.rms_over_window`) stays below these [deg]: 10x the medians measured on
the tests' seeds 10_500-10_509 (linear 3.0e-5, circular 1.27e-3; on 10_500-10_519 1.7e-5 and
1.2e-3: ``python -m agents.pointing``, results/classical/pointing_eval.txt)."""

STATIC_SEEDS = TUNING[:100]
"""The default-distribution episodes of ``python -m agents.pointing`` and the tests (10_000-10_099)."""
MOVING_SEEDS = TUNING[500:520]
"""The moving-target episodes (10_500-10_519; the tests use the first 10)."""


def _first_below_s(episode) -> float:
    """The first sample time [s] the pointing angle is below the success threshold (inf if never):
    the tuning's speed score."""
    below = np.flatnonzero(episode.angle_deg < metrics.SUCCESS_THRESHOLD_DEG)
    return float(episode.time[below[0]]) if below.size else math.inf


def tune() -> tuple[float, float]:
    """The documented grid search (module docstring); prints each row, returns (k_p, k_v)."""
    best, best_score = None, None
    for k_p in (2.0, 4.0, 6.0):
        for k_v in (10.0, 15.0, 25.0):
            agent = PointingController(k_p=k_p, k_v=k_v)
            static = evaluate_agent(agent, TUNING[:20])
            circular = evaluate_agent(agent, MOVING_SEEDS[:10], env_kwargs={"target_motion": "circular"})
            held = int(static.held.sum() + circular.held.sum())
            times = np.array([_first_below_s(e) for e in static.episodes + circular.episodes])
            mean_time = float(np.mean(np.where(np.isfinite(times), times, 10.0)))
            print(f"k_p={k_p:g} k_v={k_v:g}: held {held}/30, mean time to 0.5 deg {mean_time:.2f} s, "
                  f"circular RMS (last 5 s) {circular.steady_error_deg.mean():.4f} deg")
            score = (held, -mean_time)
            if best_score is None or score > best_score:
                best, best_score = (k_p, k_v), score
    print(f"chosen: k_p={best[0]:g}, k_v={best[1]:g}")
    return best


def main(argv=None) -> int:
    """``python -m agents.pointing [--episodes N] [--tune]``: the evaluation on the tuning seeds
    (or the grid search); returns the exit status."""
    parser = ArgumentParser(prog="python -m agents.pointing",
                            description="Evaluate (or --tune) the model-based pointing controller "
                            "on seeds 10_000+ (f3r_env.seeds.TUNING, the classical agents' range).")
    parser.add_argument("--tune", action="store_true", help="run the documented grid search")
    parser.add_argument("--episodes", type=int_in(1, len(TUNING)), default=len(STATIC_SEEDS),
                        help=f"default-distribution episodes, in [1, {len(TUNING)}]")
    args = parser.parse_args(argv)
    if args.tune:
        tune()
        return 0
    agent = PointingController()
    seeds = TUNING[:args.episodes]
    result = evaluate_agent(agent, seeds)
    n = len(seeds)
    print(f"default distribution, seeds {seeds.start}-{seeds.stop - 1}: success (below 0.5 deg at every sample of "
          f"the last 1 s, f3r_env.metrics.success) in {int(result.held.sum())}/{n} episodes; final angle median "
          f"{np.median(result.final_error_deg):.2e} deg, max {result.final_error_deg.max():.3f} deg; settling time "
          f"median {np.median(result.settle_time_s):.2f} s, max {result.settle_time_s.max():.2f} s")
    for motion in ("linear", "circular"):
        result = evaluate_agent(agent, MOVING_SEEDS, env_kwargs={"target_motion": motion})
        hold_max = max(float(e.angle_deg[metrics.hold_window(e.time)].max()) for e in result.episodes)
        print(f"{motion} target (0.1 rad/s), seeds {MOVING_SEEDS.start}-{MOVING_SEEDS.stop - 1}: success "
              f"{int(result.held.sum())}/{len(MOVING_SEEDS)}; tracking error (RMS over the last 5 s): median "
              f"{np.median(result.steady_error_deg):.2e} deg, max {result.steady_error_deg.max():.2e} deg; largest "
              f"angle over the last 1 s {hold_max:.2e} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The camera-rate interface's model-based core: a commanded camera angular velocity realised as
the env's normalized joint torques, on the nominal model.

:class:`ComputedTorque` is the realisation (below), :class:`CameraRateLayer` drives it from the
env's 18-value observation alone. ``agents.pointing.PointingController`` (the privileged
classical controller) is a :class:`ComputedTorque` with an outer loop on top, and
``Floating3RCameraRate-v0`` (:class:`f3r_env.interfaces.CameraRateServo`) and the PPO agent's
``camera_rate`` interface act through a :class:`CameraRateLayer`: one definition of the math.
It is **model-based**: the nominal model ``f3r_env.model.build_model(params)``, not the simulated
robot, turns the command into torques. Frames: {E} earth, {4} camera (x right, y down in the
image, z the optical axis). This module imports no torch and no agents.

**Generalized Jacobian (free-floating base, Umetani & Yoshida).** With ``M`` the 9x9 joint-space
inertia (``mj_fullM``), split into base (b, 6) and arm (m, 3) blocks, the base's generalized
momentum ``p_b = (M qvel)_b`` changes only through the (zero) external forces on the base over a
step, so the base velocity is ``qvel_b = M_bb^-1 (p_b - M_bm dtheta)``. The camera's angular
velocity, from ``mj_jacSite``'s rotational Jacobian ``J = [J_b, J_m]``, is then

    w_c = J* dtheta + w_0,    J* = J_m - J_b M_bb^-1 M_bm,    w_0 = J_b M_bb^-1 p_b

``J*`` is the generalized Jacobian (the arm's motion with the base's reaction), ``w_0`` the drift
of a tumbling base. Only the two components of ``w_c`` across the optical axis aim the camera
(roll about it is free), so the joint-rate command solves ``P (J* dtheta + w_0) = P w_des`` with
``P = [x4; y4]`` (2x3) by damped least squares (minimum joint speed; damping switched on
smoothly when the smallest singular value of ``P J*`` falls below ``sigma_min``).

**Singular arm (sin theta2 = 0).** At theta2 = 0 or pi joint 1's axis lies on the optical axis
and ``P J*`` loses rank (the base's reaction leaves a little authority, no more): a target
off axis in the lost direction cannot be reached to first order, and a damped least-squares
step makes no progress toward it. The part of the command the damped solution cannot achieve,
``|b - A dtheta_des|``, is therefore added to joint 2's rate, with the sign that moves theta2
away from the singularity (toward ``|sin theta2| = 1``) and a weight that fades from 1 at
``sin theta2 = 0`` to 0 at ``|sin theta2| = escape_sin``. Away from the singularity, or when the
target lies in the achievable direction, the residual is zero and the escape does nothing, so it
never disturbs holding or tracking.

**Inner loop: computed torque with the base's reaction.** The joint accelerations

    a = k_v (dtheta_des - dtheta) + clip((dtheta_des - dtheta_des_prev) / ctrl_dt, -max_accel_ff, max_accel_ff)

(the second term, elementwise, is the acceleration feed-forward: the finite-difference rate of
the joint-rate command over one control period, ``dtheta_des_prev`` being the previous step's
command; it is clipped to ``max_accel_ff`` = 2 rad/s^2 so that a jump of the command, e.g. at the
start or at the saturation's corner, does not become a torque spike, and it is left out on the
first step of an episode (``last_dtheta_des`` None) and when ``accel_feedforward`` is False) are
realised with the free-floating (Schur-complement) inertia and bias: ``tau = H* a + c*``,
``H* = M_mm - M_mb M_bb^-1 M_bm``, ``c* = c_m - M_mb M_bb^-1 c_b`` (``c`` = ``qfrc_bias -
qfrc_passive``), then each torque is divided by its limit and clipped to [-1, 1] (the env's
normalized action). ``ctrl_dt`` is the env's control period.
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from f3r_env.checks import scalar, vector
from f3r_env.model import CAMERA_SITE, LINK_BODIES, build_model

__all__ = ["ComputedTorque", "CameraRateLayer"]


class ComputedTorque:
    """A commanded camera angular velocity realised as the env's normalized joint torques on a
    model's state: generalized Jacobian from momentum conservation, damped least squares with the
    singularity escape, computed torque with the free base's reaction and the acceleration
    feed-forward (module docstring).

    Args:
        k_v: inner-loop joint-rate gain [1/s], > 0.
        sigma_min: singular value of ``P J*`` below which damping is added, > 0.
        damping: damped-least-squares factor at a singular ``P J*``, >= 0.
        escape_sin: ``|sin theta2|`` below which the singularity escape acts, > 0.
        escape_gain: joint-2 rate per unit unachievable command at ``sin theta2 = 0``, >= 0.
        accel_feedforward: add the joint-acceleration feed-forward, the clipped rate of change of
            ``dtheta_des`` over one control period (module docstring, inner loop).
        max_accel_ff: clip of that feed-forward [rad/s^2], elementwise, >= 0.

    Raises:
        ValueError: a setting that is negative, not finite, or zero where it must be positive,
            naming it.
    """

    def __init__(self, k_v: float = 15.0, sigma_min: float = 0.2, damping: float = 0.1, escape_sin: float = 0.2,
                 escape_gain: float = 1.0, accel_feedforward: bool = True, max_accel_ff: float = 2.0):
        positive = {"k_v": k_v, "sigma_min": sigma_min, "escape_sin": escape_sin}
        non_negative = {"damping": damping, "escape_gain": escape_gain, "max_accel_ff": max_accel_ff}
        for name, value in {**positive, **non_negative}.items():
            scalar(name, value, low=0.0, low_inclusive=name not in positive)
        self.k_v = float(k_v)
        self.sigma_min = float(sigma_min)
        self.damping = float(damping)
        self.escape_sin = float(escape_sin)
        self.escape_gain = float(escape_gain)
        self.accel_feedforward = bool(accel_feedforward)
        self.max_accel_ff = float(max_accel_ff)
        self._model = None
        self._data = None

    def _bind(self, model: mujoco.MjModel, ctrl_dt: float, site_id: int) -> None:
        """Work on ``model`` (a private ``MjData`` of it), with control period ``ctrl_dt`` [s] and
        the camera site ``site_id``."""
        if model is not self._model:
            self._model = model
            self._data = mujoco.MjData(model)
            nv = model.nv
            self._M = np.zeros((nv, nv))
            self._jacp = np.zeros((3, nv))
            self._jacr = np.zeros((3, nv))
            self._limits = np.array(model.actuator_gear[:, 0])
            self._joint2_body = model.body(LINK_BODIES[1]).id  # joint 2 moves link 2
        self._ctrl_dt = ctrl_dt
        self._site = site_id

    def _realise(self, w_des: np.ndarray, qpos: np.ndarray, qv: np.ndarray,
                 last_dtheta_des: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The normalized action that turns the camera at ``w_des`` [rad/s, earth frame] across its
        optical axis (module docstring: generalized Jacobian, singularity escape, computed torque),
        and the joint-rate command ``dtheta_des`` [rad/s] (the next call's ``last_dtheta_des``;
        None: no acceleration feed-forward). Needs ``self._data`` forwarded at (``qpos``, ``qv``)
        and ``self._M``, ``self._jacr`` of that state."""
        M, jacr, data = self._M, self._jacr, self._data
        dtheta = qv[6:9]
        rotation = data.site_xmat[self._site].reshape(3, 3)
        # Generalized Jacobian from momentum conservation.
        Mbb, Mbm, Mmm = M[:6, :6], M[:6, 6:], M[6:, 6:]
        bias = data.qfrc_bias - data.qfrc_passive
        p_b = M[:6] @ qv
        solved = np.linalg.solve(Mbb, np.column_stack([Mbm, p_b, bias[:6]]))
        X, base_momentum_vel, base_bias = solved[:, :3], solved[:, 3], solved[:, 4]
        J_star = jacr[:, 6:] - jacr[:, :6] @ X
        w_0 = jacr[:, :6] @ base_momentum_vel

        P = rotation[:, :2].T  # rows: x4, y4 in {E}
        A = P @ J_star
        b = P @ (w_des - w_0)
        sigma = np.linalg.svd(A, compute_uv=False)[-1]
        lam2 = 0.0
        if sigma < self.sigma_min:
            lam2 = (self.damping ** 2) * (1.0 - (sigma / self.sigma_min) ** 2)
        dtheta_des = A.T @ np.linalg.solve(A @ A.T + lam2 * np.eye(2), b)

        # Singularity escape: the part of the pointing command the damped solution cannot
        # achieve drives joint 2 away from sin(theta2) = 0 (toward |sin theta2| = 1).
        theta2 = float(qpos[8])
        s2 = abs(math.sin(theta2))
        if s2 < self.escape_sin:
            residual = b - A @ dtheta_des
            sign = 1.0 if math.sin(2.0 * theta2) >= 0.0 else -1.0
            dtheta_des[1] += sign * self.escape_gain * (1.0 - s2 / self.escape_sin) * math.sqrt(residual @ residual)

        # Computed torque with the free base's reaction.
        H = Mmm - Mbm.T @ X
        c = bias[6:] - Mbm.T @ base_bias
        accel = self.k_v * (dtheta_des - dtheta)
        if self.accel_feedforward and last_dtheta_des is not None:
            accel += np.clip((dtheta_des - last_dtheta_des) / self._ctrl_dt, -self.max_accel_ff, self.max_accel_ff)
        tau = H @ accel + c
        action = tau / self._limits
        if not np.all(np.isfinite(action)):
            action = np.zeros(3)
        return np.clip(action, -1.0, 1.0).astype(np.float32), dtheta_des



def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross`` of two 3-vectors, without its axis handling (several times faster)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class CameraRateLayer:
    """Turns the camera at a commanded angular velocity, from the env's observation alone.

    :class:`ComputedTorque` (the generalized Jacobian, singularity escape and computed torque with
    the acceleration feed-forward; ``agents.pointing.PointingController``'s inner loop), driven by a
    state rebuilt from the 18-value observation instead of the simulator's: joint angles from
    their sin/cos, joint rates, the base's angular velocity (its gyro), the base placed at the
    origin, level and without linear velocity: in zero gravity nothing in the camera frame depends
    on where the base is or how it is turned, and a uniform translation changes neither the
    camera's rotation nor the arm's dynamics (Galilean invariance). The model is the nominal one,
    ``f3r_env.model.build_model(params)``: the robot as designed, not a readout of the env.

    :meth:`action` adds to the commanded rate the line of sight's own angular velocity, ``s x
    (ds/dt + w_c x s)`` in {4} (``s``, ``ds/dt`` = obs[0:6], ``w_c`` the camera's angular velocity
    of the rebuilt state): PointingController's feed-forward ``r x (v_t - v_c) / |r|^2``, from the
    observation, so that the command is only the correction of the pointing error. With the
    classical law as the command it acts as PointingController does (tests/test_camera_rate.py).
    Unprivileged: this is what ``Floating3RCameraRate-v0`` (:class:`f3r_env.interfaces.CameraRateServo`)
    and the PPO agent's ``camera_rate`` interface (``agents.ppo.camera_rate_mode``) act through.

    Args:
        params: the robot's nominal parameters (default ``Params()``).
        ctrl_dt: the env's control period [s] (the acceleration feed-forward's step).
        sight_feedforward: add the line of sight's own rate to the command (above). Off, the
            camera turns at the commanded rate only: for a line-of-sight rate that is late or noisy
            (a camera's finite difference of frames), where the feed-forward would feed the
            camera's own past rotation back.
        **gains: :class:`ComputedTorque`'s settings (``k_v``, ``sigma_min``, ``damping``,
            ``escape_sin``, ``escape_gain``, ``accel_feedforward``, ``max_accel_ff``).
    """

    def __init__(self, params=None, ctrl_dt: float = 0.02, sight_feedforward: bool = True, **gains: Any):
        outer = sorted({"k_p", "max_rate", "feedforward"} & set(gains))
        if outer:
            raise ValueError(f"CameraRateLayer has no outer loop (the command is the camera rate): {', '.join(outer)} "
                             "would do nothing; give only the inner-loop settings")
        self._controller = ComputedTorque(**gains)
        model = build_model(params)
        self._controller._bind(model, scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False),
                               model.site(CAMERA_SITE).id)
        self._qpos = np.zeros(model.nq)
        self._qpos[3] = 1.0  # the base level at the origin
        self._qvel = np.zeros(model.nv)
        self.sight_feedforward = bool(sight_feedforward)

    def _rebuild(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state (qpos, qvel) rebuilt from an observation (18,) (class docstring), in place."""
        qpos, qvel = self._qpos, self._qvel
        qpos[7:10] = np.arctan2(obs[6:9], obs[9:12])
        qvel[3:6] = obs[15:18]
        qvel[6:9] = obs[12:15]
        return qpos, qvel

    def camera_angular_velocity(self, observation: np.ndarray) -> np.ndarray:
        """The camera's angular velocity in its own frame {4} [rad/s] of the state rebuilt from an
        observation (18,) (joint angles and rates, base gyro; the nominal model's kinematics)."""
        controller = self._controller
        model, data = controller._model, controller._data
        qpos, qvel = self._rebuild(np.asarray(observation, dtype=float))
        data.qpos[:] = qpos
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, controller._jacp, controller._jacr, controller._site)
        rotation = data.site_xmat[controller._site].reshape(3, 3)
        return rotation.T @ (controller._jacr @ qvel)

    def action(self, observation: np.ndarray, camera_rate: np.ndarray,
               last_command: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The env's normalized action for one observation (18,) and a commanded camera angular
        velocity ``camera_rate`` (2,) [rad/s] about the camera's x and y axes ({4}), and the joint-rate
        command [rad/s] to pass back as ``last_command`` next step (None at an episode's start).

        Raises:
            ValueError: an observation or command of the wrong shape or not finite (naming it),
                so that a broken policy is reported rather than turned into some torque.
        """
        controller = self._controller
        model, data = controller._model, controller._data
        obs = np.asarray(observation, dtype=float)
        camera_rate = np.asarray(camera_rate, dtype=float)
        if obs.shape != (18,) or camera_rate.shape != (2,) or not (np.isfinite(obs).all()
                                                                   and np.isfinite(camera_rate).all()):
            vector("observation", observation, 18)  # raises, naming the bad entry
            vector("camera_rate", camera_rate, 2)
        qpos, qvel = self._rebuild(obs)
        data.qpos[:] = qpos
        data.qvel[:] = qvel
        data.ctrl[:] = 0.0
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fwdVelocity(model, data)
        mujoco.mj_fullM(model, data, controller._M)
        mujoco.mj_jacSite(model, data, controller._jacp, controller._jacr, controller._site)
        rotation = data.site_xmat[controller._site].reshape(3, 3)
        sight, sight_rate = obs[0:3], obs[3:6]
        command = np.array([camera_rate[0], camera_rate[1], 0.0])
        if self.sight_feedforward:
            camera_omega = rotation.T @ (controller._jacr @ qvel)  # in {4}
            command += _cross(sight, sight_rate + _cross(camera_omega, sight))
        return controller._realise(rotation @ command, qpos, qvel, last_command)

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

**Computation.** The blocks above are not formed: one ``mj_solveM`` on MuJoCo's factorised
inertia gives the arm's rows of ``M^-1`` and ``M^-1 c``, from which ``H* = ((M^-1)_mm)^-1`` (block
inversion), ``J* = (J M^-1)_m H*``, ``c* = H* (M^-1 c)_m`` and ``w_0 = J qvel - J* dtheta``; the
2x2 damped least squares and the 3x3 inverse are solved in closed form (``ComputedTorque._realise``).
The results equal the block formulas to float rounding (tests/test_camera_rate.py, also against
trajectories recorded before this computation, tests/camera_rate_reference.npz).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np

from f3r_env.checks import scalar, vector
from f3r_env.model import CAMERA_SITE, LINK_BODIES, build_model

__all__ = ["ComputedTorque", "CameraRateLayer", "sensed_as_ideal", "IDEAL_SIZE", "SENSED_SIZE"]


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
            self._jacp = np.zeros((3, nv))
            self._jacr = np.zeros((3, nv))
            self._rows = np.zeros((4, nv))  # mj_solveM's right-hand sides: the arm's unit vectors, then c
            self._rows[0, 6] = self._rows[1, 7] = self._rows[2, 8] = 1.0
            self._solved = np.zeros((4, nv))
            self._limits = tuple(float(x) for x in model.actuator_gear[:, 0])
            self._joint2_body = model.body(LINK_BODIES[1]).id  # joint 2 moves link 2
        self._ctrl_dt = ctrl_dt
        self._site = site_id

    def _realise(self, w_des: np.ndarray, qpos: np.ndarray, qv: np.ndarray,
                 last_dtheta_des: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """The normalized action that turns the camera at ``w_des`` [rad/s, earth frame] across its
        optical axis (module docstring: generalized Jacobian, singularity escape, computed torque),
        and the joint-rate command ``dtheta_des`` [rad/s] (the next call's ``last_dtheta_des``;
        None: no acceleration feed-forward). Needs ``self._data`` at (``qpos``, ``qv``) with its
        position and velocity stages computed (``mj_fwdPosition`` and ``mj_fwdVelocity``, or
        ``mj_forward``: the factorised inertia, the bias and passive forces) and ``self._jacr``
        of that state.

        Computed from the factorised ``M`` (``mj_solveM``) rather than from its blocks: with
        ``Y = (M^-1)_mm`` the Schur complement is ``H* = Y^-1``, ``J* = (J M^-1)_m H*`` and
        ``c* = H* (M^-1 c)_m`` (the same quantities as the module docstring's, by block inversion),
        and ``w_0 = J qvel - J* dtheta``; the 2x2 damped least squares is solved in closed form,
        its smallest singular value from ``det(A A^T)`` (the sum of the squared 2x2 minors of ``A``)
        over the largest eigenvalue of ``A A^T``."""
        data, jacr, solved = self._data, self._jacr, self._solved
        rows = self._rows
        np.subtract(data.qfrc_bias, data.qfrc_passive, out=rows[3])  # c
        mujoco.mj_solveM(self._model, data, solved, rows)  # rows 0-2: (M^-1)_m (M symmetric), row 3: M^-1 c
        # H* = Y^-1, Y = (M^-1)_mm symmetric positive definite: its inverse by cofactors.
        (y00, y01, y02), (_, y11, y12), (_, _, y22) = solved[:3, 6:].tolist()
        c00, c01, c02 = y11 * y22 - y12 * y12, y02 * y12 - y01 * y22, y01 * y12 - y02 * y11
        c11, c12, c22 = y00 * y22 - y02 * y02, y01 * y02 - y00 * y12, y00 * y11 - y01 * y01
        inverse_det = 1.0 / (y00 * c00 + y01 * c01 + y02 * c02)
        h00, h01, h02 = c00 * inverse_det, c01 * inverse_det, c02 * inverse_det
        h11, h12, h22 = c11 * inverse_det, c12 * inverse_det, c22 * inverse_det
        H = np.array(((h00, h01, h02), (h01, h11, h12), (h02, h12, h22)))
        J_star = (jacr @ solved[:3].T) @ H
        rotation = data.site_xmat[self._site].reshape(3, 3)
        P = rotation[:, :2].T  # rows: x4, y4 in {E}
        A = P @ J_star
        b = P @ (w_des - jacr @ qv + J_star @ qv[6:9])  # P (w_des - w_0)
        (a00, a01, a02), (a10, a11, a12) = A.tolist()
        b0, b1 = b.tolist()

        # Damped least squares, dtheta_des = A^T (A A^T + lam2 I)^-1 b, in closed form.
        g00 = a00 * a00 + a01 * a01 + a02 * a02
        g01 = a00 * a10 + a01 * a11 + a02 * a12
        g11 = a10 * a10 + a11 * a11 + a12 * a12
        m01, m02, m12 = a00 * a11 - a01 * a10, a00 * a12 - a02 * a10, a01 * a12 - a02 * a11
        det = m01 * m01 + m02 * m02 + m12 * m12  # det(A A^T), Cauchy-Binet: no cancellation
        half_gap = 0.5 * (g00 - g11)
        largest = 0.5 * (g00 + g11) + math.sqrt(half_gap * half_gap + g01 * g01)
        sigma2 = det / largest if largest > 0.0 else 0.0  # the smallest singular value of A, squared
        lam2 = 0.0
        sigma_min2 = self.sigma_min * self.sigma_min
        if sigma2 < sigma_min2:
            lam2 = (self.damping ** 2) * (1.0 - sigma2 / sigma_min2)
        scale = det + lam2 * (g00 + g11) + lam2 * lam2  # det(A A^T + lam2 I)
        if scale > 0.0:
            y0 = ((g11 + lam2) * b0 - g01 * b1) / scale
            y1 = ((g00 + lam2) * b1 - g01 * b0) / scale
        else:  # A = 0 and no damping: no joint motion turns the camera
            y0 = y1 = 0.0
        d0, d1, d2 = a00 * y0 + a10 * y1, a01 * y0 + a11 * y1, a02 * y0 + a12 * y1

        # Singularity escape: the part of the pointing command the damped solution cannot
        # achieve drives joint 2 away from sin(theta2) = 0 (toward |sin theta2| = 1).
        theta2 = float(qpos[8])
        s2 = abs(math.sin(theta2))
        if s2 < self.escape_sin:
            r0 = b0 - (a00 * d0 + a01 * d1 + a02 * d2)
            r1 = b1 - (a10 * d0 + a11 * d1 + a12 * d2)
            sign = 1.0 if math.sin(2.0 * theta2) >= 0.0 else -1.0
            d1 += sign * self.escape_gain * (1.0 - s2 / self.escape_sin) * math.sqrt(r0 * r0 + r1 * r1)

        # Computed torque with the free base's reaction: tau = H* (accel + (M^-1 c)_m).
        k_v = self.k_v
        q0, q1, q2 = qv[6:9].tolist()
        accel = [k_v * (d0 - q0), k_v * (d1 - q1), k_v * (d2 - q2)]
        if self.accel_feedforward and last_dtheta_des is not None:
            top, dt = self.max_accel_ff, self._ctrl_dt
            for i, (new, old) in enumerate(zip((d0, d1, d2), np.asarray(last_dtheta_des, dtype=float).tolist())):
                accel[i] += min(max((new - old) / dt, -top), top)
        z0, z1, z2 = solved[3, 6:].tolist()
        v0, v1, v2 = accel[0] + z0, accel[1] + z1, accel[2] + z2
        l0, l1, l2 = self._limits
        u0 = (h00 * v0 + h01 * v1 + h02 * v2) / l0
        u1 = (h01 * v0 + h11 * v1 + h12 * v2) / l1
        u2 = (h02 * v0 + h12 * v1 + h22 * v2) / l2
        dtheta_des = np.array((d0, d1, d2))
        if not (math.isfinite(u0) and math.isfinite(u1) and math.isfinite(u2)):
            return np.zeros(3, dtype=np.float32), dtheta_des
        return np.array((min(max(u0, -1.0), 1.0), min(max(u1, -1.0), 1.0), min(max(u2, -1.0), 1.0)),
                        dtype=np.float32), dtheta_des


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
    and the learned camera-rate agents (:class:`agents.zoo.ZooAgent` of a camera-rate run) act through.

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
        data = self._controller._data
        data.qpos[:] = self._qpos  # the base's pose and linear velocity stay so: only the arm and the
        data.qvel[:] = self._qvel  # base's angular velocity are written per call (_rebuild)
        self.sight_feedforward = bool(sight_feedforward)

    def _rebuild(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The state (qpos, qvel) rebuilt from an observation (18,) of float64 (class docstring), in
        place, and written into the private ``MjData``."""
        qpos, qvel, data = self._qpos, self._qvel, self._controller._data
        qpos[7:10] = np.arctan2(obs[6:9], obs[9:12])
        qvel[3:6] = obs[15:18]
        qvel[6:9] = obs[12:15]
        data.qpos[7:10] = qpos[7:10]
        data.qvel[3:9] = qvel[3:9]
        return qpos, qvel

    def camera_angular_velocity(self, observation: np.ndarray) -> np.ndarray:
        """The camera's angular velocity in its own frame {4} [rad/s] of the state rebuilt from an
        observation (18,) (joint angles and rates, base gyro; the nominal model's kinematics)."""
        controller = self._controller
        model, data = controller._model, controller._data
        qpos, qvel = self._rebuild(np.asarray(observation, dtype=float))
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
        obs = np.asarray(observation, dtype=float)
        camera_rate = np.asarray(camera_rate, dtype=float)
        if obs.shape != (18,) or camera_rate.shape != (2,) or not (np.isfinite(obs).all()
                                                                   and np.isfinite(camera_rate).all()):
            vector("observation", observation, 18)  # raises, naming the bad entry
            vector("camera_rate", camera_rate, 2)
        return self._action(obs, float(camera_rate[0]), float(camera_rate[1]), last_command)

    def _action(self, obs: np.ndarray, rate_x: float, rate_y: float,
                last_command: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`action` without its checks: ``obs`` a finite float64 observation (18,), the
        command ``(rate_x, rate_y)`` finite [rad/s] (the env's own observation and an action the
        caller has checked, as :class:`f3r_env.interfaces.CameraRateServo` has)."""
        controller = self._controller
        model, data = controller._model, controller._data
        qpos, qvel = self._rebuild(obs)
        mujoco.mj_fwdPosition(model, data)
        mujoco.mj_fwdVelocity(model, data)
        mujoco.mj_jacSite(model, data, controller._jacp, controller._jacr, controller._site)
        rotation = data.site_xmat[controller._site].reshape(3, 3)
        command = [rate_x, rate_y, 0.0]
        if self.sight_feedforward:  # s x (ds/dt + w_c x s), all in {4}
            w0, w1, w2 = (rotation.T @ (controller._jacr @ qvel)).tolist()
            s0, s1, s2, r0, r1, r2 = obs[0:6].tolist()
            r0 += w1 * s2 - w2 * s1
            r1 += w2 * s0 - w0 * s2
            r2 += w0 * s1 - w1 * s0
            command[0] += s1 * r2 - s2 * r1
            command[1] += s2 * r0 - s0 * r2
            command[2] += s0 * r1 - s1 * r0
        return controller._realise(rotation @ command, qpos, qvel, last_command)


IDEAL_SIZE = 18
"""The ideal observation's length (``f3r_env.env.OBSERVATION_NAMES``): what the layer reads."""
SENSED_SIZE = 17
"""The sensed observation's length (``f3r_env.sensing.SENSED_OBSERVATION_NAMES``)."""


def sensed_as_ideal(observation: np.ndarray, camera_omega: np.ndarray | None = None) -> np.ndarray:
    """A sensed observation (17,) or batch (n, 17) in the ideal 18-value layout (float64):
    the line of sight ``s = p / |p|``, ``p = (x, y, 1)`` from the measured image point, its rate
    ``(dp - s (s . dp)) / |p|`` with ``dp = (dx, dy, 0)`` the image point's rate estimate (the
    camera-frame derivative, as the ideal observation's), the encoders' sin/cos and rates, the gyro.
    Meaningful only where the visibility flag is 1 (elsewhere the image point reads zeros, i.e. a
    centred target).

    With ``camera_omega`` (the camera's angular velocity in {4} [rad/s], (3,) or (n, 3), e.g.
    :meth:`CameraRateLayer.camera_angular_velocity` of the encoders and gyro) the rate is instead
    ``s x camera_omega``, the line of sight's rate for a target fixed in space: then a camera-rate
    layer's line-of-sight feed-forward, ``s x (ds/dt + w_c x s)``, is zero (the camera's
    frame-difference rate is one to two frames late, and fed forward it returns the camera's own
    past rotation as a command)."""
    obs = np.asarray(observation, dtype=np.float64)
    if obs.shape[-1] != SENSED_SIZE:
        raise ValueError(f"observation must have {SENSED_SIZE} values (the sensed layout), got shape {obs.shape}")
    x, y, dx, dy = obs[..., 1], obs[..., 2], obs[..., 3], obs[..., 4]
    norm = np.sqrt(1.0 + x * x + y * y)
    s = np.stack([x, y, np.ones_like(x)], axis=-1) / norm[..., None]
    dp = np.stack([dx, dy, np.zeros_like(dx)], axis=-1)
    along = np.sum(s * dp, axis=-1, keepdims=True)
    ds = (dp - s * along) / norm[..., None]
    if camera_omega is not None:
        ds = np.cross(s, np.broadcast_to(np.asarray(camera_omega, dtype=np.float64), s.shape))
    return np.concatenate([s, ds, obs[..., 5:17]], axis=-1)

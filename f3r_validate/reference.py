"""The seed's Lagrangian model of Floating3R, independent of MuJoCo (for validation).

This module restates the dynamics of the seed document (restated in ``docs/model.md``) in its own
nine generalized coordinates and never calls MuJoCo: it imports only ``numpy`` and ``scipy``,
and nothing from ``f3r_env`` (``f3r_env.geometry`` imports MuJoCo), so the rotation
helpers it needs are written here again.

Coordinates and frames
----------------------
``q = (x, y, z, alpha, beta, gamma, theta1, theta2, theta3)``: the base origin in the earth frame
{E} [m]; the base orientation as the seed's fixed X-Y-Z angles, ``E_R_0 = Rz(alpha) Ry(beta)
Rx(gamma)`` [rad]; the joint angles [rad]. ``dq`` are their time derivatives. Frames {1}..{3}
are the links' modified-DH frames (Craig), {4} the camera. Units are SI.

The derivation (numerical, not symbolic)
----------------------------------------
1. **Velocities** by the seed's outward iteration, equations (4) and (6)::

       i+1 w_{i+1} = i+1_R_i  i w_i + dtheta_{i+1} z
       i+1 v_{i+1} = i+1_R_i (i v_i + i w_i x i P_{i+1})

   started from the base with ``0 w_0 = dgamma x + dbeta Rx(gamma)^T y + dalpha Rx(gamma)^T
   Ry(beta)^T z`` and, reading the erratum correctly, ``0 v_0 = (E_R_0)^T (dx, dy, dz)``: the
   seed writes ``0 v_0 = (dx, dy, dz)``, but those are the base velocity's components in {E}.
   Every ``i v_i``, ``i w_i`` is in frame {i}. Both are linear in ``dq``, so the iteration is
   run on 3x9 matrices: it yields the Jacobians ``Jv_i``, ``Jw_i`` (``i v_i = Jv_i dq``).
2. **Kinetic energy** (equation 7), each link's mass ``m_i`` at the origin of its frame {i} and
   a diagonal inertia ``I_i`` (principal moments in {i}); the base (i = 0) has ``J I3``::

       k = 1/2 sum_i (m_i |i v_i|^2 + i w_i^T I_i i w_i) = 1/2 dq^T A(q) dq,
       A(q) = sum_i (m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i)                       (9x9)

3. **Potentials**: gravity ``u_g = g sum_i m_i z_i`` (g along -Z_E, ``z_i`` the height of mass
   point i in {E}) and joint springs ``u_e = 1/2 sum K_i theta_i^2``.
4. **Lagrange's equations** ``d/dt dL/d(dq) - dL/dq = Q`` with the generalized forces
   ``Q = (0, 0, 0, 0, 0, 0, tau - C dtheta)`` (viscous damping, the seed's C_i) become the seed's
   equation (12), ``A(q) ddq = -B(q, dq, tau)``, with::

       B_k = sum_ij (dA_kj/dq_i - 1/2 dA_ij/dq_k) dq_i dq_j + du/dq_k - Q_k

   (the Christoffel form of ``dA/dt dq - d(k)/dq``). The nine derivatives ``dA/dq_i`` and
   ``du/dq`` are taken by **complex-step differentiation**, ``f'(x) = Im f(x + i h) / h`` with
   h = 1e-30: every function here is written with analytic operations only (no abs, no
   conjugate), so these derivatives are exact to rounding (no truncation error, no
   cancellation), unlike finite differences. One call evaluates the kinematics of a batch of
   ten copies of q (the real one and nine complex-perturbed ones).

Cost (measured on the 2-core CPU sandbox): A alone about 0.2 ms, one right-hand side (the
batched kinematics, A, B and a 9x9 solve) about 0.4 ms; there is no one-off derivation step
(no sympy), so importing the module costs nothing. A 5 s trajectory with DOP853 at
rtol = atol = 1e-11 takes 2-7 s (4,000-15,000 right-hand sides).

Functions take a :class:`ReferenceParams`; :meth:`ReferenceParams.from_params` copies any object
with the attributes of ``f3r_env.Params`` (duck-typed, so no import of ``f3r_env`` is needed).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from scipy.integrate import DOP853, solve_ivp

__all__ = [
    "ReferenceParams",
    "rotation_xyz", "angle_rate_matrix",
    "link_rotation", "frames", "velocity_jacobians", "mass_matrix", "kinetic_energy",
    "potential_energy", "total_energy", "generalized_forces", "bias", "accelerations",
    "rhs", "simulate", "solve", "camera_pose", "target_in_camera", "pointing_errors", "momentum",
    "COMPLEX_STEP",
]

COMPLEX_STEP = 1e-30
"""Step h of the complex-step derivatives (any h below ~1e-8 gives the same result)."""

# Seed's modified-DH table: alpha_{i-1} for the links 1..3 and the origins i-1 P_i (link
# lengths substituted in :func:`_origins`).
_ALPHA_PREV = (0.0, np.pi / 2, np.pi / 2)


@dataclasses.dataclass(frozen=True)
class ReferenceParams:
    """The physical parameters the reference model uses (SI units).

    Attributes:
        base_mass: M0 [kg]; its mass point is the origin of {0}.
        link_masses: (M1, M2, M3) [kg], each at the origin of its frame {i}.
        link_lengths: (L1, L2, L3) [m]: a1 = L1, d3 = L2, d4 = L3.
        joint_stiffness: (K1, K2, K3) [N m/rad].
        joint_damping: (C1, C2, C3) [N m s/rad].
        gravity: g [m/s^2] along -Z_E.
        base_inertia: J [kg m^2]: base inertia J I3 about its mass point.
        link_inertias: 3x3, row i = principal moments of link i+1 in its frame {i+1} [kg m^2]
            (may be zero here, unlike ``f3r_env.Params``: the seed's point masses).
        literal_base_velocity: False (the default, correct): ``0 v_0 = (E_R_0)^T (dx, dy, dz)``.
            True: the seed's text taken literally, ``0 v_0 = (dx, dy, dz)`` (wrong once the base
            has rotated; kept only to show the erratum).
    """

    base_mass: float = 20.0
    link_masses: tuple[float, float, float] = (1.0, 1.0, 1.0)
    link_lengths: tuple[float, float, float] = (0.25, 0.25, 0.25)
    joint_stiffness: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint_damping: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gravity: float = 0.0
    base_inertia: float = 2.0
    link_inertias: tuple[tuple[float, float, float], ...] = ((0.002, 0.002, 0.002),) * 3
    literal_base_velocity: bool = False

    @classmethod
    def from_params(cls, params: Any, **changes: Any) -> ReferenceParams:
        """Copy the fields of an ``f3r_env.Params`` (or anything with the same attributes)."""
        names = [f.name for f in dataclasses.fields(cls) if f.name != "literal_base_velocity"]
        values = {name: getattr(params, name) for name in names}
        values.update(changes)
        return cls(**values)

    def replace(self, **changes: Any) -> ReferenceParams:
        return dataclasses.replace(self, **changes)

    @property
    def masses(self) -> np.ndarray:
        """(M0, M1, M2, M3) [kg]."""
        return np.array([self.base_mass, *self.link_masses], dtype=float)

    @property
    def inertias(self) -> np.ndarray:
        """(4, 3, 3): inertia of the base and of each link about its mass point, in its own frame."""
        out = np.zeros((4, 3, 3))
        out[0] = self.base_inertia * np.eye(3)
        for i, moments in enumerate(self.link_inertias):
            out[i + 1] = np.diag(moments)
        return out


# -- rotations (complex-safe: numpy trig only, broadcasting over leading axes) ----------------


def _matrix(rows) -> np.ndarray:
    """A (..., 3, 3) array from nine equally shaped entries given as three rows."""
    return np.stack([entry for row in rows for entry in row], axis=-1).reshape(np.shape(rows[0][0]) + (3, 3))


def rotation_xyz(angles) -> np.ndarray:
    """``E_R_0 = Rz(alpha) Ry(beta) Rx(gamma)`` from the seed's (alpha, beta, gamma), shape (..., 3):
    the rotation part of the seed's closed-form ``E_T_0``."""
    angles = np.asarray(angles)
    ca, cb, cg = np.cos(angles[..., 0]), np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sa, sb, sg = np.sin(angles[..., 0]), np.sin(angles[..., 1]), np.sin(angles[..., 2])
    return _matrix([[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
                    [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
                    [-sb, cb * sg, cb * cg]])


def angle_rate_matrix(angles) -> np.ndarray:
    """E(angles): the base angular velocity in {0} is ``E @ (dalpha, dbeta, dgamma)``, the seed's
    ``0w0 = dgamma x + dbeta Rx(gamma)^T y + dalpha Rx(gamma)^T Ry(beta)^T z`` written out."""
    angles = np.asarray(angles)
    cb, cg = np.cos(angles[..., 1]), np.cos(angles[..., 2])
    sb, sg = np.sin(angles[..., 1]), np.sin(angles[..., 2])
    zero = 0.0 * cb
    return _matrix([[-sb, zero, zero + 1.0], [sg * cb, cg, zero], [cg * cb, -sg, zero]])


def link_rotation(alpha_prev: float, theta) -> np.ndarray:
    """``i-1_R_i``, the rotation part of the seed's equation (1) (= ``Rx(alpha_{i-1}) Rz(theta_i)``)."""
    theta = np.asarray(theta)
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(alpha_prev), np.sin(alpha_prev)
    zero = 0.0 * ct
    return _matrix([[ct, -st, zero], [st * ca, ct * ca, zero - sa], [st * sa, ct * sa, zero + ca]])


def _origins(params: ReferenceParams) -> np.ndarray:
    """``i-1 P_i`` for i = 1..4 (rows), in frame {i-1} [m]."""
    l1, l2, l3 = params.link_lengths
    return np.array([[0.0, 0.0, 0.0], [l1, 0.0, 0.0], [0.0, -l2, 0.0], [0.0, 0.0, l3]])


def _link_rotations(q: np.ndarray) -> list[np.ndarray]:
    """``i-1_R_i`` for i = 1..4, each (..., 3, 3)."""
    rotations = [link_rotation(_ALPHA_PREV[i], q[..., 6 + i]) for i in range(3)]
    rotations.append(np.broadcast_to(np.eye(3), rotations[0].shape))
    return rotations


def frames(q, params: ReferenceParams) -> tuple[np.ndarray, np.ndarray]:
    """Positions (..., 5, 3) [m] and orientations (..., 5, 3, 3) of frames {0}..{4} in {E}."""
    q = np.asarray(q)
    origins = _origins(params)
    rotation = rotation_xyz(q[..., 3:6])
    position = q[..., 0:3]
    positions, rotations = [position], [rotation]
    for i, local in enumerate(_link_rotations(q)):
        position = position + rotation @ origins[i]
        rotation = rotation @ local
        positions.append(position)
        rotations.append(rotation)
    return np.stack(positions, axis=-2), np.stack(rotations, axis=-3)


def velocity_jacobians(q, params: ReferenceParams) -> tuple[np.ndarray, np.ndarray]:
    """``Jv`` and ``Jw``, each (..., 5, 3, 9): ``i v_i = Jv[i] dq`` and ``i w_i = Jw[i] dq``,
    the velocity of the origin of frame {i} and its angular velocity, in frame {i}, for
    i = 0 (base) .. 4 (camera), by the seed's equations (4) and (6)."""
    q = np.asarray(q)
    batch = q.shape[:-1]
    dtype = np.result_type(q, float)
    jv = np.zeros(batch + (5, 3, 9), dtype=dtype)
    jw = np.zeros(batch + (5, 3, 9), dtype=dtype)
    jw[..., 0, :, 3:6] = angle_rate_matrix(q[..., 3:6])
    if params.literal_base_velocity:
        jv[..., 0, :, 0:3] = np.eye(3)
    else:
        jv[..., 0, :, 0:3] = np.swapaxes(rotation_xyz(q[..., 3:6]), -1, -2)
    origins = _origins(params)
    for i, local in enumerate(_link_rotations(q)):
        back = np.swapaxes(local, -1, -2)  # i+1_R_i
        p = origins[i]
        skew = np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])
        jv[..., i + 1, :, :] = back @ (jv[..., i, :, :] - skew @ jw[..., i, :, :])  # w x P = -P x w
        jw[..., i + 1, :, :] = back @ jw[..., i, :, :]
        if i < 3:
            jw[..., i + 1, 2, 6 + i] += 1.0
    return jv, jw


def _weights(params: ReferenceParams) -> np.ndarray:
    """(4, 2, 3): sqrt of the mass (row 0) and of the principal moments (row 1) of each body."""
    moments = np.vstack([[params.base_inertia] * 3, np.asarray(params.link_inertias, dtype=float)])
    return np.sqrt(np.stack([np.repeat(params.masses[:, None], 3, axis=1), moments], axis=1))


def mass_matrix(q, params: ReferenceParams) -> np.ndarray:
    """The seed's A(q), 9x9 (or (..., 9, 9)): ``k = 1/2 dq^T A(q) dq`` in the seed's coordinates.

    ``A = sum_i (m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i)`` over the base and the three links (every
    inertia is diagonal in its own frame), computed as ``W^T W`` with ``W`` the 24 x 9 stack of
    ``sqrt(m_i) Jv_i`` and ``sqrt(I_i) Jw_i``.
    """
    jv, jw = velocity_jacobians(q, params)
    stacked = np.stack([jv[..., :4, :, :], jw[..., :4, :, :]], axis=-3)  # (..., 4, 2, 3, 9)
    weighted = (_weights(params)[..., None] * stacked).reshape(stacked.shape[:-4] + (24, 9))
    return np.swapaxes(weighted, -1, -2) @ weighted


def kinetic_energy(q, dq, params: ReferenceParams) -> float:
    """k [J]."""
    dq = np.asarray(dq, dtype=float)
    return float(0.5 * dq @ mass_matrix(q, params) @ dq)


def potential_energy(q, params: ReferenceParams):
    """u = u_g + u_e [J]: gravity (zero at Z_E = 0) and joint springs (zero at theta = 0)."""
    q = np.asarray(q)
    gravity = 0.0
    if params.gravity:
        positions, _ = frames(q, params)
        gravity = params.gravity * (positions[..., :4, 2] * params.masses).sum(axis=-1)
    theta = q[..., 6:9]
    springs = 0.5 * (np.asarray(params.joint_stiffness) * theta * theta).sum(axis=-1)
    return gravity + springs


def total_energy(q, dq, params: ReferenceParams) -> float:
    """k + u [J]."""
    return kinetic_energy(q, dq, params) + float(potential_energy(np.asarray(q, dtype=float), params))


def generalized_forces(dq, tau, params: ReferenceParams) -> np.ndarray:
    """Q (9,): joint torques ``tau`` [N m] minus viscous damping ``C dtheta``; none on the base."""
    out = np.zeros(9)
    out[6:9] = np.asarray(tau, dtype=float) - np.asarray(params.joint_damping) * np.asarray(dq)[6:9]
    return out


def _mass_matrix_and_derivatives(q: np.ndarray, params: ReferenceParams):
    """A(q), dA/dq (9 x 9 x 9, [k] = dA/dq_k) and du/dq (9,) by complex step, one batched call."""
    h = COMPLEX_STEP
    batch = np.empty((10, 9), dtype=complex)
    batch[:] = q
    batch[1:] += 1j * h * np.eye(9)
    a = mass_matrix(batch, params)
    u = potential_energy(batch, params)
    return a[0].real, a[1:].imag / h, u[1:].imag / h


def bias(q, dq, tau, params: ReferenceParams) -> np.ndarray:
    """The seed's B(q, dq, tau) of equation (12), (9,), such that ``A(q) ddq = -B``."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    _, d_a, d_u = _mass_matrix_and_derivatives(q, params)
    return _bias_from(d_a, d_u, q, dq, tau, params)


def _bias_from(d_a, d_u, q, dq, tau, params) -> np.ndarray:
    # sum_ij dA_kj/dq_i dq_i dq_j  -  1/2 sum_ij dA_ij/dq_k dq_i dq_j
    a_dot_dq = np.einsum("ikj,i,j->k", d_a, dq, dq)
    d_kinetic = 0.5 * np.einsum("kij,i,j->k", d_a, dq, dq)
    return a_dot_dq - d_kinetic + d_u - generalized_forces(dq, tau, params)


def accelerations(q, dq, tau, params: ReferenceParams) -> np.ndarray:
    """ddq (9,) = -A(q)^-1 B(q, dq, tau)."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    a, d_a, d_u = _mass_matrix_and_derivatives(q, params)
    return np.linalg.solve(a, -_bias_from(d_a, d_u, q, dq, tau, params))


def rhs(params: ReferenceParams, torque: Callable[[float], Sequence[float]] | Sequence[float]):
    """``f(t, s)`` for ``scipy.integrate.solve_ivp`` with the state ``s = (q, dq)`` (18,);
    ``torque`` is (tau1, tau2, tau3) [N m] or a function of time returning it."""
    if callable(torque):
        torque_at = torque
    else:
        constant = np.asarray(torque, dtype=float)

        def torque_at(t: float) -> np.ndarray:
            return constant

    def f(t: float, s: np.ndarray) -> np.ndarray:
        return np.concatenate([s[9:], accelerations(s[:9], s[9:], torque_at(t), params)])

    return f


def simulate(params: ReferenceParams, state0, torques, hold: float, *, rtol: float = 1e-12,
             atol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    """Integrate with piecewise-constant torques, as the env applies its actions (DOP853).

    Args:
        params: the physical parameters.
        state0: initial (q, dq) (18,).
        torques: (n, 3) [N m]: ``torques[k]`` acts on ``[k hold, (k+1) hold)``.
        hold: the hold time [s] (the env's ``ctrl_dt``).
        rtol, atol: DOP853 tolerances.

    Returns:
        times (n+1,) = k hold and states (n+1, 18), starting with ``state0``. Each hold interval
        is a separate DOP853 solve (the torque steps are resolved exactly); the step size reached
        in one interval starts the next, which spares a step-size search per interval. This is
        what ``solve_ivp(method="DOP853")`` does, interval by interval, with that one change.
    """
    torques = np.atleast_2d(np.asarray(torques, dtype=float))
    state = np.asarray(state0, dtype=float).copy()
    states = [state.copy()]
    step = None
    for k, tau in enumerate(torques):
        t0, t1 = k * hold, (k + 1) * hold
        solver = DOP853(rhs(params, tau), t0, state, t1, rtol=rtol, atol=atol,
                        first_step=None if step is None else min(step, t1 - t0))
        while solver.status == "running":
            if solver.t_bound - solver.t > solver.h_abs:
                step = solver.h_abs  # a step not cut short by the interval's end
            message = solver.step()
            if solver.status == "failed":
                raise RuntimeError(f"reference integration failed at t = {solver.t}: {message}")
        state = solver.y.copy()
        states.append(state.copy())
    return hold * np.arange(len(states)), np.array(states)


def solve(params: ReferenceParams, state0, torque, duration: float, *, rtol: float = 1e-12,
          atol: float = 1e-12, t_eval=None):
    """``solve_ivp(method="DOP853")`` of the reference from ``state0`` over [0, duration] with a
    constant torque or a torque function of time [N m]; returns scipy's solution object."""
    solution = solve_ivp(rhs(params, torque), (0.0, duration), np.asarray(state0, dtype=float),
                         method="DOP853", rtol=rtol, atol=atol, t_eval=t_eval)
    if not solution.success:
        raise RuntimeError(f"reference integration failed: {solution.message}")
    return solution


def camera_pose(q, params: ReferenceParams) -> tuple[np.ndarray, np.ndarray]:
    """Origin [m] and orientation ``E_R_4`` of the camera frame {4} in {E}."""
    positions, rotations = frames(np.asarray(q, dtype=float), params)
    return positions[4], rotations[4]


def target_in_camera(q, target, params: ReferenceParams) -> np.ndarray:
    """The seed's e: the target [m, in {E}] in the camera frame {4},
    the translation of ``(E_T_4)^-1 E_T_object``."""
    position, rotation = camera_pose(q, params)
    return rotation.T @ (np.asarray(target, dtype=float) - position)


def pointing_errors(q, target, params: ReferenceParams) -> tuple[float, float]:
    """The seed's (error1, error2) = (e1/e3, e2/e3)."""
    e = target_in_camera(q, target, params)
    return float(e[0] / e[2]), float(e[1] / e[2])


def momentum(q, dq, params: ReferenceParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Total linear momentum [kg m/s], angular momentum about the system's centre of mass
    [kg m^2/s] (both in {E}) and the centre of mass [m], from the reference kinematics."""
    q = np.asarray(q, dtype=float)
    dq = np.asarray(dq, dtype=float)
    positions, rotations = frames(q, params)
    jv, jw = velocity_jacobians(q, params)
    masses, inertias = params.masses, params.inertias
    com = masses @ positions[:4] / masses.sum()
    linear = np.zeros(3)
    angular = np.zeros(3)
    for i in range(4):
        v_world = rotations[i] @ (jv[i] @ dq)
        w_local = jw[i] @ dq
        linear += masses[i] * v_world
        angular += masses[i] * np.cross(positions[i] - com, v_world) + rotations[i] @ (inertias[i] @ w_local)
    return linear, angular, com

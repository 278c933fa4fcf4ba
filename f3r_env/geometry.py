"""The one definition of each geometric quantity of Floating3R.

Frames: {E} earth (MuJoCo's world), {0} base, {4} camera, the seed's computer-vision convention
(x4 right in the image, y4 down, z4 the optical axis, pointing at the scene).

* ``e = (e1, e2, e3)``: the target's position in the camera frame [m], the translation part of
  ``(E_T_4)^-1 E_T_object`` (seed).
* ``error1 = e1/e3``, ``error2 = e2/e3``: the seed's pointing errors (tangents of the two angles
  of the target off the optical axis). Undefined at ``e3 = 0`` and sign-flipped behind the camera
  (``e3 < 0``); see :func:`pointing_errors` for what is returned there.
* the pointing angle: the angle between the optical axis and the line of sight, in [0, pi],
  finite everywhere.

Every consumer (observation, reward, info, agents, plots) calls these functions.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

__all__ = [
    "E3_FLOOR",
    "RATE_DISTANCE_FLOOR",
    "rot_x",
    "rot_y",
    "rot_z",
    "rotation_vector_to_matrix",
    "xyz_angles_to_matrix",
    "xyz_angles_to_quat",
    "quat_to_xyz_angles",
    "angle_rates_to_base_angular_velocity",
    "base_angular_velocity_to_angle_rates",
    "target_in_camera",
    "camera_vector",
    "sight",
    "sight_rate",
    "line_of_sight",
    "line_of_sight_rate",
    "pointing_errors",
    "tangents",
    "pointing_angle",
    "pointing_cost",
    "seed_link_transform",
    "seed_T04",
    "seed_TE0",
]

E3_FLOOR = 1e-12
"""Where ``|e3| < E3_FLOOR |e|`` (the target in, or within 1e-12 rad of, the camera's focal
plane), :func:`pointing_errors` divides by ``E3_FLOOR |e|`` with the sign of e3 (``+`` at
``e3 = 0``) instead, so the errors stay finite (at most 1e12 in magnitude)."""


RATE_DISTANCE_FLOOR = 1e-6
"""[m] Below this camera-target distance the line-of-sight rate is computed as if at this distance."""


def rot_x(angle: float) -> np.ndarray:
    """Rotation matrix about x by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> np.ndarray:
    """Rotation matrix about y by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> np.ndarray:
    """Rotation matrix about z by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_vector_to_matrix(vector: np.ndarray) -> np.ndarray:
    """The rotation matrix of a rotation vector [rad] (its direction the axis, its length the angle;
    Rodrigues' formula); the identity below 1e-12 rad."""
    angle = math.sqrt(float(vector @ vector))
    if angle < 1e-12:
        return np.eye(3)
    k = vector / angle
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def xyz_angles_to_matrix(angles) -> np.ndarray:
    """Base orientation ``E_R_0`` from the seed's fixed X-Y-Z angles (alpha, beta, gamma) [rad]:
    ``Rz(alpha) Ry(beta) Rx(gamma)`` (gamma about X_E first, then beta about Y_E, alpha about Z_E)."""
    alpha, beta, gamma = angles
    return rot_z(alpha) @ rot_y(beta) @ rot_x(gamma)


def xyz_angles_to_quat(angles) -> np.ndarray:
    """MuJoCo unit quaternion (w, x, y, z) of the seed's fixed X-Y-Z angles (alpha, beta, gamma)."""
    alpha, beta, gamma = angles
    quat = np.empty(4)
    # Upper case = extrinsic (fixed) axes, applied in the order given: X by gamma, Y by beta, Z by alpha.
    mujoco.mju_euler2Quat(quat, np.array([gamma, beta, alpha], dtype=float), "XYZ")
    return quat


def quat_to_xyz_angles(quat) -> np.ndarray:
    """The seed's fixed X-Y-Z angles (alpha, beta, gamma) [rad] of a MuJoCo quaternion (w, x, y, z).

    beta is in [-pi/2, pi/2] (Craig's solution); at beta = +-pi/2 (gimbal lock) alpha is set to 0.
    """
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quat, dtype=float) / np.linalg.norm(quat))
    r = rotation.reshape(3, 3)
    beta = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.isclose(abs(beta), math.pi / 2, rel_tol=0.0, abs_tol=1e-12):
        return np.array([0.0, beta, math.copysign(1.0, beta) * math.atan2(r[0, 1], r[1, 1])])
    return np.array([math.atan2(r[1, 0], r[0, 0]), beta, math.atan2(r[2, 1], r[2, 2])])


def _angle_rate_matrix(angles) -> np.ndarray:
    """E such that the base angular velocity in {0} is ``E @ (dalpha, dbeta, dgamma)`` (seed):
    ``0w0 = dgamma x + dbeta Rx(gamma)^T y + dalpha Rx(gamma)^T Ry(beta)^T z``."""
    _, beta, gamma = angles
    rx_t = rot_x(gamma).T
    return np.column_stack([rx_t @ rot_y(beta).T @ [0.0, 0.0, 1.0], rx_t @ [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def angle_rates_to_base_angular_velocity(angles, angle_rates) -> np.ndarray:
    """Base angular velocity in the base frame {0} [rad/s] (MuJoCo's free-joint qvel[3:6]) from
    the X-Y-Z angles and their rates (dalpha, dbeta, dgamma)."""
    return _angle_rate_matrix(angles) @ np.asarray(angle_rates, dtype=float)


def base_angular_velocity_to_angle_rates(angles, omega_base) -> np.ndarray:
    """Inverse of :func:`angle_rates_to_base_angular_velocity` (singular at beta = +-pi/2)."""
    return np.linalg.solve(_angle_rate_matrix(angles), np.asarray(omega_base, dtype=float))


def target_in_camera(camera_pos, camera_rot, target) -> np.ndarray:
    """The seed's ``e``: the target's position in the camera frame {4} [m].

    Args:
        camera_pos: origin of {4} in the earth frame [m] (MuJoCo ``site_xpos``).
        camera_rot: ``E_R_4``, 3x3 or flat 9, row-major (MuJoCo ``site_xmat``).
        target: the target's position in the earth frame [m].
    """
    return np.array(camera_vector(np.ravel(camera_pos).tolist(), np.ravel(camera_rot).tolist(),
                                  np.ravel(target).tolist()))


def camera_vector(p, r, d) -> tuple[float, float, float]:
    """Float core of :func:`target_in_camera`: ``R^T (d - p)`` with ``p``, ``d`` 3 floats and
    ``r`` the 9 floats of ``E_R_4`` row-major (what ``tolist()`` of MuJoCo's arrays gives)."""
    dx, dy, dz = d[0] - p[0], d[1] - p[1], d[2] - p[2]
    return (r[0] * dx + r[3] * dy + r[6] * dz,
            r[1] * dx + r[4] * dy + r[7] * dz,
            r[2] * dx + r[5] * dy + r[8] * dz)


def sight(e1: float, e2: float, e3: float) -> tuple[float, float, float, float]:
    """Float core of :func:`line_of_sight`: ``(u1, u2, u3, abs(e))``."""
    norm = math.hypot(e1, e2, e3)  # no overflow for abs(e) beyond 1e154, unlike sqrt of the squares
    if norm == 0.0:
        return 0.0, 0.0, 1.0, 0.0
    return e1 / norm, e2 / norm, e3 / norm, norm


def sight_rate(u1: float, u2: float, u3: float, norm: float, ed1: float, ed2: float,
               ed3: float) -> tuple[float, float, float]:
    """Float core of :func:`line_of_sight_rate`: ``(e_dot - u (u . e_dot)) / abs(e)``, with
    ``abs(e)`` floored at ``RATE_DISTANCE_FLOOR`` so the rate stays finite (also in float32)."""
    if norm == 0.0:
        return 0.0, 0.0, 0.0
    norm = max(norm, RATE_DISTANCE_FLOOR)
    along = u1 * ed1 + u2 * ed2 + u3 * ed3
    return (ed1 - u1 * along) / norm, (ed2 - u2 * along) / norm, (ed3 - u3 * along) / norm


def line_of_sight(e) -> np.ndarray:
    """Unit vector ``e/|e|`` toward the target in the camera frame; (0, 0, 1) if ``e = 0``
    (target at the camera's optical centre, where no direction exists)."""
    return np.array(sight(float(e[0]), float(e[1]), float(e[2]))[:3])


def line_of_sight_rate(e, e_dot) -> np.ndarray:
    """Time derivative [1/s] of :func:`line_of_sight` in the camera frame, given ``e`` [m] and its
    derivative ``e_dot`` in the camera frame [m/s]; zero if ``e = 0``."""
    return np.array(sight_rate(*sight(float(e[0]), float(e[1]), float(e[2])),
                               float(e_dot[0]), float(e_dot[1]), float(e_dot[2])))


def pointing_errors(e) -> tuple[float, float]:
    """The seed's (error1, error2) = (e1/e3, e2/e3).

    These are the tangents of the target's angles off the optical axis, exactly as the seed
    defines them for a target in front of the camera (e3 > 0). Behind the camera (e3 < 0) they
    keep the same formula, so their signs flip and they shrink again toward the anti-axis: a
    target straight behind gives (0, 0). Use :func:`pointing_angle` for a measure valid
    everywhere. In the focal plane (e3 = 0) the ratio is taken with ``E3_FLOOR |e|`` (see there),
    and at ``e = 0`` both are 0.
    """
    return tangents(float(e[0]), float(e[1]), float(e[2]))


def tangents(e1: float, e2: float, e3: float, norm: float | None = None) -> tuple[float, float]:
    """Float core of :func:`pointing_errors`; ``norm`` = ``abs(e)`` if already known (from :func:`sight`)."""
    floor = E3_FLOOR * (math.hypot(e1, e2, e3) if norm is None else norm)
    if abs(e3) < floor:
        e3 = math.copysign(floor, e3)
    if e3 == 0.0:
        return 0.0, 0.0
    return e1 / e3, e2 / e3


def pointing_angle(e) -> float:
    """Angle [rad] in [0, pi] between the optical axis z4 and the line of sight to the target;
    0 when the target is centred, pi straight behind; 0 at ``e = 0``."""
    return math.atan2(math.hypot(e[0], e[1]), e[2])


def pointing_cost(u) -> float:
    """Bounded pointing cost ``2 (1 - cos(angle)) = abs(u - z4)^2`` in [0, 4], from the unit line of
    sight ``u`` in the camera frame. It equals ``error1^2 + error2^2 = tan(angle)^2`` to leading
    order near the target (both are ``angle^2 + O(angle^4)``) and grows monotonically to 4 behind.
    In front of the camera it is evaluated as ``2 (u1^2 + u2^2) / (1 + u3)``, which keeps full
    relative precision at tiny angles, where ``1 - u3`` would cancel."""
    u1, u2, u3 = float(u[0]), float(u[1]), float(u[2])
    if u3 > 0.0:
        return 2.0 * (u1 * u1 + u2 * u2) / (1.0 + u3)
    return 2.0 * (1.0 - u3)


def seed_link_transform(alpha_prev: float, a_prev: float, d: float, theta: float) -> np.ndarray:
    """The seed's equation (1): the modified-DH transform ``{i-1}T_i`` (Craig's convention)."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha_prev), math.sin(alpha_prev)
    return np.array([
        [ct, -st, 0.0, a_prev],
        [st * ca, ct * ca, -sa, -sa * d],
        [st * sa, ct * sa, ca, ca * d],
        [0.0, 0.0, 0.0, 1.0],
    ])


def seed_T04(joint_angles, link_lengths) -> np.ndarray:
    """The seed's closed-form ``0T4``: the camera frame {4} in the base frame {0} (4x4)."""
    t1, t2, t3 = joint_angles
    l1, l2, l3 = link_lengths
    c1, s1, c2, s2, c3, s3 = (math.cos(t1), math.sin(t1), math.cos(t2), math.sin(t2),
                              math.cos(t3), math.sin(t3))
    reach = l1 + (l2 + l3) * s2
    return np.array([
        [c1 * c2 * c3 + s1 * s3, -c1 * c2 * s3 + s1 * c3, c1 * s2, c1 * reach],
        [s1 * c2 * c3 - c1 * s3, -s1 * c2 * s3 - c1 * c3, s1 * s2, s1 * reach],
        [s2 * c3, -s2 * s3, -c2, -(l2 + l3) * c2],
        [0.0, 0.0, 0.0, 1.0],
    ])


def seed_TE0(position, angles) -> np.ndarray:
    """The seed's ``E_T_0``: the base frame {0} in the earth frame (4x4), from the base position
    [m] and the fixed X-Y-Z angles (alpha, beta, gamma) [rad]."""
    transform = np.eye(4)
    transform[:3, :3] = xyz_angles_to_matrix(angles)
    transform[:3, 3] = position
    return transform

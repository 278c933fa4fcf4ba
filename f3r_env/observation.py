"""What :class:`f3r_env.env.Floating3REnv` measures after the physics has advanced.

After ``mj_step`` MuJoCo's frames belong to the start of its last substep, so :class:`Observer`
first recomputes the kinematics of the new state (``mj_kinematics``, ``mj_comPos``, ``mj_comVel``,
then ``mj_objectVelocity`` of the camera site), then the 18-value observation and the
:class:`Quantities` that the reward and ``info`` share, and says whether the state is healthy.

Healthy: the state is finite, every generalized velocity is within :data:`VELOCITY_LIMIT` and the
line-of-sight rate below :data:`RATE_LIMIT`, which keeps every observation element far inside
float32's range. An unhealthy state is a diverged simulation: the env ends the episode.

The arithmetic runs on Python floats through the float cores of :mod:`f3r_env.geometry`
(``tolist()`` once per array, no small numpy arrays): numpy's per-call cost on 3-vectors is
larger than this arithmetic itself (a by-hand comparison; no script in the repo repeats it).
``scripts/speed.py`` measures the overhead as it is: the Observer alone (``step_parts``) and its
share inside the step (``step_attribution``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from f3r_env import geometry

__all__ = ["Quantities", "QUANTITIES", "VELOCITY_LIMIT", "RATE_LIMIT", "Observer", "fine_sight"]

class Quantities(NamedTuple):
    """What :meth:`Observer.observe` measures besides the observation, shared by the reward and
    ``info``: the seed's e and the line of sight in the camera frame {4}, the seed's errors, the
    pointing angle and the pointing cost."""

    e1: float
    """The target's position in the camera frame {4}, x [m] (e = R^T (d - p))."""
    e2: float
    """e, y [m]."""
    e3: float
    """e, z (along the optical axis) [m]."""
    u1: float
    """The line of sight e/abs(e) in {4}, x [1] ((0, 0, 1) when e = 0)."""
    u2: float
    """The line of sight, y [1]."""
    u3: float
    """The line of sight, z [1]: the cosine of the pointing angle."""
    error1: float
    """The seed's error1 = e1/e3 (:func:`f3r_env.geometry.tangents`, finite everywhere) [1]."""
    error2: float
    """The seed's error2 = e2/e3 [1]."""
    pointing_angle: float
    """The angle between the optical axis and the line of sight [rad], in [0, pi]."""
    pointing_cost: float
    """2 (1 - cos(pointing_angle)), in [0, 4] (:func:`f3r_env.geometry.pointing_cost`) [1]."""


QUANTITIES = Quantities._fields
"""The names of :class:`Quantities`' fields, in order."""

VELOCITY_LIMIT = 1e6
"""[m/s or rad/s] A generalized velocity beyond this is an unhealthy (diverged) state."""
RATE_LIMIT = 1e30
"""[1/s] A line-of-sight rate of this or more (as |r1| + |r2| + |r3|) is an unhealthy state (a
target receding absurdly fast)."""



def fine_sight(point: np.ndarray, scale: float) -> np.ndarray:
    """The two fine-sight entries ``tanh(point / scale)`` (float32) of a pointing error ``point``
    (the line of sight's x, y in {4}, or the measured image point): the v1 observation's last two
    entries (``fine_sight_scale``) and :class:`f3r_env.interfaces.FineSight`'s, one definition."""
    return np.tanh(np.asarray(point, dtype=np.float64) / scale).astype(np.float32)


_SITE = int(mujoco.mjtObj.mjOBJ_SITE)
_ZERO3 = (0.0, 0.0, 0.0)
_kinematics, _com_pos, _com_vel, _object_velocity = (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_comVel,
                                                     mujoco.mj_objectVelocity)
_camera_vector, _sight, _sight_rate, _tangents, _pointing_angle, _pointing_cost = (
    geometry.camera_vector, geometry.sight, geometry.sight_rate, geometry.tangents, geometry.pointing_angle,
    geometry.pointing_cost)
_sin, _cos, _isfinite = math.sin, math.cos, math.isfinite


class Observer:
    """The observation, its health and the :class:`Quantities` of the current MuJoCo state.

    Args:
        model, data: the env's MuJoCo model and data (joints at qpos 7..9 after the free joint).
        site_id: the camera site, frame {4}.
        target: float64, 6: the target's position [m] and velocity [m/s] in the earth frame; the
            env's array, which the env writes and this reads.
        observation: float32, 18: the env's array for the last healthy observation, which this
            writes (and the env returns again when the simulation diverges).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, site_id: int, target: np.ndarray,
                 observation: np.ndarray):
        self._model, self._data, self._site_id = model, data, int(site_id)
        self._qvel, self._joint_angles = data.qvel, data.qpos[7:10]
        self._camera_pos, self._camera_rot = data.site_xpos[site_id], data.site_xmat[site_id]
        self._target, self._observation = target, observation
        self._velocity = np.zeros(6)  # mj_objectVelocity's output: (angular, linear) in {4}

    def observe(self) -> Quantities | None:
        """Measure the current state: if it is healthy, write its observation into ``observation``
        and return its :class:`Quantities`; otherwise return None and leave ``observation`` as it was."""
        healthy, values, quantities = self._measure()
        if not healthy:
            return None
        self._observation[:] = values
        return quantities

    def observe_any(self) -> tuple[bool, np.ndarray, Quantities]:
        """Measure the current state, healthy or not: ``(healthy, observation, quantities)``, the
        observation a fresh float32 array (beyond float32's range: +-inf), also written into
        ``observation`` if healthy."""
        healthy, values, quantities = self._measure()
        if healthy:
            self._observation[:] = values
        with np.errstate(over="ignore", invalid="ignore"):
            observation = np.array(values, dtype=np.float32)
        return healthy, observation, quantities

    def _measure(self) -> tuple[bool, tuple[float, ...], Quantities]:
        """Kinematics of the current state, then ``(healthy, the 18 observation values, the quantities)``."""
        model, data = self._model, self._data
        _kinematics(model, data)
        _com_pos(model, data)
        _com_vel(model, data)
        _object_velocity(model, data, _SITE, self._site_id, self._velocity, 1)
        w0, w1, w2, v0, v1, v2 = self._velocity.tolist()  # camera's (angular, linear) velocity in {4}
        rotation = self._camera_rot.tolist()
        x, y, z, d0, d1, d2 = self._target.tolist()
        e1, e2, e3 = _camera_vector(self._camera_pos.tolist(), rotation, (x, y, z))
        t0, t1, t2 = _camera_vector(_ZERO3, rotation, (d0, d1, d2))
        # d/dt of R^T (d - p) = R^T d_dot - R^T p_dot - omega x e, all in {4}.
        u1, u2, u3, norm = _sight(e1, e2, e3)
        r1, r2, r3 = _sight_rate(u1, u2, u3, norm, t0 - v0 - (w1 * e3 - w2 * e2),
                                 t1 - v1 - (w2 * e1 - w0 * e3), t2 - v2 - (w0 * e2 - w1 * e1))
        q1, q2, q3 = self._joint_angles.tolist()
        qv = self._qvel.tolist()
        values = (u1, u2, u3, r1, r2, r3, _sin(q1), _sin(q2), _sin(q3),
                  _cos(q1), _cos(q2), _cos(q3), qv[6], qv[7], qv[8], qv[3], qv[4], qv[5])
        # A NaN or inf anywhere in qpos reaches e, one in qvel the sum.
        healthy = (_isfinite(e1 + e2 + e3 + sum(qv)) and abs(r1) + abs(r2) + abs(r3) < RATE_LIMIT
                   and -VELOCITY_LIMIT <= min(qv) and max(qv) <= VELOCITY_LIMIT)
        error1, error2 = _tangents(e1, e2, e3, norm)
        quantities = Quantities(e1, e2, e3, u1, u2, u3, error1, error2, _pointing_angle((e1, e2, e3)),
                                _pointing_cost((u1, u2, u3)))
        return healthy, values, quantities

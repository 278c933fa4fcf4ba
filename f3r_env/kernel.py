"""The per-step work of :class:`f3r_env.env.Floating3REnv`, in one place.

A step writes the clipped action to ``ctrl``, advances the physics ``frame_skip`` MuJoCo steps,
recomputes the kinematics of the new state (after ``mj_step`` MuJoCo's frames belong to the start
of its last substep: ``mj_kinematics``, ``mj_comPos``, ``mj_comVel``, then ``mj_objectVelocity`` of
the camera site) and from them the observation and the quantities the reward and ``info`` share.

Two implementations of one interface:

* :class:`PythonKernel`, the definition, on the float cores of :mod:`f3r_env.geometry`;
* the compiled kernel ``f3r_env._kernel`` (``_kernel.c``), a transcription of it in C that does a
  whole step in one call. It is built when the package is installed on a machine with a C
  compiler and is optional: without it the env runs :class:`PythonKernel`, with the same results.
  ``tests/test_kernel.py`` checks that the two give float32 observations within 1 ulp (equal in
  practice) and quantities within a few units in the last place (Python's ``math.hypot`` and C's ``hypot`` round
  differently).

The interface (:class:`PythonKernel` documents each method):

* ``advance(a0, a1, a2)``; ``observe()`` -> the :data:`QUANTITIES` if the state is healthy, else
  None; ``observe(True)`` -> ``(healthy, quantities)``; ``step(a0, a1, a2)`` = advance + observe();
* the buffers belong to the env and are shared with the kernel: ``target`` (float64, 6: the
  target's position [m] and velocity [m/s] in the earth frame, written by the env),
  ``observation`` (float32, 18: the last healthy observation) and ``latest`` (float32, 18: the
  observation of the last ``observe(True)``, healthy or not; beyond float32's range, +-inf).

Healthy: the state is finite, every generalized velocity is within ``VELOCITY_LIMIT`` and the
line-of-sight rate below ``RATE_LIMIT``, which keeps every observation element far inside
float32's range.
"""

from __future__ import annotations

import ctypes
import functools
import math
import os
from pathlib import Path

import mujoco
import numpy as np

from f3r_env import geometry

__all__ = ["QUANTITIES", "KERNELS", "VELOCITY_LIMIT", "RATE_LIMIT", "PythonKernel", "make_kernel",
           "compiled_kernel_error"]

QUANTITIES = ("e1", "e2", "e3", "u1", "u2", "u3", "error1", "error2", "pointing_angle", "pointing_cost")
"""What ``observe`` returns: e [m] and the line of sight e/abs(e) in the camera frame {4}, the
seed's errors (:func:`f3r_env.geometry.tangents`), the pointing angle [rad] and the pointing cost
2 (1 - cos(angle)) (:func:`f3r_env.geometry.pointing_cost`)."""

KERNELS = ("auto", "compiled", "python")
COMPILED_INTERFACE = 1
"""The interface version ``_kernel.c`` must report (its ``KERNEL_INTERFACE``)."""
VELOCITY_LIMIT = 1e6
"""[m/s or rad/s] A generalized velocity beyond this is an unhealthy (diverged) state."""
RATE_LIMIT = 1e30
"""[1/s] A line-of-sight rate of this or more (as |r1| + |r2| + |r3|) is an unhealthy state (a
target receding absurdly fast)."""

_SITE = int(mujoco.mjtObj.mjOBJ_SITE)
_ZERO3 = (0.0, 0.0, 0.0)
_kinematics, _com_pos, _com_vel, _object_velocity = (mujoco.mj_kinematics, mujoco.mj_comPos, mujoco.mj_comVel,
                                                     mujoco.mj_objectVelocity)
_camera_vector, _sight, _sight_rate, _tangents, _pointing_angle, _pointing_cost = (
    geometry.camera_vector, geometry.sight, geometry.sight_rate, geometry.tangents, geometry.pointing_angle,
    geometry.pointing_cost)
_sin, _cos, _isfinite = math.sin, math.cos, math.isfinite


class PythonKernel:
    """The step's work in Python: the definition that ``_kernel.c`` transcribes.

    Args:
        model, data: the env's MuJoCo model and data (joints at qpos 7..9 after the free joint).
        frame_skip: MuJoCo steps per env step.
        site_id: the camera site, frame {4}.
        target, observation, latest: the shared buffers (see the module docstring).
    """

    name = "python"

    def __init__(self, model, data, frame_skip: int, site_id: int, target: np.ndarray, observation: np.ndarray,
                 latest: np.ndarray):
        self._model, self._data, self._frame_skip, self._site_id = model, data, int(frame_skip), int(site_id)
        self._ctrl, self._qvel, self._joint_angles = data.ctrl, data.qvel, data.qpos[7:10]
        self._camera_pos, self._camera_rot = data.site_xpos[site_id], data.site_xmat[site_id]
        self._target, self._observation, self._latest = target, observation, latest
        self._velocity = np.zeros(6)  # mj_objectVelocity's output: (angular, linear) in {4}
        self.observation = observation.copy  # a fresh copy of the last healthy observation

    def advance(self, a0: float, a1: float, a2: float) -> None:
        """Write the clipped action (3 floats in [-1, 1]) to ``ctrl``, then ``frame_skip`` MuJoCo steps."""
        ctrl = self._ctrl
        ctrl[0], ctrl[1], ctrl[2] = a0, a1, a2
        mujoco.mj_step(self._model, self._data, self._frame_skip)

    def step(self, a0: float, a1: float, a2: float) -> tuple[float, ...] | None:
        """:meth:`advance`, then :meth:`observe`."""
        self.advance(a0, a1, a2)
        return self.observe()

    def observe(self, always: bool = False):
        """Kinematics of the current state, then the observation into ``observation`` if the state
        is healthy. Returns the :data:`QUANTITIES` if healthy, else None; with ``always``,
        ``(healthy, quantities)``, and the observation also into ``latest``, healthy or not."""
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
        quantities = (e1, e2, e3, u1, u2, u3, error1, error2, _pointing_angle((e1, e2, e3)),
                      _pointing_cost((u1, u2, u3)))
        if healthy:
            self._observation[:] = values
        if not always:
            return quantities if healthy else None
        with np.errstate(over="ignore", invalid="ignore"):  # beyond float32: inf, as the C kernel
            self._latest[:] = values
        return healthy, quantities


class _CompiledKernel:
    """The same interface on ``f3r_env._kernel.Kernel`` (its methods, bound: no Python in between)."""

    name = "compiled"

    def __init__(self, model, data, frame_skip: int, site_id: int, target: np.ndarray, observation: np.ndarray,
                 latest: np.ndarray):
        from f3r_env import _kernel

        library = _mujoco_library()
        functions = tuple(ctypes.cast(getattr(library, name), ctypes.c_void_p).value
                          for name in ("mj_step", "mj_kinematics", "mj_comPos", "mj_comVel", "mj_objectVelocity"))
        for buffer, dtype, size in ((target, np.float64, 6), (observation, np.float32, 18), (latest, np.float32, 18)):
            if buffer.dtype != dtype or buffer.shape != (size,) or not buffer.flags.c_contiguous:
                raise ValueError(f"kernel buffers: expected a contiguous {np.dtype(dtype).name} array of {size}")
        views = (data.ctrl, data.qpos, data.qvel, data.site_xpos[site_id], data.site_xmat[site_id])
        owners = (model, data, library, target, observation, latest, *views)
        self._kernel = _kernel.Kernel(
            model._address, data._address, functions, int(frame_skip), _SITE, int(site_id),
            *(view.ctypes.data for view in views), target.ctypes.data, observation.ctypes.data, latest.ctypes.data,
            RATE_LIMIT, VELOCITY_LIMIT, geometry.RATE_DISTANCE_FLOOR, geometry.E3_FLOOR, owners)
        self.advance, self.observe, self.step = self._kernel.advance, self._kernel.observe, self._kernel.step
        self.observation = observation.copy


@functools.lru_cache(maxsize=None)
def _mujoco_library() -> ctypes.CDLL:
    """The MuJoCo shared library that the ``mujoco`` package loaded (the same handle, so the same
    functions and global state: loading a library already loaded returns it)."""
    folder = Path(mujoco.__file__).parent
    candidates = sorted(p for p in folder.iterdir()
                        if p.name.startswith("libmujoco.so") or p.name in ("libmujoco.dylib", "mujoco.dll")
                        or (p.name.startswith("libmujoco.") and p.name.endswith(".dylib")))
    if not candidates:
        raise OSError(f"no MuJoCo shared library in {folder}")
    return ctypes.CDLL(os.fspath(candidates[0]))


def compiled_kernel_error() -> str | None:
    """Why the compiled kernel cannot be used here (None if it can)."""
    try:
        from f3r_env import _kernel
    except ImportError as error:
        return f"f3r_env._kernel is not built ({error}); install the package with a C compiler present"
    if getattr(_kernel, "INTERFACE", None) != COMPILED_INTERFACE:
        return (f"f3r_env._kernel ({_kernel.__file__}) is a build of another interface "
                f"({getattr(_kernel, 'INTERFACE', None)}, expected {COMPILED_INTERFACE}): reinstall the package")
    if not (hasattr(mujoco.MjModel, "_address") and hasattr(mujoco.MjData, "_address")):
        return f"mujoco {mujoco.__version__} does not expose MjModel/MjData addresses (_address)"
    try:
        _mujoco_library()
    except OSError as error:
        return str(error)
    return None


def make_kernel(kind: str, model, data, frame_skip: int, site_id: int, target: np.ndarray,
                observation: np.ndarray, latest: np.ndarray):
    """The kernel ``kind`` (one of :data:`KERNELS`): ``"auto"`` is the compiled one where it is
    available and :class:`PythonKernel` otherwise; ``"compiled"`` raises ``ValueError`` saying why
    where it is not."""
    if kind not in KERNELS:
        raise ValueError(f"kernel must be one of {KERNELS}, got {kind!r}")
    if kind != "python":
        reason = compiled_kernel_error()
        if reason is None:
            return _CompiledKernel(model, data, frame_skip, site_id, target, observation, latest)
        if kind == "compiled":
            raise ValueError(f"kernel='compiled' is not available: {reason}")
    return PythonKernel(model, data, frame_skip, site_id, target, observation, latest)

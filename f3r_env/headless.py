"""Rendering without a display: choose MuJoCo's headless OpenGL backend when there is no display.

MuJoCo renders through one of three OpenGL backends, chosen by the environment variable
``MUJOCO_GL``: ``glfw`` (a window system: X11 or Wayland), ``egl`` (headless, GPU or Mesa) or
``osmesa`` (headless, software). ``import mujoco`` reads it for ``mujoco.GLContext``, and
Gymnasium's MuJoCo renderer (the env's ``render()``) when it opens its first rendering context;
unset, the renderer tries ``glfw`` first, which on a machine without a display fails with
``GLFWError: ... DISPLAY environment variable is missing`` and then ``mujoco.FatalError``.

:func:`choose_gl_backend`, called when ``f3r_env`` is imported, sets ``MUJOCO_GL`` the way
MuJoCo-based suites do (dm_control, Gymnasium's documentation): only on Linux, only when
``MUJOCO_GL`` is unset (or empty) and there is no display (neither ``DISPLAY`` nor
``WAYLAND_DISPLAY`` set), to ``"egl"``, or to ``"osmesa"`` where the EGL library is missing and
OSMesa's is present. A value set by the user is never changed, and a machine with a display keeps
``glfw``. It must run before mujoco is imported (``f3r_env/__init__.py`` calls it first), or at
the latest before the first ``render()``.

:func:`no_backend_message` words the failure when no backend can be opened (what was tried, why,
and the fixes), for ``render()`` to raise instead of MuJoCo's own.

This module imports only the standard library (it runs before mujoco is imported).
"""

from __future__ import annotations

import ctypes.util
import os
import sys
from collections.abc import MutableMapping

__all__ = ["choose_gl_backend", "no_backend_message"]

_LIBRARIES = {"egl": "EGL", "osmesa": "OSMesa"}
_chosen: str | None = None  # what choose_gl_backend set in os.environ, for the message


def _has_display(environ: MutableMapping[str, str]) -> bool:
    return bool(environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"))


def choose_gl_backend(environ: MutableMapping[str, str] | None = None, platform: str | None = None,
                      find_library=ctypes.util.find_library) -> str | None:
    """Set ``MUJOCO_GL`` to a headless backend where there is no display; returns what it set.

    Sets ``environ["MUJOCO_GL"]`` (default ``os.environ``) only if ``platform`` (default
    ``sys.platform``) is Linux, ``MUJOCO_GL`` is unset or empty, and neither ``DISPLAY`` nor
    ``WAYLAND_DISPLAY`` is set: to ``"egl"``, unless ``find_library("EGL")`` finds no EGL library and
    ``find_library("OSMesa")`` finds OSMesa, then ``"osmesa"``. Returns the backend it set, or None
    where it changed nothing (a display, another platform, or ``MUJOCO_GL`` already chosen).
    ``find_library`` is consulted only where a backend is set (it runs ``ldconfig``, ~30 ms).
    """
    global _chosen
    environ = os.environ if environ is None else environ
    platform = sys.platform if platform is None else platform
    if not platform.startswith("linux") or environ.get("MUJOCO_GL") or _has_display(environ):
        return None
    backend = "egl"
    if find_library(_LIBRARIES["egl"]) is None and find_library(_LIBRARIES["osmesa"]) is not None:
        backend = "osmesa"
    environ["MUJOCO_GL"] = backend
    if environ is os.environ:
        _chosen = backend
    return backend


def no_backend_message(error: BaseException, environ: MutableMapping[str, str] | None = None,
                       find_library=ctypes.util.find_library) -> str:
    """One paragraph saying that no OpenGL backend could be opened for rendering: the backend
    tried (``MUJOCO_GL``, and whether :func:`choose_gl_backend` chose it), the display, the
    headless libraries found, the original ``error``, and what to do."""
    environ = os.environ if environ is None else environ
    backend = environ.get("MUJOCO_GL") or ""
    display = "a display is set" if _has_display(environ) else "no display (DISPLAY and WAYLAND_DISPLAY unset)"
    if not backend:
        tried = "MUJOCO_GL is unset, so the renderer tried glfw (a window system) first"
    elif backend == _chosen and environ is os.environ:
        tried = f"MUJOCO_GL={backend} (chosen by f3r_env.headless.choose_gl_backend: there is no display)"
    else:
        tried = f"MUJOCO_GL={backend} (set outside f3r_env)"
    found = ", ".join(f"lib{name} {'found' if find_library(name) else 'not found'}" for name in _LIBRARIES.values())
    return (f"rendering needs an OpenGL backend and none could be opened: {tried}; {display}; {found}. "
            f"The error was {type(error).__name__}: {str(error).rstrip('.')}. Fixes: on a headless machine install EGL (a GPU "
            "driver, or Mesa's libegl1) and set MUJOCO_GL=egl, or install OSMesa (libosmesa6) and set "
            "MUJOCO_GL=osmesa; with a display, MUJOCO_GL=glfw. Set it before the first render() "
            "(docs/environment.md, 'Rendering without a display').")

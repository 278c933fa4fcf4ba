"""Rendering without a display and with no variable set (issue 25): f3r_env.headless chooses
MuJoCo's headless backend (MUJOCO_GL=egl, or osmesa) where there is no display, and words the
failure where no backend can be opened. The rendering runs in subprocesses with MUJOCO_GL,
DISPLAY, WAYLAND_DISPLAY and PYOPENGL_PLATFORM removed (the tests' own conftest sets MUJOCO_GL)."""

import ctypes.util
import os
import subprocess
import sys

import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

from f3r_env import headless
from f3r_env.headless import choose_gl_backend, no_backend_message

HAS_EGL = ctypes.util.find_library("EGL") is not None
HAS_OSMESA = ctypes.util.find_library("OSMesa") is not None
RENDER = ("import gymnasium, f3r_env; env = gymnasium.make('Floating3R-v0', render_mode='rgb_array', width=32, "
          "height=24); env.reset(seed=0); image = env.render(); print(image.shape, image.dtype)")


def _bare_environment(**extra):
    environ = {k: v for k, v in os.environ.items()
               if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY", "PYOPENGL_PLATFORM")}
    return {**environ, **extra}


def _python(code, **extra):
    return subprocess.run([sys.executable, "-c", code], env=_bare_environment(**extra), capture_output=True,
                          text=True, timeout=HANG_GUARD, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _libraries(*present):
    return lambda name: f"lib{name}.so.1" if name in present else None


@pytest.mark.parametrize("environ, platform, libraries, chosen", [
    ({}, "linux", ("EGL", "OSMesa"), "egl"),  # no display: headless
    ({"MUJOCO_GL": ""}, "linux", ("EGL",), "egl"),  # empty is unset (Gymnasium would refuse "")
    ({}, "linux", ("OSMesa",), "osmesa"),  # no EGL library, OSMesa's present
    ({}, "linux", (), "egl"),  # neither: EGL, whose error then names it
    ({"DISPLAY": ":0"}, "linux", ("EGL",), None),  # a display: glfw, as before
    ({"WAYLAND_DISPLAY": "wayland-0"}, "linux", ("EGL",), None),
    ({"MUJOCO_GL": "osmesa"}, "linux", ("EGL",), None),  # the user's choice stands
    ({"MUJOCO_GL": "glfw"}, "linux", ("EGL",), None),
    ({}, "darwin", ("EGL",), None),  # macOS and Windows have their own window-system contexts
    ({}, "win32", ("EGL",), None),
])
def test_a_headless_backend_is_chosen_only_without_a_display_and_a_choice(environ, platform, libraries, chosen):
    before = dict(environ)
    assert choose_gl_backend(environ, platform, find_library=_libraries(*libraries)) == chosen
    assert environ == (before if chosen is None else {**before, "MUJOCO_GL": chosen})


def test_choosing_looks_for_no_library_where_it_changes_nothing():
    def refuse(name):
        raise AssertionError(f"looked for {name}")

    assert choose_gl_backend({"DISPLAY": ":1"}, "linux", find_library=refuse) is None
    assert choose_gl_backend({"MUJOCO_GL": "egl"}, "linux", find_library=refuse) is None


@pytest.mark.skipif(not (HAS_EGL or HAS_OSMESA), reason="no headless OpenGL library on this machine")
def test_rendering_works_without_a_display_and_without_mujoco_gl():
    done = _python("import os; from f3r_env.headless import choose_gl_backend; choose_gl_backend(); "
                   "print(os.environ['MUJOCO_GL']); " + RENDER)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split("\n")[:2] == ["egl" if HAS_EGL else "osmesa", "(24, 32, 3) uint8"]


@pytest.mark.skipif(not (HAS_EGL or HAS_OSMESA), reason="no headless OpenGL library on this machine")
def test_importing_f3r_env_is_enough_to_render_without_a_display():
    done = _python(RENDER)  # the README's quick start, on a machine without a display
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip().endswith("(24, 32, 3) uint8")


def test_the_message_without_a_backend_says_what_was_tried_and_what_to_do(monkeypatch):
    error = RuntimeError("Attempt to call an undefined function OSMesaCreateContextExt")
    environ = {"MUJOCO_GL": "osmesa"}
    text = no_backend_message(error, environ, find_library=_libraries("EGL"))
    assert text.startswith("rendering needs an OpenGL backend and none could be opened: MUJOCO_GL=osmesa (set outside f3r_env)")
    for part in ("no display (DISPLAY and WAYLAND_DISPLAY unset)", "libEGL found, libOSMesa not found",
                 "RuntimeError: Attempt to call an undefined function OSMesaCreateContextExt",
                 "MUJOCO_GL=egl", "libosmesa6", "MUJOCO_GL=glfw"):
        assert part in text, part
    unset = no_backend_message(error, {"DISPLAY": ":0"}, find_library=_libraries())
    assert "MUJOCO_GL is unset, so the renderer tried glfw" in unset and "a display is set" in unset
    monkeypatch.setattr(headless, "_chosen", "egl")
    monkeypatch.setitem(os.environ, "MUJOCO_GL", "egl")
    assert "MUJOCO_GL=egl (chosen by f3r_env.headless.choose_gl_backend: there is no display)" in no_backend_message(error)


@pytest.mark.skipif(HAS_OSMESA, reason="OSMesa is installed here: MUJOCO_GL=osmesa would work")
def test_render_without_a_working_backend_raises_a_clear_error():
    done = _python("try:\n    " + RENDER.replace("; ", "\n    ") +
                   "\nexcept RuntimeError as error:\n    print('RuntimeError:', error)", MUJOCO_GL="osmesa")
    assert "RuntimeError: rendering needs an OpenGL backend and none could be opened: MUJOCO_GL=osmesa" in done.stdout, \
        done.stdout + done.stderr[-3000:]

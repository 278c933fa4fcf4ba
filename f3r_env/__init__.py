"""Floating3R: a MuJoCo free-floating base with a 3R camera arm, as a Gymnasium environment.

``import f3r_env`` registers ``Floating3R-v0`` and ``Floating3RCamera-v0`` (the same env measured
and moved as a real camera arm: ``sensing="camera", actuation="realistic"``, see
``f3r_env.sensing``, ``f3r_env.actuation``); ``gymnasium.make("f3r_env:Floating3R-v0")`` imports
and registers them in one go. It also registers the action-interface variants of
:mod:`f3r_env.interfaces` (``Floating3RJointRate-v0``, ``Floating3RCameraRate-v0``) and the v1 ids
(``Floating3R-v1``, ``Floating3RJointRate-v1``, ``Floating3RCameraRate-v1``, ``Floating3RCamera-v1``:
the same envs with the reward and observation of :data:`V1_DEFAULTS`, the ones to learn on), and
``Floating3RCameraCameraRate-v1`` (``Floating3RCamera-v1`` on the camera-rate interface). This
package never imports torch.

The package holds the env, its models and its interfaces: :mod:`~f3r_env.params`,
:mod:`~f3r_env.model`, :mod:`~f3r_env.geometry`, :mod:`~f3r_env.observation`,
:mod:`~f3r_env.sensing`, :mod:`~f3r_env.actuation`, :mod:`~f3r_env.env`,
:mod:`~f3r_env.interfaces` (with :mod:`~f3r_env.camera_rate`), :mod:`~f3r_env.checks` and
:mod:`~f3r_env.headless`. How episodes are judged (metrics, seeds, the scenarios' wrappers) and
measurements kept is :mod:`f3r_eval`; the validation run is :mod:`f3r_validate`. Neither is
imported here; their old paths in this package (``f3r_env.metrics``, ``f3r_env.validate``, ...)
are aliases kept for existing imports.
"""

import warnings

from f3r_env.headless import choose_gl_backend

choose_gl_backend()  # MUJOCO_GL=egl (or osmesa) where there is no display, before mujoco is imported

from gymnasium.envs.registration import register, registry  # noqa: E402

from f3r_env import geometry  # noqa: E402  (imports mujoco)
from f3r_env.params import SCENARIOS, InitialState, Params, Scenario, scenario, scenario_names  # noqa: E402

__all__ = ["Params", "InitialState", "Scenario", "SCENARIOS", "scenario", "scenario_names", "geometry",
           "ENV_ID", "CAMERA_ENV_ID", "MAX_EPISODE_STEPS", "V1_DEFAULTS", "V1_IDS", "make_env"]
__version__ = "0.2.0"

ENV_ID = "Floating3R-v0"
MAX_EPISODE_STEPS = 500
"""Registered time limit: 500 steps of ctrl_dt = 0.02 s, i.e. 10 s of simulated time."""

CAMERA_ENV_ID = "Floating3RCamera-v0"
"""``Floating3R-v0`` with the realistic camera arm's sensors and actuators (keywords passed to
``gymnasium.make`` override these defaults, e.g. ``sensing="camera-randomised"``)."""

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="f3r_env.env:Floating3REnv", max_episode_steps=MAX_EPISODE_STEPS)
if CAMERA_ENV_ID not in registry:
    register(id=CAMERA_ENV_ID, entry_point="f3r_env.env:Floating3REnv", max_episode_steps=MAX_EPISODE_STEPS,
             kwargs={"sensing": "camera", "actuation": "realistic"})

from f3r_env.interfaces import V1_DEFAULTS, V1_IDS, register_variants  # noqa: E402  (needs Floating3R-v0 registered)

register_variants()
# The v0 ids are not deprecated: they are the benchmark's fixed tasks, kept bit-identical. Gymnasium's
# "out of date, consider upgrading to v1" note on every make of a v0 id is silenced; the docs say
# which version is for what (learn on v1).
warnings.filterwarnings("ignore", message=r".*The environment Floating3R\w*-v0 is out of date", category=DeprecationWarning)


def make_env(**kwargs):
    """``gymnasium.make(ENV_ID, **kwargs)``."""
    import gymnasium

    return gymnasium.make(ENV_ID, **kwargs)

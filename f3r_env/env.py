"""``Floating3R-v0``: keep a target centred in the camera of a free-floating 3R arm."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import math
import numbers
import reprlib
from collections.abc import Callable, Mapping
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv
from gymnasium.error import ResetNeeded

from f3r_env import geometry
from f3r_env.actuation import ActuationConfig, Actuator, actuation_config
from f3r_env.checks import scalar, vector
from f3r_env.headless import no_backend_message
from f3r_env.model import (
    CAMERA_SITE,
    EXTERNAL_CAMERA,
    EYE_CAMERA,
    JOINTS,
    TARGET_MARKER,
    XML_PATH,
    build_model,
    check_joint_stability,
)
from f3r_env.observation import RATE_LIMIT, VELOCITY_LIMIT, Observer, Quantities, fine_sight
from f3r_env.params import InitialState, Params, Scenario, scenario
from f3r_env.sensing import SENSED_OBSERVATION_NAMES, SensingConfig, Sensors, sensing_config

__all__ = ["Floating3REnv", "EnvConfig", "TARGET_MOTIONS", "OBSERVATION_NAMES", "SENSED_OBSERVATION_NAMES", "RESET_OPTIONS",
           "VELOCITY_LIMIT", "FINE_SIGHT_NAMES", "SENSED_FINE_SIGHT_NAMES", "REWARD_TERMS", "sight_rate_term",
           "observation_names"]

TARGET_MOTIONS = ("static", "linear", "circular")
RENDER_MODES = ("human", "rgb_array", "depth_array")
RESET_OPTIONS = ("scenario", "initial_state", "target", "target_velocity")
OBSERVATION_NAMES = (
    "los_x", "los_y", "los_z",
    "los_rate_x", "los_rate_y", "los_rate_z",
    "sin_theta1", "sin_theta2", "sin_theta3",
    "cos_theta1", "cos_theta2", "cos_theta3",
    "theta1_rate", "theta2_rate", "theta3_rate",
    "base_omega_x", "base_omega_y", "base_omega_z",
)
REWARD_TERMS = ("reward_pointing", "reward_ctrl", "reward_precision", "reward_sight_rate")
"""The names of the reward's terms, in the order :meth:`Floating3REnv._get_rew` adds them; each is a
key of ``info`` (0.0 after ``reset``)."""
_NO_REWARD = dict.fromkeys(REWARD_TERMS, 0.0)
_WORST = (4.0, math.inf, 3.0)
"""The worst state of the reward's terms (:meth:`Floating3REnv._get_rew`'s arguments): the pointing
cost at its bound 4 (the target behind the camera), the pointing angle beyond every precision scale
and every action at +-1."""
FINE_SIGHT_NAMES = ("fine_los_x", "fine_los_y")
"""The two entries ``fine_sight_scale`` > 0 appends to the ideal observation: tanh(los_x / scale), tanh(los_y / scale)."""
SENSED_FINE_SIGHT_NAMES = ("fine_image_x", "fine_image_y")
"""The same two entries of the sensed observation, of its measured image point (entries 1 and 2)."""


def observation_names(sensed: bool = False, fine_sight: bool = False) -> tuple[str, ...]:
    """The names of the observation's entries, in order: the ideal 18 (or the sensed 17), then the
    two fine-sight entries when ``fine_sight_scale`` > 0 (the v1 ids)."""
    names = SENSED_OBSERVATION_NAMES if sensed else OBSERVATION_NAMES
    if fine_sight:
        names = names + (SENSED_FINE_SIGHT_NAMES if sensed else FINE_SIGHT_NAMES)
    return tuple(names)


_EPISODE_STATE = ("_np_random", "_np_random_seed", "_target_start", "_target_velocity", "_circle_axes",
                  "_circle_radius", "_circle_rate", "_motion", "_diverged", "_needs_reset", "_episode_params",
                  "_mismatch")
_SHARED_BUFFERS = ("_target_state", "_observation")  # held by the Observer too
_mj_step = mujoco.mj_step  # bound once: step runs it every control step


def sight_rate_term(weight: float, observation: np.ndarray, limit: float = math.inf) -> float:
    """The reward term ``-weight * min(|d(los)/dt|, limit)^2`` of an 18-value observation:
    ``d(los)/dt`` its entries 3:6 (the line of sight's rate in the camera frame {4}, 1/s) in
    float64, ``weight`` in s^2, ``limit`` in 1/s (inf: unbounded). The env's ``reward_sight_rate``
    and :class:`f3r_env.interfaces.SightRateCost`'s added term."""
    rate = observation[3:6].astype(np.float64)
    return -weight * min(float(rate @ rate), limit * limit)


# -- the keywords: each one's default, check and documentation, written once ---------------------


@dataclasses.dataclass(frozen=True)
class _Real:
    """The check of a real keyword: one finite float in [low, high] ((low, high] with
    ``low_inclusive=False``; None accepted too with ``optional``), refused with ``ValueError``
    naming the keyword and the range (:func:`f3r_env.checks.scalar`)."""

    low: float = -math.inf
    high: float = math.inf
    low_inclusive: bool = True
    optional: bool = False

    def __call__(self, name: str, value: Any, checked: Mapping[str, Any]) -> float | None:
        if value is None and self.optional:
            return None
        return scalar(name, value, low=self.low, low_inclusive=self.low_inclusive, high=self.high)

    @property
    def text(self) -> str:
        """The range as the docstring's table says it."""
        if self.high == math.inf:
            return f"{'>=' if self.low_inclusive else '>'} {_number(self.low)}"
        return f"in {'[' if self.low_inclusive else '('}{_number(self.low)}, {_number(self.high)}]"


def _number(value: float) -> str:
    return "pi" if value == math.pi else format(value, "g").replace("e+0", "e")


def _params(name: str, value: Any, checked: Mapping[str, Any]) -> Params:
    if value is None:
        return Params()
    if isinstance(value, Mapping):
        return Params.from_dict(value)
    if not isinstance(value, Params):
        raise ValueError(f"{name} must be an f3r_env.Params, a dict or None, got {type(value).__name__}")
    return value


def _ctrl_dt(name: str, value: Any, checked: Mapping[str, Any]) -> float:
    sim_dt = checked["sim_dt"]
    ctrl_dt = scalar(name, value, low=sim_dt, high=10.0)
    if abs(round(ctrl_dt / sim_dt) * sim_dt - ctrl_dt) > 1e-9 * ctrl_dt:
        raise ValueError(f"{name} must be a whole multiple of sim_dt = {sim_dt}, got {ctrl_dt}")
    return ctrl_dt


def _distance_range(name: str, value: Any, checked: Mapping[str, Any]) -> tuple[float, float]:
    low, high = vector(name, value, 2, low=0.0, low_inclusive=False)
    if low > high:
        raise ValueError(f"{name} must be (low, high) with low <= high, got {value}")
    return low, high


def _one_of(*choices: Any) -> Callable[[str, Any, Mapping[str, Any]], Any]:
    def check(name: str, value: Any, checked: Mapping[str, Any]) -> Any:
        if value not in choices:
            if None in choices:
                valid = [c for c in choices if c is not None]
                raise ValueError(f"{name} must be None or one of {valid}, got {value!r}")
            raise ValueError(f"{name} must be one of {choices}, got {value!r}")
        return value
    return check


def _camera(name: str, value: Any, checked: Mapping[str, Any]) -> str:
    if value not in (EYE_CAMERA, EXTERNAL_CAMERA):
        raise ValueError(f"{name} must be {EYE_CAMERA!r} or {EXTERNAL_CAMERA!r}, got {value!r}")
    return value


def _keyword(default: Any, check: Callable[[str, Any, Mapping[str, Any]], Any], doc: str) -> Any:
    """One env keyword: its default, its check ``check(name, value, the keywords checked before it)``
    that returns the value as the env keeps it or raises ``ValueError`` naming the keyword and what
    it accepts, and its line in the docstring's table (a :class:`_Real` adds its range)."""
    if isinstance(check, _Real):
        doc = f"{doc}, {check.text}" if "{range}" not in doc else doc.replace("{range}", check.text)
    return dataclasses.field(default=default, metadata={"check": check, "doc": doc})


_WEIGHT = _Real(low=0.0)
_STD = _Real(0.0, 100.0)


@dataclasses.dataclass(frozen=True)
class EnvConfig:
    """The keywords of :class:`Floating3REnv` (and of ``gymnasium.make`` for its ids), checked: the
    one place that gives each keyword's default, accepted values and meaning. The env's signature,
    its ``EzPickle`` arguments, its checks and its docstring's ``## Arguments`` table are made from
    these fields; the env keeps the checked values as attributes of the same names (``params`` as a
    :class:`~f3r_env.params.Params`, ``sensing`` and ``actuation`` as their configs) and this
    config as ``env.config``. A wrong value raises ``ValueError`` naming the keyword and what it
    accepts; an unknown keyword ``TypeError``. Adding a keyword is one field here."""

    params: Params | dict | None = _keyword(
        None, _params, "physical parameters (``f3r_env.Params``; None = the seed's values)")
    sim_dt: float = _keyword(0.005, _Real(0.0, 1.0, low_inclusive=False), "MuJoCo timestep [s] (RK4)")
    ctrl_dt: float = _keyword(0.02, _ctrl_dt, "control period [s], a whole multiple of ``sim_dt``, in [sim_dt, 10]")
    pointing_weight: float = _keyword(1.0, _WEIGHT, "weight of the pointing cost 2 (1 - cos(angle))")
    ctrl_cost_weight: float = _keyword(0.01, _WEIGHT, "weight of sum(action^2)")
    precision_weight: float = _keyword(0.0, _WEIGHT, "weight of the precision term")
    precision_scale_deg: float = _keyword(1.0, _Real(0.0, 180.0, low_inclusive=False),
                                          "angular scale of the precision term [deg]")
    target_motion: str = _keyword("static", _one_of(*TARGET_MOTIONS), "'static', 'linear' or 'circular'")
    target_angular_speed: float = _keyword(0.1, _Real(0.0, 100.0),
                                           "apparent angular speed of a moving target [rad/s]")
    target_circle_angle: float = _keyword(0.1, _Real(0.0, 1.0, low_inclusive=False),
                                          "circle radius over target distance [rad]")
    target_distance_range: tuple = _keyword((2.0, 1000.0), _distance_range,
                                            "initial target distance range [m] (log-uniform), 0 < low <= high")
    max_initial_pointing_error_deg: float = _keyword(180.0, _Real(0.0, 180.0),
                                                     "half-angle of the initial target-direction cap [deg]")
    joint_angle_range: float = _keyword(math.pi, _Real(0.0, math.pi),
                                        "initial joint angles ~ U(-range, range) [rad]")
    joint_rate_std: float = _keyword(0.0, _STD, "std of the initial joint rates [rad/s]")
    base_angular_velocity_std: float = _keyword(0.05, _STD, "std of the initial base angular velocity per axis [rad/s]")
    marker_distance: float = _keyword(1.5, _Real(0.0, low_inclusive=False),
                                      "distance from the camera at which the target marker is drawn [m]")
    render_mode: str | None = _keyword(None, _one_of(None, *RENDER_MODES), "'human', 'rgb_array' or 'depth_array'")
    width: int = _keyword(480, lambda name, value, checked: _pixels(name, value),
                          "image width [px], a whole number >= 1")
    height: int = _keyword(480, lambda name, value, checked: _pixels(name, value),
                           "image height [px], a whole number >= 1")
    camera_name: str = _keyword(EYE_CAMERA, _camera, "'eye' (the seed's camera) or 'external'")
    sensing: None | str | SensingConfig | dict = _keyword(
        None, lambda name, value, checked: sensing_config(value),
        "sensor models: None (off), 'camera', 'camera-randomised' or a config (``f3r_env.sensing``)")
    actuation: None | str | ActuationConfig | dict = _keyword(
        None, lambda name, value, checked: actuation_config(value),
        "actuator models: None (off), 'realistic', 'realistic-randomised' or a config (``f3r_env.actuation``)")
    sight_rate_cost_weight: float = _keyword(0.0, _Real(0.0, 1e6),
                                             "weight of the line-of-sight rate cost abs(d(los)/dt)^2 [s^2]")
    fine_sight_scale: float = _keyword(0.0, _Real(0.0, 1.0),
                                       "scale of the two fine-sight observation entries, {range}; 0: none")
    sight_rate_limit: float | None = _keyword(None, _Real(0.0, 1e6, low_inclusive=False, optional=True),
                                              "the rate [1/s] above which that cost stops growing, {range}; "
                                              "None: unbounded")
    mismatch_range: float = _keyword(0.0, _Real(0.0, 0.5),
                                     "model mismatch: each episode's masses, inertias and link lengths are "
                                     "``params``' scaled by factors ~ U(1 - range, 1 + range) from ``np_random`` "
                                     "at reset, {range}; 0: none")

    def __post_init__(self) -> None:
        checked: dict[str, Any] = {}
        for field in dataclasses.fields(self):
            checked[field.name] = field.metadata["check"](field.name, getattr(self, field.name), checked)
        for name, value in checked.items():
            object.__setattr__(self, name, value)


_KEYWORDS = dataclasses.fields(EnvConfig)
_SIGNATURE = inspect.Signature([inspect.Parameter(f.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=f.default,
                                                  annotation=f.type) for f in _KEYWORDS])


def _arguments_table(indent: str) -> str:
    """The docstring's ``## Arguments`` table, one row per :class:`EnvConfig` field."""
    rows = ["| Parameter | Type | Default | Description |", "|-----------|------|---------|-------------|"]
    for f in _KEYWORDS:
        kinds = [kind.strip() for kind in str(f.type).split("|")]
        kind = kinds[0] if len(kinds) == 1 else ", ".join(kinds[:-1]) + " or " + kinds[-1]
        rows.append(f"| {f.name} | {kind} | {f.default!r} | {f.metadata['doc']} |")
    return "".join(f"{indent}{row}\n" for row in rows)


class Floating3REnv(MujocoEnv, utils.EzPickle):
    r"""
    ## Description

    A free-floating base (a 20 kg body with no actuator, in zero gravity) carries a three-joint
    arm with a camera on its end, frame {4} of the seed document. The task is to keep a target
    centred in the camera: to drive the seed's pointing errors ``error1 = e1/e3`` and
    ``error2 = e2/e3`` to zero, where ``e`` is the target's position in the camera frame, with
    the three joint torques. Every joint torque also turns the base (momentum is conserved), so
    pointing the camera moves what it is mounted on.

    Frames: {E} earth (MuJoCo world), {0} base, {4} camera with x right in the image, y down
    and z along the optical axis toward the scene (the seed's computer-vision convention).

    ## Action Space

    ``Box(-1, 1, (3,), float32)``: normalized joint torques; the torque applied is the action
    times ``params.torque_limits`` (the actuators' ``gear``).

    | Num | Action | Min | Max | Name in XML | Unit |
    |-----|--------|-----|-----|-------------|------|
    | 0 | torque on joint 1 / tau1_max | -1 | 1 | tau1 | 1 |
    | 1 | torque on joint 2 / tau2_max | -1 | 1 | tau2 | 1 |
    | 2 | torque on joint 3 / tau3_max | -1 | 1 | tau3 | 1 |

    Finite values outside [-1, 1] are clipped to the range, and the control cost uses the
    clipped action. A NaN or +-inf anywhere in the action, a wrong shape, or values that are not
    real numbers (bool, complex, strings, objects) raise ``ValueError`` before the simulator is
    touched; a list or tuple of 3 numbers is accepted.

    ## Observation Space

    ``Box((18,), float32)``; a fresh array every step (never a view into ``MjData``).

    | Num | Observation | Min | Max | Unit | Frame |
    |-----|-------------|-----|-----|------|-------|
    | 0 | line of sight to the target e/abs(e), x | -1 | 1 | 1 | camera {4} |
    | 1 | line of sight to the target e/abs(e), y | -1 | 1 | 1 | camera {4} |
    | 2 | line of sight to the target e/abs(e), z (cos of the pointing angle) | -1 | 1 | 1 | camera {4} |
    | 3 | rate of the line of sight, x | -inf | inf | 1/s | camera {4} |
    | 4 | rate of the line of sight, y | -inf | inf | 1/s | camera {4} |
    | 5 | rate of the line of sight, z | -inf | inf | 1/s | camera {4} |
    | 6 | sin(theta1) | -1 | 1 | 1 | joint |
    | 7 | sin(theta2) | -1 | 1 | 1 | joint |
    | 8 | sin(theta3) | -1 | 1 | 1 | joint |
    | 9 | cos(theta1) | -1 | 1 | 1 | joint |
    | 10 | cos(theta2) | -1 | 1 | 1 | joint |
    | 11 | cos(theta3) | -1 | 1 | 1 | joint |
    | 12 | joint 1 rate | -inf | inf | rad/s | joint |
    | 13 | joint 2 rate | -inf | inf | rad/s | joint |
    | 14 | joint 3 rate | -inf | inf | rad/s | joint |
    | 15 | base angular velocity, x | -inf | inf | rad/s | base {0} |
    | 16 | base angular velocity, y | -inf | inf | rad/s | base {0} |
    | 17 | base angular velocity, z | -inf | inf | rad/s | base {0} |

    The line of sight is (0, 0, 1) and its rate 0 if the target sits exactly at the camera's
    optical centre (no direction exists there). The base angular velocity is what the base's
    IMU gyro (sensor ``base_gyro``) reads.

    ## Fine-sight entries (v1)

    With ``fine_sight_scale`` > 0 (every ``-v1`` id: 0.01) two entries follow the others
    (``FINE_SIGHT_NAMES``; the ideal observation is then ``Box((20,))``):

    | Num | Observation | Min | Max | Unit | Frame |
    |-----|-------------|-----|-----|------|-------|
    | 18 | tanh(los_x / fine_sight_scale) | -1 | 1 | 1 | camera {4} |
    | 19 | tanh(los_y / fine_sight_scale) | -1 | 1 | 1 | camera {4} |

    Near the target ``los_x`` and ``los_y`` are the pointing error itself (0.0087 at 0.5 degrees)
    and a network sees them only faintly beside entries of order 1; these two magnify the last
    degree (scale 0.01 ~ 0.57 degrees) and saturate at +-1 beyond a few scales. With ``sensing``
    they are ``tanh(image_x / scale)``, ``tanh(image_y / scale)`` of the measured image point
    (entries 1 and 2; 0 while the target is not seen), appended as entries 17 and 18
    (``SENSED_FINE_SIGHT_NAMES``). ``observation_names(sensed, fine_sight)`` lists every layout.

    ## Observation with Sensing

    With ``sensing`` on (``Floating3RCamera-v0``) the observation is what a real camera arm's
    sensors give (``f3r_env.sensing``, ``docs/sensing.md``): ``Box((17,), float32)``, names in
    ``SENSED_OBSERVATION_NAMES``. The bounds of 1 and 2 are the image's half-extents in normalised
    coordinates, ``width / (2 f)`` and ``height / (2 f)`` with ``f = (height / 2) / tan(fovy / 2)``
    px (below: 640 x 480 px at the MJCF's fovy of 60 deg, f = 415.7 px).

    | Num | Observation | Min | Max | Unit | Source |
    |-----|-------------|-----|-----|------|--------|
    | 0 | target visible in the delivered frame: 1, else 0 | 0 | 1 | 1 | camera |
    | 1 | image point x: measured error1 = e1/e3 | -0.7698 | 0.7698 | 1 | camera |
    | 2 | image point y: measured error2 = e2/e3 | -0.5774 | 0.5774 | 1 | camera |
    | 3 | rate estimate of 1 (finite difference of frames) | -inf | inf | 1/s | camera |
    | 4 | rate estimate of 2 (finite difference of frames) | -inf | inf | 1/s | camera |
    | 5 | sin(encoder theta1) | -1 | 1 | 1 | encoders |
    | 6 | sin(encoder theta2) | -1 | 1 | 1 | encoders |
    | 7 | sin(encoder theta3) | -1 | 1 | 1 | encoders |
    | 8 | cos(encoder theta1) | -1 | 1 | 1 | encoders |
    | 9 | cos(encoder theta2) | -1 | 1 | 1 | encoders |
    | 10 | cos(encoder theta3) | -1 | 1 | 1 | encoders |
    | 11 | joint 1 rate estimate (finite difference of readings) | -inf | inf | rad/s | encoders |
    | 12 | joint 2 rate estimate (finite difference of readings) | -inf | inf | rad/s | encoders |
    | 13 | joint 3 rate estimate (finite difference of readings) | -inf | inf | rad/s | encoders |
    | 14 | gyro x: base angular velocity + bias + noise | -inf | inf | rad/s | base {0} |
    | 15 | gyro y | -inf | inf | rad/s | base {0} |
    | 16 | gyro z | -inf | inf | rad/s | base {0} |

    The camera measures the target only while it projects inside the image (in front of the
    camera, within the field of view), at its frame rate, ``latency_frames`` frames late, with
    centroid noise and pixel quantisation; when it is not visible the flag is 0 and the image
    point and rate read 0 (``when_lost="zeros"``, the default) or the last visible measurement
    (``"hold"``), never the true direction. Nothing in this observation is the true state: ``info``
    keeps the true quantities (for privileged controllers) and adds ``target_in_view`` (whether
    the target projects inside the image now). With ``actuation`` on, each step's clipped action
    goes through ``f3r_env.actuation.Actuator`` (command delay, torque saturation and scale) and
    the joints get its viscous and Coulomb friction (MuJoCo ``damping`` and ``frictionloss``); the
    control cost uses the commanded action. Every draw of both (noise, biases, per-episode
    randomised values) comes from ``np_random`` after the env's own draws at reset, so a seeded
    reset starts the same state and target with or without them. After ``reset`` ``info``
    gives the episode's configs as ``sensing`` and ``actuation`` (with the randomised values
    drawn). Both off (the default), the env is ``Floating3R-v0`` exactly.

    ## Rewards

    ``reward = reward_pointing + reward_ctrl + reward_precision + reward_sight_rate``, each term
    in ``info`` (their names: ``REWARD_TERMS``; one function, ``_get_rew``, defines them all and
    the diverged step's worst reward):

    - ``reward_pointing = -pointing_weight * 2 (1 - cos(angle))``, with ``angle`` the pointing
      angle between the optical axis and the line of sight. Near the target it equals
      ``-pointing_weight * (error1^2 + error2^2)`` to leading order (both are ``angle^2``); unlike
      the tangents it stays bounded in [-4 pointing_weight, 0] everywhere, including 90 degrees
      off axis and behind the camera, where it keeps growing toward the worst case.
    - ``reward_ctrl = -ctrl_cost_weight * sum(action^2)`` (clipped action).
    - ``reward_precision = precision_weight * (exp(-(angle / precision_scale)^2) - 1)``, in
      [-precision_weight, 0]; off by default. Near the target it too is proportional to
      ``angle^2`` to leading order, with a curvature ``1/precision_scale^2`` that rewards fine
      pointing more sharply (a shaping term for learning agents).
    - ``reward_sight_rate = -sight_rate_cost_weight * min(|d(los)/dt|, sight_rate_limit)^2``, with
      ``d(los)/dt`` the line of sight's rate in {4} (the ideal observation's entries 3:6, 1/s; the
      true rate, also with ``sensing`` on), bounded by ``-sight_rate_cost_weight *
      sight_rate_limit^2`` (unbounded at the default limit, None; 10 1/s in v1); off by default
      (0.0, and then the reward is the other three terms' sum, bit for bit). The image's motion:
      zero while the camera holds a target still in view,
      also a moving one it tracks; a shaping term that damps the free-floating arm for learning
      agents, the same term, bit for bit, as ``f3r_env.interfaces.SightRateCost`` adds to the
      ideal env's reward (``f3r_env.env.sight_rate_term``).

    ## Starting State

    By default a randomized acquisition task, drawn from ``np_random``: base at the origin,
    level, with angular velocity ~ N(0, ``base_angular_velocity_std``^2) per axis (a small
    tumble) and no linear velocity; joint angles ~ U(-``joint_angle_range``,
    ``joint_angle_range``) and joint rates ~ N(0, ``joint_rate_std``^2); the target at a
    distance log-uniform in ``target_distance_range`` from the camera, in a direction uniform
    on the cap of half-angle ``max_initial_pointing_error_deg`` around the optical axis
    (180 = the whole sphere, targets behind the camera included).

    ``reset(options=...)`` accepts: ``"scenario"`` (a name from ``f3r_env.scenario_names()``
    or a ``Scenario``: its target and initial state, e.g. ``"seed-example-1"``),
    ``"initial_state"`` (an ``InitialState`` or the seed's 18 values), ``"target"`` (earth-frame
    position, m) and ``"target_velocity"`` (m/s: a constant-velocity target for this episode,
    whatever ``target_motion`` says). The physical parameters are always the env's ``params``.
    ``options`` must be None or a mapping; anything else, an unknown key, or a value that is wrong
    raises ``ValueError`` naming it (the mapping and its keys are checked before anything changes).
    ``step`` before the first ``reset``, or after a ``reset`` that raised part-way, raises
    ``gymnasium.error.ResetNeeded`` (also on the unwrapped env) until a ``reset`` succeeds.

    ## Model Mismatch

    With ``mismatch_range`` > 0 (default 0: off, bit for bit) every reset first draws from
    ``np_random`` 11 factors ~ U(1 - ``mismatch_range``, 1 + ``mismatch_range``), for the base mass,
    the base inertia, the link masses, the link inertias (each link's three moments together) and
    the link lengths (``f3r_env.Params.mismatched``), and the simulator runs the episode with
    ``params`` scaled by them: ``env.unwrapped.episode_params``, the factors in ``info["mismatch"]``
    after ``reset``. The start is drawn after them, in the perturbed arm's camera frame: a seeded
    reset is reproducible, but it does not start as the same seed without mismatch. ``params``
    stays the nominal model, and ``env.unwrapped.model`` is the episode's (true) one: a privileged
    agent that must not see it is given ``f3r_eval.wrappers.NominalModelView``, as in the
    benchmark's mismatch scenarios (which draw their factors from the episode seed instead, in the
    same order, ``f3r_bench.scenarios.perturbed_params``; ``mismatch_range=0.3`` is their range).
    At make time the lightest arm the range allows must be stable under RK4 with the joints'
    damping (and the actuators' friction), else ``ValueError``.

    ## Moving Targets

    ``target_motion="static"`` (default), ``"linear"`` or ``"circular"``. Both moving kinds
    start at the initial target position and move across the initial line of sight with an
    apparent angular speed ``target_angular_speed`` (rad/s, as seen from the camera's start):
    ``"linear"`` at the constant velocity ``target_angular_speed * distance`` in a random
    direction perpendicular to the line of sight; ``"circular"`` on a circle in the plane
    perpendicular to the line of sight, of radius ``distance * target_circle_angle``, at the
    angular frequency ``target_angular_speed / target_circle_angle``.

    ## Episode End

    Truncation by the time limit set at registration: 500 steps of 0.02 s = 10 s. Termination
    only on numerical divergence: a NaN or inf in the state, a generalized velocity beyond
    ``VELOCITY_LIMIT`` = 1e6 m/s or rad/s, or a line-of-sight rate of 1e30 1/s or more (as |r1| + |r2| + |r3|; a target
    receding at an absurd speed). MuJoCo's automatic reset is disabled in the model, so a bad
    state is never silently replaced. Then ``info["diverged"]`` is True, ``info["divergence"]``
    says why, the observation is the last finite one, the reward is the worst possible
    (``-4 pointing_weight - 3 ctrl_cost_weight - precision_weight``; plus ``reward_sight_rate`` of
    that observation when ``sight_rate_cost_weight`` > 0) and the env must be reset. With a finite
    ``sight_rate_limit`` every step's reward lies in ``[-4 pointing_weight - 3 ctrl_cost_weight -
    precision_weight - sight_rate_cost_weight sight_rate_limit^2, 0]`` (the v1 ids: [-10.03, 0]).
    No exception and no NaN reaches the caller. ``reset`` refuses, with ``ValueError``, a state
    whose observation would not be finite in float32.

    ## Info

    After ``step``: ``error1``, ``error2`` (the seed's e1/e3, e2/e3, see
    ``f3r_env.geometry.pointing_errors`` for the focal plane and behind the camera),
    ``pointing_angle`` [rad], ``target_in_camera`` (e in {4}, m), ``base_angular_velocity`` (base
    frame {0}, rad/s), ``time`` [s], ``diverged`` and the reward terms ``reward_pointing``,
    ``reward_ctrl``, ``reward_precision``, ``reward_sight_rate``; on divergence ``divergence`` (why) and only the flag and
    the reward terms. After ``reset``: the same keys (the reward terms 0.0) plus
    ``target_position`` (earth frame, m); during an episode ``env.unwrapped.target_position``
    gives it.

    ## Arguments

    {arguments}

    Every keyword is checked when the env is made: a wrong value (numbers written as strings
    included) raises ``ValueError`` naming the keyword and what it accepts. ``render()`` needs a
    ``render_mode``; without one it raises ``ValueError`` saying so.

    A step writes the clipped action to ``ctrl``, advances the physics ``ctrl_dt / sim_dt``
    MuJoCo steps, moves a moving target, then measures the new state
    (``f3r_env.observation.Observer``: kinematics, observation, health, the quantities of the
    reward and ``info``).

    ## Version History

    - v1 (``Floating3R-v1`` and its variants, :data:`f3r_env.V1_DEFAULTS`): the same dynamics,
      with a reward and an observation that standard RL learns from: the precision term on
      (``precision_weight=1``, 1 degree), the line-of-sight rate cost on
      (``sight_rate_cost_weight=0.05``, bounded at ``sight_rate_limit=10`` 1/s) and the two fine-sight
      entries (``fine_sight_scale=0.01``).
      Every one of them stays a keyword; ``gymnasium.make("Floating3R-v1", precision_weight=0)``
      turns the term off. The class defaults stay v0's.
    - v0: first version. The ``sensing`` and ``actuation`` keywords (default off) and
      ``Floating3RCamera-v0`` were added without changing v0's default behaviour (bit-identical).
    """

    metadata = {"render_modes": list(RENDER_MODES), "render_fps": 50}

    def __init__(self, *args: Any, **kwargs: Any):
        # The keywords of EnvConfig, in its order (the signature below): checked there.
        try:
            arguments = _SIGNATURE.bind(*args, **kwargs)
        except TypeError as error:  # an unknown keyword, too many arguments, one given twice
            raise TypeError(f"{type(self).__name__}() {error}") from None
        arguments.apply_defaults()
        utils.EzPickle.__init__(self, **arguments.arguments)
        self.config = config = EnvConfig(**arguments.arguments)
        for field in _KEYWORDS:
            setattr(self, field.name, getattr(config, field.name))
        self._precision_scale = math.radians(self.precision_scale_deg)
        self._sight_rate_limit = math.inf if self.sight_rate_limit is None else self.sight_rate_limit
        frame_skip = round(self.ctrl_dt / self.sim_dt)
        render_mode, width, height, camera_name = self.render_mode, self.width, self.height, self.camera_name
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.ctrl_dt)}

        observation_space = spaces.Box(low=_OBS_LOW, high=_OBS_HIGH, dtype=np.float32)
        MujocoEnv.__init__(
            self, str(XML_PATH), frame_skip, observation_space=observation_space, render_mode=render_mode,
            width=width, height=height, camera_name=camera_name,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

        # Ids, constants and views into MjData cached once; nothing on the step path looks a
        # name up, and it allocates little beyond the returned observation and info.
        model = self.model
        self.camera_site_id = model.site(CAMERA_SITE).id
        self._marker = model.body(TARGET_MARKER).mocapid[0]
        if [model.joint(j).qposadr[0] for j in JOINTS] != [7, 8, 9]:
            raise RuntimeError("floating3r.xml: expected the joints at qpos 7..9 after the free joint")
        self._target_start = (0.0, 0.0, 0.0)
        self._target_velocity = (0.0, 0.0, 0.0)
        self._circle_axes = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        self._circle_radius = 0.0
        self._circle_rate = 0.0
        self._motion = "static"
        self._diverged: str | None = None  # why the episode diverged, None while it runs
        self._needs_reset = True  # until a reset has placed the target and the initial state
        self._episode_params = self.params  # what the simulator runs: params, or their mismatch this episode
        self._mismatch: dict[str, Any] | None = None  # this episode's mismatch factors
        # Shared with the Observer: the target's position and velocity (earth frame, the one
        # record of where the target is) and the last healthy observation (returned again on
        # divergence).
        self._target_state = np.zeros(6)
        self._observation = np.zeros(18, dtype=np.float32)
        data = self.data
        self._observer = Observer(model, data, self.camera_site_id, self._target_state, self._observation)
        self._ctrl = data.ctrl
        self._joint_angles = data.qpos[7:10]
        self._base_omega = data.qvel[3:6]
        self._camera_pos = data.site_xpos[self.camera_site_id]
        self._camera_rot = data.site_xmat[self.camera_site_id]
        self._sensors = self._actuator = None
        if self.sensing is not None:  # the observation through the sensor models
            fovy = float(model.cam_fovy[model.camera(EYE_CAMERA).id])
            self._sensors = Sensors(self.sensing, self.ctrl_dt, fovy)
            low, high = self._sensors.observation_bounds()
            self.observation_space = spaces.Box(low=low, high=high, dtype=np.float32)
            self._sensed = np.zeros(len(SENSED_OBSERVATION_NAMES), dtype=np.float32)  # the last healthy one
        self._fine_entries = None  # the raw observation's entries the fine-sight features magnify
        if self.fine_sight_scale:
            self._fine_entries = slice(0, 2) if self._sensors is None else slice(1, 3)
            space = self.observation_space
            self.observation_space = spaces.Box(low=np.concatenate([space.low, -np.ones(2, np.float32)]),
                                                high=np.concatenate([space.high, np.ones(2, np.float32)]),
                                                dtype=np.float32)
        if self.actuation is not None:  # the action through the actuator models
            self._actuator = Actuator(self.actuation)
            self._joint_dofs = [int(model.joint(j).dofadr[0]) for j in JOINTS]
            damping = np.add(self.params.joint_damping, self.actuation.highest_viscous_friction())
            check_joint_stability(model, self.params.replace(joint_damping=tuple(damping.tolist())))
        if self.mismatch_range:  # the lightest arm the mismatch can draw (the fastest joint modes): stable too
            low = 1.0 - self.mismatch_range
            lightest = self.params.scaled({"base_mass": low, "base_inertia": low, "link_masses": [low] * 3,
                                           "link_inertias": [low] * 3, "link_lengths": [low] * 3})
            try:
                lightest_model = build_model(lightest, sim_dt=self.sim_dt)
                if self.actuation is not None:
                    check_joint_stability(lightest_model, lightest.replace(joint_damping=tuple(damping.tolist())))
            except ValueError as error:
                raise ValueError(f"with mismatch_range = {self.mismatch_range} (every mass, inertia and length "
                                 f"at {low:g} times params'): {error}") from None

    def __deepcopy__(self, memo):
        """An independent env: rebuilt from the constructor arguments, then the simulation state
        (``mj_copyData``), the random generator and the episode's target state are copied."""
        new = type(self)(*self._ezpickle_args, **self._ezpickle_kwargs)
        memo[id(self)] = new
        mujoco.mj_copyData(new.data, new.model, self.data)
        for name in _EPISODE_STATE:
            setattr(new, name, copy.deepcopy(getattr(self, name), memo))
        for name in _SHARED_BUFFERS:  # in place: the new Observer holds these arrays
            getattr(new, name)[:] = getattr(self, name)
        if self._mismatch is not None:
            _copy_model(build_model(new._episode_params, sim_dt=new.sim_dt), new.model)
        if self._sensors is not None:
            new._sensors.set_state(self._sensors.get_state())
            new._sensed[:] = self._sensed
        if self._actuator is not None:
            new._actuator.set_state(self._actuator.get_state())
            new._actuator.apply_friction(new.model, new._joint_dofs, new.params.joint_damping)
        return new

    # -- simulation ---------------------------------------------------------------------------

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = build_model(self.params, sim_dt=self.sim_dt)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def _move_target(self, time: float) -> None:
        """Put the target's position and velocity at ``time`` [s] (earth frame) into ``_target_state``."""
        if self._motion == "linear":
            s0, s1, s2 = self._target_start
            v0, v1, v2 = self._target_velocity
            self._target_state[:] = (s0 + v0 * time, s1 + v1 * time, s2 + v2 * time, v0, v1, v2)
        elif self._motion == "circular":
            phase = self._circle_rate * time
            c, s = math.cos(phase) - 1.0, math.sin(phase)
            (a0, a1, a2), (b0, b1, b2) = self._circle_axes
            radius, (s0, s1, s2) = self._circle_radius, self._target_start
            speed, dc, ds = radius * self._circle_rate, -s, c + 1.0  # d/dt of (cos - 1, sin)
            self._target_state[:] = (s0 + radius * (c * a0 + s * b0), s1 + radius * (c * a1 + s * b1),
                                     s2 + radius * (c * a2 + s * b2), speed * (dc * a0 + ds * b0),
                                     speed * (dc * a1 + ds * b1), speed * (dc * a2 + ds * b2))

    @property
    def episode_params(self) -> Params:
        """The physical parameters the simulator runs this episode: ``params``, or with
        ``mismatch_range`` > 0 the episode's mismatch of them (``info["mismatch"]`` after
        ``reset`` gives its factors). ``params`` stays the nominal model."""
        return self._episode_params

    def target_velocity(self) -> np.ndarray:
        """The target's velocity in the earth frame [m/s] at the current time (a copy)."""
        return self._target_state[3:].copy()

    @property
    def target_position(self) -> np.ndarray:
        """The target's position in the earth frame [m] (a copy)."""
        return self._target_state[:3].copy()

    def target_in_camera(self) -> np.ndarray:
        """The seed's e: the target in the camera frame {4} [m], for the current state."""
        return geometry.target_in_camera(self._camera_pos, self._camera_rot, self._target_state[:3])

    def _get_rew(self, pointing_cost: float, angle: float, action_squared: float) -> tuple[float, dict[str, float]]:
        """The reward and its terms by name (:data:`REWARD_TERMS`), the one definition of both:
        of the pointing cost 2 (1 - cos(angle)) in [0, 4], the pointing angle [rad], the squared
        norm of the clipped action, and the line of sight's rate in the last healthy observation
        (the ideal observation's entries 3:6 in {4}, 1/s; the true rate, also with ``sensing``).

        The sum is formed in the order of :data:`REWARD_TERMS`, the sight-rate term last (the order
        :class:`f3r_env.interfaces.SightRateCost` adds it in). A diverged step's reward is this
        function at :data:`_WORST` (the lowest value of its first three terms)."""
        reward_pointing = -self.pointing_weight * pointing_cost
        reward_ctrl = -self.ctrl_cost_weight * action_squared
        reward_precision = 0.0
        if self.precision_weight:
            ratio = angle / self._precision_scale
            reward_precision = self.precision_weight * (math.exp(-ratio * ratio) - 1.0)
        reward = reward_pointing + reward_ctrl + reward_precision
        reward_sight_rate = 0.0
        if self.sight_rate_cost_weight:
            reward_sight_rate = sight_rate_term(self.sight_rate_cost_weight, self._observation, self._sight_rate_limit)
            reward = reward + reward_sight_rate
        return reward, {"reward_pointing": reward_pointing, "reward_ctrl": reward_ctrl,
                        "reward_precision": reward_precision, "reward_sight_rate": reward_sight_rate}

    def _info(self, quantities: Quantities, reward_terms: Mapping[str, float] = _NO_REWARD) -> dict[str, Any]:
        """The step's ``info`` from the Observer's :class:`~f3r_env.observation.Quantities` and
        the reward's terms by name (:meth:`_get_rew`; 0.0 each after ``reset``)."""
        return {
            "error1": quantities.error1,
            "error2": quantities.error2,
            "pointing_angle": quantities.pointing_angle,
            "target_in_camera": np.array((quantities.e1, quantities.e2, quantities.e3)),
            "base_angular_velocity": self._base_omega.copy(),
            "time": self.data.time,
            "diverged": False,
            **reward_terms,
        }

    def _check_action(self, action: Any) -> list[float]:
        """The action as 3 floats in [-1, 1] (clipped), or ``ValueError`` if it has no meaning:
        not 3 real numbers (bool, complex, strings, objects are refused), or a NaN or +-inf."""
        try:
            array = np.asarray(action)
            if array.dtype.kind == "O" and all(isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))
                                               for x in array.flat):
                array = np.array([float(x) for x in array.flat]).reshape(array.shape)
        except (TypeError, ValueError, OverflowError):
            array = np.empty(0, dtype=object)
        if array.dtype.kind not in "iuf":
            raise ValueError(f"action must be 3 real numbers (int or float) in [-1, 1], got {reprlib.repr(action)}")
        if array.shape != (3,):
            raise ValueError(f"action must have shape (3,), got shape {array.shape}")
        array = array.astype(np.float64)
        if not np.isfinite(array).all():
            raise ValueError(f"action contains NaN or inf (each value must be finite, in [-1, 1]): {array}")
        return np.clip(array, -1.0, 1.0).tolist()

    def _divergence(self) -> str:
        """Why the simulation diverged (MuJoCo's warnings, or a non-finite state)."""
        counts = self.data.warning.number
        names = [name for name, value in mujoco.mjtWarning.__members__.items()
                 if int(value) < len(counts) and counts[int(value)]]
        if names:
            return "MuJoCo warning: " + ", ".join(names)
        return (f"a velocity beyond {VELOCITY_LIMIT:g}, a line-of-sight rate of {RATE_LIMIT:g} or more "
                "(|r1| + |r2| + |r3|), or a non-finite state")

    def step(self, action):
        if self._needs_reset:
            raise ResetNeeded("Floating3REnv.step() before reset(): call reset() first (it sets the initial state "
                              "and the target)")
        if self._diverged is not None:
            return self._diverged_result()
        try:  # fast path: a float ndarray of 3 values already in range (NaN fails the comparisons)
            if action.dtype.kind != "f":
                raise TypeError
            a0, a1, a2 = action.tolist()
            if not (-1.0 <= a0 <= 1.0 and -1.0 <= a1 <= 1.0 and -1.0 <= a2 <= 1.0):
                raise ValueError
        except (AttributeError, TypeError, ValueError):
            a0, a1, a2 = self._check_action(action)
        ctrl = self._ctrl
        if self._actuator is None:
            ctrl[0], ctrl[1], ctrl[2] = a0, a1, a2
        else:  # what the actuators deliver of the command; the control cost stays the command's
            ctrl[0], ctrl[1], ctrl[2] = self._actuator.command(a0, a1, a2)
        _mj_step(self.model, self.data, self.frame_skip)
        if self._motion != "static":
            self._move_target(self.data.time)
        quantities = self._observer.observe()
        if quantities is None:
            return self._diverge()
        reward, terms = self._get_rew(quantities.pointing_cost, quantities.pointing_angle,
                                      a0 * a0 + a1 * a1 + a2 * a2)
        info = self._info(quantities, terms)
        if self.render_mode == "human":
            self.render()
        if self._sensors is None:
            return self._output(self._observation.copy()), reward, False, False, info
        return self._output(self._sense(self._sensors.step, quantities, info)), reward, False, False, info

    def _output(self, observation: np.ndarray) -> np.ndarray:
        """The observation the caller gets: ``observation`` (a fresh array), with the two
        fine-sight entries appended when ``fine_sight_scale`` > 0."""
        if self._fine_entries is None:
            return observation
        return np.concatenate([observation, fine_sight(observation[self._fine_entries], self.fine_sight_scale)])

    def _sense(self, read, quantities: Quantities, info: dict[str, Any]) -> np.ndarray:
        """The sensed observation of the current (healthy) state through ``read`` (the sensors'
        ``reset`` or ``step``), kept as the last healthy one; ``info`` gains ``target_in_view``."""
        e = quantities.e1, quantities.e2, quantities.e3
        self._sensed[:] = read(self.np_random, e, self._joint_angles.tolist(), self._base_omega.tolist())
        info["target_in_view"] = self._sensors.camera.in_view(*e)
        return self._sensed.copy()

    def _diverge(self):
        self._diverged = self._divergence()
        return self._diverged_result()

    def _diverged_result(self):
        # The worst reward of the weights; the sight-rate term of the last healthy observation,
        # which is returned again.
        reward, terms = self._get_rew(*_WORST)
        info = {"diverged": True, "divergence": self._diverged, **terms}
        last = self._observation if self._sensors is None else self._sensed
        return self._output(last.copy()), reward, True, False, info

    # -- reset --------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        options = _reset_options(options)  # refused before anything changes
        super(MujocoEnv, self).reset(seed=seed)  # seeds self.np_random (gymnasium.Env.reset)
        mujoco.mj_resetData(self.model, self.data)
        self._diverged = None
        observation, quantities = self._reset_state(options)
        info = self._info(quantities)
        info["target_position"] = self.target_position
        if self._sensors is not None:
            observation = self._sense(self._sensors.reset, quantities, info)
            info["sensing"] = self._sensors.episode
        if self._actuator is not None:
            info["actuation"] = self._actuator.episode
        if self._mismatch is not None:
            info["mismatch"] = copy.deepcopy(self._mismatch)
        if self.render_mode == "human":
            self.render()
        return self._output(observation), info

    def reset_model(self) -> np.ndarray:
        observation, quantities = self._reset_state({})
        if self._sensors is not None:
            observation = self._sense(self._sensors.reset, quantities, {})
        return self._output(observation)

    def _reset_state(self, options: dict[str, Any]) -> tuple[np.ndarray, Quantities]:
        """The new episode's state from the checked ``options``; the env steps only once it succeeded."""
        self._needs_reset = True
        rng = self.np_random
        if self.mismatch_range:  # the episode's model first: the start is drawn in its camera's frame
            self._episode_params, self._mismatch = self.params.mismatched(rng, self.mismatch_range)
            _copy_model(build_model(self._episode_params, sim_dt=self.sim_dt), self.model)
        target = None
        if "scenario" in options:
            chosen = options["scenario"]
            chosen = chosen if isinstance(chosen, Scenario) else scenario(chosen)
            state, target = chosen.initial_state, np.array(chosen.target)
        else:
            state = self._sample_initial_state(rng)
        if "initial_state" in options:
            given = options["initial_state"]
            state = given if isinstance(given, InitialState) else InitialState.from_array(given)
        self.set_state(state.qpos, state.qvel)  # runs mj_forward
        if "target" in options:
            target = np.array(vector("target", options["target"], 3))
        if target is None:
            target = self._sample_target(rng)
        self._target_start = tuple(float(x) for x in target)
        self._target_state[:] = (*self._target_start, 0.0, 0.0, 0.0)
        self._setup_motion(rng, options.get("target_velocity"))
        self._move_target(self.data.time)  # at t = 0: the start position, and the velocity
        self._place_marker()
        healthy, observation, quantities = self._observer.observe_any()
        if not healthy:
            if not np.isfinite(observation).all():
                raise ValueError(
                    "the reset state gives a non-finite observation: initial_state velocities must be finite and "
                    f"far below float32's range (episodes end above VELOCITY_LIMIT = {VELOCITY_LIMIT:g}), and "
                    "target / target_velocity must keep the line-of-sight rate finite")
            self._observation[:] = observation  # returned again if the first step diverges
        if self._actuator is not None:  # after the env's own draws: the same start with or without it
            self._actuator.reset(rng)
            self._actuator.apply_friction(self.model, self._joint_dofs, self.params.joint_damping)
        self._needs_reset = False
        return self._observation.copy(), quantities

    def _sample_initial_state(self, rng: np.random.Generator) -> InitialState:
        angles = rng.uniform(-self.joint_angle_range, self.joint_angle_range, size=3)
        rates = rng.normal(0.0, self.joint_rate_std, size=3)
        omega = rng.normal(0.0, self.base_angular_velocity_std, size=3)
        # InitialState holds angle rates; at zero base angles E = [[0,0,1],[0,1,0],[1,0,0]].
        angle_rates = geometry.base_angular_velocity_to_angle_rates((0.0, 0.0, 0.0), omega)
        return InitialState(joint_angles=angles, joint_rates=rates, angle_rates=angle_rates)

    def _sample_target(self, rng: np.random.Generator) -> np.ndarray:
        """A target direction uniform on the cap around the optical axis, at a log-uniform distance."""
        low, high = self.target_distance_range
        distance = math.exp(rng.uniform(math.log(low), math.log(high)))
        cos_max = math.cos(math.radians(self.max_initial_pointing_error_deg))
        cos_angle = rng.uniform(cos_max, 1.0)
        azimuth = rng.uniform(-math.pi, math.pi)
        sin_angle = math.sqrt(max(0.0, 1.0 - cos_angle * cos_angle))
        direction = np.array([sin_angle * math.cos(azimuth), sin_angle * math.sin(azimuth), cos_angle])
        return self._camera_pos + distance * (self._camera_rot.reshape(3, 3) @ direction)

    def _setup_motion(self, rng: np.random.Generator, velocity: Any) -> None:
        self._motion = self.target_motion
        if velocity is not None:
            self._motion = "linear"
            self._target_velocity = vector("target_velocity", velocity, 3)
            return
        if self._motion == "static":
            return
        sight = np.array(self._target_start) - self._camera_pos
        distance = float(np.linalg.norm(sight))
        if distance == 0.0:
            self._motion = "static"
            return
        sight /= distance
        # Two unit vectors perpendicular to the line of sight, in a random orientation about it.
        helper = np.array([1.0, 0.0, 0.0]) if abs(sight[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
        first = np.cross(sight, helper)
        first /= np.linalg.norm(first)
        second = np.cross(sight, first)
        turn = rng.uniform(-math.pi, math.pi)
        axes = np.array([math.cos(turn) * first + math.sin(turn) * second,
                         -math.sin(turn) * first + math.cos(turn) * second])
        if self._motion == "linear":
            self._target_velocity = tuple((self.target_angular_speed * distance * axes[0]).tolist())
        else:
            self._circle_axes = tuple(tuple(axis) for axis in axes.tolist())
            self._circle_radius = distance * self.target_circle_angle
            self._circle_rate = self.target_angular_speed / self.target_circle_angle

    # -- rendering ----------------------------------------------------------------------------

    def _place_marker(self) -> None:
        """Put the visual marker on the true line of sight, ``marker_distance`` from the camera."""
        d0, d1, d2 = (self._target_state[:3] - self._camera_pos).tolist()
        u1, u2, u3, norm = geometry.sight(d0, d1, d2)  # earth frame; no overflow for far targets
        direction = np.array((u1, u2, u3)) if norm else self._camera_rot.reshape(3, 3)[:, 2]
        self.data.mocap_pos[self._marker] = self._camera_pos + self.marker_distance * direction

    def render(self):
        if self.render_mode is None:
            raise ValueError(f"render() needs a render_mode: make the env with render_mode one of "
                             f"{', '.join(map(repr, self.metadata['render_modes']))} (it was made with render_mode=None)")
        self._place_marker()
        mujoco.mj_kinematics(self.model, self.data)  # moves the marker body to its mocap pose
        try:
            image = self.mujoco_renderer.render(self.render_mode)
        except Exception as error:
            if self.mujoco_renderer.viewer is not None:  # the context was open: not a backend failure
                raise
            raise RuntimeError(no_backend_message(error)) from error
        if image is None:
            return None
        image = np.array(image)
        if self.render_mode == "rgb_array" and self.camera_name == EYE_CAMERA:
            _mark_image_centre(image)
        return image


Floating3REnv.__init__.__signature__ = _SIGNATURE.replace(  # what inspect and help() show
    parameters=[inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD), *_SIGNATURE.parameters.values()])
if Floating3REnv.__doc__:  # None under python -OO
    Floating3REnv.__doc__ = Floating3REnv.__doc__.replace("    {arguments}\n", _arguments_table("    "))


_MODEL_ARRAYS = tuple(name for name in dir(mujoco.MjModel) if not name.startswith("_")
                      and isinstance(getattr(mujoco.MjModel, name, None), property))
_MODEL_STATISTICS = ("center", "extent", "meaninertia", "meanmass", "meansize")


def _copy_model(source: mujoco.MjModel, target: mujoco.MjModel) -> None:
    """Make ``target`` simulate as ``source`` (a model of the same structure, built from other
    ``Params``): every array of ``source`` (masses, inertias, positions and what the compiler
    derived from them) and its statistics, in place, so that the env's ``MjData``, its Observer and
    its renderer keep theirs. The visual settings (``vis``) and options (``opt``) stay."""
    for name in _MODEL_ARRAYS:
        array = getattr(target, name)
        if isinstance(array, np.ndarray):
            array[...] = getattr(source, name)
    for name in _MODEL_STATISTICS:
        setattr(target.stat, name, getattr(source.stat, name))


def _reset_options(options: Any) -> dict[str, Any]:
    """``reset``'s options as a dict, or ``ValueError``: not a mapping, or unknown keys."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a mapping (None or a dict with keys from {list(RESET_OPTIONS)}), "
                         f"got {type(options).__name__} {reprlib.repr(options)}; e.g. options={{'scenario': "
                         "'seed-example-1'}")
    unknown = set(options) - set(RESET_OPTIONS)
    if unknown:
        raise ValueError(f"unknown reset option(s) {sorted(map(str, unknown))}; valid options: {list(RESET_OPTIONS)}")
    return dict(options)


def _pixels(name: str, value: Any) -> int:
    """An image size: a whole number >= 1 (an int, or a float with a whole value), else ``ValueError``."""
    if isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)):
        if math.isfinite(value) and value == int(value) and value >= 1:
            return int(value)
    raise ValueError(f"{name} must be a whole number of pixels >= 1, got {value!r}")


def _mark_image_centre(image: np.ndarray) -> None:
    """A green cross at the image centre with its middle left open, so a centred target shows."""
    height, width = image.shape[:2]
    cy, cx = (height - 1) / 2, (width - 1) / 2
    arm, gap = max(3, min(height, width) // 20), max(2, min(height, width) // 60)
    rows = np.arange(height)
    cols = np.arange(width)
    green = np.array([0, 255, 0], dtype=image.dtype)
    vertical = (np.abs(rows - cy) <= arm) & (np.abs(rows - cy) >= gap)
    horizontal = (np.abs(cols - cx) <= arm) & (np.abs(cols - cx) >= gap)
    image[vertical, int(round(cx))] = green
    image[int(round(cy)), horizontal] = green


_OBS_LOW = np.array([-1.0] * 3 + [-np.inf] * 3 + [-1.0] * 6 + [-np.inf] * 6, dtype=np.float32)
_OBS_HIGH = -_OBS_LOW

"""Floating3R's action interfaces as registered Gymnasium variants, so any library learns on them
through ``gymnasium.make`` alone.

===========================  ==============================================================  ===========
env id                       action                                                          model-based
===========================  ==============================================================  ===========
``Floating3R-v0``            normalized joint torques (the seed's interface, the default)    no
``Floating3RJointRate-v0``   joint-rate commands through a joint servo in the env            no
``Floating3RCameraRate-v0``  the camera's angular velocity about x4, y4 (CameraRateServo)    **yes**
===========================  ==============================================================  ===========

``Floating3RCameraCameraRate-v1`` (:data:`CAMERA_ARM_CAMERA_RATE_ID`) is the realistic camera arm
(``Floating3RCamera-v1``: ``sensing="camera", actuation="realistic"``) on the camera-rate interface,
its layer reading the sensed observation.

Every variant keeps the base env's observation (the 18 values of
:class:`f3r_env.env.Floating3REnv`, the camera-frame line of sight first), its reward, its time
limit and its keywords: ``gymnasium.make("Floating3RJointRate-v0", precision_weight=1.0)`` passes
``precision_weight`` to the env, and the servo's own keywords (``max_joint_rate``,
``servo_gain``) to :class:`JointRateServo`; likewise ``max_camera_rate``, ``sight_feedforward`` and
``nominal_params`` to :class:`CameraRateServo`.

The camera-rate variant is **model-based**: the nominal model (``f3r_env.model.build_model(nominal_params)``,
the robot as designed, ``Params()`` by default, whatever the env's ``params``) realises the command,
through :class:`f3r_env.camera_rate.CameraRateLayer` on the env's own observation (the ideal one, or
with ``sensing`` the sensed one: encoders and gyro); the PPO agent's ``camera_rate`` interface acts
through the same layer.

:func:`register_variants` registers the variants (idempotent); ``import f3r_env`` calls it.
This module imports no torch and no agents.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium.envs.registration import register, registry

from f3r_env.checks import scalar, vector
from f3r_env.observation import fine_sight
from f3r_env.params import Params

__all__ = ["JointRateServo", "CameraRateServo", "SightRateCost", "FineSight", "KeepObservation", "make_joint_rate_env",
           "make_camera_rate_env", "register_variants", "servo_parameters", "joint_servo_torque", "BASE_ID", "JOINT_RATE_ID",
           "CAMERA_RATE_ID", "CAMERA_ARM_CAMERA_RATE_ID", "SENSED_IDS", "VARIANTS", "V1_DEFAULTS", "V1_IDS", "MAX_JOINT_RATE", "SERVO_GAIN", "MAX_CAMERA_RATE"]

BASE_ID = "Floating3R-v0"
JOINT_RATE_ID = "Floating3RJointRate-v0"
CAMERA_RATE_ID = "Floating3RCameraRate-v0"

MAX_JOINT_RATE = (2.5, 2.5, 2.5)
"""[rad/s] The joint rate commanded by an action of +-1 (joints 1, 2, 3). At this rate the camera
turns 90 degrees in about 0.6 s, the full-torque slew time of joints 1-2 (scripts/learnability.py slew)."""

SERVO_GAIN = (1.0, 1.0, 0.2)
"""[normalized torque per rad/s] The servo's proportional gains (joints 1, 2, 3): the torque
``gain * (command - rate)`` of each joint, divided by its limit. At full torque the free-floating arm
accelerates joint 1 by 4-16 rad/s^2 (by configuration), joint 2 by 16 and joint 3 by 50
(scripts/learnability.py slew), so one control period (0.02 s) closes ``0.02 * accel * gain`` of the
rate error: 0.08-0.32, 0.32 and 0.2, a first-order lag of about 0.06-0.25 s. Chosen by what PPO
learns through it: stiffer servos track the command more tightly but a policy's high gain on the
pointing error then dithers around the target (the comparison of gains: docs/reports/learning_v0.md)."""


MAX_CAMERA_RATE = 1.0
"""[rad/s] The camera angular velocity about x4 or y4 commanded by an action of +-1: the rate the
first PPO policy (``agents/policies/ppo_v0``) was trained with, so that it acts through
``Floating3RCameraRate-v0`` as it was trained."""


def servo_parameters(max_joint_rate, servo_gain) -> tuple[np.ndarray, np.ndarray]:
    """A joint-rate servo's ``(max_joint_rate, servo_gain)`` checked, as float arrays of 3: each rate
    in (0, 100] rad/s, each gain in (0, 1000] normalized torque per rad/s; ``ValueError`` naming the
    keyword otherwise. Shared by :class:`JointRateServo` and the agents' observation-only servo."""
    return (np.array(vector("max_joint_rate", max_joint_rate, 3, low=0.0, low_inclusive=False, high=100.0)),
            np.array(vector("servo_gain", servo_gain, 3, low=0.0, low_inclusive=False, high=1000.0)))


def joint_servo_torque(command, joint_rates, max_joint_rate, servo_gain) -> np.ndarray:
    """The proportional joint servo's law: the normalized torque (float32)

        clip(servo_gain * (clip(command, -1, 1) * max_joint_rate - joint_rates), -1, 1)

    for the action ``command`` (3 values in [-1, 1], or a batch) and the joint rates [rad/s] it is
    closed on. The one definition of the law: :class:`JointRateServo` closes it on the simulator's
    rates, the agents' observation-only servos (``agents.zoo.servo_torque``, the PPO agent's ``rate``
    interface) on the rates an observation reports. ``ValueError`` for a NaN or +-inf command."""
    command = np.asarray(command, dtype=np.float64)
    if not np.isfinite(command).all():
        raise ValueError(f"joint-rate command contains NaN or inf: {command}")
    return _servo_law(command, joint_rates, np.asarray(max_joint_rate), np.asarray(servo_gain))[1]


def _servo_law(command: np.ndarray, joint_rates, max_joint_rate: np.ndarray,
               servo_gain: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`joint_servo_torque`'s law, unchecked: ``(rate command [rad/s], normalized torque
    (float32))`` for a finite float64 ``command``. ``np.minimum(np.maximum(x, -1), 1)`` is
    ``np.clip(x, -1, 1)`` value for value (NaN included) without ``np.clip``'s dispatch."""
    rate_command = np.minimum(np.maximum(command, -1.0), 1.0) * max_joint_rate
    torque = servo_gain * (rate_command - joint_rates)
    return rate_command, np.minimum(np.maximum(torque, -1.0), 1.0).astype(np.float32)


class JointRateServo(gymnasium.ActionWrapper):
    """Joint-velocity commands realised by a proportional joint servo inside the env.

    Action: ``Box(-1, 1, (3,))``; ``u`` commands the joint rates ``u * max_joint_rate`` [rad/s]
    (finite out-of-range values are clipped, a NaN or +-inf is refused with ``ValueError``). Each control step (the env's
    ``ctrl_dt`` = 0.02 s) the servo reads the joint rates ``dtheta`` from the simulator (ideal
    joint encoders, ``MjData.qvel[6:9]``, not the observation) and applies the normalized torque

        action = clip(servo_gain * (u * max_joint_rate - dtheta), -1, 1)

    held over the step, so the joint torques stay within the actuators' limits
    (``params.torque_limits``) whatever is commanded. Proportional only: with no gravity and no
    friction a joint turning at a constant rate needs no torque beyond the arm's coupling, so no
    integral; the coupling leaves a steady error that grows with the rates. Response, from rest, to a
    step command ``u`` with every ``|u_i| <= 0.2`` (0.5 rad/s): every joint within 10 % of
    ``max_i |command_i|`` of its command within :attr:`SETTLING_TIME_S` = 0.7 s (checked over 100
    random starts and commands by tests/test_interfaces.py). The steady error grows with the
    commanded rates, most where the coupling torques reach the limits (1, 1, 0.1 N m).

    The observation and reward are the env's, unchanged (the reward's control cost is on the
    torque action the servo applied). ``info["joint_rate_command"]`` is the commanded rate [rad/s].

    Args:
        env: a Floating3R env (its ``unwrapped`` is a :class:`f3r_env.env.Floating3REnv`).
        max_joint_rate: (3,) rate [rad/s] at an action of 1, each > 0 (default :data:`MAX_JOINT_RATE`).
        servo_gain: (3,) proportional gains [normalized torque per rad/s], each > 0
            (default :data:`SERVO_GAIN`).
    """

    SETTLING_TIME_S = 0.7
    SETTLING_TOLERANCE = 0.1
    SETTLING_COMMAND = 0.2

    def __init__(self, env: gymnasium.Env, max_joint_rate=MAX_JOINT_RATE, servo_gain=SERVO_GAIN):
        super().__init__(env)
        self.max_joint_rate, self.servo_gain = servo_parameters(max_joint_rate, servo_gain)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self._joint_rates = self.env.unwrapped.data.qvel[6:9]  # a view: always the current rates
        self._command = np.zeros(3)

    def action(self, action) -> np.ndarray:
        command = np.asarray(action, dtype=np.float64)
        if command.shape != (3,):
            raise ValueError(f"action must have shape (3,), got shape {command.shape}")
        u0, u1, u2 = command.tolist()
        if not (math.isfinite(u0) and math.isfinite(u1) and math.isfinite(u2)):
            raise ValueError(f"action contains NaN or inf (each value must be finite, in [-1, 1]): {command}")
        # checked here: the law's unchecked path (joint_servo_torque would check the command again)
        self._command, torque = _servo_law(command, self._joint_rates, self.max_joint_rate, self.servo_gain)
        return torque

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(self.action(action))
        info["joint_rate_command"] = self._command.copy()
        return observation, reward, terminated, truncated, info


class CameraRateServo(gymnasium.Wrapper):
    """Camera angular-velocity commands realised by the model-based camera-rate layer inside the env.

    Action: ``Box(-1, 1, (2,))``; ``u`` commands the camera's angular velocity ``u * max_camera_rate``
    [rad/s] about the camera's x and y axes (frame {4}: x right, y down in the image; the roll about
    the optical axis is left free). Finite out-of-range values are clipped; a NaN, +-inf or a wrong
    shape raises ``ValueError``. Each control step :class:`f3r_env.camera_rate.CameraRateLayer` turns the command
    into the env's normalized torques from the env's last observation alone (the 18 values: joint
    angles from their sin and cos, joint rates, the base's gyro, the line of sight and its rate; on a
    sensed env, below, the encoders' and the gyro's readings), on
    the nominal model ``f3r_env.model.build_model(nominal_params)`` at the env's ``ctrl_dt``: the generalized Jacobian with the free base's reaction, damped least squares with
    the singularity escape, computed torque clipped to the actuators' limits, and the acceleration
    feed-forward, whose memory (the last joint-rate command) is kept across steps and cleared at
    ``reset``. With ``sight_feedforward`` the line of sight's own rate is added to the command
    (the command then corrects the pointing error only). It is **model-based**: the layer knows the
    robot as designed (``nominal_params``), not the simulated one: an env made with other ``params``
    (the benchmark's mismatch scenarios) is driven through the nominal model, as the PPO agent's layer
    drives it, and ``actuation``'s delay and friction are not in the model either.

    Response, from a default reset, to a step command with every ``|u_i| <= 0.5`` (0.5 rad/s) and
    ``sight_feedforward=False``: while the arm stays away from the singular arm (``|sin theta2| >=
    0.2`` throughout, the escape's threshold) the camera's rate about x4 and y4 is within 10 % of the
    largest commanded component from :attr:`SETTLING_TIME_S` = 0.3 s on (checked over the random
    starts and commands of seeds 10_000-10_099 that stay away, by tests/test_camera_rate_env.py).
    Nearer the singular arm the damped least squares trades tracking for bounded joint rates and the
    escape turns joint 2 away: the rate is not tracked there.

    **With sensing** (``sensing`` on: ``Floating3RCamera-v0/v1``'s observation, the id
    :data:`CAMERA_ARM_CAMERA_RATE_ID`) the layer uses only what the real arm has: the encoders'
    angles (sin, cos) and rate estimates, the gyro (bias and noise included) and the nominal model;
    no true state. The sight feed-forward is then off by default (``sight_feedforward=None``): the
    camera's rate estimate is a difference of frames one or two frames late, and 0 while the target
    is lost, so fed forward it returns the camera's own past rotation as a command; ``True`` turns it
    on, from the line of sight through the measured image point
    (:func:`f3r_env.camera_rate.sensed_as_ideal`). The image point itself is for the policy: the
    command is its output. The actuators' delay, saturation and friction are not in the model.

    The observation and reward are the env's, unchanged (the control cost is on the torque the
    layer applied). ``info["camera_rate_command"]`` is the commanded rate [rad/s] about x4, y4.
    The defaults are the interface the first PPO policy (``agents/policies/ppo_v0``) was trained
    through.

    Args:
        env: a Floating3R env, its own observation (ideal, 18 or 20 values; sensed, 17 or 19): an
            observation wrapper inside the servo, whose layout the layer cannot read, is refused
            with ``ValueError``.
        max_camera_rate: the rate [rad/s] at an action of 1, in (0, 100] (default
            :data:`MAX_CAMERA_RATE`).
        sight_feedforward: add the line of sight's own rate to the command: True, False, or None
            (the default: on for the ideal observation, off with sensing).
        nominal_params: the robot the layer's model is built from: an ``f3r_env.Params``, a dict of
            its fields, or None (default: ``Params()``, the seed's robot and the PPO agent's layer's).
    """

    SETTLING_TIME_S = 0.3
    SETTLING_TOLERANCE = 0.1
    SETTLING_COMMAND = 0.5
    SINGULAR_SIN = 0.2

    def __init__(self, env: gymnasium.Env, max_camera_rate: float = MAX_CAMERA_RATE, sight_feedforward: bool | None = None,
                 nominal_params: Any = None):
        super().__init__(env)
        # here, not at the top: ``import f3r_env`` stays without the model
        from f3r_env.camera_rate import IDEAL_SIZE, SENSED_SIZE, CameraRateLayer

        base = env.unwrapped
        self.sensed = getattr(base, "sensing", None) is not None
        size = SENSED_SIZE if self.sensed else IDEAL_SIZE
        shape = env.observation_space.shape
        if shape not in ((size,), (size + 2,)):
            kind = "sensed" if self.sensed else "ideal"
            raise ValueError(f"{type(self).__name__} reads the env's own {kind} observation ({size} values, or "
                             f"{size + 2} with the fine-sight entries), got observation shape {shape}: wrap the env "
                             "with observation wrappers outside it, not inside")
        self.max_camera_rate = scalar("max_camera_rate", max_camera_rate, low=0.0, low_inclusive=False, high=100.0)
        if not (sight_feedforward is None or isinstance(sight_feedforward, (bool, np.bool_))):
            raise ValueError(f"sight_feedforward must be True, False or None, got {sight_feedforward!r}")
        self.sight_feedforward = (not self.sensed) if sight_feedforward is None else bool(sight_feedforward)
        if isinstance(nominal_params, Mapping):
            nominal_params = Params.from_dict(nominal_params)
        elif not (nominal_params is None or isinstance(nominal_params, Params)):
            raise ValueError(f"nominal_params must be an f3r_env.Params, a dict or None, "
                             f"got {type(nominal_params).__name__}")
        self.nominal_params = Params() if nominal_params is None else nominal_params
        self.layer = CameraRateLayer(self.nominal_params, base.ctrl_dt, sight_feedforward=self.sight_feedforward)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._observation = None  # the env's last observation: what the layer acts on
        self._layer_input = np.zeros(IDEAL_SIZE)  # that observation in the layer's float64 ideal layout
        self._layer_input[2] = 1.0
        self._last_joint_rate_command = None  # the acceleration feed-forward's memory [rad/s]
        self._command = np.zeros(2)

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        self._observation, self._last_joint_rate_command = observation, None
        return observation, info

    def _layer_observation(self) -> np.ndarray:
        """The last observation as the layer reads it (float64, the ideal 18-value layout): on a
        sensed env the encoders' sin, cos and rates and the gyro, and with the sight feed-forward
        the line of sight and its rate from the image point (:func:`f3r_env.camera_rate.sensed_as_ideal`;
        without it the layer reads no sight entry)."""
        observation, layer_input = self._observation, self._layer_input
        if not self.sensed:
            layer_input[:] = observation[:18]
        elif self.sight_feedforward:
            from f3r_env.camera_rate import sensed_as_ideal

            layer_input[:] = sensed_as_ideal(observation[:17])
        else:
            layer_input[6:18] = observation[5:17]
        return layer_input

    def action(self, action) -> np.ndarray:
        """The env's normalized torque (float32, (3,)) for ``action`` at the last observation; it
        advances the acceleration feed-forward's memory (call it once per step, as :meth:`step` does)."""
        command = np.asarray(action, dtype=np.float64)
        if command.shape != (2,):
            raise ValueError(f"action must have shape (2,), got shape {command.shape}")
        rate_x, rate_y = command.tolist()
        if not (math.isfinite(rate_x) and math.isfinite(rate_y)):
            raise ValueError(f"action contains NaN or inf (each value must be finite, in [-1, 1]): {command}")
        if self._observation is None:
            raise gymnasium.error.ResetNeeded(f"{type(self).__name__}: call reset() before step()")
        top = self.max_camera_rate
        rate_x, rate_y = min(max(rate_x, -1.0), 1.0) * top, min(max(rate_y, -1.0), 1.0) * top
        self._command = np.array((rate_x, rate_y))
        # the env's own observation is finite and the command checked: the layer's unchecked path
        torque, self._last_joint_rate_command = self.layer._action(self._layer_observation(), rate_x, rate_y,
                                                                   self._last_joint_rate_command)
        return torque

    def step(self, action):
        observation, reward, terminated, truncated, info = self.env.step(self.action(action))
        self._observation = observation
        info["camera_rate_command"] = self._command.copy()
        return observation, reward, terminated, truncated, info


class SightRateCost(gymnasium.Wrapper):
    """Training-time reward shaping: a cost on the rate of the line of sight in the camera frame,

        reward = env reward - weight * |d(los)/dt|^2        (obs[3:6], 1/s)

    the image's motion: zero when the camera holds a target still in view, also a moving one it
    tracks. On the torque interface it is what lets PPO learn at all: the env's reward gives no
    signal for stopping a turning arm (nothing damps the free-floating joints), and PPO's initial
    noise spins the arm up (docs/reports/learning_v0.md). ``info["reward_sight_rate"]`` is the added term. Use it
    for training; evaluate on the env's own reward (rl-zoo3: ``env_wrapper`` in hyperparams/*.yml).

    The env's own keyword ``sight_rate_cost_weight`` gives the same term, bit for bit on the ideal
    observation (one definition: :func:`f3r_env.env.sight_rate_term`), from the true line-of-sight
    rate also with ``sensing`` on; this wrapper reads the observation it is given (on a sensed
    env obs[3:6] are not the line of sight's rate) and stays for the zoo files that name it.

    Args:
        env: a Floating3R env (any interface: the observation is the same).
        weight: the cost's weight [s^2], >= 0 (default 0.05: a camera turning at 1 rad/s costs as
            much per step as a pointing error of 13 degrees).
    """

    def __init__(self, env: gymnasium.Env, weight: float = 0.05):
        super().__init__(env)
        self.weight = scalar("weight", weight, low=0.0, high=1e6)

    def step(self, action):
        from f3r_env.env import sight_rate_term  # here: ``import f3r_env`` stays without the env module

        observation, reward, terminated, truncated, info = self.env.step(action)
        cost = sight_rate_term(self.weight, observation)
        info["reward_sight_rate"] = cost
        return observation, reward + cost, terminated, truncated, info


class FineSight(gymnasium.ObservationWrapper):
    """An agent-side feature: the observation plus ``tanh(los_x / scale), tanh(los_y / scale)``.

    Near the target the line of sight's x and y are the pointing error itself (about 0.009 at the
    0.5 degree success threshold) and a network sees them only faintly beside values of order 1;
    the two extra entries magnify the last degrees (``scale`` = 0.01 ~ 0.57 degrees) and saturate at
    +-1 beyond a few ``scale``. The env's 18 values come first, unchanged; nothing else is read. A
    policy trained with it must be evaluated with it (rl-zoo3 applies a run's ``env_wrapper``
    again when it loads the run).

    Args:
        env: a Floating3R env (any interface).
        scale: [1, the line of sight's unit], > 0.
    """

    def __init__(self, env: gymnasium.Env, scale: float = 0.01):
        super().__init__(env)
        self.scale = scalar("scale", scale, low=0.0, low_inclusive=False, high=1.0)
        low = np.concatenate([env.observation_space.low, -np.ones(2, np.float32)])
        high = np.concatenate([env.observation_space.high, np.ones(2, np.float32)])
        self.observation_space = gymnasium.spaces.Box(low, high, dtype=np.float32)

    def observation(self, observation):
        return np.concatenate([observation, fine_sight(observation[0:2], self.scale)])


class KeepObservation(gymnasium.ObservationWrapper):
    """The observation cut down to the entries at ``indices``, in that order: ``observation[indices]``.

    Each kept entry is the wrapped observation's value unchanged: its unit and frame are that
    entry's (for the Floating3R observation, :data:`f3r_env.env.OBSERVATION_NAMES`: 0-2 the line of
    sight, a unit vector in the camera frame {4}, 3-5 its rate [1/s] in {4}, 6-11 the joint angles'
    sin and cos, 12-14 the joint rates [rad/s], 15-17 the base's angular velocity [rad/s] in the base
    frame {0}; after :class:`FineSight`, its two entries 18 and 19, dimensionless in [-1, 1], of the
    line of sight in {4}). Nothing is computed;
    the bounds of the observation space are the kept entries' bounds. Observation only: the action
    and the reward go through unchanged.

    ``FineSight(scale=0.1)`` then ``KeepObservation(indices=[0, 1, 2, 6, 7, 8, 9, 10, 11, 18, 19])``
    on ``Floating3RCameraRate-v0`` is the 11-value observation of the earlier PPO policy
    (``agents/policies/ppo_v0``): the line of sight, the joint angles' sin and cos, the fine sight.

    Args:
        env: an env with a one-dimensional ``Box`` observation of ``n`` values.
        indices: the entries to keep: a non-empty sequence of distinct integers in [0, n).
    """

    def __init__(self, env: gymnasium.Env, indices):
        super().__init__(env)
        space = env.observation_space
        if not (isinstance(space, gymnasium.spaces.Box) and len(space.shape) == 1):
            raise ValueError(f"KeepObservation needs a one-dimensional Box observation, got {space}")
        size = space.shape[0]
        if isinstance(indices, (str, bytes, Mapping)) or not hasattr(indices, "__iter__"):
            raise ValueError(f"indices must be a non-empty sequence of distinct integers in [0, {size}), "
                             f"got {indices!r}")
        items = list(indices)
        if not items:
            raise ValueError(f"indices must be a non-empty sequence of distinct integers in [0, {size}), got []")
        bad = [i for i in items if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer))
               or not 0 <= i < size]
        if bad:
            raise ValueError(f"indices must be distinct integers in [0, {size}) (the observation's length), "
                             f"got {bad[0]!r} in {items!r}")
        if len(set(int(i) for i in items)) != len(items):
            raise ValueError(f"indices must be distinct, got {items!r}")
        self.indices = tuple(int(i) for i in items)
        self._index = np.array(self.indices, dtype=np.intp)
        self.observation_space = gymnasium.spaces.Box(space.low[self._index], space.high[self._index],
                                                      dtype=space.dtype)

    def observation(self, observation):
        return np.asarray(observation)[..., self._index]


def make_joint_rate_env(max_joint_rate=MAX_JOINT_RATE, servo_gain=SERVO_GAIN, **env_kwargs: Any) -> JointRateServo:
    """The entry point of ``Floating3RJointRate-v0``: a :class:`f3r_env.env.Floating3REnv` built with
    ``env_kwargs`` inside a :class:`JointRateServo`."""
    from f3r_env.env import Floating3REnv

    return JointRateServo(Floating3REnv(**env_kwargs), max_joint_rate=max_joint_rate, servo_gain=servo_gain)


def make_camera_rate_env(max_camera_rate: float = MAX_CAMERA_RATE, sight_feedforward: bool | None = None,
                         nominal_params: Any = None, **env_kwargs: Any) -> CameraRateServo:
    """The entry point of ``Floating3RCameraRate-v0`` (and of its v1 and :data:`CAMERA_ARM_CAMERA_RATE_ID`):
    a :class:`f3r_env.env.Floating3REnv` built with ``env_kwargs`` inside a :class:`CameraRateServo`."""
    from f3r_env.env import Floating3REnv

    return CameraRateServo(Floating3REnv(**env_kwargs), max_camera_rate=max_camera_rate,
                           sight_feedforward=sight_feedforward, nominal_params=nominal_params)


VARIANTS = {JOINT_RATE_ID: "f3r_env.interfaces:make_joint_rate_env",
            CAMERA_RATE_ID: "f3r_env.interfaces:make_camera_rate_env"}
"""The registered variants beside ``Floating3R-v0``: env id -> entry point."""

V1_DEFAULTS = {"precision_weight": 1.0, "sight_rate_cost_weight": 0.05, "sight_rate_limit": 10.0,
               "fine_sight_scale": 0.01}
"""The keywords every ``-v1`` id sets on :class:`f3r_env.env.Floating3REnv` (its "Version History"):
the precision term, the line-of-sight rate cost (bounded) and the two fine-sight observation entries."""

V1_IDS = {
    "Floating3R-v1": ("f3r_env.env:Floating3REnv", {}),
    "Floating3RJointRate-v1": ("f3r_env.interfaces:make_joint_rate_env", {}),
    "Floating3RCameraRate-v1": ("f3r_env.interfaces:make_camera_rate_env", {}),
    "Floating3RCamera-v1": ("f3r_env.env:Floating3REnv", {"sensing": "camera", "actuation": "realistic"}),
}
"""The v1 ids: env id -> (entry point, the keywords it sets beside :data:`V1_DEFAULTS`). Each is its
v0 id with the v1 reward and observation; keywords given to ``gymnasium.make`` override them."""


CAMERA_ARM_CAMERA_RATE_ID = "Floating3RCameraCameraRate-v1"
"""The realistic camera arm (``Floating3RCamera-v1``: ``sensing="camera", actuation="realistic"``,
the v1 reward and observation) commanded through the camera-rate interface: the layer reads the
sensed observation (encoders, gyro; :class:`CameraRateServo`)."""

SENSED_IDS = {CAMERA_ARM_CAMERA_RATE_ID: ("f3r_env.interfaces:make_camera_rate_env",
                                         {"sensing": "camera", "actuation": "realistic"})}
"""The ids on the realistic camera arm beside ``Floating3RCamera-v0/v1``: env id -> (entry point, the
keywords it sets beside :data:`V1_DEFAULTS`)."""


def register_variants() -> None:
    """Register every id of :data:`VARIANTS`, :data:`V1_IDS` and :data:`SENSED_IDS` (those already registered are
    left as they are), with the base env's time limit (``Floating3R-v0``'s spec, which must be registered first)."""
    if BASE_ID not in registry:
        raise RuntimeError(f"register {BASE_ID} before its variants (import f3r_env)")
    steps = registry[BASE_ID].max_episode_steps
    for env_id, entry_point in VARIANTS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps)
    for env_id, (entry_point, kwargs) in {**V1_IDS, **SENSED_IDS}.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point, max_episode_steps=steps, kwargs={**V1_DEFAULTS, **kwargs})

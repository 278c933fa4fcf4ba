"""``Floating3R-v0``: keep a target centred in the camera of a free-floating 3R arm."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces, utils
from gymnasium.envs.mujoco.mujoco_env import MujocoEnv

from f3r_env import geometry
from f3r_env.model import (ACTUATORS, CAMERA_SITE, EYE_CAMERA, EXTERNAL_CAMERA, JOINTS, TARGET_MARKER,
                           XML_PATH, build_model)
from f3r_env.params import InitialState, Params, Scenario, _scalar, _vector, scenario

__all__ = ["Floating3REnv", "TARGET_MOTIONS", "OBSERVATION_NAMES", "RESET_OPTIONS"]

TARGET_MOTIONS = ("static", "linear", "circular")
RESET_OPTIONS = ("scenario", "initial_state", "target", "target_velocity")
OBSERVATION_NAMES = (
    "los_x", "los_y", "los_z",
    "los_rate_x", "los_rate_y", "los_rate_z",
    "sin_theta1", "sin_theta2", "sin_theta3",
    "cos_theta1", "cos_theta2", "cos_theta3",
    "theta1_rate", "theta2_rate", "theta3_rate",
    "base_omega_x", "base_omega_y", "base_omega_z",
)
_DIVERGENCE_LIMIT = 1e6  # |qvel| beyond this (rad/s or m/s) counts as numerical divergence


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

    Finite values outside [-1, 1] (and +-inf) are clipped to the range, and the control cost
    uses the clipped action. A NaN anywhere in the action, a wrong shape or a non-numeric
    action raises ``ValueError`` before the simulator is touched.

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

    ## Rewards

    ``reward = reward_pointing + reward_ctrl + reward_precision``, each term in ``info``:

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
    only on numerical divergence (a MuJoCo warning such as a bad acceleration, or a state
    beyond 1e6 or non-finite): then ``info["diverged"]`` is True, ``info["divergence"]`` says
    why, the observation is the last finite one, the reward is the worst possible
    (``-4 pointing_weight - 3 ctrl_cost_weight``) and the env must be reset. No exception and no
    NaN reaches the caller.

    ## Arguments

    | Parameter | Type | Default | Description |
    |-----------|------|---------|-------------|
    | params | Params, dict or None | None | physical parameters (``f3r_env.Params``; None = the seed's values) |
    | sim_dt | float | 0.005 | MuJoCo timestep [s] (RK4) |
    | ctrl_dt | float | 0.02 | control period [s], a multiple of ``sim_dt`` |
    | pointing_weight | float | 1.0 | weight of the pointing cost 2 (1 - cos(angle)) |
    | ctrl_cost_weight | float | 0.01 | weight of sum(action^2) |
    | precision_weight | float | 0.0 | weight of the precision term |
    | precision_scale_deg | float | 1.0 | angular scale of the precision term [deg] |
    | target_motion | str | 'static' | 'static', 'linear' or 'circular' |
    | target_angular_speed | float | 0.1 | apparent angular speed of a moving target [rad/s] |
    | target_circle_angle | float | 0.1 | circle radius over target distance [rad] |
    | target_distance_range | tuple | (2.0, 1000.0) | initial target distance range [m] (log-uniform) |
    | max_initial_pointing_error_deg | float | 180.0 | half-angle of the initial target-direction cap [deg] |
    | joint_angle_range | float | 3.141592653589793 | initial joint angles ~ U(-range, range) [rad] |
    | joint_rate_std | float | 0.0 | std of the initial joint rates [rad/s] |
    | base_angular_velocity_std | float | 0.05 | std of the initial base angular velocity per axis [rad/s] |
    | marker_distance | float | 1.5 | distance from the camera at which the target marker is drawn [m] |
    | render_mode | str or None | None | 'human', 'rgb_array' or 'depth_array' |
    | width | int | 480 | image width [px] |
    | height | int | 480 | image height [px] |
    | camera_name | str | 'eye' | 'eye' (the seed's camera) or 'external' |

    ## Version History

    - v0: first version.
    """

    metadata = {"render_modes": ["human", "rgb_array", "depth_array"], "render_fps": 50}

    def __init__(
        self,
        params: Params | Mapping[str, Any] | None = None,
        sim_dt: float = 0.005,
        ctrl_dt: float = 0.02,
        pointing_weight: float = 1.0,
        ctrl_cost_weight: float = 0.01,
        precision_weight: float = 0.0,
        precision_scale_deg: float = 1.0,
        target_motion: str = "static",
        target_angular_speed: float = 0.1,
        target_circle_angle: float = 0.1,
        target_distance_range: tuple[float, float] = (2.0, 1000.0),
        max_initial_pointing_error_deg: float = 180.0,
        joint_angle_range: float = math.pi,
        joint_rate_std: float = 0.0,
        base_angular_velocity_std: float = 0.05,
        marker_distance: float = 1.5,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera_name: str = EYE_CAMERA,
    ):
        utils.EzPickle.__init__(
            self, params, sim_dt, ctrl_dt, pointing_weight, ctrl_cost_weight, precision_weight,
            precision_scale_deg, target_motion,
            target_angular_speed, target_circle_angle, target_distance_range,
            max_initial_pointing_error_deg, joint_angle_range, joint_rate_std,
            base_angular_velocity_std, marker_distance, render_mode, width, height, camera_name,
        )
        if params is None:
            params = Params()
        elif isinstance(params, Mapping):
            params = Params.from_dict(params)
        elif not isinstance(params, Params):
            raise ValueError(f"params must be an f3r_env.Params, a dict or None, got {type(params).__name__}")
        self.params = params
        self.sim_dt = _scalar("sim_dt", sim_dt, low=0.0, low_inclusive=False, high=1.0)
        self.ctrl_dt = _scalar("ctrl_dt", ctrl_dt, low=self.sim_dt, high=10.0)
        frame_skip = round(self.ctrl_dt / self.sim_dt)
        if abs(frame_skip * self.sim_dt - self.ctrl_dt) > 1e-9 * self.ctrl_dt:
            raise ValueError(f"ctrl_dt must be a whole multiple of sim_dt = {self.sim_dt}, got {self.ctrl_dt}")
        self.pointing_weight = _scalar("pointing_weight", pointing_weight, low=0.0)
        self.ctrl_cost_weight = _scalar("ctrl_cost_weight", ctrl_cost_weight, low=0.0)
        self.precision_weight = _scalar("precision_weight", precision_weight, low=0.0)
        self.precision_scale_deg = _scalar("precision_scale_deg", precision_scale_deg, low=0.0,
                                           low_inclusive=False, high=180.0)
        self._precision_scale = math.radians(self.precision_scale_deg)
        if target_motion not in TARGET_MOTIONS:
            raise ValueError(f"target_motion must be one of {TARGET_MOTIONS}, got {target_motion!r}")
        self.target_motion = target_motion
        self.target_angular_speed = _scalar("target_angular_speed", target_angular_speed, low=0.0, high=100.0)
        self.target_circle_angle = _scalar("target_circle_angle", target_circle_angle, low=0.0,
                                           low_inclusive=False, high=1.0)
        self.target_distance_range = _vector("target_distance_range", target_distance_range, 2, low=0.0,
                                             low_inclusive=False)
        if self.target_distance_range[0] > self.target_distance_range[1]:
            raise ValueError(f"target_distance_range must be (low, high) with low <= high, got {target_distance_range}")
        self.max_initial_pointing_error_deg = _scalar("max_initial_pointing_error_deg",
                                                      max_initial_pointing_error_deg, low=0.0, high=180.0)
        self.joint_angle_range = _scalar("joint_angle_range", joint_angle_range, low=0.0, high=math.pi)
        self.joint_rate_std = _scalar("joint_rate_std", joint_rate_std, low=0.0, high=100.0)
        self.base_angular_velocity_std = _scalar("base_angular_velocity_std", base_angular_velocity_std,
                                                 low=0.0, high=100.0)
        self.marker_distance = _scalar("marker_distance", marker_distance, low=0.0, low_inclusive=False)
        if camera_name not in (EYE_CAMERA, EXTERNAL_CAMERA):
            raise ValueError(f"camera_name must be {EYE_CAMERA!r} or {EXTERNAL_CAMERA!r}, got {camera_name!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.metadata = {**type(self).metadata, "render_fps": round(1.0 / self.ctrl_dt)}

        observation_space = spaces.Box(low=_OBS_LOW, high=_OBS_HIGH, dtype=np.float32)
        MujocoEnv.__init__(
            self, str(XML_PATH), frame_skip, observation_space=observation_space, render_mode=render_mode,
            width=int(width), height=int(height), camera_name=camera_name,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

        # Ids and constants cached once; nothing on the step path looks a name up.
        model = self.model
        self.camera_site_id = model.site(CAMERA_SITE).id
        self._marker = model.body(TARGET_MARKER).mocapid[0]
        self._qpos_joints = np.array([model.joint(j).qposadr[0] for j in JOINTS])
        self._worst_reward = -4.0 * self.pointing_weight - 3.0 * self.ctrl_cost_weight - self.precision_weight
        self._velocity = np.zeros(6)  # mj_objectVelocity output: (angular, linear) in {4}
        self._target = np.zeros(3)
        self._target_start = np.zeros(3)
        self._target_velocity = np.zeros(3)
        self._circle_axes = np.zeros((2, 3))
        self._circle_radius = 0.0
        self._circle_rate = 0.0
        self._motion = "static"
        self._diverged: str | None = None
        self._last_obs = np.zeros(18, dtype=np.float32)

    # -- simulation ---------------------------------------------------------------------------

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        model = build_model(self.params, sim_dt=self.sim_dt)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    def _forward_kinematics(self) -> None:
        """Positions and velocities of every frame for the current state (after mj_step the
        kinematic quantities in MjData belong to the last substep's start, not the new state)."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_comVel(self.model, self.data)

    def _target_at(self, time: float) -> None:
        if self._motion == "linear":
            np.multiply(self._target_velocity, time, out=self._target)
            self._target += self._target_start
        elif self._motion == "circular":
            phase = self._circle_rate * time
            self._target[:] = self._target_start + self._circle_radius * (
                (math.cos(phase) - 1.0) * self._circle_axes[0] + math.sin(phase) * self._circle_axes[1])

    def target_velocity(self) -> np.ndarray:
        """The target's velocity in the earth frame [m/s] at the current time."""
        if self._motion == "linear":
            return self._target_velocity.copy()
        if self._motion == "circular":
            phase = self._circle_rate * self.data.time
            return self._circle_radius * self._circle_rate * (
                -math.sin(phase) * self._circle_axes[0] + math.cos(phase) * self._circle_axes[1])
        return np.zeros(3)

    @property
    def target_position(self) -> np.ndarray:
        """The target's position in the earth frame [m] (a copy)."""
        return self._target.copy()

    def target_in_camera(self) -> np.ndarray:
        """The seed's e: the target in the camera frame {4} [m], for the current state."""
        data = self.data
        return geometry.target_in_camera(data.site_xpos[self.camera_site_id], data.site_xmat[self.camera_site_id], self._target)

    def _measure(self) -> tuple[np.ndarray, np.ndarray]:
        """e and its time derivative in the camera frame, both [m] and [m/s]."""
        data = self.data
        rotation = data.site_xmat[self.camera_site_id].reshape(3, 3)
        e = geometry.target_in_camera(data.site_xpos[self.camera_site_id], rotation, self._target)
        mujoco.mj_objectVelocity(self.model, data, mujoco.mjtObj.mjOBJ_SITE, self.camera_site_id, self._velocity, 1)
        e_dot = rotation.T @ self.target_velocity() - self._velocity[3:] - np.cross(self._velocity[:3], e)
        return e, e_dot

    def _get_obs_from(self, e: np.ndarray, e_dot: np.ndarray) -> np.ndarray:
        data = self.data
        theta = data.qpos[self._qpos_joints]
        return np.concatenate([
            geometry.line_of_sight(e), geometry.line_of_sight_rate(e, e_dot),
            np.sin(theta), np.cos(theta), data.qvel[6:9], data.qvel[3:6],
        ]).astype(np.float32)

    def _get_obs(self) -> np.ndarray:
        return self._get_obs_from(*self._measure())

    def _get_rew(self, e: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        reward_pointing = -self.pointing_weight * geometry.pointing_cost(geometry.line_of_sight(e))
        reward_ctrl = -self.ctrl_cost_weight * float(action @ action)
        reward_precision = 0.0
        if self.precision_weight:
            ratio = geometry.pointing_angle(e) / self._precision_scale
            reward_precision = self.precision_weight * (math.exp(-ratio * ratio) - 1.0)
        reward = reward_pointing + reward_ctrl + reward_precision
        return reward, {"reward_pointing": reward_pointing, "reward_ctrl": reward_ctrl,
                        "reward_precision": reward_precision}

    def _info(self, e: np.ndarray) -> dict[str, Any]:
        error1, error2 = geometry.pointing_errors(e)
        return {
            "error1": error1,
            "error2": error2,
            "pointing_angle": geometry.pointing_angle(e),
            "target_in_camera": e,
            "target_position": self._target.copy(),
            "base_angular_velocity": self.data.qvel[3:6].copy(),
            "time": self.data.time,
            "diverged": self._diverged is not None,
        }

    def _check_action(self, action: Any) -> np.ndarray:
        try:
            action = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be 3 real numbers in [-1, 1], got {action!r}") from None
        if action.shape != (3,):
            raise ValueError(f"action must have shape (3,), got shape {action.shape}")
        if not math.isfinite(action[0] + action[1] + action[2]) or abs(action).max() > 1.0:
            if np.isnan(action).any():
                raise ValueError(f"action contains NaN: {action}")
            action = np.clip(action, -1.0, 1.0)
        return action

    def _divergence(self) -> str | None:
        data = self.data
        if data.warning.number.any():
            names = [name for name, value in mujoco.mjtWarning.__members__.items()
                     if int(value) < len(data.warning) and data.warning[int(value)].number]
            return "MuJoCo warning: " + ", ".join(names)
        scale = abs(data.qvel).max() + abs(data.qpos).max()
        if not math.isfinite(scale) or scale > _DIVERGENCE_LIMIT:
            return f"state beyond {_DIVERGENCE_LIMIT:g} or not finite"
        return None

    def step(self, action):
        if self._diverged is not None:
            return self._diverged_result()
        action = self._check_action(action)
        self.data.ctrl[:] = action
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        self._diverged = self._divergence()
        if self._diverged is not None:
            return self._diverged_result()
        self._forward_kinematics()
        self._target_at(self.data.time)
        e, e_dot = self._measure()
        observation = self._get_obs_from(e, e_dot)
        self._last_obs = observation
        reward, reward_info = self._get_rew(e, action)
        info = self._info(e)
        info.update(reward_info)
        if self.render_mode == "human":
            self.render()
        return observation.copy(), reward, False, False, info

    def _diverged_result(self):
        info = {"diverged": True, "divergence": self._diverged,
                "reward_pointing": -4.0 * self.pointing_weight, "reward_ctrl": -3.0 * self.ctrl_cost_weight,
                "reward_precision": -self.precision_weight}
        return self._last_obs.copy(), self._worst_reward, True, False, info

    # -- reset --------------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super(MujocoEnv, self).reset(seed=seed)  # seeds self.np_random (gymnasium.Env.reset)
        mujoco.mj_resetData(self.model, self.data)
        self._diverged = None
        observation = self._reset_state(options)
        e = self.target_in_camera()
        info = self._info(e)
        if self.render_mode == "human":
            self.render()
        return observation, info

    def reset_model(self) -> np.ndarray:
        return self._reset_state(None)

    def _reset_state(self, options: Mapping[str, Any] | None) -> np.ndarray:
        options = dict(options or {})
        unknown = set(options) - set(RESET_OPTIONS)
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid options: {list(RESET_OPTIONS)}")
        rng = self.np_random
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
            target = np.array(_vector("target", options["target"], 3))
        if target is None:
            target = self._sample_target(rng)
        self._target[:] = target
        self._target_start[:] = target
        self._setup_motion(rng, options.get("target_velocity"))
        self._place_marker()
        observation = self._get_obs()
        self._last_obs = observation
        return observation.copy()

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
        data = self.data
        rotation = data.site_xmat[self.camera_site_id].reshape(3, 3)
        return data.site_xpos[self.camera_site_id] + distance * (rotation @ direction)

    def _setup_motion(self, rng: np.random.Generator, velocity: Any) -> None:
        self._motion = self.target_motion
        if velocity is not None:
            self._motion = "linear"
            self._target_velocity[:] = _vector("target_velocity", velocity, 3)
            return
        if self._motion == "static":
            return
        sight = self._target_start - self.data.site_xpos[self.camera_site_id]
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
            self._target_velocity[:] = self.target_angular_speed * distance * axes[0]
        else:
            self._circle_axes[:] = axes
            self._circle_radius = distance * self.target_circle_angle
            self._circle_rate = self.target_angular_speed / self.target_circle_angle

    # -- rendering ----------------------------------------------------------------------------

    def _place_marker(self) -> None:
        """Put the visual marker on the true line of sight, ``marker_distance`` from the camera."""
        data = self.data
        sight = self._target - data.site_xpos[self.camera_site_id]
        norm = float(np.linalg.norm(sight))
        if norm == 0.0:
            sight, norm = data.site_xmat[self.camera_site_id].reshape(3, 3)[:, 2].copy(), 1.0
        data.mocap_pos[self._marker] = data.site_xpos[self.camera_site_id] + self.marker_distance * sight / norm

    def render(self):
        self._place_marker()
        mujoco.mj_kinematics(self.model, self.data)  # moves the marker body to its mocap pose
        image = self.mujoco_renderer.render(self.render_mode)
        if image is None:
            return None
        image = np.array(image)
        if self.render_mode == "rgb_array" and self.camera_name == EYE_CAMERA:
            _mark_image_centre(image)
        return image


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

"""``Floating3RCameraRate-v0`` (f3r_env.interfaces.CameraRateServo): the model-based camera-rate
interface as a registered env. It reaches a commanded camera rate within its stated time, keeps the
actuators' torque limits, gives bit for bit the torques of the agent-side layer and of the PPO
agent's camera_rate interface, refuses bad keywords and sensed observations, passes Gymnasium's
checker, pickles and reseeds like the other variants."""

from __future__ import annotations

import pickle
import re
import warnings

import gymnasium
import mujoco
import numpy as np
import pytest
from _torque_limits import drive_at_extremes  # tests/_torque_limits.py: pytest puts tests/ on sys.path

import f3r_env
from f3r_env.camera_rate import sensed_as_ideal
from f3r_env.interfaces import (
    CAMERA_ARM_CAMERA_RATE_ID,
    CAMERA_RATE_ID,
    MAX_CAMERA_RATE,
    VARIANTS,
    CameraRateServo,
    make_camera_rate_env,
    register_variants,
)

register_variants()


def _servo(env) -> CameraRateServo:
    while not isinstance(env, CameraRateServo):
        env = env.env
    return env


def _camera_rate(env) -> np.ndarray:
    """The simulated camera's angular velocity about x4, y4 [rad/s] (MuJoCo's, in the site frame {4})."""
    base = env.unwrapped
    velocity = np.zeros(6)
    mujoco.mj_objectVelocity(base.model, base.data, mujoco.mjtObj.mjOBJ_SITE, base.camera_site_id, velocity, 1)
    return velocity[:2]


def test_registered_with_the_base_envs_time_limit_spaces_and_keywords():
    register_variants()  # idempotent
    spec = gymnasium.spec(CAMERA_RATE_ID)
    assert spec.entry_point == VARIANTS[CAMERA_RATE_ID] == "f3r_env.interfaces:make_camera_rate_env"
    assert spec.max_episode_steps == f3r_env.MAX_EPISODE_STEPS
    env = gymnasium.make(CAMERA_RATE_ID, precision_weight=0.5, target_motion="linear")
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert env.observation_space == gymnasium.make(f3r_env.ENV_ID).observation_space
    assert env.unwrapped.precision_weight == 0.5 and env.unwrapped.target_motion == "linear"
    servo = _servo(env)
    assert servo.max_camera_rate == MAX_CAMERA_RATE == 1.0 and servo.sight_feedforward
    assert servo.layer.sight_feedforward
    obs, _ = env.reset(seed=3)
    _, _, _, _, info = env.step(np.array([0.5, -2.0], np.float32))
    np.testing.assert_array_equal(info["camera_rate_command"], [0.5, -1.0])  # clipped, times the rate
    slow = gymnasium.make(CAMERA_RATE_ID, max_camera_rate=0.25)
    slow.reset(seed=3)
    np.testing.assert_array_equal(slow.step(np.array([0.5, -2.0], np.float32))[4]["camera_rate_command"],
                                  [0.125, -0.25])


def test_the_defaults_are_the_shipped_v0_ppo_policys_interface():
    pytest.importorskip("stable_baselines3")
    from agents.zoo import ppo_v0_agent

    servo = ppo_v0_agent().camera_rate_servo
    assert MAX_CAMERA_RATE == servo.max_camera_rate and servo.sight_feedforward


def _step_response(seed: int):
    """From a default reset, a step command of the stated size held 1 s, ``sight_feedforward`` off:
    the largest error of the simulated camera's rate about x4, y4 [rad/s] after each step, the
    times [s], the tolerance (10 % of the largest commanded component) and the lowest |sin theta2|."""
    env = gymnasium.make(CAMERA_RATE_ID, sight_feedforward=False)
    env.reset(seed=seed)
    bound = CameraRateServo.SETTLING_COMMAND
    rng = np.random.default_rng(seed)
    command = rng.uniform(-bound, bound, 2)
    command[rng.integers(2)] = rng.choice([-bound, bound])  # one component at the stated bound
    target = command * MAX_CAMERA_RATE
    data = env.unwrapped.data
    errors, times, lowest = [], [], 1.0
    for _ in range(50):
        _, _, terminated, _, info = env.step(command.astype(np.float32))
        assert not terminated
        errors.append(np.max(np.abs(_camera_rate(env) - target)))
        times.append(info["time"])
        lowest = min(lowest, abs(np.sin(data.qpos[8])))
    np.testing.assert_allclose(info["camera_rate_command"], target)
    return np.array(errors), np.array(times), CameraRateServo.SETTLING_TOLERANCE * np.max(np.abs(target)), lowest


def test_a_commanded_camera_rate_is_reached_within_the_stated_time():
    """On 20 seeds: every response that stays away from the singular arm (the stated condition) is
    within tolerance from SETTLING_TIME_S on, and at least 12 of the 20 are checked."""
    checked = 0
    for seed in range(10_000, 10_020):
        errors, times, tolerance, lowest = _step_response(seed)
        assert errors[0] > tolerance, seed  # a response, not a start already at the command
        if lowest < CameraRateServo.SINGULAR_SIN:
            continue  # outside the stated condition
        after = times >= CameraRateServo.SETTLING_TIME_S - 1e-9
        assert np.all(errors[after] <= tolerance), (seed, errors[after].max())
        checked += 1
    assert checked >= 12


def test_the_stated_time_is_missed_with_a_tenth_of_the_layers_joint_rate_gain():
    """A tenth of the layer's joint-rate gain misses the settling time: the stated time is the layer's."""
    env = gymnasium.make(CAMERA_RATE_ID, sight_feedforward=False)
    servo = _servo(env)
    servo.layer._controller.k_v /= 10
    env.reset(seed=10_001)
    command = np.array([CameraRateServo.SETTLING_COMMAND, 0.0], np.float32)
    for _ in range(round(CameraRateServo.SETTLING_TIME_S / env.unwrapped.ctrl_dt)):
        env.step(command)
    assert abs(_camera_rate(env)[0] - command[0]) > CameraRateServo.SETTLING_TOLERANCE * command[0]


@pytest.mark.parametrize("limits", [None, (0.5, 0.3, 0.05)])
def test_torque_limits_hold_under_extreme_commands(limits):
    params = None if limits is None else f3r_env.Params(torque_limits=limits)
    env = gymnasium.make(CAMERA_RATE_ID, params=params, max_camera_rate=20.0)
    saturated = drive_at_extremes(env, 2)
    assert saturated.any()  # the checks saw the clip act


def _actions(seed: int, steps: int) -> np.ndarray:
    """Commands, some out of range (the clip is part of the interface)."""
    return np.random.default_rng(seed).uniform(-1.3, 1.3, (steps, 2)).astype(np.float32)


LIGHT_ARM = f3r_env.Params(base_mass=12.0, link_masses=(0.8, 0.8, 0.8))


@pytest.mark.parametrize(("kwargs", "nominal"), [
    ({}, None),
    ({"target_motion": "circular", "joint_rate_std": 0.5}, None),
    ({"params": LIGHT_ARM}, None),  # a mismatched robot, driven through the nominal model
    ({"params": LIGHT_ARM}, LIGHT_ARM),  # a layer built on the robot it drives
])
def test_bit_identical_to_the_agent_side_layer_driving_the_torque_env(kwargs, nominal):
    """The variant is Floating3R-v0 driven by agents.pointing.CameraRateLayer (the re-export) on the
    observation, with the last joint-rate command carried: same torques, observations, rewards."""
    from agents.pointing import CameraRateLayer

    variant = gymnasium.make(CAMERA_RATE_ID, nominal_params=nominal, **kwargs)
    torque_env = gymnasium.make(f3r_env.ENV_ID, **kwargs)
    layer = CameraRateLayer(nominal)
    assert _servo(variant).nominal_params == (nominal or f3r_env.Params())
    for episode in range(2):  # the second episode starts without the first one's memory
        obs_v, _ = variant.reset(seed=10_060 + episode)
        obs_t, _ = torque_env.reset(seed=10_060 + episode)
        last = None
        for action in _actions(episode, 120):
            torque, last = layer.action(obs_t, np.clip(action.astype(float), -1, 1) * MAX_CAMERA_RATE, last)
            obs_v, r_v, term_v, trunc_v, _ = variant.step(action)
            obs_t, r_t, term_t, trunc_t, _ = torque_env.step(torque)
            np.testing.assert_array_equal(variant.unwrapped.data.ctrl, torque_env.unwrapped.data.ctrl)
            np.testing.assert_array_equal(obs_v, obs_t)
            assert (r_v, term_v, trunc_v) == (r_t, term_t, trunc_t)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"max_camera_rate": 0.0}, r"max_camera_rate must be in \(0.0, 100.0\]"),
    ({"max_camera_rate": 101.0}, r"max_camera_rate must be in \(0.0, 100.0\]"),
    ({"max_camera_rate": float("nan")}, "max_camera_rate must be finite"),
    ({"max_camera_rate": "1.0"}, "max_camera_rate must be a real number"),
    ({"max_camera_rate": True}, "max_camera_rate must be a real number"),
    ({"sight_feedforward": "yes"}, "sight_feedforward must be True, False or None"),
    ({"sight_feedforward": 1}, "sight_feedforward must be True, False or None"),
    ({"nominal_params": 5}, "nominal_params must be an f3r_env.Params, a dict or None"),
    ({"nominal_params": {"base_mass": -1.0}}, "base_mass must be in"),
    ({"precision_weight": -1.0}, "precision_weight"),  # the base env's own check
])
def test_bad_keywords_are_refused_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gymnasium.make(CAMERA_RATE_ID, **kwargs)


def test_the_nominal_model_is_the_layers_not_the_envs():
    """A layer on another robot gives other torques: the test above compares models that matter."""
    default, light = make_camera_rate_env(params=LIGHT_ARM), make_camera_rate_env(params=LIGHT_ARM,
                                                                                  nominal_params=LIGHT_ARM.to_dict())
    default.reset(seed=4)
    light.reset(seed=4)
    assert light.nominal_params == LIGHT_ARM
    assert not np.array_equal(default.action([0.5, -0.5]), light.action([0.5, -0.5]))


def test_an_observation_the_layer_cannot_read_is_refused_in_one_line():
    """Only a layout the layer cannot place is refused: an observation wrapper inside the servo."""
    for inner, kind, size in ((gymnasium.make(f3r_env.CAMERA_ENV_ID), "sensed", 17),
                              (gymnasium.make(f3r_env.ENV_ID), "ideal", 18)):
        wrapped = gymnasium.wrappers.FrameStackObservation(inner, 2)
        with pytest.raises(ValueError, match=re.escape(f"reads the env's own {kind} observation ({size} values, or "
                                                       f"{size + 2} with the fine-sight entries), got observation "
                                                       f"shape (2, {size})")) as raised:
            CameraRateServo(wrapped)
        assert "\n" not in str(raised.value)


# -- the camera-rate interface on the realistic camera arm (sensed observation) ------------------------

def test_the_realistic_camera_arm_on_camera_rates_is_registered_as_the_v1_camera_arm():
    spec = gymnasium.spec(CAMERA_ARM_CAMERA_RATE_ID)
    assert CAMERA_ARM_CAMERA_RATE_ID == "Floating3RCameraCameraRate-v1"
    assert spec.entry_point == "f3r_env.interfaces:make_camera_rate_env"
    assert spec.max_episode_steps == f3r_env.MAX_EPISODE_STEPS
    camera_arm = gymnasium.spec("Floating3RCamera-v1")
    assert spec.kwargs == camera_arm.kwargs  # the v1 defaults, sensing="camera", actuation="realistic"
    env = gymnasium.make(CAMERA_ARM_CAMERA_RATE_ID)
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
    assert env.observation_space == gymnasium.make("Floating3RCamera-v1").observation_space  # the sensed 19
    servo = _servo(env)
    assert servo.sensed and not servo.sight_feedforward and not servo.layer.sight_feedforward  # off by default
    assert _servo(gymnasium.make(CAMERA_ARM_CAMERA_RATE_ID, sight_feedforward=True)).layer.sight_feedforward


def test_on_the_sensed_arm_the_layer_reads_only_the_sensed_observation():
    """The servo's torques on the sensed arm are the proportional agent's (agents.proportional, which
    reads only the encoders, gyro and image point), bit for bit along an episode; the layer's input
    is the encoders' and gyro's values, and changing the simulator's true state under the servo does
    not change its torque."""
    from agents.proportional import ProportionalPointing

    kwargs = dict(sensing="camera", actuation="realistic", max_initial_pointing_error_deg=25.0)
    agent, agent_env = ProportionalPointing(), gymnasium.make(f3r_env.CAMERA_ENV_ID, max_initial_pointing_error_deg=25.0)
    variant = gymnasium.make(CAMERA_RATE_ID, **kwargs)
    obs_a, _ = agent_env.reset(seed=901_000)
    obs_v, _ = variant.reset(seed=901_000)
    state, k = None, agent.gain(17)
    for _ in range(120):
        torque, state = agent.predict(obs_a, state)
        obs_a, r_a, *_ = agent_env.step(torque)
        sight = sensed_as_ideal(obs_v)[:2]  # the agent's law: on the line of sight through the image point
        obs_v, r_v, *_ = variant.step(np.clip(k * np.array([-sight[1], sight[0]]), -1, 1))  # float64, as the agent
        np.testing.assert_array_equal(obs_a, obs_v)
        assert r_a == r_v
    servo = _servo(variant)
    layer_input = servo._layer_observation()
    np.testing.assert_array_equal(layer_input[6:18], obs_v[5:17])  # encoders' sin, cos, rates; gyro
    np.testing.assert_array_equal(layer_input[:6], [0, 0, 1, 0, 0, 0])  # no sight entry without the feed-forward
    memory = servo._last_joint_rate_command
    torque = servo.action(np.array([0.3, -0.2]))
    servo._last_joint_rate_command = memory
    data = variant.unwrapped.data
    data.qpos[7:10] += 0.3  # the true joint angles and rates move, the observation does not
    data.qvel[:] += 0.2
    again = servo.action(np.array([0.3, -0.2]))
    np.testing.assert_array_equal(torque, again)


@pytest.mark.parametrize("seed", [901_010, 901_011, 901_012])
def test_the_proportional_law_on_the_image_point_points_the_realistic_camera_arm(seed):
    """Realistic defaults (camera at 30 fps, one frame late, noisy encoders and gyro, a step of
    command delay, saturation and friction), a target in view at the start: the law
    u = clip(k (-image_y, image_x)) through the registered id ends the episode pointing (the
    project's success: below 0.5 degrees over the final second), with the agent's tuned gain."""
    from agents.proportional import TUNED_GAINS
    from f3r_eval.metrics import success

    env = gymnasium.make(CAMERA_ARM_CAMERA_RATE_ID, max_initial_pointing_error_deg=25.0)
    obs, info = env.reset(seed=seed)
    times, angles = [], []
    k = TUNED_GAINS["camera"]
    for _ in range(f3r_env.MAX_EPISODE_STEPS):
        command = np.clip(k * np.array([-obs[2], obs[1]]), -1, 1) if obs[0] == 1.0 else np.zeros(2)
        obs, _, terminated, truncated, info = env.step(command.astype(np.float32))
        times.append(info["time"])
        angles.append(np.degrees(info["pointing_angle"]))
        assert not terminated
    assert truncated
    assert angles[0] > 1.0  # the law had to point
    assert success(np.array(times), angle_deg=np.array(angles)), angles[-50:]


def test_bad_actions_and_a_step_before_reset_are_refused():
    env = make_camera_rate_env()
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(2, np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([0.0, np.nan], np.float32))
    with pytest.raises(ValueError, match=r"shape \(2,\)"):
        env.step(np.zeros(3, np.float32))


def test_gymnasium_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    allowed = [r".*Box observation space (minimum|maximum) value is -?infinity.*",
               r".*is different from the unwrapped version.*"]  # a wrapper variant, by design
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(make_camera_rate_env(), skip_render_check=True)
    unexpected = [str(w.message) for w in caught if not any(re.match(p, str(w.message), re.S) for p in allowed)]
    assert unexpected == []


def _trajectory(env, seed: int, steps: int = 40):
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for action in _actions(seed, steps):
        obs, reward, terminated, truncated, info = env.step(action)
        out.append((obs, reward, terminated, truncated, info["camera_rate_command"]))
    return out


def _assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            np.testing.assert_array_equal(u, v)


def test_reset_clears_the_feedforward_memory_and_seeds_repeat():
    used = gymnasium.make(CAMERA_RATE_ID)
    _trajectory(used, seed=5)  # leaves a last joint-rate command behind
    assert _servo(used)._last_joint_rate_command is not None
    _assert_same(_trajectory(used, seed=7), _trajectory(gymnasium.make(CAMERA_RATE_ID), seed=7))


def test_a_kept_memory_would_change_the_first_step():
    """What the reset test guards: the first torque of an episode with the last one's memory differs."""
    env = make_camera_rate_env()
    env.reset(seed=7)
    fresh = env.action(np.array([0.5, 0.5]))
    env.reset(seed=7)
    env._last_joint_rate_command = fresh_command = env.layer.action(env._observation, [0.0, 0.0])[1]
    assert not np.array_equal(env.action(np.array([0.5, 0.5])), fresh), fresh_command


@pytest.mark.parametrize("wrapped", [False, True])
def test_pickles_and_the_copy_runs_identically_from_the_same_seed(wrapped):
    kwargs = dict(params=f3r_env.Params(base_mass=12.0), target_motion="circular", max_camera_rate=0.5)
    env = gymnasium.make(CAMERA_RATE_ID, **kwargs) if wrapped else make_camera_rate_env(**kwargs)
    _trajectory(env, seed=1, steps=7)
    clone = pickle.loads(pickle.dumps(env))
    assert _servo(clone).max_camera_rate == 0.5 and clone.unwrapped.params.base_mass == 12.0
    _assert_same(_trajectory(env, seed=11), _trajectory(clone, seed=11))

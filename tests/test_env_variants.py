"""The env's sensing and actuation keywords (issue 14) and Floating3RCamera-v0: off, the env is
Floating3R-v0 bit for bit (against observations and rewards recorded before the keywords
existed, tests/env_v0_reference.npz); on, the agent sees only the sensor models and the physics
gets only what the actuators deliver, reproducibly from the seed, in vector envs too."""

import copy
import math
import pickle
import re
from pathlib import Path

import gymnasium
import numpy as np
import pytest

import f3r_env
from f3r_env.actuation import ActuationConfig
from f3r_env.env import SENSED_OBSERVATION_NAMES, Floating3REnv
from f3r_env.sensing import CameraConfig, SensingConfig

REFERENCE = Path(__file__).with_name("env_v0_reference.npz")
CASES = [(11, {}), (12, {}), (13, {}), (14, {"target_motion": "circular", "precision_weight": 1.0}),
         (15, {"target_motion": "linear", "ctrl_cost_weight": 0.1})]
STEPS = 120
LIMITS = np.array(f3r_env.Params().torque_limits)


def actions_for(seed, steps=STEPS):
    """The recorded rollouts' actions: uniform in [-1.5, 1.5], so some are clipped."""
    return np.random.default_rng(1000 + seed).uniform(-1.5, 1.5, (steps, 3)).astype(np.float32)


def rollout(seed, steps=STEPS, env_id="Floating3R-v0", **kwargs):
    env = gymnasium.make(env_id, **kwargs)
    obs, info = env.reset(seed=seed)
    observations, rewards, infos = [obs], [], [info]
    for action in actions_for(seed, steps):
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        infos.append(info)
    return np.array(observations), np.array(rewards), infos


def errors(infos):
    return np.array([(info["error1"], info["error2"]) for info in infos])


# -- off: Floating3R-v0 exactly --------------------------------------------------------------------

@pytest.mark.parametrize("seed, kwargs", CASES)
@pytest.mark.parametrize("off", [{}, {"sensing": None, "actuation": None}, {"actuation": ActuationConfig.ideal()},
                                 {"mismatch_range": 0.0}])
def test_with_every_option_off_observations_and_rewards_are_bit_identical(seed, kwargs, off):
    reference = np.load(REFERENCE)
    observations, rewards, infos = rollout(seed, **kwargs, **off)
    assert np.array_equal(observations, reference[f"obs_{seed}"])
    assert np.array_equal(rewards, reference[f"reward_{seed}"])
    assert np.array_equal(errors(infos), reference[f"errors_{seed}"])


def test_the_default_env_matches_the_reference_quickly():
    reference = np.load(REFERENCE)
    observations, rewards, _ = rollout(11, steps=30)
    assert np.array_equal(observations, reference["obs_11"][:31]) and np.array_equal(rewards, reference["reward_11"][:30])


def test_off_the_spaces_and_info_are_floating3r_v0s():
    env = gymnasium.make("Floating3R-v0")
    assert env.observation_space.shape == (18,)
    _, info = env.reset(seed=0)
    assert "sensing" not in info and "actuation" not in info
    *_, info = env.step(np.zeros(3, dtype=np.float32))
    assert "target_in_view" not in info


# -- sensing: the observation through the sensor models -------------------------------------------

def test_sensing_changes_only_the_observation_not_the_physics_or_the_reward():
    # Same seed, same actions: the true errors and rewards are those recorded without sensing.
    reference = np.load(REFERENCE)
    observations, rewards, infos = rollout(12, sensing="camera")
    assert observations.shape == (STEPS + 1, 17) and observations.dtype == np.float32
    assert np.array_equal(rewards, reference["reward_12"])
    assert np.array_equal(errors(infos), reference["errors_12"])


def test_the_sensed_observation_space_and_its_docstring_table():
    env = gymnasium.make("Floating3R-v0", sensing="camera")
    space = env.observation_space
    assert space.shape == (17,) == (len(SENSED_OBSERVATION_NAMES),)
    focal = 240.0 / math.tan(math.radians(30.0))
    assert space.high[1] == pytest.approx(320 / focal, rel=1e-6) and space.high[2] == pytest.approx(240 / focal, rel=1e-6)
    section = Floating3REnv.__doc__.split("## Observation with Sensing", 1)[1].split("\n    ## ", 1)[0]
    rows = [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in section.splitlines() if line.strip().startswith("|")][2:]
    assert [int(r[0]) for r in rows] == list(range(17))
    assert [float(r[2]) for r in rows] == pytest.approx(space.low.tolist(), abs=1e-4)
    assert [float(r[3]) for r in rows] == pytest.approx(space.high.tolist(), abs=1e-4)
    obs, _ = env.reset(seed=0)
    assert space.contains(obs)
    for _ in range(50):
        obs, *_ = env.step(env.action_space.sample())
        assert space.contains(obs)


def test_check_env_passes_with_sensing_and_actuation():
    from gymnasium.utils.env_checker import check_env

    allowed = r".*Box observation space (minimum|maximum) value is -?infinity.*"
    import warnings
    env = gymnasium.make("Floating3RCamera-v0").unwrapped  # outside: gymnasium.make notes that v1 exists
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    assert [str(w.message) for w in caught if not re.match(allowed, str(w.message), re.S)] == []


def _env_with_target(direction, sensing):
    """An env reset with seed 0 and the target along ``direction`` in the camera frame (5 m away)."""
    env = gymnasium.make("Floating3R-v0", sensing=sensing)
    env.reset(seed=0)
    unwrapped = env.unwrapped
    direction = np.asarray(direction, dtype=float)
    camera, rotation = unwrapped.data.site_xpos[unwrapped.camera_site_id], unwrapped.data.site_xmat[unwrapped.camera_site_id]
    target = camera + 5.0 * rotation.reshape(3, 3) @ (direction / np.linalg.norm(direction))
    obs, info = env.reset(seed=0, options={"target": target})  # the same state, this target
    return env, obs, info


@pytest.mark.parametrize("factor, visible", [(1 - 1e-7, True), (1 + 1e-7, False)])
def test_the_field_of_view_edge_in_the_env(factor, visible):
    edge = math.tan(math.radians(30.0))  # the MJCF's fovy = 60 deg, vertical
    _, obs, info = _env_with_target((0.0, edge * factor, 1.0), SensingConfig.ideal())
    assert info["target_in_view"] is visible and obs[0] == float(visible)
    if visible:
        assert obs[2] == pytest.approx(info["error2"], rel=1e-6)
    else:
        assert np.all(obs[:5] == 0.0)
    assert info["error2"] == pytest.approx(edge * factor, rel=1e-9)  # info keeps the truth


def test_a_target_behind_the_camera_is_not_seen_but_info_knows_where_it_is():
    _, obs, info = _env_with_target((0.01, 0.0, -1.0), "camera")
    assert obs[0] == 0.0 and np.all(obs[1:5] == 0.0)
    assert not info["target_in_view"] and info["pointing_angle"] > 3.0  # the true quantities


def test_latency_in_the_env_the_image_point_is_the_true_error_n_frames_earlier():
    latency = 2
    sensing = SensingConfig.ideal(camera=CameraConfig.ideal(latency_frames=latency))
    env, obs, info = _env_with_target((0.05, -0.03, 1.0), sensing)
    truth, measured = [(info["error1"], info["error2"])], [obs[1:3]]
    for _ in range(15):
        obs, _, _, _, info = env.step(np.array([0.3, -0.2, 0.5], dtype=np.float32))
        truth.append((info["error1"], info["error2"]))
        measured.append(obs[1:3])
    truth, measured = np.array(truth, dtype=np.float32), np.array(measured)
    assert np.all(measured[:latency] == 0.0)
    assert np.array_equal(measured[latency:], truth[:-latency])
    assert not np.allclose(measured[latency:], truth[latency:])  # the target moves in the image: a real delay


def test_ideal_encoders_and_gyro_read_the_true_state_and_estimate_the_joint_rates():
    env, obs, info = _env_with_target((0.0, 0.0, 1.0), SensingConfig.ideal())
    ideal = gymnasium.make("Floating3R-v0")
    ideal_obs, _ = ideal.reset(seed=0, options={"target": env.unwrapped.target_position})
    assert np.array_equal(obs[5:11], ideal_obs[6:12]) and np.array_equal(obs[14:17], ideal_obs[15:18])
    angles = [env.unwrapped.data.qpos[7:10].copy()]
    for _ in range(5):
        action = np.array([0.5, -0.5, 0.2], dtype=np.float32)
        obs, *_ = env.step(action)
        ideal_obs, *_ = ideal.step(action)
        angles.append(env.unwrapped.data.qpos[7:10].copy())
        assert np.array_equal(obs[14:17], ideal_obs[15:18])  # the gyro: the true base angular velocity
        assert obs[11:14] == pytest.approx((angles[-1] - angles[-2]) / 0.02, rel=1e-5)  # not the true rate
    assert not np.allclose(obs[11:14], ideal_obs[12:15], rtol=1e-3)


def test_the_realistic_sensors_are_noisy():
    env = gymnasium.make("Floating3R-v0", sensing="camera")
    ideal = gymnasium.make("Floating3R-v0", sensing=SensingConfig.ideal())
    obs, _ = env.reset(seed=3)
    ideal_obs, _ = ideal.reset(seed=3)
    assert not np.array_equal(obs[14:17], ideal_obs[14:17])  # gyro bias and noise
    gyro_error = np.degrees(obs[14:17] - ideal_obs[14:17])
    assert np.all(np.abs(gyro_error) < 0.5)  # of the order of the configured 0.05 deg/s bias + 0.057 deg/s noise


# -- actuation in the env ------------------------------------------------------------------------------

def test_command_delay_and_saturation_reach_mujocos_applied_torque():
    config = ActuationConfig.ideal(delay_steps=2, torque_saturation=(0.5, 0.8, 1.0), torque_scale=(1.0, 1.2, 0.9))
    env = gymnasium.make("Floating3R-v0", actuation=config)
    env.reset(seed=0)
    data = env.unwrapped.data
    commands = actions_for(3, 8).clip(-1, 1)
    applied = []
    for action in commands:
        _, reward, _, _, info = env.step(action)
        applied.append(data.qfrc_actuator[6:9].copy())
        assert info["reward_ctrl"] == pytest.approx(-0.01 * float(np.sum(action.astype(float) ** 2)))  # the command's
    expected = np.clip(np.array(config.torque_scale) * commands[:-2], -np.array(config.torque_saturation),
                       config.torque_saturation) * LIMITS
    assert np.all(np.array(applied[:2]) == 0.0)
    assert np.allclose(applied[2:], expected, rtol=1e-6, atol=1e-7)


def test_friction_is_written_into_the_model_per_episode():
    params = f3r_env.Params(joint_damping=(0.001, 0.0, 0.0))
    env = gymnasium.make("Floating3R-v0", params=params, actuation="realistic-randomised")
    model = env.unwrapped.model
    seen = set()
    for seed in range(4):
        _, info = env.reset(seed=seed)
        episode = info["actuation"]
        assert not episode.randomise
        assert model.dof_frictionloss[6:9] == pytest.approx(episode.coulomb_friction)
        assert model.dof_damping[6:9] == pytest.approx(np.add(params.joint_damping, episode.viscous_friction))
        assert np.all(model.dof_damping[:6] == 0.0) and np.all(model.dof_frictionloss[:6] == 0.0)
        seen.add(episode.coulomb_friction)
    assert len(seen) == 4


def test_friction_slows_a_spinning_joint():
    runs = {}
    for name, actuation in (("free", None), ("friction", ActuationConfig.ideal(coulomb_friction=(0.05, 0.05, 0.005)))):
        env = gymnasium.make("Floating3R-v0", actuation=actuation)
        env.reset(seed=0, options={"initial_state": f3r_env.InitialState(joint_rates=(1.0, 0.0, 0.0))})
        for _ in range(20):
            env.step(np.zeros(3, dtype=np.float32))
        runs[name] = abs(env.unwrapped.data.qvel[6])
        if actuation is not None:
            assert env.unwrapped.data.qfrc_constraint[6] != 0.0
    assert runs["friction"] < 0.9 * runs["free"]


def test_an_episode_starts_the_same_with_or_without_the_options():
    _, plain = gymnasium.make("Floating3R-v0").reset(seed=21)
    env = gymnasium.make("Floating3RCamera-v0", sensing="camera-randomised", actuation="realistic-randomised")
    _, varied = env.reset(seed=21)
    assert np.array_equal(plain["target_position"], varied["target_position"])
    assert np.array_equal(plain["target_in_camera"], varied["target_in_camera"])
    assert np.array_equal(plain["base_angular_velocity"], varied["base_angular_velocity"])


# -- reproducibility ------------------------------------------------------------------------------------

RANDOMISED = {"sensing": "camera-randomised", "actuation": "realistic-randomised"}


def test_the_same_seed_gives_the_same_noise_delays_and_randomised_values():
    first = rollout(5, steps=60, **RANDOMISED)
    second = rollout(5, steps=60, **RANDOMISED)
    other = rollout(6, steps=60, **RANDOMISED)
    assert np.array_equal(first[0], second[0]) and np.array_equal(first[1], second[1])
    assert first[2][0]["sensing"] == second[2][0]["sensing"] and first[2][0]["actuation"] == second[2][0]["actuation"]
    assert first[2][0]["sensing"] != other[2][0]["sensing"]


def test_later_episodes_continue_the_generator_reproducibly():
    def episodes():
        env = gymnasium.make("Floating3RCamera-v0", **RANDOMISED)
        out = []
        env.reset(seed=8)
        for _ in range(3):
            for action in actions_for(8, 20):
                obs, *_ = env.step(action)
                out.append(obs)
            _, info = env.reset()
            out.append(info["actuation"].torque_scale)
        return out

    a, b = episodes(), episodes()
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


def test_vector_envs_give_what_sequential_envs_give():
    seeds, steps = [31, 32, 33], 40
    vector = gymnasium.vector.SyncVectorEnv([lambda: gymnasium.make("Floating3RCamera-v0", **RANDOMISED)] * 3)
    obs, _ = vector.reset(seed=seeds)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 3, 3)).astype(np.float32)
    vector_obs = [obs]
    for action in actions:
        obs, *_ = vector.step(action)
        vector_obs.append(obs)
    vector_obs = np.array(vector_obs)
    for i, seed in enumerate(seeds):
        env = gymnasium.make("Floating3RCamera-v0", **RANDOMISED)
        sequential = [env.reset(seed=seed)[0]]
        for action in actions[:, i]:
            sequential.append(env.step(action)[0])
        assert np.array_equal(vector_obs[:, i], np.array(sequential)), seed


def test_deepcopy_continues_identically():
    env = gymnasium.make("Floating3RCamera-v0", **RANDOMISED).unwrapped
    env.reset(seed=4)
    for action in actions_for(4, 7):
        env.step(action)
    twin = copy.deepcopy(env)
    assert np.array_equal(twin.model.dof_frictionloss, env.model.dof_frictionloss)
    for action in actions_for(9, 25):
        a, ra, *_ = env.step(action)
        b, rb, *_ = twin.step(action)
        assert np.array_equal(a, b) and ra == rb


def test_pickle_keeps_the_options():
    env = Floating3REnv(sensing="camera", actuation=ActuationConfig(delay_steps=3))
    clone = pickle.loads(pickle.dumps(env))
    assert clone.sensing == env.sensing and clone.actuation.delay_steps == 3
    assert clone.observation_space == env.observation_space


def test_divergence_with_sensing_returns_the_last_sensed_observation():
    params = f3r_env.Params(torque_limits=(1e9, 1e9, 1e9), link_inertias=((1e-9,) * 3,) * 3, link_masses=(1e-6,) * 3)
    env = gymnasium.make("Floating3R-v0", params=params, sensing="camera")
    last, _ = env.reset(seed=0)
    for _ in range(500):
        obs, reward, terminated, truncated, info = env.step(np.ones(3, dtype=np.float32))
        assert obs.shape == (17,) and np.isfinite(obs).all()
        if terminated:
            break
        last = obs
    assert terminated and info["diverged"] and np.array_equal(obs, last)


# -- the registered id and bad keywords ------------------------------------------------------------------

def test_floating3r_camera_v0_is_registered_with_the_realistic_presets():
    env = gymnasium.make("Floating3RCamera-v0")
    assert env.spec.max_episode_steps == f3r_env.MAX_EPISODE_STEPS
    assert env.unwrapped.sensing == f3r_env.sensing.SENSING_PRESETS["camera"]
    assert env.unwrapped.actuation == f3r_env.actuation.ACTUATION_PRESETS["realistic"]
    assert env.observation_space.shape == (17,)
    assert gymnasium.make("Floating3RCamera-v0", actuation=None).unwrapped.actuation is None


@pytest.mark.parametrize("kwargs, message", [
    ({"sensing": "webcam"}, r"sensing must be None, one of \['camera', 'camera-randomised'\]"),
    ({"actuation": 1}, r"actuation must be None, one of"),
    ({"sensing": {"camera": {"latency_frames": -2}}}, r"latency_frames must be an integer in \[0, 100\]"),
    ({"sensing": "camera", "ctrl_dt": 0.05}, r"frame_rate must be in \(0, 20\] Hz"),
    ({"actuation": {"torque_saturation": (1.5, 1.0, 1.0)}}, r"torque_saturation\[0\] must be in \(0.0, 1.0\]"),
    ({"actuation": {"viscous_friction": (10.0, 10.0, 10.0)}}, r"too stiff for RK4"),
])
def test_bad_keywords_raise_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Floating3REnv(**kwargs)

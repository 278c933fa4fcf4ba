"""agents.zoo.ZooAgent on a user's own rl_zoo3 runs (trained here, tiny): the policy acts through
ZooAgent exactly as it acted inside the zoo's wrappers (servo, VecNormalize, VecFrameStack, LSTM); on
runs of the v1 ids (from the shipped hyperparams/ppo.yml) it sees the v1 observation, rebuilt from the
v0 one the benchmark's tracks give, and a joint-rate v1 run is realised by the env servo's law; a
camera-rate run's commands by the env's CameraRateServo, agent-side (the same trajectory as inside the
env); runs of other env ids, missing, corrupt or foreign runs are refused."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

import f3r_env  # noqa: F401  (registers the envs)
from agents.zoo import EncoderJointRateServo, ZooAgent, servo_torque
from f3r_env.interfaces import joint_servo_torque

pytestmark = pytest.mark.slow

HYPERPARAMS = Path(__file__).resolve().parents[1] / "hyperparams" / "ppo.yml"
ENV_ID = "Floating3RCamera-v0"
ENV_KWARGS = {"sensing": "camera-randomised", "actuation": "realistic-randomised", "max_initial_pointing_error_deg": 25.0}
TINY = """Floating3RCamera-v0:
  env_kwargs:
    sensing: camera-randomised
    actuation: realistic-randomised
    max_initial_pointing_error_deg: 25.0
  env_wrapper:
    - agents.zoo.EncoderJointRateServo
{extra}  normalize: true
  n_envs: 2
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy: '{policy}'
  policy_kwargs: "dict(net_arch=[16])"
  n_timesteps: 256
"""


def _zoo_train(folder: Path, algo: str, env_id: str, conf: Path, *options: str) -> Path:
    """``python -m rl_zoo3.train`` of ``algo`` on ``env_id`` from ``conf`` into ``folder/logs``: the model's path."""
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", env_id, "--gym-packages", "f3r_env",
               "--conf-file", str(conf), "--seed", "0", "--num-threads", "1", "--eval-freq", "-1",
               "-f", str(folder / "logs"), *options]
    done = subprocess.run(command, capture_output=True, text=True, timeout=HANG_GUARD)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    model = folder / "logs" / algo / f"{env_id}_1" / f"{env_id}.zip"
    assert model.is_file()
    return model


def _train(folder: Path, algo: str, extra: str, policy: str) -> Path:
    """A tiny run of ``algo`` on the randomised camera env, from the TINY config."""
    conf = folder / f"{algo}.yml"
    conf.write_text(TINY.format(extra=extra, policy=policy))
    return _zoo_train(folder, algo, ENV_ID, conf, "-n", "256")


def _train_v1(folder: Path, env_id: str) -> Path:
    """A tiny PPO run on a v1 id from the shipped hyperparams/ppo.yml."""
    return _zoo_train(folder, "ppo", env_id, HYPERPARAMS, "-n", "2048", "-params", "n_steps:128")


@pytest.fixture(scope="module")
def stacked_model(tmp_path_factory) -> Path:
    return _train(tmp_path_factory.mktemp("zoo_ppo"), "ppo", "  frame_stack: 3\n", "MlpPolicy")


@pytest.fixture(scope="module")
def recurrent_model(tmp_path_factory) -> Path:
    return _train(tmp_path_factory.mktemp("zoo_lstm"), "ppo_lstm", "", "MlpLstmPolicy")


def _env(max_episode_steps: int | None = None):
    kwargs = dict(ENV_KWARGS)
    if max_episode_steps is not None:
        kwargs["max_episode_steps"] = max_episode_steps
    return gymnasium.make(ENV_ID, **kwargs)


def test_loads_the_run_and_acts_in_bounds(stacked_model):
    agent = ZooAgent(stacked_model)
    assert (agent.algo, agent.env_id, agent.frame_stack, agent.observation_size) == ("ppo", ENV_ID, 3, 17)
    assert agent.servo is not None and agent.normalizer is not None and not agent.privileged
    env = _env()
    observation, _ = env.reset(seed=3)
    agent.reset(env)
    state = None
    for step in range(20):
        action, state = agent.predict(observation, state, step == 0)
        assert action.shape == (3,) and action.dtype == np.float32
        assert np.all(np.abs(action) <= 1.0) and env.action_space.contains(action)
        observation, *_ = env.step(action)
    batch = np.stack([observation, observation])
    actions, _ = agent.predict(batch, None, np.array([True, True]))
    assert actions.shape == (2, 3)


def test_stack_and_normalization_equal_the_zoos_wrappers(stacked_model):
    """The zoo's own VecNormalize (the run's statistics) and VecFrameStack on the same env, through
    an episode boundary: the policy sees the same input, and the agent's torque is the servo's
    of the policy's action on that input."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecFrameStack, VecNormalize

    agent = ZooAgent(stacked_model)
    venv = DummyVecEnv([lambda: EncoderJointRateServo(_env(max_episode_steps=7))])
    venv = VecNormalize.load(str(agent.run_dir / "vecnormalize.pkl"), venv)
    venv.training, venv.norm_reward = False, False
    venv.seed(11)
    stacked_env = VecFrameStack(venv, 3)
    stacked = stacked_env.reset()
    start, state = np.array([True]), None
    rng = np.random.default_rng(0)
    boundaries = 0
    for _ in range(20):
        raw = venv.get_original_obs()
        seen, state = agent.policy_observation(raw, state, start)
        np.testing.assert_allclose(seen, stacked, rtol=0, atol=1e-6)
        command, _ = agent.model.predict(stacked, deterministic=True)
        action, _ = agent.predict(raw, {"stack": np.roll(state["stack"], 17, axis=-1)} if not start[0] else None,
                                  start)
        np.testing.assert_allclose(action, servo_torque(command, raw), atol=1e-6)
        stacked, _, done, _ = stacked_env.step(rng.uniform(-1, 1, (1, 3)).astype(np.float32))
        start = done.astype(bool)
        boundaries += int(done[0])
    assert boundaries >= 2


def test_recurrent_state_is_carried_and_reset(recurrent_model):
    agent = ZooAgent(recurrent_model)
    assert agent.recurrent and agent.frame_stack == 1
    fresh = ZooAgent(recurrent_model)
    env = _env()
    observation, _ = env.reset(seed=5)
    first = observation
    agent.reset(env)
    state = None
    for step in range(15):
        action, state = agent.predict(observation, state, step == 0)
        observation, *_ = env.step(action)
    hidden = state["lstm"]
    assert np.abs(hidden[0]).max() > 0  # the LSTM state is carried
    carried, _ = agent.predict(first)  # no reset: memory of 15 steps
    agent.reset(env)
    after_reset, _ = agent.predict(first)
    reference, _ = fresh.predict(first)
    np.testing.assert_array_equal(after_reset, reference)
    assert not np.array_equal(carried, reference)


def test_missing_and_corrupt_files(stacked_model, tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        ZooAgent(tmp_path / "nothing.zip")
    with pytest.raises(FileNotFoundError, match="folder"):
        ZooAgent(tmp_path)
    junk = tmp_path / "junk.zip"
    junk.write_bytes(b"not a zip at all")
    with pytest.raises(ValueError, match="not a zip"):
        ZooAgent(junk)
    foreign = tmp_path / "foreign.zip"
    with zipfile.ZipFile(foreign, "w") as archive:
        archive.writestr("data", "{not json")
    with pytest.raises(ValueError, match="not a readable PPO model"):
        ZooAgent(foreign, algo="ppo")
    with pytest.raises(ValueError, match="algo must be one of"):
        ZooAgent(stacked_model, algo="dreamer")
    # a copy of the run with its statistics missing, then damaged, then its config damaged
    run = tmp_path / "run"
    shutil.copytree(stacked_model.parent, run)
    model = run / stacked_model.name
    stats = run / ENV_ID / "vecnormalize.pkl"
    stats.unlink()
    with pytest.raises(FileNotFoundError, match="statistics are missing"):
        ZooAgent(model)
    stats.write_bytes(b"\x80\x04garbage")
    with pytest.raises(ValueError, match="not readable VecNormalize statistics"):
        ZooAgent(model)
    (run / ENV_ID / "config.yml").write_text("!!python/object/apply:os.system ['echo hi']\n")
    with pytest.raises(ValueError, match="not a readable rl-zoo3 run file"):
        ZooAgent(model)


def test_servo_reads_the_observation_only():
    env = EncoderJointRateServo(_env())
    observation, _ = env.reset(seed=2)
    expected = servo_torque(np.array([0.4, -0.2, 1.5]), observation)
    assert np.all(np.abs(expected) <= 1.0)
    _, _, _, _, info = env.step(np.array([0.4, -0.2, 1.5], dtype=np.float32))
    np.testing.assert_allclose(info["joint_rate_command"], [1.0, -0.5, 2.5])
    with pytest.raises(ValueError, match="17 \\(sensed\\) or 18"):
        servo_torque(np.zeros(3), np.zeros(5))
    with pytest.raises(ValueError, match="max_joint_rate"):
        EncoderJointRateServo(_env(), max_joint_rate=(0.0, 1.0, 1.0))


# ---------------------------------------------------------------------------------------------
# runs of the v1 ids


@pytest.fixture(scope="module")
def torque_v1(tmp_path_factory) -> Path:
    return _train_v1(tmp_path_factory.mktemp("zoo_v1"), "Floating3R-v1")


@pytest.fixture(scope="module")
def joint_rate_v1(tmp_path_factory) -> Path:
    return _train_v1(tmp_path_factory.mktemp("zoo_v1_rate"), "Floating3RJointRate-v1")


def _steps(env_id, seed=5, steps=15):
    """The v1 env's observations and the v0 env's, from one seed with the same actions."""
    v1, v0 = gymnasium.make(env_id), gymnasium.make(env_id.replace("-v1", "-v0"))
    o1, _ = v1.reset(seed=seed)
    o0, _ = v0.reset(seed=seed)
    rng = np.random.default_rng(seed)
    pairs = [(o1, o0)]
    for _ in range(steps):
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        o1, *_ = v1.step(action)
        o0, *_ = v0.step(action)
        pairs.append((o1, o0))
    return pairs


def test_a_torque_v1_run_sees_the_v1_observation_from_either_layout(torque_v1):
    agent = ZooAgent(torque_v1)
    assert agent.env_id == "Floating3R-v1" and agent.observation_size == 18 and agent.fine_sight is not None
    assert agent.model.observation_space.shape == (20,)
    for o1, o0 in _steps("Floating3R-v1"):
        seen, _ = agent.policy_observation(o0[None], None, np.ones(1, bool))
        expected = agent.normalizer.normalize_obs(o1[None])  # what the zoo's VecNormalize gave in training
        np.testing.assert_allclose(seen, expected, rtol=0, atol=1e-6)
        a0, _ = agent.predict(o0, episode_start=True)
        a1, _ = agent.predict(o1, episode_start=True)
        np.testing.assert_array_equal(a0, a1)
        assert a0.shape == (3,) and np.all(np.abs(a0) <= 1)


def test_a_joint_rate_v1_run_acts_through_the_env_servos_law(joint_rate_v1):
    agent = ZooAgent(joint_rate_v1)
    assert agent.joint_rate_env and agent.servo is not None and agent.fine_sight is not None
    (o1, o0), *_ = _steps("Floating3RJointRate-v1", steps=1)
    torque, _ = agent.predict(o0, episode_start=True)
    command, _ = agent.model.predict(agent.policy_observation(o0[None], None, np.ones(1, bool))[0], deterministic=True)
    np.testing.assert_array_equal(torque, joint_servo_torque(command[0], o0[12:15], **agent.servo))


def test_a_run_of_another_env_id_is_refused_naming_what_zooagent_acts_for(tmp_path, torque_v1):
    run = tmp_path / "Floating3RCamera-v1_1"
    shutil.copytree(torque_v1.parent, run)
    (run / "Floating3R-v1").rename(run / "Floating3RCamera-v1")
    args = run / "Floating3RCamera-v1" / "args.yml"
    args.write_text(args.read_text().replace("Floating3R-v1", "Floating3RCamera-v1"))
    model = run / "Floating3RCamera-v1.zip"
    (run / "Floating3R-v1.zip").rename(model)
    with pytest.raises(ValueError, match="a Floating3RCamera-v1 run; ZooAgent acts for the runs of Floating3R-v0, "
                                         ".*Floating3RCameraRate-v0, Floating3RCameraRate-v1") as refused:
        ZooAgent(model)
    assert "\n" not in str(refused.value)


CAMERA_RATE_V0 = """Floating3RCameraRate-v0:
  env_kwargs:
    max_camera_rate: 0.8
  normalize: true
  n_envs: 2
  n_steps: 64
  batch_size: 64
  n_epochs: 1
  policy: 'MlpPolicy'
  policy_kwargs: "dict(net_arch=[16])"
  n_timesteps: 256
"""


def test_a_users_camera_rate_v0_run_acts_as_inside_the_env(tmp_path):
    """A user's own run of Floating3RCameraRate-v0 (the v0 observation, no FineSight, its own
    max_camera_rate): the agent on the torque env Floating3R-v0 and the policy inside
    gymnasium.make("Floating3RCameraRate-v0", max_camera_rate=0.8) give the same trajectory."""
    conf = tmp_path / "camera_rate.yml"
    conf.write_text(CAMERA_RATE_V0)
    agent = ZooAgent(_zoo_train(tmp_path, "ppo", "Floating3RCameraRate-v0", conf, "-n", "256"))
    assert agent.camera_rate_env and agent.fine_sight is None and agent.observation_size == 18
    assert agent.camera_rate_servo.max_camera_rate == 0.8
    mine, theirs = gymnasium.make("Floating3R-v0"), gymnasium.make("Floating3RCameraRate-v0", max_camera_rate=0.8)
    observation, _ = mine.reset(seed=7)
    seen, _ = theirs.reset(seed=7)
    state = None
    for step in range(60):
        np.testing.assert_array_equal(observation, seen)
        torque, state = agent.predict(observation, state, step == 0)
        command, _ = agent.model.predict(agent.normalizer.normalize_obs(seen[None]).astype(np.float32),
                                         deterministic=True)
        observation, *_ = mine.step(torque)
        seen, *_ = theirs.step(command[0])
        np.testing.assert_array_equal(mine.unwrapped.data.qpos, theirs.unwrapped.data.qpos)

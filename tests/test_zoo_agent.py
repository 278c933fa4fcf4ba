"""agents.zoo: a policy trained by rl_zoo3 (here a tiny one, trained in the test) acts through
ZooAgent exactly as it acted inside the zoo's wrappers (servo, VecNormalize, VecFrameStack, LSTM)."""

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

pytestmark = pytest.mark.slow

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


def _train(folder: Path, algo: str, extra: str, policy: str) -> Path:
    conf = folder / f"{algo}.yml"
    conf.write_text(TINY.format(extra=extra, policy=policy))
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", algo, "--env", ENV_ID, "--gym-packages", "f3r_env",
               "--conf-file", str(conf), "-n", "256", "--seed", "0", "--num-threads", "1", "--eval-freq", "-1",
               "-f", str(folder / "logs")]
    done = subprocess.run(command, capture_output=True, text=True, timeout=HANG_GUARD)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    model = folder / "logs" / algo / f"{ENV_ID}_1" / f"{ENV_ID}.zip"
    assert model.is_file()
    return model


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


def test_the_shipped_realistic_policy_loads_and_acts():
    from agents.zoo import DEFAULT_REALISTIC_POLICY, realistic_agent

    agent = realistic_agent()
    assert agent.path == DEFAULT_REALISTIC_POLICY and agent.name == "realistic-ppo"
    assert (agent.frame_stack, agent.observation_size) == (4, 17) and agent.normalizer is not None
    np.testing.assert_allclose(agent.servo["max_joint_rate"], [0.5, 0.5, 0.5])
    env = _env()
    observation, _ = env.reset(seed=1)
    agent.reset(env)
    action, state = agent.predict(observation)
    assert action.shape == (3,) and np.all(np.abs(action) <= 1.0) and state["stack"].shape == (1, 68)

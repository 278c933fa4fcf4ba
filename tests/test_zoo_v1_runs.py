"""agents.zoo.ZooAgent on runs of the v1 ids (trained here, tiny, from the shipped hyperparams/ppo.yml):
the policy sees the v1 observation, rebuilt from the v0 one the benchmark's tracks give, and acts
the same on a v1 env's own observation; a joint-rate v1 run is realised by the env servo's law."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import gymnasium
import numpy as np
import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

import f3r_env  # noqa: F401  (registers the envs)
from agents.zoo import ZooAgent

pytestmark = pytest.mark.slow
HYPERPARAMS = Path(__file__).resolve().parents[1] / "hyperparams" / "ppo.yml"


def _train(folder: Path, env_id: str) -> Path:
    command = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages", "f3r_env",
               "--conf-file", str(HYPERPARAMS), "-n", "2048", "--seed", "0", "--num-threads", "1",
               "--eval-freq", "-1", "-f", str(folder / "logs"), "-params", "n_steps:128"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=HANG_GUARD)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    model = folder / "logs" / "ppo" / f"{env_id}_1" / f"{env_id}.zip"
    assert model.is_file()
    return model


@pytest.fixture(scope="module")
def torque_v1(tmp_path_factory) -> Path:
    return _train(tmp_path_factory.mktemp("zoo_v1"), "Floating3R-v1")


@pytest.fixture(scope="module")
def joint_rate_v1(tmp_path_factory) -> Path:
    return _train(tmp_path_factory.mktemp("zoo_v1_rate"), "Floating3RJointRate-v1")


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
    from f3r_env.interfaces import joint_servo_torque

    np.testing.assert_array_equal(torque, joint_servo_torque(command[0], o0[12:15], **agent.servo))


def test_a_camera_rate_v1_run_is_refused_naming_what_zooagent_acts_for(tmp_path, torque_v1):
    import shutil

    run = tmp_path / "Floating3RCameraRate-v1_1"
    shutil.copytree(torque_v1.parent, run)
    (run / "Floating3R-v1").rename(run / "Floating3RCameraRate-v1")
    args = run / "Floating3RCameraRate-v1" / "args.yml"
    args.write_text(args.read_text().replace("Floating3R-v1", "Floating3RCameraRate-v1"))
    model = run / "Floating3RCameraRate-v1.zip"
    (run / "Floating3R-v1.zip").rename(model)
    with pytest.raises(ValueError, match="ZooAgent acts for the runs of Floating3R-v1, Floating3RJointRate-v1"):
        ZooAgent(model)

"""train.py's training envs (agents.ppo.make_training_env): each policy interface trains on the
registered env that realises its action (issue 16: no agent-side action wrapper), and the PPO
agent's own realisation of the command on the torque env is that env's law."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import f3r_env
from agents.ppo import (
    TORQUE_MODE,
    PolicyObservation,
    camera_rate_mode,
    make_training_env,
    policy_observation,
    rate_mode,
    to_env_action,
    training_env_id,
)
from f3r_env.interfaces import CAMERA_RATE_ID, JOINT_RATE_ID, JointRateServo


def _inner(env, cls):
    while not isinstance(env, cls):
        env = env.env
    return env


def test_each_interface_names_its_registered_env_and_keywords():
    assert training_env_id(TORQUE_MODE) == (f3r_env.ENV_ID, {})
    assert training_env_id(None, "Floating3RCamera-v0") == ("Floating3RCamera-v0", {})  # torque: the id as given
    mode = rate_mode(rate_max=(2.0, 2.0, 2.0), rate_gain=(0.5, 0.6, 0.1))
    assert training_env_id(mode) == (JOINT_RATE_ID, {"max_joint_rate": [2.0] * 3, "servo_gain": [0.5, 0.6, 0.1]})
    assert training_env_id(camera_rate_mode(rate_max=0.7)) == (CAMERA_RATE_ID, {"max_camera_rate": 0.7})


@pytest.mark.parametrize("mode", [rate_mode(), camera_rate_mode()], ids=["rate", "camera_rate"])
def test_the_variants_are_of_the_base_env_only(mode):
    with pytest.raises(ValueError, match=f"env_id must be {f3r_env.ENV_ID} for the {mode['mode']} interface"):
        training_env_id(mode, "Floating3RCamera-v0")


def test_an_unknown_interface_is_refused():
    with pytest.raises(ValueError, match="unknown policy interface mode 'joint'"):
        training_env_id({"mode": "joint"})


def test_the_torque_interface_trains_on_the_env_itself():
    env = make_training_env(TORQUE_MODE, precision_weight=0.5)
    assert not isinstance(env, PolicyObservation) and env.spec.id == f3r_env.ENV_ID
    assert env.unwrapped.precision_weight == 0.5


def test_the_rate_interface_trains_on_the_joint_servo_at_its_gains_and_the_agent_applies_its_law():
    """The policy's joint-rate commands through Floating3RJointRate-v0 (the simulator's rates) and
    through the agent's to_env_action on the torque env (the observation's float32 rates): the same
    torques to float32 rounding of the rates, so the same episode to ~1e-6."""
    mode = rate_mode()
    training = make_training_env(mode)
    servo = _inner(training, JointRateServo)
    assert training.spec.id == JOINT_RATE_ID
    np.testing.assert_array_equal(servo.servo_gain, mode["rate_gain"])
    np.testing.assert_array_equal(servo.max_joint_rate, mode["rate_max"])
    assert training.observation_space.shape == (20,) and training.action_space.shape == (3,)
    agent_env = gymnasium.make(f3r_env.ENV_ID)
    seen, _ = training.reset(seed=5)
    obs, _ = agent_env.reset(seed=5)
    np.testing.assert_array_equal(seen, policy_observation(obs, mode))
    commands = np.random.default_rng(3).uniform(-1, 1, (100, 3)).astype(np.float32)
    largest = 0.0
    for command in commands:
        torque, state = to_env_action(command, obs, mode)
        assert state is None
        seen, *_ = training.step(command)
        obs, *_ = agent_env.step(torque)
        largest = max(largest, float(np.max(np.abs(training.unwrapped.data.ctrl - agent_env.unwrapped.data.ctrl))))
        np.testing.assert_allclose(seen, policy_observation(obs, mode), atol=1e-5)
    assert largest < 1e-5  # the torques [N m]: float32 rounding of the rates, not another law


def test_a_halved_servo_gain_would_be_seen():
    """The comparison above can fail: the agent's law at half the gains gives other torques."""
    mode = rate_mode()
    halved = rate_mode(rate_gain=np.asarray(mode["rate_gain"]) / 2)
    obs, _ = gymnasium.make(f3r_env.ENV_ID).reset(seed=5)
    obs = obs.copy()
    obs[12:15] = 0.3
    command = np.full(3, 0.2, np.float32)
    assert not np.allclose(to_env_action(command, obs, mode)[0], to_env_action(command, obs, halved)[0])


def test_a_sensed_env_cannot_train_the_camera_rate_interface():
    with pytest.raises(ValueError, match="sensing must be None"):
        make_training_env(camera_rate_mode(), sensing="camera")

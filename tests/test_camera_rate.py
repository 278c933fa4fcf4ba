"""The PPO agent's camera_rate interface: the model-based layer works from the observation alone
(it gives the privileged controller's actions), the centred policy's mean action is exactly zero
at a centred target whatever its weights, and the interface carries its state per episode."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401
from agents.base import Agent
from agents.evaluation import run_episodes
from agents.pointing import CameraRateLayer, PointingController
from agents.ppo import CAMERA_RATE_INPUTS, camera_rate_mode, make_training_env, policy_observation, to_env_action
from f3r_env.seeds import HELD_OUT


def _observed_law(observation: np.ndarray, k_p: float = 6.0, max_rate: float = 2.5) -> np.ndarray:
    """PointingController's outer loop, ``sat(k_p phi)``, from the observed line of sight, in {4}."""
    s = np.asarray(observation[:3], dtype=float)
    across = math.hypot(s[0], s[1])
    if across < 1e-12:
        return np.zeros(2)
    w = k_p * math.atan2(across, s[2]) * np.array([-s[1], s[0]]) / across
    rate = math.hypot(*w)
    return w * (max_rate / rate) if rate > max_rate else w


class ObservedPointing(Agent):
    """The classical law on the CameraRateLayer: model-based, but from the observation alone."""

    def __init__(self):
        self.layer = CameraRateLayer()

    def reset(self, env=None):
        self.last = None

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        action, self.last = self.layer.action(observation, _observed_law(observation), self.last)
        return action, state


def _tumbling_states(count: int = 6):
    """Env states with a tumbling base, moving joints and a translating camera (a few random
    torque steps after a reset), with the env to read the privileged state from."""
    env = gymnasium.make("Floating3R-v0", joint_rate_std=0.5, base_angular_velocity_std=0.2)
    rng = np.random.default_rng(0)
    for seed in range(count):
        obs, _ = env.reset(seed=seed)
        for _ in range(5):
            obs, *_ = env.step(rng.uniform(-0.3, 0.3, 3).astype(np.float32))
        yield env, obs


def test_the_layer_from_the_observation_gives_the_privileged_controllers_action():
    """Same law, same state: the layer's rebuilt state (base level at the origin, linear velocity
    from zero momentum) gives the torques PointingController computes from MuJoCo's state and the
    target, to the float32 rounding of the observation."""
    layer = CameraRateLayer()
    controller = PointingController(accel_feedforward=False)
    previous = np.array([0.1, -0.2, 0.3])
    compared = 0
    for env, obs in _tumbling_states():
        controller.reset(env)
        privileged = controller.predict(obs)[0]
        observed, command = layer.action(obs, _observed_law(obs), None)
        np.testing.assert_allclose(observed, privileged, atol=2e-4)
        assert command.shape == (3,) and np.all(np.isfinite(command))
        # the acceleration feed-forward uses the command passed back
        controller.accel_feedforward = True
        controller._last_dtheta_des = previous
        np.testing.assert_allclose(layer.action(obs, _observed_law(obs), previous)[0], controller.predict(obs)[0],
                                   atol=2e-4)
        controller.accel_feedforward = False
        compared += int(np.any(np.abs(privileged) < 1.0))  # not all saturated: a real comparison
    assert compared >= 3


def test_the_observed_law_on_the_layer_points_as_precisely_as_the_privileged_controller():
    seeds = HELD_OUT[:4]
    privileged = [e.angle_deg[-1] for e in run_episodes(PointingController(), seeds)]
    observed = [e.angle_deg[-1] for e in run_episodes(ObservedPointing(), seeds)]
    assert max(privileged) < 1e-3
    np.testing.assert_allclose(observed, privileged, rtol=0.05, atol=1e-7)


def test_camera_rate_actions_batched_equal_single_and_carry_their_state():
    mode = camera_rate_mode()
    states = list(_tumbling_states(3))
    observations = np.stack([obs for _, obs in states])
    commands = np.array([[0.3, -0.2], [0.0, 0.0], [-1.0, 1.0]])
    batch, batch_state = to_env_action(commands, observations, mode)
    assert batch.shape == (3, 3) and batch.dtype == np.float32 and batch_state.shape == (3, 3)
    for i in range(3):
        single, single_state = to_env_action(commands[i], observations[i], mode)
        np.testing.assert_array_equal(single, batch[i])
        np.testing.assert_array_equal(single_state, batch_state[i])
    # the state feeds the acceleration feed-forward; a NaN row starts that episode afresh
    moved = batch_state + 1.0
    with_state, _ = to_env_action(commands, observations, mode, moved)
    assert not np.allclose(with_state, batch)
    restarted = moved.copy()
    restarted[1] = np.nan
    partly, _ = to_env_action(commands, observations, mode, restarted)
    np.testing.assert_array_equal(partly[1], batch[1])
    np.testing.assert_array_equal(partly[[0, 2]], with_state[[0, 2]])
    # out-of-range commands are clipped like the other interfaces' actions
    np.testing.assert_array_equal(to_env_action(commands * 5, observations, mode)[0],
                                  to_env_action(np.clip(commands * 5, -1, 1), observations, mode)[0])


def test_the_layer_refuses_a_broken_command_or_observation_and_outer_loop_settings():
    layer = CameraRateLayer()
    (env, obs), = _tumbling_states(1)
    with pytest.raises(ValueError, match=r"camera_rate\[1\] must be finite"):
        layer.action(obs, [0.0, np.nan])
    with pytest.raises(ValueError, match=r"camera_rate\[1\] must be finite"):  # through the PPO interface
        to_env_action(np.array([0.1, np.nan]), obs, camera_rate_mode())
    with pytest.raises(ValueError, match=r"observation must have shape \(18,\)"):
        layer.action(obs[:11], [0.0, 0.0])
    with pytest.raises(ValueError, match="k_p"):
        CameraRateLayer(k_p=3.0)
    with pytest.raises(ValueError, match="ctrl_dt"):
        CameraRateLayer(ctrl_dt=0.0)


def test_the_training_env_gives_the_policy_two_commands_and_eleven_values():
    mode = camera_rate_mode()
    env = make_training_env(mode)
    assert env.action_space.shape == (2,) and env.observation_space.shape == (11,)
    obs, _ = env.reset(seed=1)
    raw = env.unwrapped._observation
    np.testing.assert_array_equal(obs, policy_observation(raw, mode))
    np.testing.assert_array_equal(obs[:9], raw[list(CAMERA_RATE_INPUTS)])  # line of sight, sin, cos
    np.testing.assert_allclose(obs[9:], np.tanh(raw[:2] / mode["fine_scale"]), rtol=1e-6)
    assert env.observation_space.contains(obs)
    servo = env.env
    while not hasattr(servo, "_last_joint_rate_command"):
        servo = servo.env
    assert servo._last_joint_rate_command is None
    env.step(np.array([0.1, 0.1], np.float32))
    assert servo._last_joint_rate_command.shape == (3,)
    env.reset(seed=2)
    assert servo._last_joint_rate_command is None  # a new episode starts without the last one's command


def _policy(centre=None, **kwargs):
    pytest.importorskip("stable_baselines3")  # the tests above need neither it nor torch
    from agents.ppo_policy import CentredMlpPolicy

    obs_space = gymnasium.spaces.Box(-np.inf, np.inf, (11,), np.float32)
    act_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
    centre = {int(i): v for i, v in camera_rate_mode()["centre"].items()} if centre is None else centre
    return CentredMlpPolicy(obs_space, act_space, lambda _: 3e-4, centre=centre, net_arch=[16, 16], **kwargs)


@pytest.mark.slow
def test_the_centred_policys_mean_is_exactly_zero_at_a_centred_target_whatever_its_weights():
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    policy = _policy()
    with torch.no_grad():
        for parameter in policy.parameters():
            parameter.add_(torch.randn_like(parameter))  # any weights, biases included
    rest = torch.randn(64, 11)
    centred = policy.centred(rest)
    np.testing.assert_array_equal(centred[:, [0, 1, 2, 9, 10]].numpy(), np.tile([0, 0, 1, 0, 0], (64, 1)))
    np.testing.assert_array_equal(centred[:, 3:9].numpy(), rest[:, 3:9].numpy())  # the joint angles kept
    with torch.no_grad():
        assert torch.equal(policy.mean_action(centred), torch.zeros(64, 2))
        assert torch.equal(policy._predict(centred, deterministic=True), torch.zeros(64, 2))
        assert policy.mean_action(rest).abs().min() > 0  # off centre the network is free
        actions, values, log_prob = policy(rest)
        values2, log_prob2, entropy = policy.evaluate_actions(rest, actions)
    torch.testing.assert_close(values, values2)
    torch.testing.assert_close(log_prob, log_prob2)
    assert actions.shape == (64, 2) and entropy.shape == (64,)


def test_the_centred_policy_saves_its_centre_and_refuses_a_bad_one(tmp_path):
    policy = _policy()
    import torch

    from agents.ppo_policy import CentredMlpPolicy

    policy.save(tmp_path / "policy.pt")
    loaded = CentredMlpPolicy.load(tmp_path / "policy.pt")
    assert loaded.centre == policy.centre
    x = torch.randn(4, 11)
    with torch.no_grad():
        torch.testing.assert_close(loaded.mean_action(x), policy.mean_action(x))
    with pytest.raises(ValueError, match=r"centre indices must be in \[0, 11\)"):
        _policy(centre={11: 0.0})
    with pytest.raises(ValueError, match="centre"):
        _policy(centre={})
    with pytest.raises(ValueError, match="use_sde"):
        _policy(use_sde=True)

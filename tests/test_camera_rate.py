"""The PPO agent's camera_rate interface: the model-based layer works from the observation alone
(it gives the privileged controller's actions), the centred policy's mean action is exactly zero
at a centred target whatever its weights, and the interface carries its state per episode."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest

import f3r_env
from agents.base import Agent
from agents.evaluation import run_episodes
from agents.pointing import CameraRateLayer, PointingController
from f3r_eval.seeds import HELD_OUT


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


def test_the_layer_refuses_a_broken_command_or_observation_and_outer_loop_settings():
    layer = CameraRateLayer()
    (env, obs), = _tumbling_states(1)
    with pytest.raises(ValueError, match=r"camera_rate\[1\] must be finite"):
        layer.action(obs, [0.0, np.nan])
    with pytest.raises(ValueError, match=r"observation must have shape \(18,\)"):
        layer.action(obs[:11], [0.0, 0.0])
    with pytest.raises(ValueError, match="k_p"):
        CameraRateLayer(k_p=3.0)
    with pytest.raises(ValueError, match="ctrl_dt"):
        CameraRateLayer(ctrl_dt=0.0)


V0_CENTRE = {0: 0.0, 1: 0.0, 2: 1.0, 9: 0.0, 10: 0.0}
"""The centre of the shipped v0 PPO's policy (agents/policies/ppo_v0): the line of sight on the
optical axis and its two fine-sight entries zero, in its 11-value observation."""


def _policy(centre=None, **kwargs):
    pytest.importorskip("stable_baselines3")  # the tests above need neither it nor torch
    from agents.ppo_policy import CentredMlpPolicy

    obs_space = gymnasium.spaces.Box(-np.inf, np.inf, (11,), np.float32)
    act_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)
    centre = V0_CENTRE if centre is None else centre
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


# -- the layer's fast path against the recorded reference and against the block formulas ------------

REFERENCE = Path(__file__).with_name("camera_rate_reference.npz")
"""Recorded with the layer as it was before its speed-up (commit 955b6e3, ``np.linalg.solve`` on the
base block of ``mj_fullM``'s inertia, ``np.linalg.svd``): trajectories of the camera-rate ids under
random actions (also from near the singular arm, with the sight feed-forward off and another nominal
model), the privileged controller's actions, and the layer alone on random states."""


def _reference_actions(seed: int, steps: int = 150) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, (steps, 2)).astype(np.float32)


def _episode(env_id: str, seed: int, options=None, **kwargs):
    env = gymnasium.make(env_id, **kwargs)
    obs, _ = env.reset(seed=seed, options=options)
    observations, rewards = [obs], []
    for action in _reference_actions(seed):
        obs, reward, *_ = env.step(action)
        observations.append(obs)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


SINGULAR_START = [0.0] * 6 + [0.4, 0.05, -0.3] + [0.0] * 6 + [0.1, -0.2, 0.3]  # theta2 = 0.05 rad


@pytest.mark.parametrize(("name", "env_id", "seed", "options", "kwargs"), [
    ("Floating3RCameraRate-v0/3", "Floating3RCameraRate-v0", 3, None, {}),
    ("Floating3RCameraRate-v0/4", "Floating3RCameraRate-v0", 4, None, {}),
    ("Floating3RCameraRate-v1/3", "Floating3RCameraRate-v1", 3, None, {}),
    ("Floating3RCameraRate-v1/4", "Floating3RCameraRate-v1", 4, None, {}),
    ("singular", "Floating3RCameraRate-v0", 5, {"initial_state": SINGULAR_START}, {}),
    ("options", "Floating3RCameraRate-v0", 6, None, {"sight_feedforward": False, "nominal_params": {"base_mass": 12.0}}),
])
def test_the_camera_rate_ids_repeat_their_recorded_trajectories(name, env_id, seed, options, kwargs):
    """The step as it is gives the trajectory recorded before the layer's speed-up: the same
    float32 observations and rewards (the float64 rounding of the new formulas does not reach them)."""
    reference = np.load(REFERENCE)
    observations, rewards = _episode(env_id, seed, options, **kwargs)
    np.testing.assert_allclose(observations, reference[f"{name}/obs"], rtol=0, atol=1e-6)
    np.testing.assert_allclose(rewards, reference[f"{name}/reward"], rtol=0, atol=1e-9)


def test_the_layer_and_the_privileged_controller_repeat_their_recorded_actions():
    reference = np.load(REFERENCE)
    layer = CameraRateLayer()
    for i, (obs, command) in enumerate(zip(reference["layer/observations"], reference["layer/commands"])):
        last = None if i % 2 else reference["layer/lasts"][i]
        action, joint_rates = layer.action(obs, command, last)
        np.testing.assert_allclose(action, reference["layer/actions"][i], rtol=0, atol=1e-6)
        np.testing.assert_allclose(joint_rates, reference["layer/joint_rate_commands"][i], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(layer.camera_angular_velocity(obs), reference["layer/camera_angular_velocity"][i],
                                   rtol=1e-12, atol=1e-14)
    env = gymnasium.make("Floating3R-v0", target_motion="circular")
    controller = PointingController()
    obs, _ = env.reset(seed=7)
    controller.reset(env)
    for expected in reference["pointing/actions"]:
        action, _ = controller.predict(obs)
        np.testing.assert_allclose(action, expected, rtol=0, atol=1e-6)
        obs, *_ = env.step(action)


def _block_formulas(layer: CameraRateLayer, obs: np.ndarray, camera_rate, last):
    """The layer's action by the module docstring's formulas, written out on MuJoCo's full inertia
    (``mj_forward``, ``mj_fullM``, ``mj_jacSite``) with NumPy's solve and SVD: the slow path."""
    c = layer._controller
    model = c._model
    data = mujoco.MjData(model)
    data.qpos[3] = 1.0
    data.qpos[7:10] = np.arctan2(obs[6:9], obs[9:12])
    data.qvel[3:6], data.qvel[6:9] = obs[15:18], obs[12:15]
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    jacr = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, None, jacr, c._site)
    R = data.site_xmat[c._site].reshape(3, 3)
    qv, dtheta = data.qvel.copy(), data.qvel[6:9].copy()
    bias = data.qfrc_bias - data.qfrc_passive
    X = np.linalg.solve(M[:6, :6], M[:6, 6:])
    J_star = jacr[:, 6:] - jacr[:, :6] @ X
    w_0 = jacr[:, :6] @ np.linalg.solve(M[:6, :6], M[:6] @ qv)
    command = np.array([camera_rate[0], camera_rate[1], 0.0])
    if layer.sight_feedforward:
        s, ds = obs[0:3], obs[3:6]
        command += np.cross(s, ds + np.cross(R.T @ (jacr @ qv), s))
    P = R[:, :2].T
    A, b = P @ J_star, P @ (R @ command - w_0)
    sigma = np.linalg.svd(A, compute_uv=False)[-1]
    lam2 = c.damping ** 2 * (1 - (sigma / c.sigma_min) ** 2) if sigma < c.sigma_min else 0.0
    dtheta_des = A.T @ np.linalg.solve(A @ A.T + lam2 * np.eye(2), b)
    s2 = abs(math.sin(data.qpos[8]))
    if s2 < c.escape_sin:
        dtheta_des[1] += (np.sign(math.sin(2 * data.qpos[8])) or 1.0) * c.escape_gain * (1 - s2 / c.escape_sin) * \
            np.linalg.norm(b - A @ dtheta_des)
    H = M[6:, 6:] - M[6:, :6] @ X
    c_star = bias[6:] - M[6:, :6] @ np.linalg.solve(M[:6, :6], bias[:6])
    accel = c.k_v * (dtheta_des - dtheta)
    if c.accel_feedforward and last is not None:
        accel += np.clip((dtheta_des - last) / c._ctrl_dt, -c.max_accel_ff, c.max_accel_ff)
    return np.clip((H @ accel + c_star) / model.actuator_gear[:, 0], -1, 1), dtheta_des


@pytest.mark.parametrize("settings", [{}, {"sight_feedforward": False, "params": f3r_env.Params(base_mass=8.0)},
                                      {"k_v": 4.0, "damping": 0.3, "sigma_min": 0.5, "escape_gain": 2.0}])
def test_the_layer_equals_the_block_formulas_on_random_states(settings):
    """The layer's fast path (``mj_solveM``, the Schur complement by cofactors, the 2x2 least
    squares in closed form) against the slow path, on random states, a quarter of them near each
    singular arm (sin theta2 below escape_sin), unsaturated torques compared to rounding."""
    rng = np.random.default_rng(11)
    layer = CameraRateLayer(**settings)
    compared = 0
    for i in range(60):
        angles = rng.uniform(-np.pi, np.pi, 3)
        if i % 4 < 2:
            angles[1] = (np.pi if i % 4 else 0.0) + rng.uniform(-0.15, 0.15)
        s = rng.normal(size=3)
        obs = np.concatenate([s / np.linalg.norm(s), rng.normal(0, 0.3, 3), np.sin(angles), np.cos(angles),
                              rng.normal(0, 0.5, 3), rng.normal(0, 0.2, 3)])
        command, last = rng.uniform(-0.5, 0.5, 2), (rng.normal(0, 0.5, 3) if i % 3 else None)
        action, joint_rates = layer.action(obs, command, last)
        expected, expected_rates = _block_formulas(layer, obs, command, last)
        np.testing.assert_allclose(joint_rates, expected_rates, rtol=1e-9, atol=1e-11)
        np.testing.assert_allclose(action, expected, rtol=0, atol=1e-6)
        compared += int(np.all(np.abs(expected) < 1.0))
    assert compared >= 10

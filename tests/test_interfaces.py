"""The env's action interfaces (f3r_env.interfaces): the joint-rate variant's servo reaches a commanded
joint rate within its stated time at its stated gains, and the actuators' torque limits still hold."""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
import pytest
from _torque_limits import drive_at_extremes  # tests/_torque_limits.py: pytest puts tests/ on sys.path

import f3r_env
from f3r_env import interfaces
from f3r_env.interfaces import JOINT_RATE_ID, MAX_JOINT_RATE, SERVO_GAIN, JointRateServo, register_variants

register_variants()


def test_register_variants_is_idempotent_and_keeps_the_time_limit():
    register_variants()
    register_variants()
    spec = gymnasium.spec(JOINT_RATE_ID)
    assert spec.entry_point == interfaces.VARIANTS[JOINT_RATE_ID]
    assert spec.max_episode_steps == gymnasium.spec(f3r_env.ENV_ID).max_episode_steps == f3r_env.MAX_EPISODE_STEPS


def test_variant_keeps_the_observation_space_and_passes_env_keywords():
    env = gymnasium.make(JOINT_RATE_ID, precision_weight=0.5, max_joint_rate=(1.0, 2.0, 3.0))
    base = gymnasium.make(f3r_env.ENV_ID)
    assert env.observation_space == base.observation_space
    assert env.action_space == gymnasium.spaces.Box(-1.0, 1.0, (3,), np.float32)
    assert env.unwrapped.precision_weight == 0.5
    servo = env.get_wrapper_attr("max_joint_rate")
    np.testing.assert_array_equal(servo, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(env.get_wrapper_attr("servo_gain"), SERVO_GAIN)


def _step_response(seed: int, command: np.ndarray, seconds: float):
    """Joint rates [rad/s] after each step of a constant command from a default reset."""
    env = gymnasium.make(JOINT_RATE_ID)
    env.reset(seed=seed)
    data = env.unwrapped.data
    rates, times = [], []
    for _ in range(round(seconds / env.unwrapped.ctrl_dt)):
        _, _, terminated, _, info = env.step(command.astype(np.float32))
        assert not terminated
        rates.append(data.qvel[6:9].copy())
        times.append(info["time"])
    return np.array(times), np.array(rates), info


@pytest.mark.parametrize("seed", range(10_000, 10_012))
def test_commanded_joint_rate_is_reached_within_the_stated_time(seed):
    bound = JointRateServo.SETTLING_COMMAND
    rng = np.random.default_rng(seed)
    command = rng.uniform(-bound, bound, 3)
    command[rng.integers(3)] = rng.choice([-bound, bound])  # one joint at the stated bound
    target = command * np.asarray(MAX_JOINT_RATE)
    times, rates, info = _step_response(seed, command, 1.5)
    np.testing.assert_allclose(info["joint_rate_command"], target)
    tolerance = JointRateServo.SETTLING_TOLERANCE * np.max(np.abs(target))
    within = np.all(np.abs(rates - target) <= tolerance, axis=1)
    after = times >= JointRateServo.SETTLING_TIME_S - 1e-9
    assert within[after].all(), f"off by {np.abs(rates - target)[after].max():.3f} rad/s after the settling time"
    # it is a response, not a start already at the command
    assert not within[0]


def test_servo_gain_sets_the_response_speed():
    """A tenth of the gain misses the settling time: the stated gains are what make it."""
    env = gymnasium.make(JOINT_RATE_ID, servo_gain=tuple(g / 10 for g in SERVO_GAIN))
    env.reset(seed=10_000)
    bound = JointRateServo.SETTLING_COMMAND
    command = np.array([0.0, bound, 0.0], np.float32)
    for _ in range(round(JointRateServo.SETTLING_TIME_S / env.unwrapped.ctrl_dt)):
        env.step(command)
    target = bound * MAX_JOINT_RATE[1]
    assert abs(env.unwrapped.data.qvel[7] - target) > JointRateServo.SETTLING_TOLERANCE * target


@pytest.mark.parametrize("limits", [None, (0.5, 0.3, 0.05)])
@pytest.mark.parametrize("gain", [SERVO_GAIN, (10.0, 10.0, 10.0)])
def test_torque_limit_holds_under_extreme_commands(limits, gain):
    params = None if limits is None else f3r_env.Params(torque_limits=limits)
    env = gymnasium.make(JOINT_RATE_ID, params=params, servo_gain=gain)
    saturated = drive_at_extremes(env, 3)
    # at the stiff gains every joint asks for more than its limit: the checks saw the clip act
    assert saturated.all() or gain == SERVO_GAIN


def test_variant_is_the_base_env_driven_by_the_servo_torque():
    """Same observation and reward as the torque env given the servo's torque: the contract is kept."""
    rate_env = gymnasium.make(JOINT_RATE_ID)
    torque_env = gymnasium.make(f3r_env.ENV_ID)
    obs_rate, _ = rate_env.reset(seed=10_070)
    obs_torque, _ = torque_env.reset(seed=10_070)
    np.testing.assert_array_equal(obs_rate, obs_torque)
    servo = rate_env.env
    while not isinstance(servo, JointRateServo):
        servo = servo.env
    rng = np.random.default_rng(1)
    for _ in range(40):
        command = rng.uniform(-1, 1, 3).astype(np.float32)
        torque = servo.action(command)
        obs_rate, r_rate, *_ = rate_env.step(command)
        obs_torque, r_torque, *_ = torque_env.step(torque)
        np.testing.assert_array_equal(obs_rate, obs_torque)
        assert r_rate == r_torque


def test_servo_parameters_bounds_are_the_documented_ones():
    rate, gain = interfaces.servo_parameters((100.0, 1.0, 0.5), (1000.0, 1.0, 1e-9))
    assert rate.dtype == gain.dtype == np.float64 and rate.shape == gain.shape == (3,)
    np.testing.assert_array_equal(rate, [100.0, 1.0, 0.5])
    for bad_rate in ((0.0, 1.0, 1.0), (100.5, 1.0, 1.0), (1.0, np.nan, 1.0), (1.0, 1.0)):
        with pytest.raises(ValueError, match="max_joint_rate"):
            interfaces.servo_parameters(bad_rate, SERVO_GAIN)
    for bad_gain in ((0.0, 1.0, 1.0), (1000.5, 1.0, 1.0), (1.0, np.inf, 1.0), "1 1 1"):
        with pytest.raises(ValueError, match="servo_gain"):
            interfaces.servo_parameters(MAX_JOINT_RATE, bad_gain)


def test_bad_servo_settings_and_actions_are_refused():
    with pytest.raises(ValueError, match="max_joint_rate"):
        gymnasium.make(JOINT_RATE_ID, max_joint_rate=(1.0, -1.0, 1.0))
    with pytest.raises(ValueError, match="servo_gain"):
        gymnasium.make(JOINT_RATE_ID, servo_gain=(1.0, 1.0))
    env = gymnasium.make(JOINT_RATE_ID, disable_env_checker=True)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(np.array([0.0, np.nan, 0.0], np.float32))
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2, np.float32))


def test_sight_rate_cost_adds_the_line_of_sight_rate_cost_and_nothing_else():
    from f3r_env.interfaces import SightRateCost

    shaped = SightRateCost(gymnasium.make(f3r_env.ENV_ID), weight=0.2)
    plain = gymnasium.make(f3r_env.ENV_ID)
    shaped.reset(seed=10_080)
    plain.reset(seed=10_080)
    for action in np.random.default_rng(2).uniform(-1, 1, (30, 3)).astype(np.float32):
        obs_s, r_s, *_, info = shaped.step(action)
        obs_p, r_p, *_ = plain.step(action)
        np.testing.assert_array_equal(obs_s, obs_p)
        rate = obs_p[3:6].astype(float)
        assert info["reward_sight_rate"] == pytest.approx(-0.2 * rate @ rate)
        assert r_s == pytest.approx(r_p - 0.2 * rate @ rate)
    assert info["reward_sight_rate"] < 0  # the arm moved: the test saw a cost
    with pytest.raises(ValueError, match="weight"):
        SightRateCost(plain, weight=-1.0)


def test_fine_sight_appends_the_magnified_pointing_error():
    from f3r_env.interfaces import FineSight

    env = FineSight(gymnasium.make(JOINT_RATE_ID), scale=0.02)
    plain = gymnasium.make(JOINT_RATE_ID)
    obs, _ = env.reset(seed=10_090)
    assert obs.shape == (20,) and env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[:18], plain.reset(seed=10_090)[0])
    np.testing.assert_allclose(obs[18:], np.tanh(obs[:2].astype(float) / 0.02), rtol=1e-6)
    with pytest.raises(ValueError, match="scale"):
        FineSight(plain, scale=0.0)


# -- the servo's action path against the trajectories recorded before its speed-up -----------------

JOINT_RATE_REFERENCE = Path(__file__).with_name("joint_rate_reference.npz")
"""Recorded with the servo as it was before its speed-up (commit d77038c, ``np.clip`` and
``np.isfinite`` on each step): for Floating3RJointRate-v0 and -v1 and seeds 0, 1, 2, the 201
observations, 200 rewards, ``info["joint_rate_command"]`` and the torques in ``MjData.ctrl`` under
the actions of :func:`_reference_joint_rate_actions` (uniform in [-1.3, 1.3]: a quarter clipped)."""


def _reference_joint_rate_actions(seed: int, steps: int = 200) -> np.ndarray:
    return np.random.default_rng(100 + seed).uniform(-1.3, 1.3, size=(steps, 3)).astype(np.float32)


@pytest.mark.parametrize("env_id", ["Floating3RJointRate-v0", "Floating3RJointRate-v1"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_the_joint_rate_ids_repeat_their_recorded_trajectories_bit_for_bit(env_id, seed):
    reference = np.load(JOINT_RATE_REFERENCE)
    key = f"{env_id}/{seed}"
    env = gymnasium.make(env_id)
    obs, _ = env.reset(seed=seed)
    observations, rewards, commands, torques = [obs], [], [], []
    for action in _reference_joint_rate_actions(seed):
        obs, reward, terminated, truncated, info = env.step(action)
        assert not (terminated or truncated)
        observations.append(obs)
        rewards.append(reward)
        commands.append(info["joint_rate_command"])
        torques.append(env.unwrapped.data.ctrl.copy())
    np.testing.assert_array_equal(np.array(observations), reference[f"{key}/obs"])
    np.testing.assert_array_equal(np.array(rewards), reference[f"{key}/reward"])
    np.testing.assert_array_equal(np.array(commands), reference[f"{key}/command"])
    np.testing.assert_array_equal(np.array(torques), reference[f"{key}/ctrl"])
    assert np.abs(np.array(commands)).max() == pytest.approx(2.5)  # some actions were clipped


def test_joint_servo_torque_is_its_stated_law_bit_for_bit_on_batches():
    """The law as its docstring writes it (``np.clip``), on a batch with out-of-range commands and
    float32 rates (as the agents' observation-only servos pass them), and on one command."""
    rng = np.random.default_rng(7)
    command = rng.uniform(-3.0, 3.0, (500, 3)).astype(np.float32)
    rates = rng.uniform(-6.0, 6.0, (500, 3)).astype(np.float32)
    gain = np.asarray(SERVO_GAIN)
    expected = np.clip(gain * (np.clip(command.astype(np.float64), -1.0, 1.0) * np.asarray(MAX_JOINT_RATE) - rates),
                       -1.0, 1.0).astype(np.float32)
    torque = interfaces.joint_servo_torque(command, rates, MAX_JOINT_RATE, SERVO_GAIN)
    assert torque.dtype == np.float32 and torque.shape == (500, 3)
    np.testing.assert_array_equal(torque, expected)
    assert (np.abs(torque) == 1.0).any() and (np.abs(torque) < 1.0).any()
    np.testing.assert_array_equal(interfaces.joint_servo_torque(command[3], rates[3], MAX_JOINT_RATE, SERVO_GAIN),
                                  expected[3])
    with pytest.raises(ValueError, match="NaN or inf"):
        interfaces.joint_servo_torque([0.0, np.inf, 0.0], rates[0], MAX_JOINT_RATE, SERVO_GAIN)

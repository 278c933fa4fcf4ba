"""Agents that read an observation by its layout refuse any other size with one clear message
(the ideal env's 18 values, the camera sensor's 17), and read the named entries of each layout."""

from __future__ import annotations

import numpy as np
import pytest

from agents.pd import SeedPD
from agents.search import IDEAL_SIZE, SENSED_SIZE

LAYOUT_MESSAGE = r"observation must have 18 \(ideal\) or 17 \(sensed\) values, got shape \({size},\)"


@pytest.mark.parametrize("size", [0, 1, 11, 12, 16, 19, 20])
def test_seed_pd_refuses_an_observation_of_neither_layout(size):
    """11-12 values used to raise an IndexError inside the law, 16, 19 and 20 to be read as the
    ideal layout; now each is one ValueError naming the two valid sizes, from predict and torques."""
    agent = SeedPD()
    observation = np.full(size, 0.1, dtype=np.float32)
    with pytest.raises(ValueError, match=LAYOUT_MESSAGE.format(size=size)):
        agent.predict(observation)
    with pytest.raises(ValueError, match=LAYOUT_MESSAGE.format(size=size)):
        agent.torques(observation)


def test_seed_pd_refuses_a_batch_and_reads_both_layouts():
    agent = SeedPD()
    with pytest.raises(ValueError, match=r"values, got shape \(2, 18\)"):
        agent.predict(np.zeros((2, IDEAL_SIZE)))
    ideal = np.zeros(IDEAL_SIZE)
    ideal[[0, 2, 9, 10, 11]] = [0.1, 1.0, 1.0, 1.0, 1.0]  # the target 0.1 to the side; joints at 0
    sensed = np.zeros(SENSED_SIZE)
    sensed[[0, 1, 8, 9, 10]] = [1.0, 0.1, 1.0, 1.0, 1.0]  # visible, image point x = 0.1; joints at 0
    for observation in (ideal, sensed):
        action, state = agent.predict(observation, "kept")
        assert action.shape == (3,) and state == "kept" and action[0] < 0 and action[2] > 0
    np.testing.assert_allclose(agent.torques(ideal), agent.torques(sensed), atol=1e-12)


# -- the zoo agents' encoder servo reads the joint rates by name ------------------------------------

def _named_rates(observation, names):
    return np.asarray(observation, dtype=np.float64)[..., [names.index(f"theta{j}_rate") for j in (1, 2, 3)]]


def test_the_encoder_servo_reads_the_joint_rate_entries_by_name():
    """Every entry different (0, 1, ..., n - 1), so that reading any other entry shows: on the camera
    sensor's 17 values the encoders' rate estimates, on the ideal 18 the joint rates, batched too."""
    from agents.zoo import ENCODER_SERVO_GAIN, joint_rate_estimates, servo_torque
    from f3r_env.env import OBSERVATION_NAMES
    from f3r_env.interfaces import MAX_JOINT_RATE, joint_servo_torque
    from f3r_env.sensing import SENSED_OBSERVATION_NAMES

    command = np.array([0.3, -0.8, 0.5])
    for names in (SENSED_OBSERVATION_NAMES, OBSERVATION_NAMES):
        observation = np.arange(len(names), dtype=np.float64) * 0.01
        expected = _named_rates(observation, names)
        np.testing.assert_array_equal(joint_rate_estimates(observation), expected)
        batch = np.stack([observation, 2 * observation])
        np.testing.assert_array_equal(joint_rate_estimates(batch), np.stack([expected, 2 * expected]))
        np.testing.assert_array_equal(servo_torque(command, observation),
                                      joint_servo_torque(command, expected, MAX_JOINT_RATE, ENCODER_SERVO_GAIN))
    sensed = np.arange(SENSED_SIZE) * 0.01
    assert _named_rates(sensed, SENSED_OBSERVATION_NAMES).tolist() == pytest.approx([0.11, 0.12, 0.13])


def test_the_realistic_zoo_agent_closes_its_servo_on_the_named_encoder_rates():
    """The shipped realistic policy on a camera observation whose every entry differs: its torque is
    the encoder servo's law (its gains and rates) of the policy's command, on the entries named
    theta1_rate, theta2_rate, theta3_rate."""
    from agents.zoo import realistic_agent
    from f3r_env.interfaces import joint_servo_torque
    from f3r_env.sensing import SENSED_OBSERVATION_NAMES

    agent = realistic_agent()
    assert agent.observation_size == SENSED_SIZE and agent.servo is not None
    observation = (np.arange(SENSED_SIZE, dtype=np.float32) - 8.0) * 0.05
    observation[0] = 1.0  # visible
    seen, _ = agent.policy_observation(observation[None], None, np.ones(1, dtype=bool))
    command, _ = agent.model.predict(seen, deterministic=True)
    expected = joint_servo_torque(command[0], _named_rates(observation, SENSED_OBSERVATION_NAMES),
                                  agent.servo["max_joint_rate"], agent.servo["servo_gain"])
    action, _ = agent.predict(observation, None, True)
    np.testing.assert_array_equal(action, expected)
    other = observation.copy()
    other[[SENSED_OBSERVATION_NAMES.index(f"theta{j}_rate") for j in (1, 2, 3)]] = 0.0  # a different torque
    assert not np.array_equal(agent.predict(other, None, True)[0], action)

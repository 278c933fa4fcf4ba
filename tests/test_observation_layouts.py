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

"""``predict(observation, state, episode_start=True)`` with a state passed in starts an episode
afresh: every agent with memory drops it (the proportional law's and the PPO agent's last
joint-rate command, the zoo agent's frame stack, the search wrapper's search and its agent's
state), so that action equals a fresh agent's; with ``episode_start`` False the state is used."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the envs)


def _carried(agent, env_id="Floating3R-v0", seed=3, steps=6, options=None, **kwargs):
    """The observation and the agent's state after ``steps`` steps of an episode."""
    env = gymnasium.make(env_id, **kwargs)
    observation, _ = env.reset(seed=seed, options=options)
    agent.reset(env)
    state = None
    for step in range(steps):
        action, state = agent.predict(observation, state, step == 0)
        observation, *_ = env.step(action)
    env.close()
    return observation, state


def _check_fresh_start(agent, fresh, observation, state):
    started = agent.predict(observation, state, True)[0]
    np.testing.assert_array_equal(started, fresh.predict(observation, None, True)[0])
    np.testing.assert_array_equal(agent.predict(observation, state, np.array([True]))[0], started)  # SB3's flags
    assert not np.array_equal(agent.predict(observation, state, False)[0], started)  # the state matters


def test_the_proportional_law_drops_its_last_command_at_an_episode_start():
    from agents.proportional import ProportionalPointing

    agent = ProportionalPointing()
    observation, state = _carried(agent)
    assert state is not None and np.isfinite(state).all()
    _check_fresh_start(agent, ProportionalPointing(), observation, state)


@pytest.fixture(scope="module")
def realistic():
    from agents.zoo import realistic_agent

    return realistic_agent, realistic_agent()


def test_the_zoo_agent_drops_its_frame_stack_at_an_episode_start(realistic):
    factory, agent = realistic
    assert agent.frame_stack > 1
    observation, state = _carried(agent, "Floating3RCamera-v0", max_initial_pointing_error_deg=25.0)
    assert np.abs(state["stack"][:, :-17]).max() > 0  # earlier observations in the stack
    _check_fresh_start(agent, factory(), observation, state)
    # the memory the agent kept itself (no state passed) is dropped too
    np.testing.assert_array_equal(agent.predict(observation, None, True)[0], factory().predict(observation)[0])
    batch = np.stack([observation, observation])
    stacks = {"stack": np.concatenate([state["stack"], state["stack"]])}
    actions, _ = agent.predict(batch, stacks, np.array([True, False]))
    np.testing.assert_allclose(actions[0], factory().predict(observation)[0], atol=1e-6)  # batched: see above
    np.testing.assert_allclose(actions[1], agent.predict(observation, state, False)[0], atol=1e-6)
    assert not np.allclose(actions[0], actions[1], atol=1e-4)


@pytest.mark.parametrize("visible", [False, True], ids=["searching", "tracking"])
def test_the_search_wrapper_drops_its_search_and_its_agents_state_at_an_episode_start(visible):
    """On the camera: with the target out of view, the search under way (its clock and attitude);
    in view, the wrapped proportional law's last command."""
    from agents.proportional import searching_proportional
    from agents.search import outside_view_target

    agent = searching_proportional()
    options = None
    if not visible:
        probe = gymnasium.make("Floating3RCamera-v0")
        options = {"target": outside_view_target(probe, 5)}
        probe.close()
    observation, state = _carried(agent, "Floating3RCamera-v0", seed=5, steps=12, options=options,
                                  max_initial_pointing_error_deg=10.0)
    assert (observation[0] > 0.5) == visible
    inner, searches, fresh, _ = state
    assert (searches[0] is None) == visible and not (visible and inner is None)
    _check_fresh_start(agent, searching_proportional(), observation, state)


def test_the_pointing_controller_drops_its_feedforward_memory_at_an_episode_start():
    """The privileged controller keeps its memory inside (``state`` passes through): an episode
    start without ``reset(env)`` should drop it too."""
    from agents.pointing import PointingController

    env = gymnasium.make("Floating3R-v0")
    observation, _ = env.reset(seed=3)
    agent = PointingController()
    agent.reset(env)
    for step in range(6):
        action, _ = agent.predict(observation, None, step == 0)
        observation, *_ = env.step(action)
    fresh = PointingController()
    fresh.reset(env)
    np.testing.assert_array_equal(agent.predict(observation, None, True)[0], fresh.predict(observation, None, True)[0])

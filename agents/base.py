"""The one interface every agent implements, shaped like Stable-Baselines3's ``predict``.

The benchmark, the tests and the scripts treat all agents alike::

    agent.reset(env)                      # at each episode start
    action, state = agent.predict(observation, state, episode_start, deterministic=True)

``action`` is the env's normalized action (float32, shape (3,), in [-1, 1]). An agent says what
it is through the class attributes of :class:`Agent` (``privileged``, ``learned``, ``reads``,
``uses_model``, ``batched``), which the benchmark reads as they are. An agent that reads simulator
state beyond the observation sets ``privileged = True``; it gets the env in :meth:`Agent.reset`
and reads ``env.unwrapped`` (``data``, the target) from there.
"""

from __future__ import annotations

import abc
import importlib
import os
import sys
from typing import Any

import numpy as np

__all__ = ["Agent", "load_agent"]


class Agent(abc.ABC):
    """Base class of Floating3R agents.

    Attributes (what the benchmark and the evaluations read, declared here with their defaults; a
    subclass overrides them as class attributes or sets them on the instance):
        name: short label used in tables and figures.
        privileged: True if the agent reads simulator state beyond the observation (the true
            target, the MuJoCo ``data``); False: observation-only.
        learned: True if the agent acts by a trained policy (PPO, an rl-zoo3 run); False: a
            classical law written by hand.
        reads: what it reads, in words, for the report (None: the report says "observation only"
            or "privileged (simulator state)" from ``privileged``).
        uses_model: which model of the robot it uses, in words, for the report (None: not stated).
        batched: True if ``predict`` takes a batch (n, size) of observations of n episodes in
            lockstep, each row with its own state, and returns actions (n, 3); the episode driver
            (:func:`agents.evaluation.run_lockstep`) then steps those episodes together.
    """

    name: str = "agent"
    privileged: bool = False
    learned: bool = False
    reads: str | None = None
    uses_model: str | None = None
    batched: bool = False

    def reset(self, env: Any = None) -> None:  # noqa: B027  (optional hook: most agents keep no episode state)
        """Called at the start of each episode, after ``env.reset``; ``env`` may be None for
        agents that need only the observation."""

    @abc.abstractmethod
    def predict(self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        """The action for ``observation`` and the agent's next recurrent state (None if none)."""


def load_agent(spec: str, **kwargs: Any) -> Agent:
    """An agent from an import path ``"package.module:ClassOrFactory"``, called with ``kwargs``
    (TypeError if it returns anything but an :class:`Agent`).

    The module is imported as usual, or, if no module of that name is importable, from the
    working directory (a ``my_agent.py`` or ``my_package/`` there): the working directory is on
    ``sys.path`` only while that import runs."""
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"agent must be given as 'module:ClassOrFactory', got {spec!r}")
    factory = getattr(_import(module_name), attribute)
    agent = factory(**kwargs)
    if not isinstance(agent, Agent):
        raise TypeError(f"{spec} did not produce an agents.base.Agent (got {type(agent).__name__}): subclass "
                        "agents.base.Agent, which declares what the benchmark reads (name, privileged, learned, "
                        "reads, uses_model, batched)")
    return agent


def _import(module_name: str):
    """``importlib.import_module``, falling back to the working directory for a top-level
    package or module that is not found elsewhere."""
    top = module_name.partition(".")[0]
    try:
        return importlib.import_module(module_name)
    except ModuleNotFoundError as error:
        cwd = os.getcwd()
        if error.name != top or cwd in sys.path:
            raise
    sys.path.insert(0, cwd)
    try:
        return importlib.import_module(module_name)
    finally:
        sys.path.remove(cwd)

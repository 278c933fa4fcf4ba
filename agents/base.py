"""The one interface every agent implements, shaped like Stable-Baselines3's ``predict``.

The benchmark, the tests and the scripts treat all agents alike::

    agent.reset(env)                      # at each episode start
    action, state = agent.predict(observation, state, episode_start, deterministic=True)

``action`` is the env's normalized action (float32, shape (3,), in [-1, 1]). An agent that reads
simulator state beyond the observation sets ``privileged = True``; the benchmark labels it so.
Such an agent gets the env in :meth:`Agent.reset` and reads ``env.unwrapped`` (``data``, the
target) from there.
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

    Attributes (what the benchmark reads; an object that is not an ``Agent`` may leave them out,
    and these defaults apply):
        name: short label used in tables and figures.
        privileged: True if the agent reads simulator state beyond the observation.
        reads: what it reads, in words, for the report (None: "observation" or "privileged state").
        uses_model: which model of the robot it uses, in words (None: not stated).
        batched: True if ``predict`` takes a batch (n, size) of observations of n episodes in
            lockstep, each row with its own state; the benchmark then runs a scenario's episodes
            together.
    """

    name: str = "agent"
    privileged: bool = False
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
    """An agent from an import path ``"package.module:ClassOrFactory"``, called with ``kwargs``.

    The module is imported as usual, or, if no module of that name is importable, from the
    working directory (a ``my_agent.py`` or ``my_package/`` there): the working directory is on
    ``sys.path`` only while that import runs."""
    module_name, sep, attribute = spec.partition(":")
    if not sep or not module_name or not attribute:
        raise ValueError(f"agent must be given as 'module:ClassOrFactory', got {spec!r}")
    factory = getattr(_import(module_name), attribute)
    agent = factory(**kwargs)
    if not callable(getattr(agent, "predict", None)):
        raise TypeError(f"{spec} did not produce an agent with a predict() method")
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

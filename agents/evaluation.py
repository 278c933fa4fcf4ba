"""The one episode loop of the agents' evaluations (torch-free, numpy + gymnasium).

:func:`run_episodes` runs one full episode per seed through the :class:`agents.base.Agent`
interface and records, per episode, the sample times (``info["time"]``, starting with t = 0 from
``reset``) and the pointing angles at those times, the return, divergence, and the largest
action. :func:`agents.ppo.evaluate_agent` (the PPO evaluation and its ``--compare``) and
:func:`agents.pointing.evaluate` (the classical tests and tuning) both use it; every metric taken
from the records is computed by :mod:`f3r_env.metrics` with its constants (the benchmark's
definitions).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from agents.base import Agent

__all__ = ["Episode", "run_episode", "run_episodes", "make_env"]


@dataclasses.dataclass
class Episode:
    """One recorded episode. ``time`` [s] starts at 0 (the reset); ``angle`` [rad] is the pointing
    angle at each time (a diverged step is not recorded)."""

    seed: int
    time: np.ndarray
    angle: np.ndarray
    total_return: float
    diverged: bool
    max_abs_action: float
    finite: bool

    @property
    def angle_deg(self) -> np.ndarray:
        return np.degrees(self.angle)


def make_env(env_id: str = "Floating3R-v0", env_kwargs: dict[str, Any] | None = None):
    import gymnasium

    import f3r_env  # noqa: F401  (registers the env)

    return gymnasium.make(env_id, **(env_kwargs or {}))


def run_episode(agent: Agent, env, seed: int) -> Episode:
    """One episode of ``env`` from ``reset(seed=seed)`` with ``agent`` (deterministic actions)."""
    obs, info = env.reset(seed=int(seed))
    agent.reset(env)
    times, angles = [float(info["time"])], [float(info["pointing_angle"])]
    state, start, total, bad, max_action, finite = None, True, 0.0, False, 0.0, True
    while True:
        action, state = agent.predict(obs, state, start, deterministic=True)
        start = False
        action_array = np.asarray(action, dtype=float)
        finite &= bool(np.all(np.isfinite(action_array)))
        max_action = max(max_action, float(np.max(np.abs(action_array))))
        obs, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        if info.get("diverged"):
            bad = True
        else:
            times.append(float(info["time"]))
            angles.append(float(info["pointing_angle"]))
        if terminated or truncated:
            break
    return Episode(int(seed), np.asarray(times), np.asarray(angles), total, bad,
                   max_action if math.isfinite(max_action) else math.inf, finite)


def run_episodes(agent: Agent, seeds: Sequence[int], env_id: str = "Floating3R-v0",
                 env_kwargs: dict[str, Any] | None = None) -> list[Episode]:
    """:func:`run_episode` for each seed on one env (closed afterwards)."""
    env = make_env(env_id, env_kwargs)
    try:
        return [run_episode(agent, env, seed) for seed in seeds]
    finally:
        env.close()

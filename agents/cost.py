"""Measured per-step cost of each classical agent: microseconds per ``predict`` call.

``python -m agents.cost [--steps N]`` runs each agent in closed loop on the default env
(seeds from 10_000, :data:`f3r_eval.seeds.TUNING`, the classical agents' range) and times only the ``predict`` calls
(``time.perf_counter``), printing a Markdown table: median and mean us per call. The env's
own step time is printed for scale. Results depend on the machine; say which when quoting them.
"""

from __future__ import annotations

import time

import gymnasium
import numpy as np

import f3r_env
from agents.base import Agent
from agents.evaluation import record_episode
from agents.pd import SeedPD
from agents.pointing import PointingController
from f3r_eval.cli import ArgumentParser, int_in
from f3r_eval.seeds import TUNING


class _TimedAgent(Agent):
    """``agent`` with the duration of each ``predict`` call recorded (seconds of ``clock``)."""

    def __init__(self, agent: Agent, clock):
        self.agent, self.clock, self.seconds = agent, clock, []
        self.name, self.privileged, self.learned = agent.name, agent.privileged, agent.learned

    def reset(self, env=None) -> None:
        self.agent.reset(env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        t0 = self.clock()
        out = self.agent.predict(observation, state, episode_start, deterministic)
        self.seconds.append(self.clock() - t0)
        return out


class _TimedSteps(gymnasium.Wrapper):
    """The env with the duration of each ``step`` recorded (seconds of ``clock``)."""

    def __init__(self, env, clock):
        super().__init__(env)
        self.clock, self.seconds = clock, []

    def step(self, action):
        t0 = self.clock()
        out = self.env.step(action)
        self.seconds.append(self.clock() - t0)
        return out


def measure(agent, steps: int = 2000, seed: int = TUNING.start,
            clock=time.perf_counter) -> tuple[np.ndarray, np.ndarray]:
    """Per-call predict times and env.step times [us] over ``steps`` closed-loop steps, timed by
    ``clock`` (seconds; wall-clock by default, ``time.process_time`` for this process's CPU time):
    episodes from ``seed``, ``seed + 1``, ... (:func:`agents.evaluation.record_episode`), the last
    one cut at ``steps`` steps in all."""
    env = f3r_env.make_env()
    timed_agent, timed_env = _TimedAgent(agent, clock), _TimedSteps(env, clock)
    try:
        episode = 0
        while len(timed_env.seconds) < steps:
            record_episode(timed_agent, timed_env, seed + episode, shown=env,
                           max_steps=steps - len(timed_env.seconds))
            episode += 1
    finally:
        env.close()
    return np.asarray(timed_agent.seconds) * 1e6, np.asarray(timed_env.seconds) * 1e6


def main(argv=None) -> int:
    """``python -m agents.cost [--steps N]``: the table (module docstring); returns the exit status."""
    parser = ArgumentParser(prog="python -m agents.cost", description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int_in(1, 10_000_000), default=2000, help="closed-loop steps per agent, in [1, 10000000]")
    args = parser.parse_args(argv)
    print("| agent | privileged | median us/predict | mean us/predict | median us/env.step |")
    print("|-------|------------|-------------------|-----------------|--------------------|")
    for agent in (SeedPD(), PointingController()):
        predict_us, step_us = measure(agent, args.steps)
        print(f"| {agent.name} | {agent.privileged} | {np.median(predict_us):.1f} | {predict_us.mean():.1f} | "
              f"{np.median(step_us):.1f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

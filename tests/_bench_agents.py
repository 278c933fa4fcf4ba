"""Small agents for the benchmark's tests (importable as ``_bench_agents:...`` by worker processes)."""

from __future__ import annotations

import numpy as np

from agents.base import Agent


class ZeroAgent(Agent):
    """No torque at all."""

    name = "zero"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.zeros(3, dtype=np.float32), state


class RandomAgent(Agent):
    """Uniform random torques, seeded from the episode (deterministic given the env's seed)."""

    name = "random"

    def reset(self, env=None):
        seed = int(env.unwrapped.np_random.integers(2**31)) if env is not None else 0
        self.rng = np.random.default_rng(seed)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.rng.uniform(-1, 1, 3).astype(np.float32), state


class LOSAgent(Agent):
    """A crude observation-only pointing law (line-of-sight feedback with rate damping)."""

    name = "los"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        los, rate = observation[0:3], observation[3:6]
        action = np.array([2.0 * los[0] + 1.0 * rate[0], 2.0 * los[1] + 1.0 * rate[1], 0.0])
        return np.clip(action, -1, 1).astype(np.float32), state


class RaisingAgent(Agent):
    """Raises on the 10th step of each episode."""

    name = "raises"

    def reset(self, env=None):
        self.steps = 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.steps += 1
        if self.steps >= 10:
            raise RuntimeError("agent exploded on purpose")
        return np.zeros(3, dtype=np.float32), state


class NaNAgent(Agent):
    """Returns a NaN action (the env refuses it with ValueError)."""

    name = "nan"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return np.full(3, np.nan, dtype=np.float32), state


class PrivilegedZero(Agent):
    """Zero torque, but declared privileged, and checks that it sees the nominal model."""

    name = "privileged-zero"
    privileged = True

    def reset(self, env=None):
        from f3r_env import Params

        self.nominal = env.unwrapped.params == Params()

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if not self.nominal:
            raise RuntimeError("privileged agent was shown the perturbed model")
        return np.zeros(3, dtype=np.float32), state


def broken_factory():
    """A factory that fails while building the agent."""
    raise ImportError("no such policy file")


class DyingAgent(Agent):
    """Kills its worker process outright (as a crashing native library would); refuses to run
    in the main process."""

    name = "dies"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import multiprocessing
        import os

        if multiprocessing.parent_process() is None:
            raise RuntimeError("DyingAgent only dies inside a worker process")
        os._exit(3)


class BatchedLOS(LOSAgent):
    """LOSAgent that also takes batches of observations (the benchmark steps them in lockstep); its
    state counts the calls per row, so a mixed-up row shows."""

    name = "batched-los"
    batched = True

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        observation = np.asarray(observation)
        if observation.ndim == 1:
            return super().predict(observation, state, episode_start, deterministic)
        actions = np.stack([super(BatchedLOS, self).predict(row)[0] for row in observation])
        count = np.zeros(len(observation)) if state is None else np.asarray(state) + 1
        return actions, count


class ActuationLimited(Agent):
    """Privileged: the model-based pointing controller while the env's command delay is at most 2
    steps and its torque saturation at least 0.35 of the limit, no torque at all otherwise; so its
    margins are known: delay 2, saturation 0.35 (if the controller holds every episode there)."""

    name = "limited"
    privileged = True

    def __init__(self):
        from agents.pointing import PointingController

        self.controller = PointingController()

    def reset(self, env=None):
        actuation = env.unwrapped.actuation
        self.works = actuation is None or (actuation.delay_steps <= 2 and min(actuation.torque_saturation) >= 0.35)
        self.controller.reset(env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        if not self.works:
            return np.zeros(3, dtype=np.float32), state
        return self.controller.predict(observation, state, episode_start, deterministic)


class GatedAgent(ZeroAgent):
    """Zero torque, held at the start of each episode until the test lets it go: a run that is
    surely mid-episode while the test acts on it, however fast or slow the machine. The folder
    named by the environment variable ``BENCH_GATE`` is the gate: each episode's reset writes
    ``started-<pid>`` there, and its first step waits until the file ``open`` exists."""

    name = "gated"

    def reset(self, env=None):
        import os
        from pathlib import Path

        self.gate = Path(os.environ["BENCH_GATE"])
        (self.gate / f"started-{os.getpid()}").touch()
        self.waited = False

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        import time

        while not self.waited and not (self.gate / "open").exists():
            time.sleep(0.01)  # polling the gate: no time limit, the test opens it or ends the run
        self.waited = True
        return super().predict(observation, state, episode_start, deterministic)


class LearnedZero(ZeroAgent):
    """No torque, but declared a learned (trained) agent: the report's learned mark."""

    name = "learned-zero"
    learned = True

"""Reading the camera sensor, and a scripted search for a target outside the view.

With ``sensing`` on (``Floating3RCamera-v0``, :mod:`f3r_env.sensing`) the env's observation is
the 17 values of :data:`f3r_env.sensing.SENSED_OBSERVATION_NAMES`: a visibility flag, the
measured image point (x, y) = (error1, error2) and its finite-difference rate, encoder sin/cos and
rate estimates, and the gyro. When the target is not visible the camera says so and gives no
direction at all, so an observation-only agent needs an answer for that case. This module gives
the classical agents (and any other observation-only agent) the same one:

- :func:`sensed_as_ideal`: a sensed observation in the ideal env's 18-value layout, for agents
  that read that layout (the camera-rate layer, the PPO policy): the line of sight rebuilt from
  the image point, ``s = (x, y, 1) / |(x, y, 1)|``, its rate from the image-point rate, and the
  encoder and gyro readings where the true joint state and base rate were. Only a visible target
  has a line of sight: call it only when the flag is 1.
- :class:`SweepSearch`: a slow sweep of joint rates (joint 1 turning at a constant rate, joint 2
  swinging back and forth), held by a proportional joint-rate loop on the encoders' rate
  estimates, until the camera sees the target.
- :class:`Searching`: an agent wrapper: with the ideal observation (18 values) it is the wrapped
  agent exactly; with the sensed one it runs :class:`SweepSearch` while the target is not visible
  and the wrapped agent (fed :func:`sensed_as_ideal` or the sensed observation as it is, as the
  agent needs) while it is. ``predict`` takes one observation or a batch of them.

Nothing here reads the simulator: every agent built this way is observation-only.
"""

from __future__ import annotations

import importlib
import math
from typing import Any

import numpy as np

from agents.base import Agent
from f3r_env.camera_rate import IDEAL_SIZE, SENSED_SIZE, CameraRateLayer, sensed_as_ideal  # re-exported
from f3r_env.checks import scalar
from f3r_env.geometry import rotation_vector_to_matrix as _rotation

__all__ = ["IDEAL_SIZE", "SENSED_SIZE", "sensed_as_ideal", "SweepSearch", "Searching", "OUTSIDE_VIEW_MIN_DEG",
           "outside_view_target"]


class SweepSearch:
    """A scripted search: the camera's optical axis sweeps great circles through the direction the
    search started from, one full turn at ``rate`` about each of ``turns`` axes spaced evenly in
    angle, then again from the first. Together the turns sweep the whole sphere: with the
    640 x 480 px, 60 deg camera (half-extents 37.6 and 30 deg) three turns 60 deg apart leave no
    gap. The first axis turns the camera toward ``toward`` (an image point, e.g. where the target
    was last seen), or about the camera's x axis (the image's wider extent across the sweep).

    The axes are fixed in space, not in the camera (which also rolls as the arm moves): the search
    integrates the camera's attitude since its start from the camera's angular velocity, itself
    from the encoders and the gyro through the nominal model
    (:meth:`agents.pointing.CameraRateLayer.camera_angular_velocity`), and commands the camera
    rate ``rate R^T n`` (``R`` the attitude, ``n`` the turn's axis) through the observation-only
    :class:`agents.pointing.CameraRateLayer` (no line-of-sight or acceleration feed-forward), so
    the base's reaction and tumble are allowed for. Observation-only.

    Args:
        rate: the camera's angular speed during the search [rad/s].
        turns: axes per cycle.
        gain: the pull back onto the great circle [1/s] (the camera rate layer lags the command).
        ctrl_dt: control period [s].
    """

    def __init__(self, rate: float = 2.0, turns: int = 3, gain: float = 6.0, ctrl_dt: float = 0.02):
        self.rate = scalar("rate", rate, low=0.0, low_inclusive=False, high=10.0)
        self.gain = scalar("gain", gain, low=0.0, high=100.0)
        self.turns = int(scalar("turns", turns, low=1.0, high=36.0))
        self.ctrl_dt = scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False)
        self.turn_time = 2.0 * math.pi / self.rate
        self._layer = CameraRateLayer(ctrl_dt=ctrl_dt, sight_feedforward=False, accel_feedforward=False)

    def start(self, toward: tuple[float, float] | None = None) -> list:
        """A new search's state ``[elapsed s, attitude R (3, 3), first axis angle]``."""
        angle = 0.0 if toward is None or (toward[0] == 0.0 and toward[1] == 0.0) else \
            math.atan2(toward[0], -toward[1])
        return [0.0, np.eye(3), angle]

    def axis(self, state) -> np.ndarray:
        """The current turn's axis in the search's start frame (the camera frame when it began)."""
        elapsed, _, first = state
        angle = first + math.pi * (int(elapsed // self.turn_time) % self.turns) / self.turns
        return np.array([math.cos(angle), math.sin(angle), 0.0])

    def action(self, ideal_observation: np.ndarray, state) -> np.ndarray:
        """The normalised action for an observation in the ideal layout (18,) (only the joint
        angles and rates and the gyro are read); advances ``state`` by one control step."""
        attitude = state[1]
        axis = self.axis(state)
        # Along the great circle, plus a correction back onto it (the layer's lag and the roll pull
        # the optical axis off): d(n . z)/dt = w . (z x n) = -k asin(n . z).
        z = attitude[:, 2]
        across = np.cross(z, axis)
        off = math.asin(max(-1.0, min(1.0, float(axis @ z))))
        correction = -self.gain * off * across / max(math.sqrt(float(across @ across)), 1e-9)
        command = attitude.T @ (self.rate * axis + correction)
        action = self._layer.action(ideal_observation, command[:2])[0]
        omega = self._layer.camera_angular_velocity(ideal_observation)  # {4}, rad/s
        state[1] = attitude @ _rotation(omega * self.ctrl_dt)
        state[0] += self.ctrl_dt
        return action


class Searching(Agent):
    """``agent`` with :class:`SweepSearch` while the camera does not see the target.

    With the ideal observation (18 values) this is ``agent`` exactly (same observation, state and
    action). With the sensed observation (17 values): while the visibility flag is 0 the action is
    the search's; while it is 1 it is ``agent``'s, given ``sensed_as_ideal(observation)`` if
    ``converts`` (an agent that reads the ideal layout) or the sensed observation as it is. The
    wrapped agent is called only on the steps where the target is visible, with its own recurrent
    state carried across the search (``episode_start`` True at the first call of an episode).

    ``predict`` takes one observation (17,) / (18,) or a batch (n, ...) with ``episode_start`` per
    row; with a batch, ``agent`` must take batches (``batched``). The state is ``(agent's state,
    each row's search state or None, each row's first-call flag, each row's last image point seen)``.
    A search starts when the target is not visible (at the start, or when it is lost); after a
    loss its first turn heads toward the image point where the target was last seen.

    Args:
        agent: the tracking agent.
        converts: feed it :func:`sensed_as_ideal` (True) or the sensed observation (False).
        search: the search (default :class:`SweepSearch`\\ ()).
        ctrl_dt: the control period [s] (the search's clock).
        batched: ``agent`` takes batches of observations (the benchmark then steps episodes in lockstep).
        reads: what the agent reads, for the benchmark's report.
        uses_model: what model it uses, for the report.
    """

    def __init__(self, agent: Agent, converts: bool, search: SweepSearch | None = None, ctrl_dt: float = 0.02,
                 batched: bool = False, reads: str | None = None, uses_model: str | None = None,
                 fixed_sight: bool = False):
        self.agent = agent
        self.converts = bool(converts)
        self.fixed_sight = bool(fixed_sight)
        self._layer = None
        self.search = SweepSearch() if search is None else search
        self.ctrl_dt = scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False)
        self.batched = bool(batched)
        self.name = agent.name
        self.privileged = agent.privileged
        self.learned = agent.learned
        self.reads = reads if reads is not None else agent.reads
        self.uses_model = uses_model if uses_model is not None else agent.uses_model

    def reset(self, env: Any = None) -> None:
        self.agent.reset(env)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs = np.asarray(observation)
        if obs.shape[-1] == IDEAL_SIZE:
            return self.agent.predict(observation, state, episode_start, deterministic)
        if obs.shape[-1] != SENSED_SIZE:
            raise ValueError(f"observation must have {IDEAL_SIZE} (ideal) or {SENSED_SIZE} (sensed) values, "
                             f"got shape {obs.shape}")
        single = obs.ndim == 1
        rows = obs[None] if single else obs
        n = len(rows)
        start = np.broadcast_to(np.asarray(True if episode_start is None else episode_start, dtype=bool), (n,))
        if state is None:
            state = (None, [None] * n, np.ones(n, dtype=bool), np.zeros((n, 2)))
        inner, searches, fresh, last_seen = state
        searches, fresh, last_seen = list(searches), np.array(fresh, dtype=bool), np.array(last_seen, dtype=float)
        for i in np.flatnonzero(start):
            searches[i], fresh[i], last_seen[i] = None, True, 0.0
        visible = rows[:, 0] > 0.5
        actions = np.zeros((n, 3), dtype=np.float32)
        hidden = np.flatnonzero(~visible)
        plain = sensed_as_ideal(rows) if hidden.size or self.converts else None
        if hidden.size:
            for i in hidden:
                if searches[i] is None:  # lost (or never seen): a new search, first toward where it was
                    searches[i] = self.search.start(None if fresh[i] else tuple(last_seen[i]))
                actions[i] = self.search.action(plain[i], searches[i])
        if visible.any():
            seen = self._convert(plain, visible) if self.converts else rows.astype(np.float64)
            if single:
                action, inner = self.agent.predict(seen[0], inner, bool(fresh[0]), deterministic)
                actions[0] = action
            else:  # the whole batch (rows not visible give an ignored action), so the state keeps its rows
                batch_actions, new_inner = self.agent.predict(seen, inner, fresh & visible, deterministic)
                actions[visible] = np.asarray(batch_actions)[visible]
                inner = _merge_state(inner, new_inner, visible)
            for i in np.flatnonzero(visible):
                searches[i], fresh[i] = None, False
            last_seen[visible] = rows[visible, 1:3]
        new_state = (inner, searches, fresh, last_seen)
        return (actions[0] if single else actions), new_state

    def _convert(self, plain: np.ndarray, visible: np.ndarray) -> np.ndarray:
        """The rows in the ideal layout, ``plain`` (:func:`sensed_as_ideal` of them) or, with
        ``fixed_sight``, with the line of sight's rate of a target fixed in space, ``s x w_c``
        (as :func:`sensed_as_ideal` with ``camera_omega``), from the camera's rate of the visible rows."""
        if not self.fixed_sight:
            return plain
        if self._layer is None:
            self._layer = CameraRateLayer(ctrl_dt=self.ctrl_dt)
        omega = np.zeros((len(plain), 3))
        for i in np.flatnonzero(visible):
            omega[i] = self._layer.camera_angular_velocity(plain[i])
        fixed = plain.copy()
        fixed[:, 3:6] = np.cross(plain[:, 0:3], omega)
        return fixed


def _merge_state(old, new, rows: np.ndarray, axis: int = 0):
    """The batched agent's state with only ``rows`` taken from ``new`` (the others kept): an array
    with a row per episode along ``axis``, or a :class:`agents.zoo.ZooAgent`'s dict (its ``stack``
    (n, ...) by rows, its ``lstm`` tuple of (layers, n, hidden) arrays along axis 1)."""
    if new is None or old is None:
        return new
    if isinstance(new, dict):
        return {key: _merge_state(old.get(key), value, rows, 1 if key == "lstm" else 0) for key, value in new.items()}
    if isinstance(new, tuple):
        return tuple(_merge_state(o, v, rows, axis) for o, v in zip(old, new))
    merged = np.array(old, dtype=float, copy=True)
    index = (slice(None),) * axis + (rows,)
    merged[index] = np.asarray(new)[index]
    return merged


_MOVED = {"searching_pd": "agents.pd:searching_pd", "searching_ppo": "agents.zoo:searching_ppo_v0",
          "searching_zoo_torque": "agents.zoo:searching_zoo_torque",
          "searching_zoo_joint_rate": "agents.zoo:searching_zoo_joint_rate"}
"""The benchmark's factories that lived here, by where they live now (the named agents are
:mod:`agents.registry`'s); ``agents.search:searching_pd`` and the like keep working
(``searching_ppo``: the same policy through :class:`agents.zoo.ZooAgent`)."""


def __getattr__(name: str):
    """The factories of :data:`_MOVED`, from their modules (imported on first use: those modules
    import this one)."""
    if name in _MOVED:
        module, _, attribute = _MOVED[name].partition(":")
        return getattr(importlib.import_module(module), attribute)
    raise AttributeError(f"module 'agents.search' has no attribute {name!r}")


OUTSIDE_VIEW_MIN_DEG = 45.0
"""Smallest angle [deg] between the optical axis and the target for a start "outside the view":
every point of the 640 x 480 px, 60 deg image lies within 43.9 deg of the axis (its corners)."""


def outside_view_target(env: Any, seed: int, min_angle_deg: float = OUTSIDE_VIEW_MIN_DEG) -> tuple[float, ...]:
    """A target position [m, earth frame] outside the camera's view at the start of the episode
    ``env.reset(seed=seed)`` gives: its direction uniform on the sphere less the cap of half-angle
    ``min_angle_deg`` about the optical axis, its distance log-uniform in the env's
    ``target_distance_range``, both drawn from ``seed`` (a stream of its own). Resets ``env``
    once to find the camera's starting pose; reset again with ``options={"target": ...}`` and the
    same seed, the episode starts from the same state (the env draws the state before the target)."""
    env.reset(seed=int(seed))
    base = env.unwrapped
    rng = np.random.default_rng([int(seed), 0x6F757473])  # "outs"
    low, high = base.target_distance_range
    distance = math.exp(rng.uniform(math.log(low), math.log(high)))
    cos_angle = rng.uniform(-1.0, math.cos(math.radians(min_angle_deg)))
    azimuth = rng.uniform(-math.pi, math.pi)
    sin_angle = math.sqrt(max(0.0, 1.0 - cos_angle * cos_angle))
    direction = np.array([sin_angle * math.cos(azimuth), sin_angle * math.sin(azimuth), cos_angle])
    rotation = base.data.site_xmat[base.camera_site_id].reshape(3, 3)
    position = base.data.site_xpos[base.camera_site_id] + distance * (rotation @ direction)
    return tuple(float(x) for x in position)

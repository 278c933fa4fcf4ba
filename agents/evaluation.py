"""The one episode recorder and the one episode result of every evaluation (numpy + gymnasium).

Every evaluation of an agent records its episodes the same way, into :class:`EpisodeResult`:
the sample times (``info["time"]``, t = 0 at the reset) and the pointing angles at those times
(``info["pointing_angle"]``; a diverged step is not recorded), the return, the largest action
and whether every action was finite, and, where asked for, the applied joint torques, the base's
angular velocity, the seed's errors, eye-camera frames and the agent's compute time. The metrics
taken from a result are :mod:`f3r_eval.metrics`' with its constants, one definition for all.

:class:`EpisodeRecorder` does the recording, and one driver steps the envs through it:
:func:`run_lockstep`, an agent (:class:`agents.base.Agent`) on one env per episode, the episodes
in lockstep (one ``predict`` call per step for all of them, for a ``batched`` agent) or a single
episode (a batch of one, the agent called with one observation). Everything else calls it:

- :func:`record_episode`: one episode of one agent in one env: the classical evaluation
  (:func:`run_episodes`, :func:`evaluate_agent`), the tuning scripts, ``python -m agents.pd``.
- :func:`rollout`: one batched policy (``predict``-shaped, e.g. ``ZooAgent.predict``) on one env
  per seed in lockstep: the held-out evaluations of the learning scripts.
- the benchmark (:mod:`f3r_bench.runner`): a batched agent's chunk of episodes in lockstep, any
  other agent's episodes one at a time, with torques, base rate, frames and timing, and its
  failures recorded instead of raised.

Both return :class:`EvaluationSummary` (:func:`summarize_episodes`) where a summary is wanted:
per-episode arrays (final error, success, settling time, steady error, ...) and the statistics
the PPO and classical reports quote. (:func:`f3r_eval.metrics.summarize` is another thing: one
statistic over episodes with its bootstrap confidence interval.)
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time as _time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import mujoco
import numpy as np

from agents.base import Agent
from f3r_env.model import BASE_BODY, JOINTS
from f3r_eval import metrics

__all__ = ["EpisodeResult", "EpisodeRecorder", "run_lockstep", "record_episode", "run_episodes", "rollout",
           "EvaluationSummary",
           "summarize_episodes", "evaluate_agent", "make_env", "FAILED_ANGLE_DEG"]

FAILED_ANGLE_DEG = 180.0
"""The pointing error [deg] a summary counts for an episode that diverged or failed."""


@dataclasses.dataclass
class EpisodeResult:
    """One recorded episode.

    Attributes:
        seed: the ``reset(seed=...)`` the episode was run from (None: reset unseeded, e.g. a seed
            example, whose state the reset options fix).
        time: sample times [s], t = 0 at the reset (one more than the steps that did not diverge).
        angle: the pointing angle [rad] at each time.
        status: ``"ok"`` (ran to its end), ``"diverged"`` (the env reported divergence; the
            episode stops there) or ``"failed"`` (the agent or the env raised; recorded only with
            ``record_episode(..., catch=True)``).
        error: why it diverged or failed (None if ok).
        stage: where it failed: ``"reset"`` (the env's reset) or ``"episode"`` (the agent's reset
            or predict, or the env refusing an action); None otherwise.
        steps: env steps taken.
        ctrl_dt: the env's control period [s] (NaN if the recorder was not given the env).
        total_return: sum of the rewards.
        max_abs_action: largest |action| entry over the finite actions.
        finite_actions: every action the agent returned was finite.
        agent_seconds: wall time in the agent's ``predict`` calls [s] (``timed=True``; else NaN).
        torque: (steps, 3) joint torques applied over each step [N m] (``torques=True``).
        base_omega: (samples, 3) the base's angular velocity in the earth frame [rad/s]
            (``base_rate=True``).
        error1, error2: the seed's tangent errors at each time (``seed_errors=True``).
        frames: ``(t [s], angle [deg], eye image, external image)`` at the asked times
            (``frame_times=...``).
    """

    seed: int | None
    time: np.ndarray
    angle: np.ndarray
    status: str = "ok"
    error: str | None = None
    stage: str | None = None
    steps: int = 0
    ctrl_dt: float = math.nan
    total_return: float = 0.0
    max_abs_action: float = 0.0
    finite_actions: bool = True
    agent_seconds: float = math.nan
    torque: np.ndarray | None = None
    base_omega: np.ndarray | None = None
    error1: np.ndarray | None = None
    error2: np.ndarray | None = None
    frames: list[tuple[float, float, np.ndarray, np.ndarray]] | None = None

    @property
    def completed(self) -> bool:
        """The episode ran to its end (neither diverged nor failed)."""
        return self.status == "ok"

    @property
    def diverged(self) -> bool:
        return self.status == "diverged"

    @property
    def angle_deg(self) -> np.ndarray:
        return np.degrees(self.angle)

    def pointing_metrics(self) -> tuple[float, bool, float, float]:
        """``(final error [deg], success, settling time [s], RMS error over the final window
        [deg])`` (:func:`f3r_eval.metrics.pointing_metrics`); an episode that diverged or failed,
        or has no samples, counts as a failure at :data:`FAILED_ANGLE_DEG`."""
        if not self.completed or len(self.angle) == 0:
            return FAILED_ANGLE_DEG, False, math.inf, FAILED_ANGLE_DEG
        return metrics.pointing_metrics(self.time, angle_deg=self.angle_deg)


class EpisodeRecorder:
    """Records one episode from the reset's ``info`` and each step's action, reward and ``info``.

    Args:
        seed: the episode's seed (recorded as given; None for an unseeded reset).
        env: the env (wrapped or not); read only for the optional records, from ``env.unwrapped``'s
            MuJoCo ``model`` and ``data``.
        torques: record ``data.qfrc_actuator`` of the arm's joints after each step [N m].
        base_rate: record the base's angular velocity in the earth frame at each sample [rad/s].
        seed_errors: record ``info["error1"]``, ``info["error2"]`` at each sample.
    """

    def __init__(self, seed: int | None, env: Any = None, *, torques: bool = False, base_rate: bool = False,
                 seed_errors: bool = False):
        self.seed = None if seed is None else int(seed)
        self.times: list[float] = []
        self.angles: list[float] = []
        self.total_return = 0.0
        self.steps = 0
        self.max_abs_action = 0.0
        self.finite_actions = True
        self.diverged: str | None = None
        self.ctrl_dt = float(getattr(env.unwrapped, "ctrl_dt", math.nan)) if env is not None else math.nan
        self._torques = [] if torques else None
        self._omegas = [] if base_rate else None
        self._errors = ([], []) if seed_errors else None
        if torques or base_rate:
            base = env.unwrapped
            self._data = base.data
            self._dofs = [base.model.joint(name).dofadr[0] for name in JOINTS]
            self._base_body = base.model.body(BASE_BODY).id

    def _sample(self, info: dict[str, Any]) -> None:
        self.times.append(float(info["time"]))
        self.angles.append(float(info["pointing_angle"]))
        if self._omegas is not None:  # qvel[3:6]: the base's angular velocity in its own frame
            self._omegas.append(self._data.xmat[self._base_body].reshape(3, 3) @ self._data.qvel[3:6])
        if self._errors is not None:
            self._errors[0].append(info["error1"])
            self._errors[1].append(info["error2"])

    def start(self, info: dict[str, Any]) -> None:
        """The sample at the reset (its ``info``)."""
        self._sample(info)

    def action(self, action: Any) -> None:
        """The action the agent returned (before the env's step)."""
        magnitude = np.abs(np.asarray(action, dtype=float))
        if np.all(np.isfinite(magnitude)):
            self.max_abs_action = max(self.max_abs_action, float(np.max(magnitude, initial=0.0)))
        else:
            self.finite_actions = False

    def step(self, reward: float, info: dict[str, Any]) -> None:
        """One env step's reward and ``info``; a diverged step records why, and no sample."""
        self.steps += 1
        self.total_return += float(reward)
        if info.get("diverged"):
            self.diverged = str(info.get("divergence", "diverged"))
            return
        self._sample(info)
        if self._torques is not None:
            self._torques.append(self._data.qfrc_actuator[self._dofs].copy())

    def result(self, *, status: str | None = None, error: str | None = None, stage: str | None = None,
               agent_seconds: float = math.nan, frames=None) -> EpisodeResult:
        """The recorded episode (``status`` "diverged" if a step diverged, else ``status`` or "ok")."""
        if status is None:
            status, error = ("diverged", self.diverged) if self.diverged is not None else ("ok", None)
        return EpisodeResult(
            seed=self.seed, time=np.asarray(self.times, dtype=float), angle=np.asarray(self.angles, dtype=float),
            status=status, error=error, stage=stage, steps=self.steps, ctrl_dt=self.ctrl_dt, total_return=self.total_return,
            max_abs_action=self.max_abs_action, finite_actions=self.finite_actions, agent_seconds=agent_seconds,
            torque=None if self._torques is None else np.asarray(self._torques, dtype=float).reshape(-1, 3),
            base_omega=None if self._omegas is None else np.asarray(self._omegas, dtype=float).reshape(-1, 3),
            error1=None if self._errors is None else np.asarray(self._errors[0], dtype=float),
            error2=None if self._errors is None else np.asarray(self._errors[1], dtype=float),
            frames=frames)


def describe(error: BaseException, limit: int = 300) -> str:
    """``"Type: message"``, cut to ``limit`` characters."""
    text = f"{type(error).__name__}: {error}"
    return text if len(text) <= limit else text[:limit - 3] + "..."


class _FrameGrabber:
    """Eye-camera images (the env's ``render()``, target marker placed) and, beside each, the
    external camera's view of the same instant, at the wanted episode times."""

    def __init__(self, env: Any, times: Sequence[float], size: int):
        self.env, self.size = env, size
        self.wanted = sorted(times)
        self.frames: list[tuple[float, float, np.ndarray, np.ndarray]] = []
        self._outside = None

    def __call__(self, info: dict[str, Any]) -> None:
        while self.wanted and info["time"] >= self.wanted[0] - 1e-9:
            self.wanted.pop(0)
            base = self.env.unwrapped
            eye = self.env.render()
            if self._outside is None:
                self._outside = mujoco.Renderer(base.model, self.size, self.size)
            self._outside.update_scene(base.data, camera="external")
            self.frames.append((float(info["time"]), math.degrees(info["pointing_angle"]), eye,
                                self._outside.render().copy()))

    def close(self) -> None:
        if self._outside is not None:
            self._outside.close()


class _Policy(Agent):
    """A ``policy(observations, state, episode_start) -> (actions, state)`` callable (SB3's
    ``predict`` shape without ``deterministic``) as a batched agent, for :func:`rollout`."""

    batched = True

    def __init__(self, policy: Callable[..., tuple[np.ndarray, Any]]):
        self.policy = policy

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.policy(observation, state, episode_start)


def run_lockstep(agent: Agent, envs: Sequence[Any], seeds: Sequence[int | None], *,
                 options: Sequence[dict[str, Any] | None] | None = None, shown: Sequence[Any] | None = None,
                 batch: bool | None = None, torques: bool = False, base_rate: bool = False, seed_errors: bool = False,
                 frame_times: Sequence[float] | None = None, frame_size: int = 160, timed: bool = False,
                 catch: bool = False, max_steps: int | None = None) -> list[EpisodeResult]:
    """The one episode driver: one episode per env, ``envs[i].reset(seed=seeds[i],
    options=options[i])``, then ``agent``'s deterministic actions, each episode recorded
    (:class:`EpisodeRecorder`) until its env terminates, truncates or diverges (or after
    ``max_steps`` steps).

    With ``batch`` (default: ``agent.batched`` and more than one env) the episodes run in lockstep:
    one ``agent.predict(observations (n, ...), state, episode_start (n,))`` call per step for all of
    them (the n episodes whose env was reset), returning actions (n, 3). An episode that ends
    early keeps its row with its last observation and its actions are ignored; the observations
    are one array, updated in place.
    Without it there must be one env, and ``predict`` gets its observation as the env returned it
    and ``episode_start`` True, then False.

    Args:
        agent: reset with ``shown[i]`` (default ``envs[i]``) for each episode, after the envs' resets.
        envs: the envs (left open).
        seeds, options: the resets' (``options`` None: none for any).
        shown: what the agent is shown of each env (e.g. :class:`f3r_eval.wrappers.NominalModelView`).
        batch: step the episodes in lockstep with batched ``predict`` calls (module docstring).
        torques, base_rate, seed_errors: the optional records of :class:`EpisodeRecorder`.
        frame_times: episode times [s] at which to grab eye-camera and external frames (the envs
            must render ``rgb_array`` from the eye camera).
        frame_size: the external frames' width and height [px].
        timed: measure the wall time of the agent's ``predict`` calls (in lockstep, shared evenly
            among the episodes that were reset).
        catch: record an exception of an env's reset (that episode, stage ``"reset"``), or of the
            agent or an env during the episodes (every episode still running, stage
            ``"episode"``), as a ``"failed"`` result instead of raising it (KeyboardInterrupt is
            always raised).
        max_steps: stop each episode after this many steps (None: when its env ends it).

    Returns:
        The episodes, in the order of ``envs``.

    Raises:
        ValueError: more than one env without ``batch``, ``seeds``, ``options`` or ``shown`` not
            one per env, or ``max_steps`` below 1.
    """
    n = len(envs)
    batch = (agent.batched and n > 1) if batch is None else bool(batch)
    options = [None] * n if options is None else list(options)
    shown = list(envs) if shown is None else list(shown)
    if not (len(seeds) == len(options) == len(shown) == n):
        raise ValueError(f"seeds, options and shown must have one entry per env ({n}), got {len(seeds)}, "
                         f"{len(options)} and {len(shown)}")
    if n > 1 and not batch:
        raise ValueError(f"{n} envs without batch: an agent that does not take batches runs one episode at a time")
    if max_steps is not None and max_steps < 1:
        raise ValueError(f"max_steps must be at least 1 (or None), got {max_steps}")
    recorders = [EpisodeRecorder(seed, env, torques=torques, base_rate=base_rate, seed_errors=seed_errors)
                 for seed, env in zip(seeds, envs)]
    grabs = [_FrameGrabber(env, frame_times, frame_size) if frame_times is not None else None for env in envs]
    failed: dict[int, tuple[str, str]] = {}  # row -> (error, stage)
    clock = _time.perf_counter
    agent_seconds = 0.0
    try:
        rows, first = [], []  # the episodes that were reset, and their first observations
        for i, (env, seed, option) in enumerate(zip(envs, seeds, options)):
            try:
                observation, info = env.reset(seed=None if seed is None else int(seed), options=option)
            except BaseException as error:  # an env may fail any way it likes (SystemExit included)
                if not catch or isinstance(error, KeyboardInterrupt):
                    raise
                failed[i] = (describe(error), "reset")
                continue
            recorders[i].start(info)
            rows.append(i)
            first.append((observation, info))
        active = np.ones(len(rows), dtype=bool)  # per episode that was reset (its row k is env rows[k])
        try:
            for i, (_, info) in zip(rows, first):
                if grabs[i] is not None:
                    grabs[i](info)
                agent.reset(shown[i])
            first = [observation for observation, _ in first]
            if batch and rows:
                observations = np.stack(first)
                start, ongoing = np.ones(len(rows), dtype=bool), np.zeros(len(rows), dtype=bool)
            else:
                observations, start = (first[0] if rows else None), True
            state = None
            while active.any():
                if timed:
                    started = clock()
                    actions, state = agent.predict(observations, state, start, deterministic=True)
                    agent_seconds += clock() - started
                else:
                    actions, state = agent.predict(observations, state, start, deterministic=True)
                if batch:
                    start = ongoing
                    actions = np.asarray(actions)
                else:
                    start = False
                for k in np.flatnonzero(active):
                    i = rows[k]
                    recorder = recorders[i]
                    action = actions[k] if batch else actions
                    recorder.action(action)
                    observation, reward, terminated, truncated, info = envs[i].step(action)
                    recorder.step(reward, info)
                    if recorder.diverged is not None:
                        active[k] = False
                        continue
                    if batch:
                        observations[k] = observation
                    else:
                        observations = observation
                    if grabs[i] is not None:
                        grabs[i](info)
                    if terminated or truncated or (max_steps is not None and recorder.steps >= max_steps):
                        active[k] = False
        except BaseException as error:  # an agent may fail any way it likes (SystemExit included)
            if not catch or isinstance(error, KeyboardInterrupt):
                raise
            for k in np.flatnonzero(active):
                failed[rows[k]] = (describe(error), "episode")
        share = agent_seconds / max(len(rows), 1) if timed else math.nan
    finally:
        for grab in grabs:
            if grab is not None:
                grab.close()
    results = []
    for i, recorder in enumerate(recorders):
        error, stage = failed.get(i, (None, None))
        results.append(recorder.result(status=None if stage is None else "failed", error=error, stage=stage,
                                       agent_seconds=share, frames=None if grabs[i] is None else grabs[i].frames))
    return results


def record_episode(agent: Agent, env: Any, seed: int | None, *, options: dict[str, Any] | None = None,
                   shown: Any = None, torques: bool = False, base_rate: bool = False, seed_errors: bool = False,
                   frame_times: Sequence[float] | None = None, frame_size: int = 160, timed: bool = False,
                   catch: bool = False, max_steps: int | None = None) -> EpisodeResult:
    """One episode of ``env`` from ``reset(seed=seed, options=options)`` with ``agent``'s
    deterministic actions: :func:`run_lockstep` with one env and no batch (the agent gets one
    observation per call), its arguments as there (``shown``: what the agent is shown of ``env``)."""
    return run_lockstep(agent, [env], [seed], options=[options], shown=[env if shown is None else shown], batch=False,
                        torques=torques, base_rate=base_rate, seed_errors=seed_errors, frame_times=frame_times,
                        frame_size=frame_size, timed=timed, catch=catch, max_steps=max_steps)[0]


def make_env(env_id: str = "Floating3R-v0", env_kwargs: dict[str, Any] | None = None):
    """``gymnasium.make(env_id, **env_kwargs)`` with Floating3R registered (by ``import f3r_env``)."""
    return gymnasium.make(env_id, **(env_kwargs or {}))


def run_episodes(agent: Agent, seeds: Sequence[int], env_id: str = "Floating3R-v0",
                 env_kwargs: dict[str, Any] | None = None) -> list[EpisodeResult]:
    """:func:`record_episode` for each seed on one env (closed afterwards)."""
    env = make_env(env_id, env_kwargs)
    try:
        return [record_episode(agent, env, seed) for seed in seeds]
    finally:
        env.close()


def rollout(policy: Callable[..., tuple[np.ndarray, Any]], seeds: Sequence[int], env_id: str = "Floating3R-v0",
            env_kwargs: dict[str, Any] | None = None, envs: list | None = None) -> EvaluationSummary:
    """One episode per seed, all in lockstep (:func:`run_lockstep` with ``batch``), with
    ``policy(observations, state, episode_start) -> (actions, state)`` shaped like SB3's
    ``predict`` (e.g. ``ZooAgent.predict``): a batch of observations (n, size), the recurrent
    state (None, or what the policy returned) and a bool per episode, to a batch of actions (n, 3)
    and the next state; an episode that ended keeps its row, its actions ignored. ``envs`` may
    pass ready-made envs to reuse (one per seed, left open); envs made here are closed at the end."""
    seeds = [int(s) for s in seeds]
    own = envs is None
    envs = [make_env(env_id, env_kwargs) for _ in seeds] if own else envs
    try:
        episodes = run_lockstep(_Policy(policy), envs, seeds, batch=True)
    finally:
        if own:
            for env in envs:
                env.close()
    return summarize_episodes(episodes)


@dataclasses.dataclass(frozen=True)
class EvaluationSummary:
    """Episodes and their per-episode metrics (angles in degrees; :meth:`EpisodeResult.pointing_metrics`:
    a diverged or failed episode counts as a failure at 180 deg), with the statistics the
    evaluations report."""

    episodes: tuple[EpisodeResult, ...]

    @functools.cached_property
    def _columns(self) -> tuple[np.ndarray, ...]:
        rows = [episode.pointing_metrics() for episode in self.episodes]
        final, held, settle, steady = zip(*rows) if rows else ((), (), (), ())
        return (np.asarray(final, dtype=float), np.asarray(held, dtype=bool), np.asarray(settle, dtype=float),
                np.asarray(steady, dtype=float))

    @property
    def seeds(self) -> list[int]:
        return [episode.seed for episode in self.episodes]

    @property
    def final_error_deg(self) -> np.ndarray:
        """The pointing angle at each episode's end [deg] (:func:`f3r_eval.metrics.final_value`)."""
        return self._columns[0]

    @property
    def held(self) -> np.ndarray:
        """Success per episode (:func:`f3r_eval.metrics.success`: reached and held)."""
        return self._columns[1]

    @property
    def settle_time_s(self) -> np.ndarray:
        """Settling time per episode [s] (:func:`f3r_eval.metrics.settling_time`; inf if never)."""
        return self._columns[2]

    @property
    def steady_error_deg(self) -> np.ndarray:
        """RMS pointing angle over the final window per episode [deg] (:func:`f3r_eval.metrics.rms_over_window`)."""
        return self._columns[3]

    @property
    def returns(self) -> np.ndarray:
        return np.array([episode.total_return for episode in self.episodes], dtype=float)

    @property
    def diverged(self) -> np.ndarray:
        return np.array([episode.diverged for episode in self.episodes], dtype=bool)

    @property
    def max_abs_action(self) -> np.ndarray:
        return np.array([episode.max_abs_action for episode in self.episodes], dtype=float)

    @property
    def healthy(self) -> np.ndarray:
        """Every action finite and the episode ran to its end, per episode."""
        return np.array([episode.finite_actions and episode.completed for episode in self.episodes], dtype=bool)

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.held))

    @property
    def median_final_error_deg(self) -> float:
        return float(np.median(self.final_error_deg))

    @property
    def median_steady_error_deg(self) -> float:
        return float(np.median(self.steady_error_deg))

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    def as_dict(self) -> dict[str, Any]:
        """The summary statistics (the PPO evaluation's JSON)."""
        return {
            "episodes": len(self.episodes), "seed_first": int(self.seeds[0]), "seed_last": int(self.seeds[-1]),
            "success_rate": self.success_rate,
            "median_final_error_deg": self.median_final_error_deg,
            "p90_final_error_deg": float(np.percentile(self.final_error_deg, 90)),
            "mean_final_error_deg": float(np.mean(self.final_error_deg)),
            "median_steady_error_deg": self.median_steady_error_deg,
            "mean_return": self.mean_return,
            "median_settle_time_s": float(np.median(self.settle_time_s)),
            "p90_settle_time_s": _percentile_with_inf(self.settle_time_s, 90),
            "diverged": int(np.sum(self.diverged)),
        }


def _percentile_with_inf(values: np.ndarray, q: float) -> float:
    """``np.percentile`` where values may be inf (never settled): inf, not NaN, when it lands there."""
    with np.errstate(invalid="ignore"):
        value = float(np.percentile(values, q))
    return math.inf if math.isnan(value) else value


def summarize_episodes(episodes: Sequence[EpisodeResult]) -> EvaluationSummary:
    """The :class:`EvaluationSummary` of recorded episodes (refuses none: a summary of no
    episodes has no statistics)."""
    if len(episodes) == 0:
        raise ValueError("no episodes to summarize")
    return EvaluationSummary(tuple(episodes))


def evaluate_agent(agent: Agent, seeds: Sequence[int], env_id: str = "Floating3R-v0",
                   env_kwargs: dict[str, Any] | None = None) -> EvaluationSummary:
    """One episode per seed through the common Agent interface (any agent, privileged ones too):
    :func:`run_episodes`, summarized."""
    return summarize_episodes(run_episodes(agent, seeds, env_id, env_kwargs))

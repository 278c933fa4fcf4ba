"""The benchmark's episodes: one episode of one agent, the tasks, and the worker processes.

A task is a chunk of episodes of one agent on one scenario (or the frame strip's one episode).
Tasks run in worker processes (``spawn``: no GL context or torch state shared), every episode
run by the one episode driver, :func:`agents.evaluation.run_lockstep`, as an
:class:`agents.evaluation.EpisodeResult`: an agent that takes batches of observations (its
attribute ``batched``, e.g. the PPO agent) runs a chunk's episodes in lockstep (:func:`run_batch`:
one forward pass per step for all of them), any other one episode at a time (:func:`run_episode`),
with the same records. An agent that cannot be built, raises, or returns an
action the env refuses fails only the episodes concerned; a worker that dies fails only its task
(the tasks in flight beside it are run again, each in a process of its own). The workers ignore
SIGINT: a run is stopped by its main process (Ctrl-C, or the signals :mod:`f3r_bench.cli` turns
into KeyboardInterrupt), which then ends every worker before it returns (:func:`execute`), so
none is left running. On a Ray cluster (``--ray``) the same tasks run as Ray tasks instead
(:mod:`f3r_bench.ray_pool`).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
import signal
import sys
from concurrent.futures.process import BrokenProcessPool
from typing import Any

import numpy as np

from agents.evaluation import EpisodeResult, describe, run_lockstep
from f3r_bench.config import Config
from f3r_bench.scenarios import (
    BENCHMARK_SCENARIOS,
    CAMERA_PROPERTY_SWEEPS,
    FRAME_SCENARIO,
    FRAME_TIMES,
    ScenarioSpec,
    acting_track,
    episode_seeds,
    perturbed_params,
    reset_options,
)

__all__ = ["BATCH", "SWEEP_STOP_AFTER", "run_episode", "run_batch", "run_task", "build_tasks", "task_size", "execute",
           "failed_episode"]

BATCH = 10
"""Episodes per task, and per lockstep batch of a batched agent."""
SWEEP_STOP_AFTER = 2
"""A margin sweep stops after this many settings in a row below the margin's success rate."""

_AGENTS: dict[str, Any] = {}  # per process: import path -> agent, or the error message of its failure
_NOMINAL_MODEL: dict[float, Any] = {}


def _get_agent(spec: str):
    """The agent for ``spec`` (built once per process); raises RuntimeError if it cannot be built."""
    if spec not in _AGENTS:
        try:
            from agents.base import load_agent

            _AGENTS[spec] = load_agent(spec)
        except BaseException as error:  # noqa: BLE001  (an agent's import may fail any way it likes)
            if isinstance(error, KeyboardInterrupt):
                raise
            _AGENTS[spec] = f"could not load {spec}: {type(error).__name__}: {error}"
    agent = _AGENTS[spec]
    if isinstance(agent, str):
        raise RuntimeError(agent)
    return agent


def _make_env(spec: ScenarioSpec, seed: int, render: bool = False, size: int = 160):
    """The env of one episode, and what the agent is shown of it."""
    import gymnasium

    import f3r_env  # noqa: F401  (registers Floating3R-v0)
    from f3r_eval.wrappers import BaseImpulse, NominalModelView

    kwargs = dict(spec.env_kwargs)
    if spec.mismatch > 0:
        kwargs["params"] = perturbed_params(seed, spec.mismatch)[0]
    if render:
        kwargs.update(render_mode="rgb_array", width=size, height=size, camera_name="eye")
    env = gymnasium.make(spec.env_id, **kwargs)
    if spec.impulse is not None:
        env = BaseImpulse(env, **spec.impulse)
    shown = env
    if spec.mismatch > 0:
        sim_dt = env.unwrapped.sim_dt
        if sim_dt not in _NOMINAL_MODEL:
            from f3r_env.model import build_model

            _NOMINAL_MODEL[sim_dt] = build_model(None, sim_dt=sim_dt)
        shown = NominalModelView(env, model=_NOMINAL_MODEL[sim_dt])
    return env, shown


def failed_episode(seed: int, message: str, stage: str) -> EpisodeResult:
    """An episode that never ran (the agent could not be built, its worker died, ...)."""
    return EpisodeResult(seed=int(seed), time=np.zeros(0), angle=np.zeros(0), status="failed", error=message,
                         stage=stage)


def run_episode(agent: Any, spec: ScenarioSpec, seed: int, frame_times=None, frame_size: int = 160) -> EpisodeResult:
    """One episode of ``agent`` on ``spec`` from ``seed`` (:func:`agents.evaluation.run_lockstep`,
    a batch of one: the agent gets one observation per call): the pointing angle, torques and the
    base's rate recorded (the seed's errors too for ``spec.full_traces``), the agent's compute time
    measured; with ``frame_times``, eye-camera frames at those times. A failure of the scenario's
    set-up (stage ``"scenario"``) or during the episode (stage ``"episode"``) is recorded, not
    raised."""
    return _run_episodes(agent, spec, [seed], batch=False, frame_times=frame_times, frame_size=frame_size)[0]


def run_batch(agent: Any, spec: ScenarioSpec, seeds: list[int]) -> list[EpisodeResult]:
    """The episodes of ``seeds`` on ``spec`` in lockstep with a batched ``agent`` (its ``predict``
    takes observations (n, ...), a state and ``episode_start`` (n,), and returns actions (n, 3);
    :func:`agents.evaluation.run_lockstep`): the same records as :func:`run_episode`, the agent's
    time per step shared evenly among the episodes. An episode that ends early (it diverged) keeps
    its row in the batch with its last observation and its actions ignored. A scenario set-up that
    fails fails its episode; an agent that raises fails the episodes still running."""
    return _run_episodes(agent, spec, seeds, batch=True)


def _run_episodes(agent: Any, spec: ScenarioSpec, seeds: list[int], batch: bool, frame_times=None,
                  frame_size: int = 160) -> list[EpisodeResult]:
    """The episodes of ``seeds`` on ``spec``: each one's env and reset options made (a failure
    there fails that episode, stage ``"scenario"``), then :func:`agents.evaluation.run_lockstep`
    on those that were made, failures recorded; the envs closed at the end."""
    results: dict[int, EpisodeResult] = {}
    envs, made = [], []  # every env made (to close), and (seed, env, view, options) of the ready ones
    try:
        for seed in seeds:
            try:
                env, view = _make_env(spec, seed, render=frame_times is not None, size=frame_size)
            except BaseException as error:  # noqa: BLE001
                if isinstance(error, KeyboardInterrupt):
                    raise
                results[seed] = failed_episode(seed, f"scenario set-up: {describe(error)}", "scenario")
                continue
            envs.append(env)
            try:
                options = reset_options(spec, env, seed)
            except BaseException as error:  # noqa: BLE001
                if isinstance(error, KeyboardInterrupt):
                    raise
                results[seed] = failed_episode(seed, f"scenario set-up: {describe(error)}", "scenario")
                continue
            made.append((seed, env, view, options))
        if made:
            seeds_made, envs_made, views, options = zip(*made)
            episodes = run_lockstep(agent, envs_made, seeds_made, options=options, shown=views, batch=batch,
                                    torques=True, base_rate=True, seed_errors=spec.full_traces,
                                    frame_times=frame_times, frame_size=frame_size, timed=True, catch=True)
            for seed, episode in zip(seeds_made, episodes):
                if episode.stage == "reset":
                    episode.error, episode.stage = f"scenario set-up: {episode.error}", "scenario"
                results[seed] = episode
    finally:
        for env in envs:
            env.close()
    return [results[seed] for seed in seeds]


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """A chunk of episodes of one agent on one scenario (what a worker process runs): the task
    with its ``episodes`` and what the agent says of itself (:class:`agents.base.Agent`'s
    ``name``, ``privileged``, ``learned``, ``reads``, ``uses_model`` as ``agent_name``,
    ``privileged``, ``learned``, ``reads``, ``model``) or why it could not be built (``load_error``)."""
    seeds = task["seeds"]
    try:
        agent = _get_agent(task["agent_spec"])
    except RuntimeError as error:
        episodes = [failed_episode(s, str(error), "load") for s in seeds]
        if task["kind"] == "sweep":  # its first setting failed: the sweep ends there
            return {**task, "load_error": str(error), "sweep_episodes": [(task["scenarios"][0].name, episodes)]}
        return {**task, "load_error": str(error), "episodes": episodes}
    about = {"agent_name": str(agent.name), "privileged": bool(agent.privileged), "learned": bool(agent.learned),
             "reads": agent.reads or None, "model": agent.uses_model or None}
    if task["kind"] == "frames":
        episodes = [run_episode(agent, task["scenario"], seeds[0], frame_times=task["frame_times"],
                                frame_size=task.get("frame_size", 160))]
    elif task["kind"] == "sweep":
        if agent.privileged and task["sweep"] in CAMERA_PROPERTY_SWEEPS:  # it does not read the camera: not run
            return {**task, **about, "sweep_episodes": []}
        return {**task, **about, "sweep_episodes": _run_sweep(agent, task["scenarios"], seeds)}
    else:
        episodes = _run_seeds(agent, task["scenario"], seeds)
    return {**task, **about, "episodes": episodes}


def _run_seeds(agent: Any, spec: ScenarioSpec, seeds: list[int]) -> list[EpisodeResult]:
    """The episodes of ``seeds``: a batched agent in lockstep, in batches of :data:`BATCH` aligned
    on the scenario's seed list (so the batches are the same whatever the number of workers);
    every other one episode at a time."""
    if agent.batched and len(seeds) > 1:
        return [episode for i in range(0, len(seeds), BATCH) for episode in run_batch(agent, spec, seeds[i:i + BATCH])]
    return [run_episode(agent, spec, seed) for seed in seeds]


def _run_sweep(agent: Any, specs: list[ScenarioSpec], seeds: list[int]) -> list[tuple[str, list[EpisodeResult]]]:
    """A margin sweep's settings in order (mildest first) on the same seeds, stopping once
    :data:`SWEEP_STOP_AFTER` settings in a row fall below the margin's success rate (the margin
    cannot be beyond them)."""
    from f3r_bench.scenarios import MARGIN_SUCCESS

    done, below = [], 0
    for spec in specs:
        episodes = _run_seeds(agent, spec, seeds)
        done.append((spec.name, episodes))
        rate = float(np.mean([episode.pointing_metrics()[1] for episode in episodes])) if episodes else 0.0
        below = below + 1 if rate < MARGIN_SUCCESS - 1e-12 else 0
        if below >= SWEEP_STOP_AFTER:
            break
    return done


def build_tasks(config: Config) -> list[dict[str, Any]]:
    """The run's tasks: first each agent's margin sweeps (one task per sweep: its settings in
    order on the same seeds, :func:`_run_sweep`), then every agent gets the same seeds on each
    scenario (one list per scenario), in chunks of :data:`BATCH` episodes (the batched agents'
    batches); then one frame-strip episode per agent. An agent gets only the tracks it acts on
    (:meth:`f3r_bench.config.Config.acts_on`)."""
    tasks = []
    scenarios = config.all_scenarios()
    seeds_of = {spec.name: episode_seeds(spec, config.episodes_of(spec), config.base_seed) for spec in scenarios}
    sweeps: dict[str, list[ScenarioSpec]] = {}
    for spec in scenarios:
        if spec.track == "margins":
            sweeps.setdefault(spec.sweep[0], []).append(spec)
    for label, agent_spec in config.agents:  # the sweeps first: the longest tasks
        for quantity, specs in sweeps.items():
            if not config.acts_on(agent_spec, acting_track(specs[0])):  # the camera's sweeps: the realistic track's
                continue
            tasks.append({"kind": "sweep", "agent": label, "agent_spec": agent_spec, "sweep": quantity,
                          "scenarios": specs, "seeds": seeds_of[specs[0].name]})
    for label, agent_spec in config.agents:
        for spec in scenarios:
            if spec.track == "margins" or not config.acts_on(agent_spec, spec.track):
                continue
            seeds = seeds_of[spec.name]
            for i in range(0, len(seeds), BATCH):
                tasks.append({"kind": "episodes", "agent": label, "agent_spec": agent_spec, "scenario": spec,
                              "seeds": seeds[i:i + BATCH]})
    if config.frames:
        frame_spec = next(s for s in BENCHMARK_SCENARIOS if s.name == FRAME_SCENARIO)
        for label, agent_spec in config.agents:
            if not config.acts_on(agent_spec, frame_spec.track):
                continue
            tasks.append({"kind": "frames", "agent": label, "agent_spec": agent_spec, "scenario": frame_spec,
                          "seeds": episode_seeds(frame_spec, 1, config.base_seed), "frame_times": FRAME_TIMES})
    return tasks


def _failed_task(task: dict[str, Any], message: str) -> dict[str, Any]:
    episodes = [failed_episode(s, message, "worker") for s in task["seeds"]]
    if task["kind"] == "sweep":  # its first setting failed: the sweep ends there
        return {**task, "sweep_episodes": [(task["scenarios"][0].name, episodes)]}
    return {**task, "episodes": episodes}


def task_size(task: dict[str, Any]) -> int:
    """The episodes a task may run (a sweep's every setting)."""
    return len(task["seeds"]) * (len(task["scenarios"]) if task["kind"] == "sweep" else 1)


def _ignore_sigint() -> None:
    """A worker's initializer: Ctrl-C reaches the whole process group, but only the main process
    acts on it (it stops the workers itself, :func:`_stop_workers`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _pool(workers: int, context) -> concurrent.futures.ProcessPoolExecutor:
    return concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_ignore_sigint)


def _stop_workers(pool: concurrent.futures.ProcessPoolExecutor) -> None:
    """End the pool's worker processes now (the run was interrupted): the tasks not started are
    cancelled, the ones in flight dropped, and every worker is gone when this returns."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # no public way before Python 3.14
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(5)
        if process.is_alive():
            process.kill()
            process.join()


def _run_isolated(task: dict[str, Any], context) -> dict[str, Any]:
    """One task in a worker process of its own: if that process dies, only this task fails."""
    with _pool(1, context) as pool:
        try:
            return pool.submit(run_task, task).result()
        except KeyboardInterrupt:
            _stop_workers(pool)
            raise
        except Exception as error:  # noqa: BLE001  (BrokenProcessPool: the task killed its worker)
            return _failed_task(task, f"worker failed: {describe(error)}")


def _run_phases(pool, phases: list[list[dict[str, Any]]], done: list[dict[str, Any]], lost: list[dict[str, Any]],
                bar) -> None:
    """Each phase's tasks in ``pool``, one phase after the other: the results into ``done``, the
    tasks of a pool that a dying worker broke into ``lost``."""
    for phase in phases:
        futures = {}
        for task in phase:
            try:
                futures[pool.submit(run_task, task)] = task
            except BrokenProcessPool:  # broken in the previous phase
                lost.append(task)
        for future in concurrent.futures.as_completed(futures):
            task = futures[future]
            try:
                done.append(future.result())
            except BrokenProcessPool:
                lost.append(task)
                continue
            except Exception as error:  # noqa: BLE001
                done.append(_failed_task(task, f"task failed: {describe(error)}"))
            bar.update(task_size(task))


def execute(tasks: list[dict[str, Any]], workers: int, progress: bool, on_ray: bool = False) -> list[dict[str, Any]]:
    """Run the tasks, in ``workers`` processes (1: in this process); a task whose worker dies is
    reported as failed, and the tasks that were in flight beside it are run again on their own.
    Interrupted (KeyboardInterrupt in this process), it ends every worker before raising again.
    ``on_ray``: as Ray tasks instead, on the Ray this process is connected to
    (:func:`f3r_bench.ray_pool.cluster`; ``workers`` is not used, the cluster's CPUs are), by
    :func:`f3r_bench.ray_pool.run_phases`.

    The frame-rendering tasks go last, once every episode is in: a renderer that brings its
    worker down (a missing GL driver can) costs the frame strip only."""
    from tqdm import tqdm

    phases = [[t for t in tasks if t["kind"] != "frames"], [t for t in tasks if t["kind"] == "frames"]]
    total = sum(task_size(t) for t in tasks)
    bar = tqdm(total=total, unit="episode", desc="benchmark", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    done: list[dict[str, Any]] = []
    try:
        if on_ray:
            from f3r_bench import ray_pool

            ray_pool.run_phases(phases, done, bar)
            return done
        if workers <= 1:
            for task in phases[0] + phases[1]:
                try:
                    done.append(run_task(task))
                except Exception as error:  # noqa: BLE001
                    done.append(_failed_task(task, f"task failed: {describe(error)}"))
                bar.update(task_size(task))
            return done
        context = multiprocessing.get_context("spawn")  # no state (GL contexts, torch) shared with workers
        lost: list[dict[str, Any]] = []  # tasks of a pool that a dying worker broke
        with _pool(workers, context) as pool:
            try:
                _run_phases(pool, phases, done, lost, bar)
            except KeyboardInterrupt:
                _stop_workers(pool)
                raise
        # A dying worker takes every task in flight in its pool down with it: run each of those
        # again in a process of its own, so only the task that kills its process fails.
        for task in lost:
            done.append(_run_isolated(task, context))
            bar.update(task_size(task))
        return done
    finally:
        bar.close()

#!/usr/bin/env python
"""Benchmark: learned (PPO) against classical (PD, model-based) pointing on Floating3R.

Runs every agent on a suite of scenarios, episodes in parallel, and writes a report a person can
look at: ``results/benchmark.md`` (tables), ``results/benchmark.json`` (the same numbers, plus
every episode), and figures in ``results/figures/``. No arguments are needed::

    python benchmark.py                          # the default run (<= 3 min on 2 CPU cores)
    python benchmark.py --list                   # scenarios and default agents
    python benchmark.py --episodes 100 --scenarios acquisition,tumbling --agents pd,ppo
    python benchmark.py --agents pd,mine=my_package.my_module:MyAgent --out /tmp/bench

Agents are looked up by name in :data:`DEFAULT_AGENTS` (import paths, imported lazily in the
worker processes) or given as ``module:Factory`` (optionally ``label=module:Factory``); the
factory is called with no arguments and must return an :class:`agents.base.Agent`. An agent that
cannot be imported or built, raises, or returns an invalid action (NaN) is reported as failed
for the episodes concerned; the rest of the benchmark still runs and is written.

Seeds: episode ``i`` of scenario number ``k`` (in :data:`SCENARIOS` order) uses seed
``base_seed + 100_000 k + i``, ``base_seed`` = 1_000_000: disjoint from PPO training and its
periodic evaluation (< 1_000_000) and from the classical controllers' tuning seeds
(10_000-10_999). Every agent sees the same episodes.

Metrics are defined in :mod:`f3r_env.metrics`.
"""

from __future__ import annotations

import argparse
import concurrent.futures
from concurrent.futures.process import BrokenProcessPool
import dataclasses
import datetime
import json
import math
import multiprocessing
import os
import platform
import subprocess
import sys
import time
import zlib
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering of the eye-camera frames
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one thread per worker process: the workers are the parallelism

import numpy as np

ROOT = Path(__file__).resolve().parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from f3r_env import metrics  # noqa: E402  (after the environment variables above)
from f3r_env.machine import atomic_write, atomic_write_text, machine_info  # noqa: E402

__all__ = ["ScenarioSpec", "SCENARIOS", "DEFAULT_AGENTS", "BASE_SEED", "SEED_BLOCK", "Config",
           "run_benchmark", "main"]

BASE_SEED = 1_000_000
SEED_BLOCK = 100_000
DEFAULT_EPISODES = 40
DEFAULT_OUT = ROOT / "results"

DEFAULT_AGENTS: dict[str, str] = {
    "pd": "agents.pd:SeedPD",
    "pointing": "agents.pointing:PointingController",
    "ppo": "agents.ppo:PPOAgent",
}
"""The agents a run uses when none are named: label -> import path ``module:Factory``."""


# -- scenarios -------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class ScenarioSpec:
    """One benchmark scenario.

    Attributes:
        name: short label (tables, figures, ``--scenarios``).
        description: one line for the report.
        env_kwargs: keyword arguments of ``gymnasium.make("Floating3R-v0", ...)``.
        reset_options: ``env.reset(options=...)``, e.g. ``{"scenario": "seed-example-1"}``.
        episodes: fixed number of episodes (1 for the deterministic seed examples), or None for
            the run's ``--episodes``.
        mismatch: if > 0, each episode's masses, inertias and lengths are scaled by factors drawn
            uniformly in [1 - mismatch, 1 + mismatch] from the episode seed; agents are shown
            the nominal model (:class:`f3r_env.wrappers.NominalModelView`).
        impulse: keyword arguments of :class:`f3r_env.wrappers.BaseImpulse`, or None.
        full_traces: keep error1/error2/torque traces (for the seed's closed-loop figures).
    """

    name: str
    description: str
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    reset_options: dict[str, Any] | None = None
    episodes: int | None = None
    mismatch: float = 0.0
    impulse: dict[str, Any] | None = None
    full_traces: bool = False


_IN_VIEW = {"max_initial_pointing_error_deg": 20.0}  # start with the target in the eye's 60 deg view

SCENARIOS: tuple[ScenarioSpec, ...] = (
    ScenarioSpec("seed-example-1", "the seed's example 1: target (300, 400, -900) m, all states zero",
                 reset_options={"scenario": "seed-example-1"}, episodes=1, full_traces=True),
    ScenarioSpec("seed-example-2", "the seed's example 2: target (300, 400, 5) m, base at z = 500 m",
                 reset_options={"scenario": "seed-example-2"}, episodes=1, full_traces=True),
    ScenarioSpec("acquisition", "random starts of the default distribution (target anywhere on the sphere)"),
    ScenarioSpec("moving-linear", "target at constant velocity, 0.1 rad/s across the line of sight; starts <= 20 deg off",
                 env_kwargs={"target_motion": "linear", **_IN_VIEW}),
    ScenarioSpec("moving-circular", "target on a circle, 0.1 rad/s apparent speed; starts <= 20 deg off",
                 env_kwargs={"target_motion": "circular", **_IN_VIEW}),
    ScenarioSpec("tumbling", "tumbling base: initial base angular velocity ~ N(0, 0.2^2) rad/s per axis",
                 env_kwargs={"base_angular_velocity_std": 0.2}),
    ScenarioSpec("mismatch", "default starts; masses, inertias, lengths each perturbed by up to +-20 %",
                 mismatch=0.2),
    ScenarioSpec("disturbance", "angular impulse of 0.3 N m s on the base at t = 4 s; starts <= 20 deg off",
                 env_kwargs=dict(_IN_VIEW), impulse={"time": 4.0, "magnitude": 0.3}),
)
SCENARIO_INDEX = {spec.name: k for k, spec in enumerate(SCENARIOS)}
FRAME_SCENARIO = "seed-example-1"
FRAME_TIMES = (0.0, 0.5, 1.0, 2.0, 4.0, 10.0)


def episode_seeds(spec: ScenarioSpec, episodes: int, base_seed: int = BASE_SEED) -> list[int]:
    """The seeds of ``spec``'s episodes (see the module docstring)."""
    count = spec.episodes if spec.episodes is not None else episodes
    index = SCENARIO_INDEX.get(spec.name, len(SCENARIOS))
    return [base_seed + SEED_BLOCK * index + i for i in range(count)]


def perturbed_params(seed: int, bound: float):
    """Nominal ``Params`` with masses, inertias (per link) and lengths each scaled by a factor
    uniform in [1 - bound, 1 + bound], drawn from ``seed`` (a stream separate from the env's).
    Returns ``(params, factors)``."""
    from f3r_env import Params

    nominal = Params()
    rng = np.random.default_rng([seed, 0x6D69736D])
    factors = {
        "base_mass": float(rng.uniform(1 - bound, 1 + bound)),
        "base_inertia": float(rng.uniform(1 - bound, 1 + bound)),
        "link_masses": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
        "link_inertias": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
        "link_lengths": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
    }
    params = nominal.replace(
        base_mass=nominal.base_mass * factors["base_mass"],
        base_inertia=nominal.base_inertia * factors["base_inertia"],
        link_masses=tuple(np.multiply(nominal.link_masses, factors["link_masses"])),
        link_inertias=tuple(tuple(row * f) for row, f in zip(np.asarray(nominal.link_inertias), factors["link_inertias"])),
        link_lengths=tuple(np.multiply(nominal.link_lengths, factors["link_lengths"])),
    )
    return params, factors


# -- the worker side: agents, episodes, frames -----------------------------------------------------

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
    from f3r_env.wrappers import BaseImpulse, NominalModelView

    kwargs = dict(spec.env_kwargs)
    extra: dict[str, Any] = {}
    if spec.mismatch > 0:
        kwargs["params"], extra["param_factors"] = perturbed_params(seed, spec.mismatch)
    if render:
        kwargs.update(render_mode="rgb_array", width=size, height=size, camera_name="eye")
    env = gymnasium.make("Floating3R-v0", **kwargs)
    if spec.impulse is not None:
        env = BaseImpulse(env, **spec.impulse)
    shown = env
    if spec.mismatch > 0:
        sim_dt = env.unwrapped.sim_dt
        if sim_dt not in _NOMINAL_MODEL:
            from f3r_env.model import build_model

            _NOMINAL_MODEL[sim_dt] = build_model(None, sim_dt=sim_dt)
        shown = NominalModelView(env, model=_NOMINAL_MODEL[sim_dt])
    return env, shown, extra


def _describe(error: BaseException) -> str:
    text = f"{type(error).__name__}: {error}"
    return text if len(text) <= 300 else text[:297] + "..."


def run_episode(agent_spec: str, spec: ScenarioSpec, seed: int, frame_times: Sequence[float] | None = None,
                frame_size: int = 160) -> dict[str, Any]:
    """One episode of one agent: its per-episode metrics and traces (or why it failed).

    With ``frame_times``, eye-camera frames are rendered at those times and returned too."""
    result: dict[str, Any] = {"seed": int(seed), "status": "ok", "error": None}
    env = None
    try:
        agent = _get_agent(agent_spec)
        result["agent_name"] = str(getattr(agent, "name", agent_spec))
        result["privileged"] = bool(getattr(agent, "privileged", False))
    except BaseException as error:  # noqa: BLE001
        if isinstance(error, KeyboardInterrupt):
            raise
        result.update(status="failed", error=str(error), stage="load")
        return result
    try:
        env, shown, extra = _make_env(spec, seed, render=frame_times is not None, size=frame_size)
        result.update(extra)
        base = env.unwrapped
        model, data = base.model, base.data
        from f3r_env.model import BASE_BODY, JOINTS

        dofs = [model.joint(name).dofadr[0] for name in JOINTS]
        base_body = model.body(BASE_BODY).id
        dt = base.ctrl_dt
        observation, info = env.reset(seed=int(seed), options=spec.reset_options)
    except BaseException as error:  # noqa: BLE001
        if isinstance(error, KeyboardInterrupt):
            raise
        result.update(status="failed", error=f"scenario set-up: {_describe(error)}", stage="scenario")
        if env is not None:
            env.close()
        return result

    def omega_earth() -> np.ndarray:
        return data.xmat[base_body].reshape(3, 3) @ data.qvel[3:6]  # qvel: base frame -> earth frame

    times, angles, error1, error2 = [0.0], [info["pointing_angle"]], [info["error1"]], [info["error2"]]
    omegas, torques = [omega_earth()], []
    frames: list[tuple[float, float, np.ndarray, np.ndarray]] = []  # (t [s], angle [deg], eye image, external image)
    wanted = sorted(frame_times or ())
    agent_time = 0.0
    steps = 0
    outside = None

    def snapshot(t: float, angle: float) -> None:
        """The eye camera's image (the env renders it, target marker placed) and, beside it, the
        external camera's view of the same instant."""
        nonlocal outside
        eye = env.render()
        if outside is None:
            outside = mujoco.Renderer(model, frame_size, frame_size)
        outside.update_scene(data, camera="external")
        frames.append((t, math.degrees(angle), eye, outside.render().copy()))

    try:
        if frame_times is not None:
            import mujoco
        if frame_times is not None and wanted and wanted[0] <= 0.0:
            snapshot(0.0, info["pointing_angle"])
            wanted.pop(0)
        agent.reset(shown)
        state, episode_start = None, True
        while True:
            start = time.perf_counter()
            action, state = agent.predict(observation, state, episode_start, deterministic=True)
            agent_time += time.perf_counter() - start
            episode_start = False
            observation, _, terminated, truncated, info = env.step(action)
            steps += 1
            if info.get("diverged"):
                result.update(status="diverged", error=str(info.get("divergence", "diverged")))
                break
            times.append(info["time"])
            angles.append(info["pointing_angle"])
            error1.append(info["error1"])
            error2.append(info["error2"])
            omegas.append(omega_earth())
            torques.append(data.qfrc_actuator[dofs].copy())
            while wanted and info["time"] >= wanted[0] - 1e-9:
                snapshot(info["time"], info["pointing_angle"])
                wanted.pop(0)
            if terminated or truncated:
                break
    except BaseException as error:  # noqa: BLE001  (the agent's predict, or the env refusing its action)
        if isinstance(error, KeyboardInterrupt):
            raise
        result.update(status="failed", error=_describe(error), stage="episode", step=steps)
    finally:
        if outside is not None:
            outside.close()
        env.close()
    result["agent_ms_per_step"] = 1000.0 * agent_time / max(steps, 1)
    if result["status"] == "ok":
        t = np.asarray(times)
        angle_deg = np.degrees(angles)
        torque = np.asarray(torques)
        final_deg, success, settling_time, rms_deg = metrics.pointing_metrics(t, angle_deg)
        result["metrics"] = {
            "final_error_deg": final_deg,
            "success": success,
            "settling_time_s": settling_time,
            "rms_tracking_deg": rms_deg,
            "effort": metrics.control_effort(torque, dt),
            "peak_torque": metrics.peak_torque(torque),
            "base_rate_deg_s": math.degrees(metrics.induced_base_rate(np.asarray(omegas))),
        }
        result["time"] = t.astype(np.float32)
        result["angle_deg"] = angle_deg.astype(np.float32)
        if spec.full_traces:
            result["error1"] = np.asarray(error1)
            result["error2"] = np.asarray(error2)
            result["torque"] = torque
    if frame_times is not None:
        result["frames"] = frames
    return result


def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """A chunk of episodes of one agent on one scenario (what a worker process runs)."""
    if task["kind"] == "frames":
        episode = run_episode(task["agent_spec"], task["scenario"], task["seeds"][0],
                              frame_times=task["frame_times"], frame_size=task.get("frame_size", 160))
        return {**task, "episodes": [episode]}
    episodes = [run_episode(task["agent_spec"], task["scenario"], seed) for seed in task["seeds"]]
    return {**task, "episodes": episodes}


# -- the parent side: configuration, scheduling, aggregation ----------------------------------------


@dataclasses.dataclass
class Config:
    """A benchmark run.

    Attributes:
        agents: (label, import path) pairs.
        scenarios: the scenarios to run.
        episodes: episodes per random scenario (the seed examples have one each).
        out: output folder (``benchmark.md``, ``benchmark.json``, ``figures/``).
        workers: worker processes (1 = run in this process).
        base_seed: first benchmark seed.
        figures: draw the figures.
        frames: render the eye-camera frame strip (one episode per agent).
        progress: show a progress bar.
        bootstrap: bootstrap resamples per confidence interval.
        command: the command line, for the report.
    """

    agents: list[tuple[str, str]]
    scenarios: list[ScenarioSpec]
    episodes: int = DEFAULT_EPISODES
    out: Path = DEFAULT_OUT
    workers: int = 2
    base_seed: int = BASE_SEED
    figures: bool = True
    frames: bool = True
    progress: bool = True
    bootstrap: int = 2000
    command: str = "python benchmark.py"


def parse_agents(items: Iterable[str]) -> list[tuple[str, str]]:
    """``["pd", "mine=pkg.mod:Cls", "pkg.mod:Other"]`` -> (label, import path) pairs."""
    agents: list[tuple[str, str]] = []
    for item in items:
        item = item.strip()
        if not item:
            continue
        label, sep, spec = item.partition("=")
        if not sep:
            label, spec = item, item
        if spec in DEFAULT_AGENTS:
            spec = DEFAULT_AGENTS[spec]
        elif ":" not in spec:
            raise ValueError(f"unknown agent {spec!r}: give a default agent ({', '.join(DEFAULT_AGENTS)}) "
                             "or an import path 'module:Factory'")
        if not sep and ":" in label:
            label = label.rpartition(":")[2]
        if any(label == existing for existing, _ in agents):
            raise ValueError(f"agent label {label!r} given twice")
        agents.append((label, spec))
    if not agents:
        raise ValueError("no agents given")
    return agents


def parse_scenarios(items: Iterable[str]) -> list[ScenarioSpec]:
    by_name = {spec.name: spec for spec in SCENARIOS}
    chosen: list[ScenarioSpec] = []
    for item in items:
        name = item.strip()
        if not name:
            continue
        if name == "all":
            chosen.extend(s for s in SCENARIOS if s not in chosen)
            continue
        if name not in by_name:
            raise ValueError(f"unknown scenario {name!r}; valid: {', '.join(by_name)}")
        if by_name[name] not in chosen:
            chosen.append(by_name[name])
    if not chosen:
        raise ValueError("no scenarios given")
    return chosen


def _tasks(config: Config) -> list[dict[str, Any]]:
    tasks = []
    chunk = max(1, min(10, math.ceil(config.episodes / max(1, 2 * config.workers))))
    for label, agent_spec in config.agents:
        for spec in config.scenarios:
            seeds = episode_seeds(spec, config.episodes, config.base_seed)
            for i in range(0, len(seeds), chunk):
                tasks.append({"kind": "episodes", "agent": label, "agent_spec": agent_spec, "scenario": spec,
                              "seeds": seeds[i:i + chunk]})
    if config.frames:
        frame_spec = next((s for s in SCENARIOS if s.name == FRAME_SCENARIO), None)
        for label, agent_spec in config.agents:
            tasks.append({"kind": "frames", "agent": label, "agent_spec": agent_spec, "scenario": frame_spec,
                          "seeds": episode_seeds(frame_spec, 1, config.base_seed), "frame_times": FRAME_TIMES})
    return tasks


def _failed_task(task: dict[str, Any], message: str) -> dict[str, Any]:
    return {**task, "episodes": [{"seed": s, "status": "failed", "error": message, "stage": "worker"}
                                 for s in task["seeds"]]}


def _run_isolated(task: dict[str, Any], context) -> dict[str, Any]:
    """One task in a worker process of its own: if that process dies, only this task fails."""
    with concurrent.futures.ProcessPoolExecutor(max_workers=1, mp_context=context) as pool:
        try:
            return pool.submit(run_task, task).result()
        except Exception as error:  # noqa: BLE001  (BrokenProcessPool: the task killed its worker)
            return _failed_task(task, f"worker failed: {_describe(error)}")


def _execute(tasks: list[dict[str, Any]], workers: int, progress: bool) -> list[dict[str, Any]]:
    """Run the tasks, in ``workers`` processes; a task whose worker dies is reported as failed,
    and the tasks that were in flight beside it are run again on their own.

    The frame-rendering tasks go last, once every episode is in: a renderer that brings its
    worker down (a missing GL driver can) costs the frame strip only."""
    from tqdm import tqdm

    phases = [[t for t in tasks if t["kind"] != "frames"], [t for t in tasks if t["kind"] == "frames"]]
    total = sum(len(t["seeds"]) for t in tasks)
    bar = tqdm(total=total, unit="episode", desc="benchmark", disable=not progress, file=sys.stderr,
               dynamic_ncols=True)
    done: list[dict[str, Any]] = []
    try:
        if workers <= 1:
            for task in phases[0] + phases[1]:
                try:
                    done.append(run_task(task))
                except Exception as error:  # noqa: BLE001
                    done.append(_failed_task(task, f"task failed: {_describe(error)}"))
                bar.update(len(task["seeds"]))
            return done
        context = multiprocessing.get_context("spawn")  # no state (GL contexts, torch) shared with workers
        lost: list[dict[str, Any]] = []  # tasks of a pool that a dying worker broke
        with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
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
                        done.append(_failed_task(task, f"task failed: {_describe(error)}"))
                    bar.update(len(task["seeds"]))
        # A dying worker takes every task in flight in its pool down with it: run each of those
        # again in a process of its own, so only the task that kills its process fails.
        for task in lost:
            done.append(_run_isolated(task, context))
            bar.update(len(task["seeds"]))
        return done
    finally:
        bar.close()


_STATISTICS = {
    # metric key: (per-episode field, statistic over episodes)
    "success_rate": ("success", np.mean),
    "final_error_median_deg": ("final_error_deg", np.median),
    "final_error_p95_deg": ("final_error_deg", metrics.percentile95),
    "settling_time_median_s": ("settling_time_s", np.median),
    "rms_tracking_median_deg": ("rms_tracking_deg", np.median),
    "effort_median": ("effort", np.median),
    "peak_torque_median": ("peak_torque", np.median),
    "base_rate_median_deg_s": ("base_rate_deg_s", np.median),
}


def aggregate(label: str, spec: ScenarioSpec, episodes: list[dict[str, Any]], bootstrap: int) -> dict[str, Any]:
    """Summary statistics with bootstrap CIs over the episodes of one agent on one scenario.

    Success counts every episode (a failed or diverged one is not a success); the other metrics
    are over the episodes that completed."""
    episodes = sorted(episodes, key=lambda e: e["seed"])
    ok = [e for e in episodes if e["status"] == "ok"]
    failed = [e for e in episodes if e["status"] == "failed"]
    diverged = [e for e in episodes if e["status"] == "diverged"]
    errors = sorted({e["error"] for e in failed + diverged if e.get("error")})
    status = "ok" if not failed else ("failed" if not ok and not diverged else "partial")
    row: dict[str, Any] = {
        "agent": label, "scenario": spec.name, "status": status, "episodes": len(episodes),
        "completed": len(ok), "failed": len(failed), "diverged": len(diverged), "errors": errors[:5],
        "metrics": {},
    }
    for key, (field, statistic) in _STATISTICS.items():
        seed = zlib.crc32(f"{spec.name}/{key}".encode())  # the same resamples for every agent
        if key == "success_rate":
            values = [float(e["metrics"]["success"]) if e["status"] == "ok" else 0.0 for e in episodes]
        else:
            values = [e["metrics"][field] for e in ok]
        row["metrics"][key] = metrics.summarize(values, statistic, n_resamples=bootstrap, seed=seed)
    row["per_episode"] = [
        {"seed": e["seed"], "status": e["status"], **({"error": e["error"]} if e.get("error") else {}),
         **e.get("metrics", {}), **({"param_factors": e["param_factors"]} if "param_factors" in e else {})}
        for e in episodes
    ]
    times = [e["agent_ms_per_step"] for e in episodes if "agent_ms_per_step" in e and e["status"] == "ok"]
    row["agent_ms_per_step"] = float(np.mean(times)) if times else math.nan
    return row


def _machine() -> str:
    info = machine_info()
    return (f"{info['cores']}-core CPU ({info['cpu']}), {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}")


def _git_commit() -> str | None:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             timeout=5)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def run_benchmark(config: Config) -> dict[str, Any]:
    """Run the benchmark described by ``config``, write the report and figures, return the report."""
    started = time.perf_counter()
    tasks = _tasks(config)
    done = _execute(tasks, config.workers, config.progress)
    run_s = time.perf_counter() - started

    by_pair: dict[tuple[str, str], list[dict[str, Any]]] = {}
    frames: dict[str, dict[str, Any]] = {}
    agent_info: dict[str, dict[str, Any]] = {
        label: {"spec": spec, "name": label, "privileged": None, "loaded": False, "load_error": None}
        for label, spec in config.agents}
    for task in done:
        for episode in task["episodes"]:
            info = agent_info[task["agent"]]
            if "agent_name" in episode:
                info.update(name=episode["agent_name"], privileged=episode["privileged"], loaded=True)
            elif episode.get("stage") == "load":
                info["load_error"] = episode["error"]
        if task["kind"] == "frames":
            frames[task["agent"]] = task["episodes"][0]
        else:
            by_pair.setdefault((task["agent"], task["scenario"].name), []).extend(task["episodes"])

    notes: list[str] = []
    rows = []
    for spec in config.scenarios:  # grouped by scenario: the agents side by side
        for label, _ in config.agents:
            episodes = by_pair.get((label, spec.name), [])
            try:
                rows.append(aggregate(label, spec, episodes, config.bootstrap))
            except Exception as error:  # noqa: BLE001
                notes.append(f"aggregating {label} on {spec.name} failed: {_describe(error)}")
                rows.append({"agent": label, "scenario": spec.name, "status": "failed", "episodes": len(episodes),
                             "completed": 0, "failed": len(episodes), "diverged": 0,
                             "errors": [f"aggregation: {_describe(error)}"], "metrics": {}, "per_episode": []})

    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    report = {
        "meta": {
            "command": config.command,
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": _machine(),
            "workers": config.workers,
            "git_commit": _git_commit(),
            "base_seed": config.base_seed,
            "seed_block": SEED_BLOCK,
            "episodes_per_random_scenario": config.episodes,
            "bootstrap_resamples": config.bootstrap,
            "confidence": 0.95,
            "episodes_wall_s": round(run_s, 1),
        },
        "definitions": definitions(config.bootstrap),
        "agents": agent_info,
        "scenarios": {spec.name: {"description": spec.description, "env_kwargs": spec.env_kwargs,
                                  "reset_options": spec.reset_options, "mismatch": spec.mismatch,
                                  "impulse": spec.impulse,
                                  "seeds": _seed_range(episode_seeds(spec, config.episodes, config.base_seed))}
                      for spec in config.scenarios},
        "results": rows,
        "figures": {},
        "notes": notes,
    }
    if config.figures or config.frames:
        report["figures"] = write_figures(out / "figures", config, by_pair, frames, agent_info, notes)
    report["meta"]["wall_s"] = round(time.perf_counter() - started, 1)
    write_report(out, report)
    return report


def definitions(bootstrap: int) -> dict[str, str]:
    """What each reported quantity is, with the thresholds and windows of :mod:`f3r_env.metrics`
    (the ones the numbers were computed with) and ``bootstrap`` resamples per interval."""
    threshold, hold, window = metrics.SUCCESS_THRESHOLD_DEG, metrics.HOLD_S, metrics.TRACKING_WINDOW_S
    return {
        "success_rate": f"fraction of episodes whose pointing angle stays below {threshold:g} deg over the final "
                        f"{hold:g} s (every sample with t > t_end - {hold:g} s; failed or diverged episodes count as "
                        "unsuccessful)",
        "final_error": "pointing angle (optical axis to line of sight, f3r_env.geometry.pointing_angle) at the "
                       "end of the episode [deg]; median and 95th percentile over episodes",
        "settling_time": f"earliest time from which the pointing angle stays below {threshold:g} deg to the end [s]; "
                         f"infinite (n.s., not settled) if the final angle is not below {threshold:g} deg",
        "rms_tracking": f"RMS of the pointing angle over the final {window:g} s of the episode "
                        f"(t > t_end - {window:g} s) [deg]",
        "effort": "control effort: integral of |tau|^2 dt over the episode [N^2 m^2 s]",
        "peak_torque": "largest absolute joint torque over the episode [N m]",
        "base_rate": "largest change of the base's angular velocity (earth frame) from its initial value "
                     "[deg/s]: the rotation the arm's reaction (and, in 'disturbance', the impulse) gives the base",
        "ci": f"95 % percentile-bootstrap confidence interval over episodes ({bootstrap} resamples, fixed seeds)",
        "agent_ms_per_step": "mean wall time of one agent.predict call [ms]",
    }


def _seed_range(seeds: list[int]) -> list[int]:
    return [seeds[0], seeds[-1]] if seeds else []


# -- writing the report (atomically: f3r_env.machine.atomic_write) --------------------------------


def _json_safe(value: Any) -> Any:
    """Plain JSON: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


def write_report(out: Path, report: dict[str, Any]) -> None:
    """``benchmark.json`` and ``benchmark.md`` in ``out``, each replaced atomically. Both texts
    are made before either file is touched, so a failure leaves the previous report whole."""
    text_json = json.dumps(_json_safe(report), indent=1, allow_nan=False) + "\n"
    text_md = render_markdown(report)
    atomic_write_text(out / "benchmark.json", text_json)
    atomic_write_text(out / "benchmark.md", text_md)


# -- the markdown report ----------------------------------------------------------------------------


def _num(x: float | None, inf_text: str = "inf") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return inf_text if x > 0 else "-" + inf_text
    if x == 0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e4:
        return f"{x:.1e}"
    return f"{x:.3g}"


def _cell(summary: dict[str, float] | None, scale: float = 1.0, inf_text: str = "inf", digits: int | None = None) -> str:
    if not summary or summary.get("n", 0) == 0:
        return "—"

    def fmt(v):
        if v is None or not math.isfinite(v):
            return _num(v, inf_text)
        v = v * scale
        return f"{v:.{digits}f}" if digits is not None else _num(v, inf_text)

    value = fmt(summary["value"])
    if summary["n"] < 2:
        return value
    return f"{value} [{fmt(summary['ci_low'])}, {fmt(summary['ci_high'])}]"


def agent_labels(report: dict[str, Any]) -> dict[str, str]:
    """Display name of each agent (its ``name``, or its label where names clash), † if privileged."""
    agents = report["agents"]
    names = [info["name"] for info in agents.values()]
    labels = {}
    for label, info in agents.items():
        name = info["name"] if names.count(info["name"]) == 1 else label
        labels[label] = name + (" †" if info.get("privileged") else "")
    return labels


def render_markdown(report: dict[str, Any]) -> str:
    meta = report["meta"]
    labels = agent_labels(report)
    lines = ["# Floating3R benchmark: learned vs classical pointing", ""]
    lines.append(f"`{meta['command']}` · {meta['date']} · {meta['machine']} · {meta['workers']} worker(s) · "
                 f"wall time **{meta.get('wall_s', meta['episodes_wall_s'])} s**"
                 + (f" · commit `{meta['git_commit']}`" if meta.get("git_commit") else ""))
    lines.append("")
    agent_parts = []
    for label, info in report["agents"].items():
        state = "" if info["loaded"] else " — **not available**" + (f": {info['load_error']}" if info["load_error"] else "")
        agent_parts.append(f"**{labels[label]}** (`{info['spec']}`){state}")
    lines.append("Agents: " + "; ".join(agent_parts) + ".")
    if any(info.get("privileged") for info in report["agents"].values()):
        lines.append("† privileged: reads the simulator's state (true target position and velocities, the "
                     "model), not only the observation.")
    lines.append("")
    lines.append(f"Seeds: episode *i* of scenario number *k* (the order below) uses seed "
                 f"{meta['base_seed']:_} + {meta['seed_block']:_}·*k* + *i*; all agents see the same episodes. "
                 "Cells show the statistic over episodes and its 95 % bootstrap confidence interval.")
    lines.append("")
    lines += ["| # | Scenario | Episodes | Seeds | Description |", "|---|---|---|---|---|"]
    counts = {}
    for row in report["results"]:
        counts.setdefault(row["scenario"], row["episodes"])
    for k, (name, info) in enumerate(report["scenarios"].items()):
        seeds = info["seeds"]
        seed_text = f"{seeds[0]}" if seeds and seeds[0] == seeds[-1] else (f"{seeds[0]}–{seeds[-1]}" if seeds else "—")
        lines.append(f"| {k} | {name} | {counts.get(name, '—')} | {seed_text} | {info['description']} |")

    def episodes_cell(row):
        extra = [f"{row[key]} {key}" for key in ("failed", "diverged") if row.get(key)]
        return f"{row['episodes']}" + (f" ({', '.join(extra)})" if extra else "")

    agents_order = list(report["agents"])
    by_key = {(row["scenario"], row["agent"]): row for row in report["results"]}
    lines += ["", "## At a glance: success rate and median final error", "",
              "| Scenario | " + " | ".join(labels[a] for a in agents_order) + " |",
              "|---|" + "---|" * len(agents_order)]
    for name in report["scenarios"]:
        cells = []
        for label in agents_order:
            row = by_key.get((name, label))
            if row is None or row["status"] == "failed" or not row["metrics"]:
                cells.append("failed")
                continue
            m = row["metrics"]
            cells.append(f"{_cell(m['success_rate'], 100.0, digits=0).split(' ')[0]} % · "
                         f"{_num(m['final_error_median_deg']['value'])}°")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    def accuracy(row):
        m = row["metrics"]
        return [episodes_cell(row), _cell(m.get("success_rate"), 100.0, digits=0), _cell(m.get("final_error_median_deg")),
                _cell(m.get("final_error_p95_deg")), _cell(m.get("settling_time_median_s"), inf_text="n.s.")]

    def accuracy_failed(row):
        reason = row["errors"][0] if row["errors"] else "failed"
        if report["agents"][row["agent"]].get("load_error"):
            reason = "agent not available (see below)"
        elif len(reason) > 90:
            reason = reason[:87] + "..."
        return [episodes_cell(row), f"**FAILED**: {_md_escape(reason)}", "—", "—", "—"]

    def tracking(row):
        m = row["metrics"]
        return [_cell(m.get("rms_tracking_median_deg")), _cell(m.get("effort_median")), _cell(m.get("peak_torque_median")),
                _cell(m.get("base_rate_median_deg_s")), _num(row.get("agent_ms_per_step"))]

    lines += ["", "## Pointing accuracy", ""]
    lines += _result_table(report, labels, ("Episodes", "Success (%)", "Final error, median (°)",
                                            "Final error, p95 (°)", "Settling time, median (s)"),
                           accuracy, accuracy_failed)
    lines += ["", "## Tracking, effort and the base's reaction", ""]
    lines += _result_table(report, labels, (f"RMS error, last {metrics.TRACKING_WINDOW_S:g} s, median (°)", "Effort ∫τ²dt, median (N²m²s)",
                                            "Peak torque, median (N m)", "Base rate change, median (°/s)",
                                            "Agent (ms/step)"),
                           tracking, lambda row: ["**FAILED**"] + ["—"] * 4)
    unavailable = {label for label, info in report["agents"].items() if info.get("load_error")}
    problems = [row for row in report["results"] if (row["failed"] or row["diverged"]) and row["agent"] not in unavailable]
    if problems or unavailable or report["notes"]:
        lines += ["", "## Failures and notes", ""]
        for label in unavailable:
            lines.append(f"- **{labels[label]}** not available (every episode reported failed): "
                         f"{_md_escape(report['agents'][label]['load_error'])}")
        scenarios_run = len(report["scenarios"])
        for label in dict.fromkeys(row["agent"] for row in problems):
            rows = [row for row in problems if row["agent"] == label]
            errors = {tuple(row["errors"]) for row in rows}
            if len(rows) == scenarios_run and len(errors) == 1 and all(row["status"] == "failed" for row in rows):
                reasons = "; ".join(_md_escape(e) for e in rows[0]["errors"][:3]) or "no message"
                lines.append(f"- **{labels[label]}** failed every episode of every scenario — {reasons}")
                continue
            for row in rows:
                what = ", ".join(f"{row[k]}/{row['episodes']} {k}" for k in ("failed", "diverged") if row[k])
                reasons = "; ".join(_md_escape(e) for e in row["errors"][:3]) or "no message"
                lines.append(f"- **{labels[label]}** on {row['scenario']}: {what} — {reasons}")
        for note in report["notes"]:
            if not any(note.startswith(f"eye-camera frames of {row['agent']}:") for row in problems) and \
                    not any(note.startswith(f"eye-camera frames of {label}:") for label in unavailable):
                lines.append(f"- {_md_escape(note)}")
    if report.get("figures"):
        lines += ["", "## Figures", ""]
        for title, path in report["figures"].items():
            lines += [f"**{title}**", "", f"![{title}]({path})", ""]
    lines += ["", "## Definitions", ""]
    lines += [f"- **{key.replace('_', ' ')}**: {text}" for key, text in report["definitions"].items()]
    return "\n".join(lines).rstrip() + "\n"


def _result_table(report: dict[str, Any], labels: dict[str, str], headers: Sequence[str], cells, failed_cells) -> list[str]:
    """A Markdown table with a row per (scenario, agent) result: ``cells(row)`` for the columns
    ``headers``, or ``failed_cells(row)`` for a failed result."""
    lines = ["| Scenario | Agent | " + " | ".join(headers) + " |", "|---|---|" + "---|" * len(headers)]
    for row in report["results"]:
        body = failed_cells(row) if row["status"] == "failed" else cells(row)
        lines.append(f"| {row['scenario']} | {labels[row['agent']]} | " + " | ".join(body) + " |")
    return lines


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


# -- figures ----------------------------------------------------------------------------------------


def _save(fig, path: Path) -> None:
    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110, bbox_inches="tight"))


def write_figures(folder: Path, config: Config, by_pair, frames, agent_info, notes: list[str]) -> dict[str, str]:
    """Draw every figure it can; a figure that fails is noted and the others are still drawn.
    Returns {title: path relative to the report}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = agent_labels({"agents": agent_info})
    colors = {label: plt.get_cmap("tab10")(i % 10) for i, (label, _) in enumerate(config.agents)}
    made: dict[str, str] = {}
    jobs = []
    if config.figures:
        for spec in config.scenarios:
            if spec.full_traces:
                jobs.append((f"Closed loop, {spec.name}: error1, error2 and torques",
                             f"{spec.name}.png", lambda s=spec: _figure_closed_loop(plt, s, config, by_pair, labels, colors)))
        random_specs = [s for s in config.scenarios if s.episodes is None]
        if random_specs:
            jobs.append(("Final pointing error per scenario and agent", "final_errors.png",
                         lambda: _figure_final_errors(plt, random_specs, config, by_pair, labels, colors)))
        moving = [s for s in config.scenarios if s.name in ("moving-linear", "moving-circular", "disturbance")]
        if moving:
            jobs.append(("Pointing error against time: moving targets and the disturbance", "tracking.png",
                         lambda: _figure_tracking(plt, moving, config, by_pair, labels, colors)))
    if config.frames and frames:
        jobs.append((f"{FRAME_SCENARIO}, one episode per agent: the eye camera (green cross: image centre; red: "
                     "the target's direction) and the external camera", "eye_frames.png",
                     lambda: _figure_frames(plt, frames, config, labels, notes)))
    for title, name, draw in jobs:
        try:
            fig = draw()
            if fig is None:
                continue
            _save(fig, folder / name)
            plt.close(fig)
            made[title] = f"{folder.name}/{name}"
        except Exception as error:  # noqa: BLE001
            plt.close("all")
            notes.append(f"figure {name} failed: {_describe(error)}")
    return made


def _figure_closed_loop(plt, spec, config, by_pair, labels, colors):
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    drawn = 0
    for label, _ in config.agents:
        for episode in by_pair.get((label, spec.name), []):
            if episode["status"] != "ok" or "error1" not in episode:
                continue
            t = episode["time"]
            kw = dict(color=colors[label], label=labels[label], lw=1.4)
            axes[0, 0].plot(t, episode["error1"], **kw)
            axes[0, 1].plot(t, episode["error2"], **kw)
            axes[0, 2].semilogy(t, np.maximum(episode["angle_deg"], 1e-8), **kw)
            torque = episode["torque"]
            for j in range(3):
                axes[1, j].step(t[1:], torque[:, j], where="pre", **kw)
            drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    titles = ["error1 = e1/e3", "error2 = e2/e3", "pointing angle (°)", "τ1 (N m)", "τ2 (N m)", "τ3 (N m)"]
    for ax, title in zip(axes.flat, titles):
        ax.set_title(title)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 2].axhline(metrics.SUCCESS_THRESHOLD_DEG, color="k", ls=":", lw=1)
    for ax in axes[0, :2]:
        ax.axhline(0.0, color="k", lw=0.6)
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(f"{spec.name}: {spec.description}", fontsize=10)
    fig.tight_layout()
    return fig


def _figure_final_errors(plt, specs, config, by_pair, labels, colors):
    n_agents = len(config.agents)
    fig, ax = plt.subplots(figsize=(min(16, 3 + 1.7 * len(specs)), 4.8))
    width = 0.8 / max(n_agents, 1)
    rng = np.random.default_rng(0)
    every = [e["metrics"]["final_error_deg"] for label, _ in config.agents for spec in specs
             for e in by_pair.get((label, spec.name), []) if e["status"] == "ok"]
    floor = max(1e-9, 0.3 * min(every)) if every and min(every) > 0 else 1e-6
    ax.set_ylim(floor, 400.0)
    for a, (label, _) in enumerate(config.agents):
        if not any(e["status"] == "ok" for spec in specs for e in by_pair.get((label, spec.name), [])):
            ax.scatter([], [], s=8, color=colors[label], label=f"{labels[label]} (failed)")
        for k, spec in enumerate(specs):
            values = [e["metrics"]["final_error_deg"] for e in by_pair.get((label, spec.name), []) if e["status"] == "ok"]
            x = k - 0.4 + width * (a + 0.5)
            if not values:
                ax.text(x, floor * 1.5, "failed", rotation=90, ha="center", va="bottom", fontsize=7, color=colors[label])
                continue
            values = np.maximum(values, floor)
            first = all(e["status"] != "ok" for s in specs[:k] for e in by_pair.get((label, s.name), []))
            ax.scatter(x + rng.uniform(-0.3, 0.3, len(values)) * width, values, s=8, alpha=0.55,
                       color=colors[label], label=labels[label] if first else None, linewidths=0)
            ax.hlines(np.median(values), x - 0.4 * width, x + 0.4 * width, color=colors[label], lw=2.5)
    ax.axhline(metrics.SUCCESS_THRESHOLD_DEG, color="k", ls=":", lw=1, label="0.5° (success)")
    ax.set_yscale("log")
    ax.set_xticks(range(len(specs)), [s.name for s in specs], rotation=15)
    ax.set_ylabel("final pointing error (°), log scale")
    ax.set_title("Final pointing error: one dot per episode, bar = median")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(loc="upper left", fontsize=8, ncol=min(4, n_agents + 1))
    fig.tight_layout()
    return fig


def _figure_tracking(plt, specs, config, by_pair, labels, colors):
    fig, axes = plt.subplots(1, len(specs), figsize=(4.6 * len(specs), 4), sharey=True, squeeze=False)
    for ax, spec in zip(axes[0], specs):
        for label, _ in config.agents:
            traces = [e for e in by_pair.get((label, spec.name), []) if e["status"] == "ok"]
            if not traces:
                continue
            length = min(len(e["angle_deg"]) for e in traces)
            t = traces[0]["time"][:length]
            stack = np.maximum(np.stack([e["angle_deg"][:length] for e in traces]), 1e-5)
            ax.semilogy(t, np.median(stack, axis=0), color=colors[label], label=labels[label], lw=1.5)
            if len(traces) > 1:
                ax.fill_between(t, np.percentile(stack, 25, axis=0), np.percentile(stack, 75, axis=0),
                                color=colors[label], alpha=0.2, lw=0)
        ax.axhline(metrics.SUCCESS_THRESHOLD_DEG, color="k", ls=":", lw=1)
        if spec.impulse is not None:
            ax.axvline(spec.impulse.get("time", 4.0), color="r", ls="--", lw=1)
        ax.set_title(spec.name)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("pointing angle (°): median, 25–75 %")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _figure_frames(plt, frames, config, labels, notes):
    rows = [(label, frames[label]) for label, _ in config.agents if label in frames]
    usable = []
    for label, episode in rows:
        if episode.get("frames"):
            usable.append((label, episode))
        if episode["status"] != "ok":
            notes.append(f"eye-camera frames of {label}: {episode['status']}: {episode.get('error')}")
    if not usable:
        return None
    cols = max(len(e["frames"]) for _, e in usable)
    fig, axes = plt.subplots(2 * len(usable), cols, figsize=(1.9 * cols, 2.0 * 2 * len(usable)), squeeze=False)
    for r, (label, episode) in enumerate(usable):
        for view in range(2):  # 0: the eye camera, 1: the external camera
            for c in range(cols):
                ax = axes[2 * r + view, c]
                ax.set_xticks([])
                ax.set_yticks([])
                if c < len(episode["frames"]):
                    t, angle, *images = episode["frames"][c]
                    ax.imshow(images[view])
                    if view == 0:
                        ax.set_title(f"t = {t:.1f} s, {angle:.2g}°", fontsize=8)
                else:
                    ax.axis("off")
                if c == 0:
                    ax.set_ylabel(f"{labels[label]}\n{'eye' if view == 0 else 'external'}", fontsize=9)
    fig.tight_layout()
    return fig


# -- command line -----------------------------------------------------------------------------------


def _split(values: Sequence[str] | None) -> list[str]:
    return [part for value in values or () for part in value.split(",")]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--scenarios", nargs="+", default=["all"],
                        help="scenario names (comma- or space-separated), or 'all'; see --list")
    parser.add_argument("--episodes", type=int, default=DEFAULT_EPISODES,
                        help="episodes per random scenario (the seed examples have one each)")
    parser.add_argument("--agents", nargs="+", default=list(DEFAULT_AGENTS),
                        help="default agent names, 'module:Factory' or 'label=module:Factory'")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    parser.add_argument("--workers", type=int, default=max(1, min(2, os.cpu_count() or 1)),
                        help="worker processes (1: run in this process)")
    parser.add_argument("--base-seed", type=int, default=BASE_SEED, help="first benchmark seed (keep >= 1_000_000)")
    parser.add_argument("--bootstrap", type=int, default=2000, help="bootstrap resamples per confidence interval")
    parser.add_argument("--no-figures", action="store_true", help="skip the plots")
    parser.add_argument("--no-frames", action="store_true", help="skip the eye-camera frame strip")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no table on stdout")
    parser.add_argument("--strict", action="store_true", help="exit with status 1 if any episode failed")
    parser.add_argument("--list", action="store_true", help="list the scenarios and default agents, then exit")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if os.getcwd() not in sys.path:  # agents given by import path resolve from the working directory too
        sys.path.insert(1, os.getcwd())
    if args.list:
        for k, spec in enumerate(SCENARIOS):
            print(f"{k}  {spec.name:16s} {spec.description}")
        for label, spec in DEFAULT_AGENTS.items():
            print(f"agent {label:10s} {spec}")
        return 0
    try:
        if not 1 <= args.episodes <= SEED_BLOCK:
            raise ValueError(f"--episodes must be in [1, {SEED_BLOCK}] (one seed block per scenario), got {args.episodes}")
        if args.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {args.workers}")
        if args.base_seed < BASE_SEED:
            print(f"warning: --base-seed {args.base_seed} < {BASE_SEED:_} overlaps training/tuning seeds",
                  file=sys.stderr)
        config = Config(agents=parse_agents(_split(args.agents)), scenarios=parse_scenarios(_split(args.scenarios)),
                        episodes=args.episodes, out=args.out, workers=args.workers, base_seed=args.base_seed,
                        figures=not args.no_figures, frames=not args.no_frames, progress=not args.quiet,
                        bootstrap=args.bootstrap,
                        command=" ".join(["python benchmark.py", *(argv if argv is not None else sys.argv[1:])]))
    except ValueError as error:
        parser.error(str(error))
    report = run_benchmark(config)
    if not args.quiet:
        print(render_markdown(report).split("\n## Figures")[0].split("\n## Definitions")[0])
    print(f"wrote {Path(config.out) / 'benchmark.md'}, {Path(config.out) / 'benchmark.json'} and "
          f"{len(report['figures'])} figure(s) in {report['meta']['wall_s']:.1f} s (wall time)")
    if args.strict and any(row["failed"] or row["diverged"] for row in report["results"]):
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

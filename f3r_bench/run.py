"""A whole benchmark run: check and lock the output folder, run the episodes, aggregate, draw,
write the report."""

from __future__ import annotations

import datetime
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

from agents.evaluation import describe
from f3r_bench import aggregate as _aggregate
from f3r_bench import compare, figures, output, report, runner
from f3r_bench.config import Config
from f3r_bench.scenarios import acting_track, episode_seeds
from f3r_eval.machine import machine_info
from f3r_eval.seeds import BENCHMARK_BLOCK

__all__ = ["run_benchmark"]

ROOT = Path(__file__).resolve().parent.parent


def _machine() -> str:
    info = machine_info()
    return (f"{info['cores']}-core CPU ({info['cpu']}), {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}")


def _git_commit() -> str | None:
    """The checkout's commit (None outside a git checkout)."""
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True,
                             timeout=5)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def run_benchmark(config: Config, ray: str | None = None) -> dict[str, Any]:
    """Run the benchmark described by ``config`` and write its report (``benchmark.md``,
    ``benchmark.json``, ``figures/``) into ``config.out``; returns the report. ``ray``: run the
    episodes on Ray at that address instead of the process pool (:mod:`f3r_bench.ray_pool`;
    ``"local"``: a Ray of ``config.workers`` CPUs on this machine), the same tasks and seeds, so
    the same report but for its timing and ``meta["ray"]`` (where it ran);
    :class:`f3r_bench.ray_pool.ClusterError` if Ray cannot be started or reached (nothing written).

    The output folder is checked and locked before any episode runs
    (:class:`f3r_bench.output.OutputError` if it cannot take the report, another run holds it, or
    it already holds a report and ``config.replace`` is False), and every file is written at the
    end, all or none (:func:`f3r_bench.output.write_files`)."""
    out = output.check_folder(Path(config.out))
    with output.lock_folder(out):
        if not config.replace:
            output.check_no_report(out)
        return _run(config, out, ray)


def _run(config: Config, out: Path, ray: str | None = None) -> dict[str, Any]:
    started = time.perf_counter()
    tasks = runner.build_tasks(config)
    on_ray: dict[str, Any] | None = None
    if ray is None:
        done = runner.execute(tasks, config.workers, config.progress)
    else:
        from f3r_bench import ray_pool

        with ray_pool.cluster(ray, config.workers) as on_ray:
            done = runner.execute(tasks, config.workers, config.progress, on_ray=True)
    run_s = time.perf_counter() - started

    by_pair: dict[tuple[str, str], list] = {}
    frames: dict[str, Any] = {}
    agent_info: dict[str, dict[str, Any]] = {
        label: {"spec": spec, "name": label, "privileged": None, "learned": None, "loaded": False,
                "load_error": None, "reads": None, "model": None}
        for label, spec in config.agents}
    for task in done:
        info = agent_info[task["agent"]]
        if "agent_name" in task:
            info.update(name=task["agent_name"], privileged=task["privileged"], learned=task["learned"],
                        loaded=True, reads=task.get("reads"), model=task.get("model"))
        elif "load_error" in task:
            info["load_error"] = task["load_error"]
        if task["kind"] == "frames":
            frames[task["agent"]] = task["episodes"][0]
        elif task["kind"] == "sweep":
            for name, episodes in task["sweep_episodes"]:
                by_pair.setdefault((task["agent"], name), []).extend(episodes)
        else:
            by_pair.setdefault((task["agent"], task["scenario"].name), []).extend(task["episodes"])

    notes: list[str] = []
    rows = []
    specs = config.all_scenarios()
    for spec in specs:  # grouped by scenario: the agents side by side
        for label, agent_spec in config.agents:
            if not config.acts_on(agent_spec, acting_track(spec)):
                continue  # an agent of other tracks: no row
            if spec.track == "margins" and (label, spec.name) not in by_pair:
                continue  # a sweep that stopped before this setting
            episodes = by_pair.get((label, spec.name), [])
            try:
                rows.append(_aggregate.aggregate(label, spec, episodes, config.bootstrap))
            except Exception as error:  # noqa: BLE001
                notes.append(f"aggregating {label} on {spec.name} failed: {describe(error)}")
                rows.append({"agent": label, "scenario": spec.name, "status": "failed", "episodes": len(episodes),
                             "completed": 0, "failed": len(episodes), "diverged": 0,
                             "errors": [f"aggregation: {describe(error)}"], "metrics": {}, "per_episode": []})

    scenarios = {spec.name: {"description": spec.description, "track": spec.track, "env_id": spec.env_id,
                             "env_kwargs": spec.env_kwargs, "reset_options": spec.reset_options,
                             "start": spec.start, "mismatch": spec.mismatch, "impulse": spec.impulse,
                             "sweep": spec.sweep,
                             "seeds": report.seed_range(episode_seeds(spec, config.episodes_of(spec),
                                                                      config.base_seed))}
                 for spec in specs}
    notes.extend(_aggregate.unequal_episodes(rows, scenarios))
    labels = [label for label, _ in config.agents]
    compared = [row for row in rows if scenarios[row["scenario"]]["track"] != "margins"]
    margin_specs = [spec for spec in specs if spec.track == "margins"]
    camera = [spec for spec in margin_specs if acting_track(spec) == "realistic"]  # the camera arm's sweeps
    try:
        comparisons = compare.paired_comparisons(compared, labels, config.bootstrap)
    except Exception as error:  # noqa: BLE001
        notes.append(f"the paired comparisons failed: {describe(error)}")
        comparisons = []
    try:
        margins = compare.margins(rows, margin_specs, labels) if margin_specs else {}  # only the agents that ran
    except Exception as error:  # noqa: BLE001
        notes.append(f"the margins failed: {describe(error)}")
        margins = {}
    try:
        families = {"realistic": [spec.name for spec in specs if spec.track == "realistic"],
                    **{f"margins/{quantity}": [spec.name for spec in margin_specs if spec.sweep[0] == quantity]
                       for quantity in dict.fromkeys(spec.sweep[0] for spec in margin_specs)}}
        learned_vs_classical = compare.against_best_classical(rows, agent_info, families, config.bootstrap)
    except Exception as error:  # noqa: BLE001
        notes.append(f"the learned agents' comparison with the best observation-only classical law failed: "
                     f"{describe(error)}")
        learned_vs_classical = {"best": {}, "comparisons": []}
    result = {
        "meta": {
            "command": config.command,
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": _machine(),
            "workers": config.workers if on_ray is None else on_ray["cpus"],
            "git_commit": _git_commit(),
            "base_seed": config.base_seed,
            "seed_block": BENCHMARK_BLOCK,
            "episodes_per_random_scenario": config.episodes,
            "episodes_per_realistic_scenario": config.realistic_episodes,
            "episodes_per_margin_setting": config.margin_episodes if config.margins else 0,
            "episodes_per_camera_margin_setting": (config.episodes_of(camera[0]) if config.margins and camera else 0),
            "bootstrap_resamples": config.bootstrap,
            "confidence": 0.95,
            "episodes_wall_s": round(run_s, 1),
            **({} if on_ray is None else {"ray": on_ray}),
        },
        "definitions": report.definitions(config.bootstrap),
        "agents": agent_info,
        "scenarios": scenarios,
        "results": rows,
        "comparisons": comparisons,
        "margins": margins,
        "learned_vs_classical": learned_vs_classical,
        "figures": {},
        "notes": notes,
    }
    drawn = (figures.draw_figures(config, by_pair, frames, agent_info, notes, result)
             if config.figures or config.frames else {})
    result["figures"] = {title: path for title, (path, _) in drawn.items()}
    result["meta"]["wall_s"] = round(time.perf_counter() - started, 1)
    files = {path: png for path, png in drawn.values()}
    files["benchmark.json"] = report.render_json(result).encode("utf-8")
    files["benchmark.md"] = report.render_markdown(result).encode("utf-8")
    output.write_files(out, files)
    return result

"""The benchmark's wall time by backend and workers: the same run through the process pool and
through a local Ray, with 1 and 2 workers (docs/cluster.md).

    python scripts/cluster_scaling.py                      # writes results/cluster_scaling.json and .md
    python scripts/cluster_scaling.py --repeats 3 --workers 1,2,4 --out /tmp/scaling
    python scripts/cluster_scaling.py --render             # rewrites the .md from the .json, measuring nothing

Each measurement is ``python benchmark.py RUN --workers W`` (the pool; W = 1 runs in the command's
own process) or ``... --workers W --ray`` (a Ray of W CPUs started by the command for the run and
shut down at its end) in a subprocess of its own, timed from its start to its exit: Python's start,
the imports, Ray's start, the episodes and the report. ``RUN`` is :data:`RUN` unless ``--run``
gives another (one string). The configurations alternate (every one once, then again for
``--repeats``), so a change in the machine's load falls on all of them. Beside each time: the
benchmark's own ``episodes_wall_s`` (its episodes only), Ray's start (``meta.ray.start_s``) and the
machine's 1-minute load average before and after it: the numbers are only as quiet as the machine
was. Every run's report is checked to be the same as the first's apart from the timing fields
(the same tasks and seeds, whatever the backend).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from f3r_eval.machine import machine_info

ROOT = Path(__file__).resolve().parent.parent
RUN = ("--agents pd,pointing --scenarios ideal --episodes 10 --no-margins --no-frames --no-figures --quiet "
       "--bootstrap 500")
"""The measured run: two classical agents on the ideal track's eight scenarios, 10 episodes of each
random one, no figures (their drawing is the same time on any backend)."""
TIMING = {"meta": ("command", "date", "wall_s", "episodes_wall_s", "ray", "workers"), "row": ("agent_ms_per_step",)}
"""The fields of a report that may differ between runs of the same tasks."""


def _comparable(report: dict) -> dict:
    report = json.loads(json.dumps(report))
    for key in TIMING["meta"]:
        report["meta"].pop(key, None)
    for row in report["results"]:
        for key in TIMING["row"]:
            row.pop(key, None)
    return report


def measure(run: str, backend: str, workers: int, out: Path) -> dict:
    """One run of the benchmark: its wall time from outside, and what its report says."""
    command = [sys.executable, str(ROOT / "benchmark.py"), *shlex.split(run), "--workers", str(workers),
               "--out", str(out), "--force", *(["--ray"] if backend == "ray" else [])]
    load_before = os.getloadavg()[0]
    started = time.perf_counter()
    result = subprocess.run(command, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - started
    if result.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed ({result.returncode}):\n{result.stderr[-3000:]}")
    report = json.loads((out / "benchmark.json").read_text())
    meta = report["meta"]
    return {"backend": backend, "workers": workers, "wall_s": round(wall, 1),
            "episodes_wall_s": meta["episodes_wall_s"],
            "ray_start_s": (meta.get("ray") or {}).get("start_s"),
            "load_1min_before": round(load_before, 2), "load_1min_after": round(os.getloadavg()[0], 2),
            "episodes": sum(row["episodes"] for row in report["results"]), "_report": _comparable(report)}


def summarize(runs: list[dict]) -> list[dict]:
    """One row per (backend, workers): the median wall time of its runs and the speed-up over the
    same backend's 1 worker."""
    rows = []
    for backend in dict.fromkeys(run["backend"] for run in runs):
        for workers in sorted({run["workers"] for run in runs if run["backend"] == backend}):
            mine = [run for run in runs if run["backend"] == backend and run["workers"] == workers]
            rows.append({"backend": backend, "workers": workers, "runs": len(mine),
                         "wall_s": round(statistics.median(r["wall_s"] for r in mine), 1),
                         "episodes_wall_s": round(statistics.median(r["episodes_wall_s"] for r in mine), 1),
                         "ray_start_s": (round(statistics.median(r["ray_start_s"] for r in mine), 1)
                                         if backend == "ray" else None),
                         "load_1min": round(statistics.mean(r["load_1min_before"] for r in mine), 2)})
    for row in rows:
        base = next((r for r in rows if r["backend"] == row["backend"] and r["workers"] == 1), None)
        row["speedup"] = round(base["wall_s"] / row["wall_s"], 2) if base else None
    return rows


def markdown(data: dict) -> str:
    machine = data["machine"]
    lines = [
        "# The benchmark's wall time: process pool and local Ray, by workers",
        "",
        f"Written by `python scripts/cluster_scaling.py` on {data['date']}: {machine['cores']}-core {machine['cpu']}, "
        f"Ray {data['ray_version']}. The run: `python benchmark.py {data['run']}` with `--workers W` (the pool) "
        f"or `--workers W --ray` (a local Ray of W CPUs), {data['episodes']} episodes, each configuration run "
        f"{data['repeats']} time(s) in alternation; wall time from the command's start to its exit (median), "
        "the benchmark's own `episodes_wall_s` (from building the tasks to the last result: Ray's start is in it), "
        "Ray's start (`meta.ray.start_s`).",
        "",
        f"**The machine was not idle**: it is shared with other people's long training jobs (1-minute load average "
        f"{data['load_1min_min']}-{data['load_1min_max']} during the runs, on {machine['cores']} cores), so these "
        "times are slower and noisier than an idle machine's, and 2 workers get less than 2 cores.",
        "",
        "| backend | workers | wall time | episodes' wall time (Ray's start included) | Ray's start | "
        "speed-up over 1 worker | load (1 min) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in data["summary"]:
        start = f"{row['ray_start_s']} s" if row["ray_start_s"] is not None else "-"
        lines.append(f"| {'local Ray' if row['backend'] == 'ray' else 'process pool'} | {row['workers']} | "
                     f"{row['wall_s']} s | {row['episodes_wall_s']} s | {start} | {row['speedup']}x | "
                     f"{row['load_1min']} |")
    lines += ["", f"Every run's report was the same as the first's apart from the timing fields: "
              f"**{'yes' if data['same_reports'] else 'NO'}**.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", default=RUN, help="the benchmark's options (one string; --workers, --out, --ray added)")
    parser.add_argument("--workers", default="1,2", help="worker counts, comma-separated")
    parser.add_argument("--backends", default="pool,ray", help="pool, ray or both")
    parser.add_argument("--repeats", type=int, default=1, help="runs of each configuration")
    parser.add_argument("--out", type=Path, default=ROOT / "results", help="folder of cluster_scaling.json and .md")
    parser.add_argument("--render", action="store_true",
                        help="measure nothing: rewrite cluster_scaling.md from the cluster_scaling.json in --out")
    args = parser.parse_args(argv)
    if args.render:
        data = json.loads((args.out / "cluster_scaling.json").read_text())
        (args.out / "cluster_scaling.md").write_text(markdown(data))
        return 0
    backends = [b for b in args.backends.split(",") if b]
    if set(backends) - {"pool", "ray"}:
        parser.error("--backends: pool, ray")
    workers = [int(w) for w in args.workers.split(",") if w]
    import ray  # the ray backend needs it: fail here, not after the pool's runs

    runs = []
    with tempfile.TemporaryDirectory() as scratch:
        for _ in range(args.repeats):
            for backend in backends:
                for w in workers:
                    run = measure(args.run, backend, w, Path(scratch) / f"{backend}-{w}")
                    print(f"{backend:4s} workers={w} wall {run['wall_s']:7.1f} s  episodes {run['episodes_wall_s']:7.1f} s"
                          f"  load {run['load_1min_before']:.2f}", flush=True)
                    runs.append(run)
    same = all(run["_report"] == runs[0]["_report"] for run in runs)
    for run in runs:
        del run["_report"]
    loads = [run[key] for run in runs for key in ("load_1min_before", "load_1min_after")]
    data = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "machine": machine_info(), "ray_version": ray.__version__, "run": args.run, "repeats": args.repeats,
            "episodes": runs[0]["episodes"], "load_1min_min": min(loads), "load_1min_max": max(loads),
            "note": "measured on a machine shared with other people's training jobs: not idle (see the load averages)",
            "same_reports": same, "summary": summarize(runs), "runs": runs}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "cluster_scaling.json").write_text(json.dumps(data, indent=2) + "\n")
    (args.out / "cluster_scaling.md").write_text(markdown(data))
    print(markdown(data))
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())

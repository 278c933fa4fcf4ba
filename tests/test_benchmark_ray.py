"""The benchmark on Ray (``benchmark.py --ray [ADDRESS]``, f3r_bench/ray_pool.py, docs/cluster.md):
the same tasks and seeds as the process pool, so the same report but for its timing; a worker that
dies loses only its own task, which is run again or fails its episodes; SIGTERM and Ctrl-C stop
the run with no Ray process left; without Ray installed, ``--ray`` is a one-line error naming the
``cluster`` extra.

Ray comes with the ``cluster`` extra, which ``.[dev]`` includes (so CI runs these tests); where it
is not installed the tests that need it skip. Each Ray run is a local Ray of 2 CPUs started by the
run (``--ray`` without an address), a few seconds to start on 2 busy cores."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from _processes import cleaned_up, stop, wait_for_gate  # tests/ is on sys.path
from _timing import HANG_GUARD

from f3r_bench import cli, ray_pool

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent
SMALL = ["--scenarios", "seed-example-2,acquisition", "--episodes", "3", "--margins", "--margin-episodes", "1",
         "--workers", "2", "--bootstrap", "100", "--quiet", "--no-figures"]
"""A small run with every kind of task: episodes, margin sweeps (one task each), the frame strip."""


def _env(**extra: str) -> dict[str, str]:
    """A subprocess's environment: the test agents found only through the working directory."""
    return {**{k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "RAY_ADDRESS")}, **extra}


def _benchmark(*args: str, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "benchmark.py"), *args], cwd=HERE, env=_env(**env),
                          capture_output=True, text=True, timeout=HANG_GUARD)


def _rows(report):
    return {(row["agent"], row["scenario"]): row for row in report["results"]}


def _ray():
    return pytest.importorskip("ray", reason=f"Ray is not installed ({ray_pool.EXTRA_HINT})")


# -- without Ray, and the extra -----------------------------------------------------------------


def test_ray_is_an_extra_of_its_own_that_dev_brings():
    """The default install needs none of Ray: it is the ``cluster`` extra (which ``dev`` includes,
    so CI runs this file), and the command line imports it only for a Ray run."""
    import tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    assert any(requirement.startswith("ray") for requirement in extras["cluster"])
    assert not any(requirement.startswith("ray") for requirement in project["dependencies"] + extras["benchmark"])
    assert "floating3r[cluster]" in extras["dev"]
    code = "import sys, f3r_bench.cli, f3r_bench.ray_pool; print('ray' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=HANG_GUARD).stdout.strip() == "False"


def test_ray_not_installed_is_a_one_line_error_naming_the_extra(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "ray_available", lambda: False)
    monkeypatch.setattr("f3r_bench.run.run_benchmark", lambda *a, **k: pytest.fail("a run started"))
    out = tmp_path / "out"
    assert cli.main(["--agents", "zero=_bench_agents:ZeroAgent", *SMALL, "--ray", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert err.startswith("benchmark.py: error: --ray needs Ray") and '".[cluster]"' in err
    assert not out.exists()


def test_ray_unavailable_from_python_too(monkeypatch):
    monkeypatch.setattr(ray_pool.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(ray_pool.RayUnavailable, match=r"cluster"):
        ray_pool.require()


def test_an_empty_address_is_refused(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["--agents", "zero=_bench_agents:ZeroAgent", "--ray", ""])
    assert exit_.value.code == 2 and "--ray: give a Ray address" in capsys.readouterr().err


def test_a_cluster_that_cannot_be_reached_is_a_one_line_error_and_nothing_is_written(tmp_path, monkeypatch, capsys):
    """``ray.init`` failing (no cluster at the address) ends the run before any episode: exit 2,
    one line naming the address, the folder left empty (no lock)."""
    ray = _ray()

    def refuse(**options):
        assert options["address"] == "auto"
        raise ConnectionError("Could not find any running Ray instance.")

    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", refuse)
    monkeypatch.setattr(ray, "shutdown", lambda: None)
    monkeypatch.setattr("f3r_bench.runner.execute", lambda *a, **k: pytest.fail("episodes ran"))
    out = tmp_path / "out"
    assert cli.main(["--agents", "zero=_bench_agents:ZeroAgent", *SMALL, "--ray", "auto", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err == ("benchmark.py: error: could not connect to the Ray cluster at auto: ConnectionError: Could not "
                   "find any running Ray instance.; nothing was written\n")
    assert list(out.iterdir()) == []


# -- on a local Ray -----------------------------------------------------------------------------


@pytest.mark.slow  # ~30 s: the same small run in the process pool and on a local Ray
def test_the_same_run_on_ray_gives_the_report_of_the_process_pool(tmp_path):
    """Every kind of task (episodes, a batched agent's lockstep batches, margin sweeps, the frame
    strip): the two reports are the same JSON apart from the timing (the wall times, the agents'
    measured ms/step), the date, the command and ``meta.ray`` (where it ran)."""
    _ray()
    agents = ["--agents", "zero=_bench_agents:ZeroAgent", "los=_bench_agents:BatchedLOS", "nan=_bench_agents:NaNAgent"]
    reports = []
    for name, backend in (("pool", []), ("ray", ["--ray"])):
        result = _benchmark(*agents, *SMALL, *backend, "--out", str(tmp_path / name))
        assert result.returncode == 0, result.stderr[-3000:]
        reports.append(json.loads((tmp_path / name / "benchmark.json").read_text()))
    pool, on_ray = reports
    assert "ray" not in pool["meta"]
    assert on_ray["meta"]["ray"]["address"] == "local" and on_ray["meta"]["ray"]["cpus"] == 2
    assert on_ray["meta"]["workers"] == pool["meta"]["workers"] == 2
    for report in reports:
        for key in ("command", "date", "wall_s", "episodes_wall_s", "ray"):
            report["meta"].pop(key, None)
        for row in report["results"]:
            ms = row.pop("agent_ms_per_step", None)
            assert ms is None or ms >= 0  # None: no episode completed
    assert pool == on_ray
    rows = _rows(pool)
    assert rows[("zero", "acquisition")]["status"] == rows[("los", "acquisition")]["status"] == "ok"
    assert rows[("nan", "acquisition")]["status"] == "failed"  # an agent's failure: the same failed episodes
    assert any(track == "margins" for track in (s["track"] for s in pool["scenarios"].values()))
    assert (tmp_path / "ray" / "figures").is_dir()  # the frame strip, rendered in a Ray worker
    assert sorted(p.name for p in (tmp_path / "ray" / "figures").iterdir()) == \
        sorted(p.name for p in (tmp_path / "pool" / "figures").iterdir())


@pytest.mark.slow  # ~25 s: a local Ray, four workers killed
def test_a_ray_worker_that_dies_is_retried_and_one_that_always_dies_fails_only_its_episodes(tmp_path):
    """An agent that kills its worker process (``os._exit``) on the run's first episode: Ray runs
    its task again and its episodes are those of the zero-torque agent it is. One that kills its
    worker every time: its task is run 1 + MAX_RETRIES times, then its episodes are failed, named
    "worker failed" in the report; the other agents' tasks beside it are untouched, none missing."""
    _ray()
    deaths = tmp_path / "deaths"
    deaths.mkdir()
    result = _benchmark("--agents", "zero=_bench_agents:ZeroAgent", "once=_ray_agents:DiesOnce",
                        "always=_ray_agents:AlwaysDies", "--scenarios", "acquisition", "--episodes", "3",
                        "--workers", "2", "--bootstrap", "100", "--quiet", "--no-figures", "--no-frames", "--ray",
                        "--out", str(tmp_path / "out"), RAY_DEATHS=str(deaths))
    assert result.returncode == 0, result.stderr[-3000:]
    rows = _rows(json.loads((tmp_path / "out" / "benchmark.json").read_text()))
    assert set(rows) == {("zero", "acquisition"), ("once", "acquisition"), ("always", "acquisition")}
    assert len(list(deaths.glob("once-*"))) == 1  # it did die, once
    assert len(list(deaths.glob("always-*"))) == 1 + ray_pool.MAX_RETRIES  # every try of its one task
    once, zero, always = rows[("once", "acquisition")], rows[("zero", "acquisition")], rows[("always", "acquisition")]
    assert once["status"] == zero["status"] == "ok"
    assert once["per_episode"] == zero["per_episode"] and once["metrics"] == zero["metrics"]
    assert always["status"] == "failed" and always["failed"] == always["episodes"] == 3
    assert [e["seed"] for e in always["per_episode"]] == [e["seed"] for e in zero["per_episode"]]  # no silent gap
    assert any(error.startswith("worker failed") for error in always["errors"]), always["errors"]


@pytest.mark.slow  # ~15 s each: a local Ray started, stopped mid-run
@pytest.mark.parametrize("signum, group", [(signal.SIGTERM, False), (signal.SIGINT, True)],
                         ids=["sigterm", "ctrl-c-to-the-process-group"])
def test_a_signal_mid_run_cancels_the_ray_tasks_and_leaves_no_ray_process(tmp_path, signum, group):
    """SIGTERM to the run, or SIGINT to its whole process group (what Ctrl-C in a terminal does),
    while both Ray workers are held in an episode: exit 130 and the command's one line, nothing
    written, no lock left, and none of the run's processes alive (the Ray workers, raylet, GCS:
    ``ray.shutdown`` ends the local Ray). The local Ray's workers run at the run's niceness, as
    the pool's do."""
    psutil = pytest.importorskip("psutil")
    _ray()
    gate, out = tmp_path / "gate", tmp_path / "out"
    gate.mkdir()
    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "benchmark.py"), "--agents", "gated=_bench_agents:GatedAgent", "--scenarios",
         "acquisition", "--episodes", "20", "--workers", "2", "--bootstrap", "100", "--quiet", "--no-figures",
         "--no-frames", "--ray", "--out", str(out)],
        cwd=HERE, env=_env(BENCH_GATE=str(gate)), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=group)
    with cleaned_up(proc) as tracked:
        wait_for_gate(proc, gate)  # both tasks' first episode has started: each Ray worker holds one
        run = tracked[0]
        processes = run.children(recursive=True)
        tracked.extend(processes)
        workers = {int(p.name.split("-")[1]) for p in gate.glob("started-*")}
        assert workers <= {p.pid for p in processes}, [p.cmdline() for p in processes]  # the run's own Ray
        assert {psutil.Process(pid).nice() for pid in workers} == {run.nice()}  # as the pool's, not Ray's 15
        send = (lambda: os.killpg(proc.pid, signum)) if group else (lambda: proc.send_signal(signum))
        stdout, stderr, left = stop(proc, processes, send)
    assert proc.returncode == 130, stderr[-3000:]
    assert "Traceback" not in stderr, stderr[-3000:]
    assert stderr.strip().splitlines()[-1] == \
        f"benchmark.py: interrupted by {signal.Signals(signum).name}; nothing written to {out}"
    assert not left, left
    assert sorted(p.name for p in out.iterdir()) == []  # no lock, no report, no temporary file

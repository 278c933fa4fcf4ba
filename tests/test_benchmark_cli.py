"""The benchmark's command line as a new user meets it: the command's name in its usage line,
``--agents`` and ``--scenarios`` given more than once, an agent that never loaded (exit status 1,
one line naming it), a folder that already holds a report (refused without ``--force``, except the
default folder and ``--reference``), and SIGTERM, or SIGINT in a run started in the background,
stopping a run as Ctrl-C does: exit 130, one line, no lock left, no worker process alive."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from _processes import cleaned_up, stop, wait_for_gate  # tests/ is on sys.path
from _timing import HANG_GUARD

from f3r_bench import cli
from f3r_bench import output as bench_output
from f3r_bench.config import DEFAULT_OUT

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent
OPTIONS = ["--scenarios", "seed-example-2", "--workers", "1", "--bootstrap", "100", "--quiet", "--no-frames",
           "--no-figures"]
TINY = ["--agents", "zero=_bench_agents:ZeroAgent", *OPTIONS]


def _env(**extra: str) -> dict[str, str]:
    """A subprocess's environment: the test agents found only through the working directory."""
    return {**{k: v for k, v in os.environ.items() if k != "PYTHONPATH"}, **extra}


def _last_error_line(err: str) -> str:
    """The command's own message: its last line on stderr (no traceback anywhere)."""
    assert "Traceback" not in err, err
    return err.strip().splitlines()[-1]


@pytest.fixture
def configs(monkeypatch):
    """The configs ``main`` hands to the run (which does not run)."""
    seen = []
    monkeypatch.setattr("f3r_bench.run.run_benchmark", lambda config: seen.append(config) or
                        {"agents": {}, "figures": {}, "meta": {"wall_s": 0.0}, "notes": [], "results": []})
    return seen


# -- the command's name -------------------------------------------------------------------------


def test_the_usage_line_names_the_command_that_was_run(monkeypatch, capsys):
    result = subprocess.run([sys.executable, str(ROOT / "benchmark.py"), "--help"], capture_output=True, text=True,
                            timeout=HANG_GUARD)
    assert result.returncode == 0 and result.stdout.startswith("usage: benchmark.py "), result.stdout[:200]
    installed = shutil.which("floating3r-benchmark", path=str(Path(sys.executable).parent))
    if installed:  # the console script of an installed checkout
        result = subprocess.run([installed, "--help"], capture_output=True, text=True, timeout=HANG_GUARD)
        assert result.returncode == 0 and result.stdout.startswith("usage: floating3r-benchmark "), result.stdout[:200]
    for argv0, prog in (("/venv/bin/floating3r-benchmark", "floating3r-benchmark"), ("benchmark.py", "benchmark.py"),
                        ("/somewhere/pytest", "benchmark.py")):
        monkeypatch.setattr(sys, "argv", [argv0])
        assert cli.build_parser().prog == prog
        with pytest.raises(SystemExit):
            cli.main(["--episodes", "0"])
        assert capsys.readouterr().err.startswith(f"{prog}: error: argument --episodes"), prog


# -- options given more than once ---------------------------------------------------------------


def test_agents_and_scenarios_given_twice_add_up(configs):
    assert cli.main(["--agents", "pd", "--agents", "pointing", "--quiet"]) == 0
    assert [label for label, _ in configs[-1].agents] == ["pd", "pointing"]
    assert cli.main(["--agents", "pd,ppo", "pointing", "--agents", "proportional", "--scenarios", "acquisition",
                     "--scenarios", "tumbling", "cam-in-view", "--quiet"]) == 0
    assert [label for label, _ in configs[-1].agents] == ["pd", "ppo", "pointing", "proportional"]
    assert [spec.name for spec in configs[-1].scenarios] == ["acquisition", "tumbling", "cam-in-view"]
    assert not configs[-1].margins  # named scenarios: no margins unless asked for
    assert cli.main(["--quiet"]) == 0  # the defaults: every scenario, the margins, the default agents
    assert configs[-1].margins and [label for label, _ in configs[-1].agents] == ["pd", "pointing", "proportional", "ppo"]


# -- an agent that never loaded -----------------------------------------------------------------


@pytest.mark.parametrize("agent, why", [
    ("nosuchmodule:X", "No module named 'nosuchmodule'"),
    ("_bench_agents:NoSuchFactory", "NoSuchFactory"),
    ("_bench_agents:broken_factory", "no such policy file"),
], ids=["no-module", "no-factory", "factory-raises"])
def test_an_agent_that_never_loaded_is_an_error(tmp_path, monkeypatch, capsys, agent, why):
    monkeypatch.chdir(HERE)
    out = tmp_path / "out"
    assert cli.main(["--agents", "los=_bench_agents:LOSAgent", agent, *OPTIONS, "--out", str(out)]) == 1
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if "never loaded" in line]
    label = agent.rpartition(":")[2]
    assert len(lines) == 1 and lines[0].startswith(f"benchmark.py: error: agent {label} never loaded"), err
    assert why in lines[0]
    data = json.loads((out / "benchmark.json").read_text())  # the report is still written
    assert data["agents"]["los"]["loaded"] and not data["agents"][label]["loaded"]


def test_a_run_whose_agents_all_loaded_exits_0_and_strict_still_counts_failed_episodes(tmp_path, monkeypatch):
    monkeypatch.chdir(HERE)
    assert cli.main([*TINY, "--out", str(tmp_path / "a")]) == 0
    nan = ["--agents", "nan=_bench_agents:NaNAgent", *OPTIONS]
    assert cli.main([*nan, "--out", str(tmp_path / "b")]) == 0  # loaded, its episodes failed
    assert cli.main([*nan, "--strict", "--out", str(tmp_path / "c")]) == 1


# -- a folder that already holds a report -------------------------------------------------------


def _no_episodes(monkeypatch):
    from f3r_bench import runner

    def refuse(*args, **kwargs):
        raise AssertionError("an episode ran before the command was refused")

    monkeypatch.setattr(runner, "execute", refuse)


@pytest.mark.parametrize("name", ["benchmark.md", "benchmark.json"])
def test_a_folder_that_holds_a_report_is_refused_without_force(tmp_path, monkeypatch, capsys, name):
    monkeypatch.chdir(HERE)
    (tmp_path / name).write_text("the first run's report")
    with monkeypatch.context() as patch:
        _no_episodes(patch)
        assert cli.main([*TINY, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"benchmark.py: error: --out {tmp_path} already holds a report"), err
    assert "--force" in err and "unused --out" in err
    assert (tmp_path / name).read_text() == "the first run's report"  # untouched
    assert not (tmp_path / bench_output.LOCK_NAME).exists()
    assert cli.main([*TINY, "--out", str(tmp_path), "--force"]) == 0  # replaced, on request
    assert json.loads((tmp_path / "benchmark.json").read_text())["meta"]["command"].endswith("--force")


def test_a_second_run_into_the_same_out_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(HERE)
    assert cli.main([*TINY, "--out", str(tmp_path)]) == 0
    first = (tmp_path / "benchmark.json").read_bytes()
    capsys.readouterr()
    assert cli.main([*TINY, "--out", str(tmp_path)]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "benchmark.json").read_bytes() == first


def test_the_default_folder_keeps_the_latest_run_and_says_it_replaced_one(tmp_path, monkeypatch, capsys):
    """``python benchmark.py`` run twice: the second replaces the first's report in runs/benchmark/
    (the README's command, run again), and its last line says so."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(HERE))  # the test agents
    assert cli.main(TINY) == 0
    assert "replaced" not in capsys.readouterr().out
    assert cli.main(TINY) == 0 and cli.main([*TINY, "--out", str(DEFAULT_OUT)]) == 0
    assert cli.main([*TINY, "--out", str(tmp_path / DEFAULT_OUT)]) == 0  # the same folder, however it is named
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3 and all(line.endswith("the previous report there was replaced") for line in lines), lines
    assert lines[0].startswith(f"wrote {DEFAULT_OUT / 'benchmark.md'}")


def test_reference_refreshes_results_and_force_is_what_lets_an_explicit_out_be_replaced(configs):
    assert cli.main(["--reference", "--quiet"]) == 0 and configs[-1].replace
    assert configs[-1].out == ROOT / "results"
    assert cli.main(["--quiet"]) == 0 and configs[-1].replace and configs[-1].out == DEFAULT_OUT
    assert cli.main(["--quiet", "--out", "/tmp/elsewhere"]) == 0 and not configs[-1].replace
    assert cli.main(["--quiet", "--out", "/tmp/elsewhere", "--force"]) == 0 and configs[-1].replace


def test_run_benchmark_refuses_a_report_unless_told_to_replace_it(tmp_path):
    from f3r_bench.config import Config
    from f3r_bench.run import run_benchmark
    from f3r_bench.scenarios import parse_scenarios

    (tmp_path / "benchmark.md").write_text("kept")
    config = Config(agents=[("zero", "_bench_agents:ZeroAgent")], scenarios=parse_scenarios(["seed-example-2"]),
                    out=tmp_path, workers=1, figures=False, frames=False, progress=False, bootstrap=100)
    with pytest.raises(bench_output.OutputError, match="already holds a report"):
        run_benchmark(config)
    assert (tmp_path / "benchmark.md").read_text() == "kept"


# -- signals --------------------------------------------------------------------------------------


def _caught_signals(pid: int) -> int:
    """The signals process ``pid`` has a handler for (a bit mask, /proc/<pid>/status)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("SigCgt:"):
            return int(line.split()[1], 16)
    raise AssertionError("no SigCgt line")


@pytest.mark.slow  # ~10 s: a real run in 2 worker processes
@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads signal dispositions from /proc (Linux)")
@pytest.mark.parametrize("signum, background", [(signal.SIGTERM, False), (signal.SIGINT, True)],
                         ids=["sigterm", "sigint-in-the-background"])
def test_a_signal_mid_run_stops_the_benchmark_as_ctrl_c_does(tmp_path, signum, background):
    """SIGTERM (what ``kill`` and service managers send), and SIGINT to a run started in the
    background (the shell starts it with SIGINT ignored), sent while both workers are in an
    episode: exit status 130, one line, no lock left in --out, nothing written, and no process of
    the run alive (the workers and multiprocessing's resource tracker)."""
    pytest.importorskip("psutil")
    gate, out = tmp_path / "gate", tmp_path / "out"
    gate.mkdir()

    def as_in_the_background():  # what `&` in a non-interactive shell and nohup's callers do
        signal.signal(signal.SIGINT, signal.SIG_IGN)

    proc = subprocess.Popen(
        [sys.executable, str(ROOT / "benchmark.py"), "--agents", "gated=_bench_agents:GatedAgent", "--scenarios",
         "acquisition", "--episodes", "20", "--workers", "2", "--bootstrap", "100", "--quiet", "--no-figures",
         "--no-frames", "--out", str(out)],
        cwd=HERE, env=_env(BENCH_GATE=str(gate)), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=as_in_the_background if background else None)
    with cleaned_up(proc) as tracked:
        wait_for_gate(proc, gate)  # both tasks' first episode has started: each worker holds one
        processes = tracked[0].children(recursive=True)
        tracked.extend(processes)
        workers = [p for p in processes if "spawn_main" in " ".join(p.cmdline())]
        assert len(workers) == 2, [p.cmdline() for p in processes]
        assert (out / bench_output.LOCK_NAME).exists()
        assert _caught_signals(proc.pid) & (1 << (signum - 1)), "the run does not handle the signal: it would be ignored"
        stdout, stderr, left = stop(proc, processes, lambda: proc.send_signal(signum))
    assert proc.returncode == 130, stderr[-2000:]
    assert _last_error_line(stderr) == f"benchmark.py: interrupted by {signal.Signals(signum).name}; nothing written to {out}"
    assert not left, left
    assert sorted(p.name for p in out.iterdir()) == []  # no lock, no report, no temporary file

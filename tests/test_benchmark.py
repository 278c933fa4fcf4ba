"""The benchmark (f3r_bench, benchmark.py): a tiny run writes the report and figures, reproducibly;
failures are reported, not fatal."""

import copy
import errno
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest
from _timing import HANG_GUARD

import f3r_env  # noqa: F401  (registers Floating3R-v0)
from f3r_bench import config as bench_config
from f3r_bench import figures as bench_figures
from f3r_bench import output as bench_output
from f3r_bench import scenarios as bench_scenarios
from f3r_bench.config import DEFAULT_AGENTS, LEARNED_AGENTS, REFERENCE_EPISODES, Config, parse_agents
from f3r_bench.run import run_benchmark
from f3r_bench.scenarios import BENCHMARK_SCENARIOS, episode_seeds, parse_scenarios, perturbed_params
from f3r_env import Params
from f3r_eval.wrappers import BaseImpulse, NominalModelView

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent

TEST_AGENTS = {
    "zero": "_bench_agents:ZeroAgent",
    "los": "_bench_agents:LOSAgent",
    "random": "_bench_agents:RandomAgent",
    "nan": "_bench_agents:NaNAgent",
    "raises": "_bench_agents:RaisingAgent",
    "broken": "_bench_agents:broken_factory",
    "priv": "_bench_agents:PrivilegedZero",
    "learned": "_bench_agents:LearnedZero",
}


def _config(tmp_path, agents, scenarios, episodes=2, **kwargs):
    kwargs.setdefault("workers", 1)
    kwargs.setdefault("progress", False)
    kwargs.setdefault("bootstrap", 200)
    return Config(agents=[(a, TEST_AGENTS[a]) for a in agents], scenarios=parse_scenarios(scenarios),
                  episodes=episodes, out=tmp_path, **kwargs)


def _rows(report):
    return {(row["agent"], row["scenario"]): row for row in report["results"]}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """One small run with working and failing agents, every figure and the frame strip."""
    out = tmp_path_factory.mktemp("bench")
    config = _config(out, ["zero", "los", "nan", "raises", "broken", "priv"],
                     ["seed-example-1", "moving-circular", "mismatch", "disturbance", "cam-outside-view",
                      "cam-mismatch"], episodes=2, realistic_episodes=2)
    return out, run_benchmark(config)


@pytest.mark.slow  # the tiny run: ~8 s
def test_tiny_run_writes_markdown_json_and_figures(tiny_run):
    out, report = tiny_run
    markdown = (out / "benchmark.md").read_text()
    data = json.loads((out / "benchmark.json").read_text())
    assert "| seed-example-1 | zero |" in markdown and "## Ideal track: pointing accuracy" in markdown
    assert "| cam-outside-view | zero |" in markdown and "## Realistic track: pointing accuracy" in markdown
    assert "## Paired comparisons" in markdown and data["comparisons"]
    assert data["meta"]["base_seed"] == 1_000_000 and data["meta"]["wall_s"] > 0
    names = {"seed-example-1.png", "final_errors.png", "tracking.png", "eye_frames.png", "realistic_success.png",
             "realistic_errors.png"}
    assert {Path(p).name for p in data["figures"].values()} == names
    for name in names:
        path = out / "figures" / name
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000
        assert f"figures/{name}" in markdown
    assert not [p for p in out.rglob("*.tmp")]  # no temporary file left behind
    zero = _rows(report)[("zero", "mismatch")]
    assert zero["status"] == "ok" and zero["completed"] == 2
    assert len(zero["per_episode"]) == 2 and all("param_factors" in e for e in zero["per_episode"])
    metrics = zero["metrics"]
    assert metrics["effort_median"]["value"] == 0.0 and metrics["peak_torque_median"]["value"] == 0.0
    assert metrics["success_rate"]["value"] == 0.0
    assert 0 < metrics["final_error_median_deg"]["value"] <= 180
    assert metrics["final_error_median_deg"]["ci_low"] <= metrics["final_error_median_deg"]["value"]


@pytest.mark.slow  # the tiny run: ~8 s
def test_failing_agents_are_reported_and_the_others_written(tiny_run):
    out, report = tiny_run
    rows = _rows(report)
    markdown = (out / "benchmark.md").read_text()
    for label, message in (("nan", "NaN"), ("raises", "exploded on purpose")):
        for scenario in ("seed-example-1", "moving-circular", "mismatch", "disturbance", "cam-mismatch"):
            row = rows[(label, scenario)]
            assert row["status"] == "failed" and row["failed"] == row["episodes"]
            assert any(message in e for e in row["errors"])
            assert row["metrics"]["success_rate"]["value"] == 0.0
        assert f"| seed-example-1 | {label} |" in markdown
    assert report["agents"]["broken"]["load_error"] and "no such policy file" in report["agents"]["broken"]["load_error"]
    assert "**broken** not available" in markdown
    assert markdown.count("**FAILED**") >= 3 * 4 * 2  # nan, raises, broken: 4 scenarios, 2 tables
    assert rows[("los", "moving-circular")]["status"] == "ok"
    assert rows[("los", "moving-circular")]["metrics"]["peak_torque_median"]["value"] > 0


@pytest.mark.slow  # the tiny run: ~8 s
def test_privileged_agents_are_labelled_and_see_the_nominal_model(tiny_run):
    out, report = tiny_run
    assert report["agents"]["priv"]["privileged"] is True and report["agents"]["zero"]["privileged"] is False
    markdown = (out / "benchmark.md").read_text()
    assert "| mismatch | privileged-zero † |" in markdown and "† privileged" in markdown
    # PrivilegedZero raises if it is shown the perturbed parameters; it ran every episode
    assert _rows(report)[("priv", "mismatch")]["status"] == "ok"
    assert _rows(report)[("priv", "cam-mismatch")]["status"] == "ok"


def test_the_json_marks_each_agent_learned_or_classical_and_privileged_or_observation_only(tmp_path):
    """What each agent declares (agents.base.Agent's ``learned`` and ``privileged``) is in the
    JSON's agents, for the comparisons to be computed; an agent that could not be built has
    neither mark (None)."""
    config = _config(tmp_path, ["zero", "priv", "learned", "broken"], ["seed-example-1"], figures=False, frames=False)
    run_benchmark(config)
    agents = json.loads((tmp_path / "benchmark.json").read_text())["agents"]
    marks = {label: (info["learned"], info["privileged"]) for label, info in agents.items()}
    assert marks == {"zero": (False, False), "priv": (False, True), "learned": (True, False), "broken": (None, None)}
    markdown = (tmp_path / "benchmark.md").read_text()  # and the report's agents table says so in words
    assert "| **learned-zero** | learned, observation-only |" in markdown
    assert "| **privileged-zero †** | classical, privileged |" in markdown and "| **broken** | —, — |" in markdown


@pytest.mark.slow  # the tiny run: ~8 s
def test_the_realistic_track_measures_with_the_camera_and_starts_outside_the_view(tiny_run):
    """The realistic scenarios run Floating3RCamera-v0 (the sensed observation: a zero-torque agent
    never sees the target it starts away from) and the outside-view starts are outside the view."""
    out, report = tiny_run
    data = json.loads((out / "benchmark.json").read_text())
    assert data["scenarios"]["cam-outside-view"]["env_id"] == "Floating3RCamera-v0"
    assert data["scenarios"]["cam-outside-view"]["track"] == "realistic"
    zero = _rows(report)[("zero", "cam-outside-view")]  # no torque: only the base's slow tumble turns it
    assert zero["status"] == "ok" and all(e["final_error_deg"] > 10.0 for e in zero["per_episode"])
    assert zero["metrics"]["final_error_median_px"]["value"] > 70 and zero["metrics"]["success_rate"]["value"] == 0
    spec = parse_scenarios(["cam-outside-view"])[0]
    env = gymnasium.make(spec.env_id)
    for seed in episode_seeds(spec, 2):
        _, info = env.reset(seed=seed, options=bench_scenarios.reset_options(spec, env, seed))
        assert not info["target_in_view"] and np.degrees(info["pointing_angle"]) >= 45.0  # the episode's start
    assert _rows(report)[("los", "cam-mismatch")]["status"] == "ok"


def _without_pythonpath() -> dict[str, str]:
    """The environment of a subprocess that finds the test agents only through the working directory."""
    return {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}


def _benchmark(*args: str, cwd: Path = HERE, timeout: float = HANG_GUARD) -> subprocess.CompletedProcess:
    """``python benchmark.py ARGS`` in a subprocess, from ``cwd`` (the tests' folder: the agents
    given as ``_bench_agents:...`` resolve from the working directory)."""
    return subprocess.run([sys.executable, str(ROOT / "benchmark.py"), *args], capture_output=True, text=True,
                          env=_without_pythonpath(), cwd=cwd, timeout=timeout)


@pytest.mark.slow
def test_same_seeds_give_the_same_numbers_in_process_and_in_parallel(tmp_path, monkeypatch):
    from f3r_bench.cli import main

    args = ["--agents", "zero=_bench_agents:ZeroAgent", "rnd=_bench_agents:RandomAgent", "los=_bench_agents:LOSAgent",
            "--scenarios", "acquisition,disturbance,mismatch", "--episodes", "3", "--no-frames", "--no-figures",
            "--bootstrap", "300", "--quiet"]
    runs = []
    for k, workers in enumerate((2, 1)):
        out = tmp_path / f"run{k}"
        result = _benchmark(*args, "--workers", str(workers), "--out", str(out))
        assert result.returncode == 0, result.stderr[-2000:]
        assert "wall time" in result.stdout
        runs.append(json.loads((out / "benchmark.json").read_text()))
    monkeypatch.chdir(HERE)
    assert main([*args, "--workers", "1", "--out", str(tmp_path / "run2")]) == 0  # in this process
    runs.append(json.loads((tmp_path / "run2" / "benchmark.json").read_text()))
    for run in runs:  # the agents' compute time is measured, not simulated: the one field that may differ
        for row in run["results"]:
            assert row.pop("agent_ms_per_step") >= 0
    assert runs[0]["results"] == runs[1]["results"] == runs[2]["results"]
    assert all(row["status"] == "ok" for row in runs[0]["results"])
    # ...and different seeds give different numbers
    finals = {row["agent"]: [e["final_error_deg"] for e in row["per_episode"]] for row in runs[0]["results"]
              if row["scenario"] == "acquisition"}
    assert len(set(finals["zero"])) == 3


def test_batched_agents_run_in_lockstep_and_give_the_same_episodes(tmp_path, monkeypatch):
    """An agent that takes batches is stepped in lockstep (one call for every episode of a task);
    its episodes are exactly those of running it one episode at a time."""
    from f3r_bench import runner
    from f3r_bench.scenarios import parse_scenarios as scenarios_named

    monkeypatch.syspath_prepend(str(HERE))
    import _bench_agents

    spec = scenarios_named(["cam-mismatch"])[0]
    seeds = episode_seeds(spec, 3)
    batched = runner.run_batch(_bench_agents.BatchedLOS(), spec, seeds)
    single = [runner.run_episode(_bench_agents.BatchedLOS(), spec, seed) for seed in seeds]
    for a, b in zip(batched, single):
        assert a.status == b.status == "ok" and a.seed == b.seed and a.steps == b.steps == 500
        np.testing.assert_array_equal(a.angle, b.angle)
        np.testing.assert_array_equal(a.torque, b.torque)
        np.testing.assert_array_equal(a.base_omega, b.base_omega)
    calls = []
    agent = _bench_agents.BatchedLOS()
    original = agent.predict
    agent.predict = lambda obs, *rest, **kw: calls.append(np.shape(obs)) or original(obs, *rest, **kw)
    task = {"kind": "episodes", "agent": "b", "agent_spec": "x:y", "scenario": spec, "seeds": seeds}
    monkeypatch.setattr(runner, "_get_agent", lambda spec: agent)
    result = runner.run_task(task)
    assert len(result["episodes"]) == 3 and set(calls) == {(3, 17)} and len(calls) == 500


def test_a_failing_scenario_is_reported_and_the_others_written(tmp_path):
    bad = bench_scenarios.ScenarioSpec("bad-scenario", "target_motion the env refuses", env_kwargs={"target_motion": "zigzag"})
    config = _config(tmp_path, ["zero"], ["seed-example-2"], figures=True, frames=False)
    config.scenarios.append(bad)
    report = run_benchmark(config)
    rows = _rows(report)
    assert rows[("zero", "seed-example-2")]["status"] == "ok"
    assert rows[("zero", "bad-scenario")]["status"] == "failed"
    assert "scenario set-up" in rows[("zero", "bad-scenario")]["errors"][0]
    assert "bad-scenario" in (tmp_path / "benchmark.md").read_text()


def test_a_failing_figure_is_noted_and_the_report_still_written(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("no plotting today")

    monkeypatch.setattr(bench_figures, "_figure_tracking", broken)
    report = run_benchmark(_config(tmp_path, ["zero"], ["moving-linear"], episodes=1, frames=False))
    assert any("tracking.png failed" in note for note in report["notes"])
    assert (tmp_path / "figures" / "final_errors.png").exists() and not (tmp_path / "figures" / "tracking.png").exists()
    assert "no plotting today" in (tmp_path / "benchmark.md").read_text()


def test_a_full_disk_leaves_no_half_report_and_says_so(tmp_path, monkeypatch, capsys):
    """Every file is written to a temporary file first and renamed only once all are written: a
    disk that fills up midway leaves the previous report whole, no temporary file, and one clear
    line (exit status 2)."""
    from f3r_bench.cli import main

    out = tmp_path / "out"
    out.mkdir()
    (out / "benchmark.md").write_text("old report\n")
    (out / "benchmark.json").write_text("{}\n")
    written = []

    def fills_up(f, data):
        if len(written) == 2:  # the third file: the disk is full
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        written.append(len(data))
        f.write(data)

    monkeypatch.setattr(bench_output, "_write_all", fills_up)
    monkeypatch.chdir(HERE)
    status = main(["--agents", "zero=_bench_agents:ZeroAgent", "--scenarios", "seed-example-1", "--workers", "1",
                   "--bootstrap", "100", "--quiet", "--no-frames", "--out", str(out), "--force"])
    assert status == 2 and len(written) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "No space left on device" in error and str(out) in error
    assert "nothing was written" in error and "Traceback" not in error
    assert (out / "benchmark.md").read_text() == "old report\n"  # both untouched, nothing half-written
    assert (out / "benchmark.json").read_text() == "{}\n"
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()) == [
        "benchmark.json", "benchmark.md"]  # no figure, no temporary file, no lock left


def test_write_files_replaces_all_files_or_none(tmp_path, monkeypatch):
    files = {"figures/a.png": b"a" * 10, "benchmark.json": b"{}", "benchmark.md": b"# new"}
    assert [p.relative_to(tmp_path).as_posix() for p in bench_output.write_files(tmp_path, files)] == [
        "figures/a.png", "benchmark.json", "benchmark.md"]  # the Markdown last
    assert (tmp_path / "benchmark.md").read_bytes() == b"# new" and (tmp_path / "figures/a.png").read_bytes() == b"a" * 10

    def broken(f, data):
        if data == b"# newer":
            raise OSError(errno.EIO, "input/output error")
        f.write(data)

    monkeypatch.setattr(bench_output, "_write_all", broken)
    with pytest.raises(OSError):
        bench_output.write_files(tmp_path, {"figures/a.png": b"b", "benchmark.json": b"[]", "benchmark.md": b"# newer"})
    assert (tmp_path / "figures/a.png").read_bytes() == b"a" * 10 and (tmp_path / "benchmark.json").read_bytes() == b"{}"
    assert not [p for p in tmp_path.rglob("*.tmp")]


def test_seeds_are_disjoint_and_in_the_benchmark_range():
    seen = set()
    for spec in BENCHMARK_SCENARIOS:
        seeds = episode_seeds(spec, 1000)
        assert min(seeds) >= 1_000_000 and not seen.intersection(seeds)
        seen.update(seeds)
    assert episode_seeds(BENCHMARK_SCENARIOS[0], 50) == [1_000_000]  # seed examples: one episode
    by_sweep = {}
    for spec in bench_scenarios.margin_scenarios():
        by_sweep.setdefault(spec.sweep[0], []).append(episode_seeds(spec, 40))
    assert all(seeds == margins[0] for margins in by_sweep.values() for seeds in margins)  # a sweep: the same seeds
    assert by_sweep["delay"][0] == by_sweep["saturation"][0]  # one block for the ideal arm's two
    for quantity in ("delay", *bench_scenarios.CAMERA_SWEEPS):  # and one of its own for each camera sweep
        assert not seen.intersection(by_sweep[quantity][0]), quantity
        seen.update(by_sweep[quantity][0])


def test_the_ideal_track_is_the_eight_original_scenarios_and_the_realistic_track_the_camera():
    assert [s.name for s in bench_scenarios.IDEAL_SCENARIOS] == [
        "seed-example-1", "seed-example-2", "acquisition", "moving-linear", "moving-circular", "tumbling", "mismatch",
        "disturbance"]
    assert all(s.env_id == "Floating3R-v0" and s.track == "ideal" for s in bench_scenarios.IDEAL_SCENARIOS)
    realistic = {s.name: s for s in bench_scenarios.REALISTIC_SCENARIOS}
    assert all(s.env_id == "Floating3RCamera-v0" for s in realistic.values())
    assert realistic["cam-outside-view"].start == "outside-view"
    assert realistic["cam-tumbling"].env_kwargs["base_angular_velocity_std"] == 0.5
    assert realistic["cam-mismatch"].mismatch == realistic["cam-mixed"].mismatch == 0.3
    assert {(s.env_kwargs["target_motion"], s.env_kwargs["target_angular_speed"]) for s in realistic.values()
            if "target_motion" in s.env_kwargs} == {(m, v) for m in ("linear", "circular") for v in (0.1, 0.3)}
    assert realistic["cam-mixed"].env_kwargs["sensing"] == "camera-randomised"
    assert realistic["cam-mixed"].env_kwargs["actuation"] == "realistic-randomised"
    env = gymnasium.make("Floating3RCamera-v0", **realistic["cam-in-view"].env_kwargs)
    assert all(env.reset(seed=seed)[1]["target_in_view"] for seed in range(20))  # in view: in the image


def test_mismatch_parameters_are_within_bounds_and_follow_the_seed():
    params, factors = perturbed_params(1_234_567, 0.2)
    again, _ = perturbed_params(1_234_567, 0.2)
    other, _ = perturbed_params(1_234_568, 0.2)
    assert params == again and params != other
    nominal = Params()
    ratios = [params.base_mass / nominal.base_mass, params.base_inertia / nominal.base_inertia,
              *np.divide(params.link_masses, nominal.link_masses), *np.divide(params.link_lengths, nominal.link_lengths),
              *np.ravel(np.divide(params.link_inertias, nominal.link_inertias))]
    assert all(0.8 <= r <= 1.2 for r in ratios) and max(abs(r - 1) for r in ratios) > 0.01
    assert params.torque_limits == nominal.torque_limits


def test_base_impulse_gives_the_base_exactly_its_angular_momentum():
    env = BaseImpulse(gymnasium.make("Floating3R-v0"), time=0.1, impulse=[0.1, 0.2, -0.3])
    env.reset(seed=3)
    model, data = env.unwrapped.model, env.unwrapped.data
    base = model.body("base").id

    def momentum():
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        return data.subtree_angmom[base].copy()

    before = momentum()
    applied = []
    for _ in range(10):
        *_, info = env.step(np.array([0.3, -0.2, 0.5], dtype=np.float32))
        applied.append("impulse" in info)
    assert applied.count(True) == 1 and applied.index(True) == 5  # the step starting at t = 0.1 s
    np.testing.assert_allclose(momentum() - before, [0.1, 0.2, -0.3], atol=1e-9)
    assert not data.xfrc_applied.any()


def test_random_impulse_direction_follows_the_episode_seed():
    env = BaseImpulse(gymnasium.make("Floating3R-v0"), magnitude=0.3)
    env.reset(seed=11)
    first = env.impulse.copy()
    env.reset(seed=11)
    np.testing.assert_array_equal(env.impulse, first)
    assert np.linalg.norm(first) == pytest.approx(0.3)
    env.reset(seed=12)
    assert not np.allclose(env.impulse, first)


def test_nominal_model_view_shows_the_nominal_model_and_the_true_state():
    perturbed = Params().replace(base_mass=23.0, link_lengths=(0.3, 0.2, 0.25))
    env = gymnasium.make("Floating3R-v0", params=perturbed)
    env.reset(seed=0)
    view = NominalModelView(env)
    assert view.unwrapped is view and view.params == Params()
    assert view.model.body("base").mass[0] == pytest.approx(20.0) and env.unwrapped.model.body("base").mass[0] == 23.0
    assert view.data is env.unwrapped.data and view.camera_site_id == env.unwrapped.camera_site_id
    np.testing.assert_array_equal(view.target_position, env.unwrapped.target_position)
    shallow = copy.copy(view)  # used to recurse forever in __getattr__ while _base was unset
    assert shallow.model is view.model and shallow.data is env.unwrapped.data


def test_parse_agents_and_scenarios():
    assert parse_agents(["pd", "mine=pkg.mod:Agent", "pkg.other:Thing"]) == [
        ("pd", DEFAULT_AGENTS["pd"]), ("mine", "pkg.mod:Agent"), ("Thing", "pkg.other:Thing")]
    with pytest.raises(ValueError, match="unknown agent"):
        parse_agents(["nonsense"])
    with pytest.raises(ValueError, match="given twice"):
        parse_agents(["pd", "pd"])
    assert parse_agents(["default"]) == list(DEFAULT_AGENTS.items())
    assert parse_agents(["all"]) == [*DEFAULT_AGENTS.items(), *LEARNED_AGENTS.items()]
    assert parse_agents(["zoo-torque"]) == [("zoo-torque", LEARNED_AGENTS["zoo-torque"])]
    with pytest.raises(ValueError, match="'pd' given twice"):
        parse_agents(["pd", "all"])
    assert [s.name for s in parse_scenarios(["all"])] == [s.name for s in BENCHMARK_SCENARIOS]
    assert parse_scenarios(["realistic"]) == list(bench_scenarios.REALISTIC_SCENARIOS)
    assert parse_scenarios(["ideal", "cam-mixed"]) == [*bench_scenarios.IDEAL_SCENARIOS, BENCHMARK_SCENARIOS[-1]]
    with pytest.raises(ValueError, match="unknown scenario"):
        parse_scenarios(["nowhere"])


@pytest.mark.slow
def test_every_default_agent_is_reported_even_when_missing(tmp_path):
    """The default registry loads lazily: an agent whose module or policy file is absent is
    reported as not available and the rest is written (here: one episode of the seed examples)."""
    agents = list(DEFAULT_AGENTS.items()) + [("missing", "agents.does_not_exist:Nothing")]
    config = Config(agents=agents, scenarios=parse_scenarios(["seed-example-2"]), episodes=1, out=tmp_path, workers=1,
                    figures=False, frames=False, progress=False, bootstrap=100)
    report = run_benchmark(config)
    assert report["agents"]["missing"]["load_error"]
    assert _rows(report)[("missing", "seed-example-2")]["status"] == "failed"
    assert "**missing** not available" in (tmp_path / "benchmark.md").read_text()
    for label in DEFAULT_AGENTS:  # all present here (the policy ships, SB3 is installed): all ran
        info = report["agents"][label]
        assert info["loaded"] and not info["load_error"], info
        assert _rows(report)[(label, "seed-example-2")]["status"] == "ok"


@pytest.mark.slow  # ~20 s: every named agent, one episode of two scenarios and of each margin sweep's first setting
def test_every_named_agent_runs_and_a_missing_one_fails_only_its_own_rows(tmp_path):
    """Every agent of ``--agents all`` loads and runs where it acts; an agent that cannot be built
    fails its rows, its margin sweeps included, and the report is still written."""
    from f3r_bench.config import KNOWN_AGENTS

    agents = list(KNOWN_AGENTS.items()) + [("missing", "agents.does_not_exist:Nothing")]
    config = Config(agents=agents, scenarios=parse_scenarios(["seed-example-2", "cam-in-view"]), episodes=1,
                    realistic_episodes=1, margins=True, margin_episodes=1, out=tmp_path, workers=1, figures=False,
                    frames=False, progress=False, bootstrap=100)
    report = run_benchmark(config)
    rows = _rows(report)
    assert report["agents"]["missing"]["load_error"]
    assert rows[("missing", "delay-0")]["status"] == rows[("missing", "cam-in-view")]["status"] == "failed"
    for label, spec in KNOWN_AGENTS.items():
        assert report["agents"][label]["loaded"], report["agents"][label]
        for scenario in ("seed-example-2", "cam-in-view", "delay-0", "saturation-1"):
            track = report["scenarios"][scenario]["track"]
            assert ((label, scenario) in rows) == Config.acts_on(spec, track), (label, scenario)
            if (label, scenario) in rows:
                assert rows[(label, scenario)]["status"] == "ok", rows[(label, scenario)]["errors"]


@pytest.mark.slow
def test_a_worker_that_dies_is_reported_and_the_report_still_written(tmp_path):
    result = _benchmark("--agents", "zero=_bench_agents:ZeroAgent", "dies=_bench_agents:DyingAgent", "--scenarios",
                        "seed-example-2,acquisition", "--episodes", "2", "--workers", "2", "--no-figures",
                        "--no-frames", "--quiet", "--bootstrap", "100", "--out", str(tmp_path))
    assert result.returncode == 0, result.stderr[-2000:]
    report = json.loads((tmp_path / "benchmark.json").read_text())
    rows = _rows(report)
    assert rows[("dies", "acquisition")]["status"] == "failed"
    assert any("worker failed" in e for e in rows[("dies", "acquisition")]["errors"])
    assert rows[("zero", "acquisition")]["status"] == rows[("zero", "seed-example-2")]["status"] == "ok"
    assert ("dies", "seed-example-2") in rows  # reported either way, whether it died there too
    assert "| acquisition | dies |" in (tmp_path / "benchmark.md").read_text()


def _committed_text(relative: str) -> str:
    """The file as committed (``git show HEAD:...``), so that rerunning the benchmark, which
    rewrites results/, does not change what the README is checked against; the file itself
    outside a git checkout."""
    result = subprocess.run(["git", "show", f"HEAD:{relative}"], cwd=ROOT, capture_output=True, text=True)
    return result.stdout if result.returncode == 0 else (ROOT / relative).read_text()


# -- the command line and the output folder: refused before any work, never a traceback -------------

TINY = ["--agents", "zero=_bench_agents:ZeroAgent", "--scenarios", "seed-example-2", "--workers", "1",
        "--bootstrap", "100", "--quiet", "--no-frames", "--no-figures"]


@pytest.fixture
def no_episodes(monkeypatch):
    """Fails the test if any episode is run (the checks must come first)."""
    from f3r_bench import runner

    def refuse(*args, **kwargs):
        raise AssertionError("an episode ran before the command was refused")

    monkeypatch.setattr(runner, "execute", refuse)
    monkeypatch.chdir(HERE)


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert err.startswith("benchmark.py: error: "), err
    return err


@pytest.mark.parametrize("argv, option, accepted", [
    (["--bootstrap", "0"], "--bootstrap", "[100, 1000000]"),
    (["--bootstrap", "-5"], "--bootstrap", "[100, 1000000]"),
    (["--episodes", "0"], "--episodes", "[1, 100000]"),
    (["--episodes", "-3"], "--episodes", "[1, 100000]"),
    (["--episodes", "1000000000"], "--episodes", "[1, 100000]"),
    (["--episodes", "many"], "--episodes", "[1, 100000]"),
    (["--workers", "0"], "--workers", "[1, 256]"),
    (["--workers", "100000"], "--workers", "[1, 256]"),
    (["--base-seed", "-1"], "--base-seed", "[0, 4294967295]"),
])
def test_absurd_numbers_are_refused_by_the_parser_naming_the_option_and_its_range(argv, option, accepted, capsys,
                                                                                  no_episodes):
    from f3r_bench.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main([*TINY, *argv])
    assert exit_info.value.code == 2
    error = _one_line_error(capsys)
    assert f"argument {option}" in error and accepted in error


@pytest.mark.parametrize("argv, message", [
    (["--agents", "nonsense"], "unknown agent 'nonsense'"),
    (["--scenarios", "nowhere"], "unknown scenario 'nowhere'"),
    (["--reference", "--out", "elsewhere"], "--reference"),
])
def test_bad_agents_scenarios_and_options_are_one_line_errors(argv, message, capsys, no_episodes):
    from f3r_bench.cli import main

    with pytest.raises(SystemExit) as exit_info:
        main([*TINY, *argv])
    assert exit_info.value.code == 2 and message in _one_line_error(capsys)


def test_out_that_is_a_file_or_not_writable_is_refused_before_any_episode(tmp_path, capsys, monkeypatch, no_episodes):
    from f3r_bench.cli import main

    a_file = tmp_path / "report.txt"
    a_file.write_text("not a folder")
    assert main([*TINY, "--out", str(a_file)]) == 2
    assert f"--out {a_file} is a file, not a folder" in _one_line_error(capsys)
    assert main([*TINY, "--out", str(a_file / "sub")]) == 2  # a folder under a file cannot be made
    assert "is not a writable folder" in _one_line_error(capsys)
    read_only = tmp_path / "read-only"
    read_only.mkdir()

    def denied(*args, **kwargs):  # the probe file (chmod does not stop root, who runs the CI container)
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))

    monkeypatch.setattr(bench_output.tempfile, "TemporaryFile", denied)
    assert main([*TINY, "--out", str(read_only)]) == 2
    assert "is not a writable folder: Permission denied" in _one_line_error(capsys)
    assert a_file.read_text() == "not a folder" and list(read_only.iterdir()) == []


def test_a_nearly_full_disk_is_refused_before_any_episode(tmp_path, capsys, monkeypatch, no_episodes):
    from f3r_bench.cli import main

    usage = shutil.disk_usage(tmp_path)
    monkeypatch.setattr(bench_output.shutil, "disk_usage", lambda path: usage._replace(free=100_000))
    assert main([*TINY, "--out", str(tmp_path)]) == 2
    assert "0.1 MB free" in _one_line_error(capsys)


def test_a_second_run_into_the_same_folder_is_refused_by_the_lock(tmp_path, capsys, no_episodes):
    from f3r_bench.cli import main

    with bench_output.lock_folder(tmp_path):  # another run holds the folder
        assert (tmp_path / bench_output.LOCK_NAME).exists()
        assert main([*TINY, "--out", str(tmp_path)]) == 2
        assert "in use by another benchmark run" in _one_line_error(capsys)
        with pytest.raises(bench_output.OutputError):
            with bench_output.lock_folder(tmp_path):
                pass
    assert not (tmp_path / bench_output.LOCK_NAME).exists()  # released and removed
    with bench_output.lock_folder(tmp_path):  # free again
        pass


@pytest.mark.slow
def test_two_benchmarks_at_once_into_one_folder_one_is_refused(tmp_path):
    """Two real processes: the second start is refused (exit 2) while the first runs (its agent is
    held at its first step until the second has been refused, however long that takes); the
    first's report is written whole."""
    gate, out = tmp_path / "gate", tmp_path / "out"
    gate.mkdir()
    first = subprocess.Popen([sys.executable, str(ROOT / "benchmark.py"), "--agents", "gated=_bench_agents:GatedAgent",
                              "--scenarios", "acquisition", "--episodes", "2", *TINY[4:], "--out", str(out)], cwd=HERE,
                             env={**_without_pythonpath(), "BENCH_GATE": str(gate)},
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lock = out / bench_output.LOCK_NAME
    try:
        deadline = time.monotonic() + HANG_GUARD
        while not list(gate.glob("started-*")) and first.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)  # until the first run is in its first episode (it took the lock before)
        assert lock.exists(), "the first run never took the lock"
        second = _benchmark(*TINY, "--out", str(out))
        assert first.poll() is None, "the first run stopped while the second was refused"
    finally:
        (gate / "open").touch()
    _, err = first.communicate(timeout=HANG_GUARD)
    assert first.returncode == 0, err[-2000:]
    assert second.returncode == 2 and "in use by another benchmark run" in second.stderr
    assert second.stderr.count("\n") == 1 and "Traceback" not in second.stderr
    report = json.loads((out / "benchmark.json").read_text())
    assert [row["scenario"] for row in report["results"]] == ["acquisition"]  # the first run's, whole
    assert not lock.exists()


def test_the_default_output_is_the_ignored_runs_folder_and_reference_writes_results(tmp_path, monkeypatch):
    from f3r_bench import cli

    assert bench_config.DEFAULT_OUT == Path("runs/benchmark")
    ignored = subprocess.run(["git", "check-ignore", "-q", "runs/benchmark/benchmark.json"], cwd=ROOT)
    if (ROOT / ".git").exists():
        assert ignored.returncode == 0, "runs/ must be git-ignored"
    assert bench_config.reference_folder() == ROOT / "results"
    seen = []
    monkeypatch.setattr("f3r_bench.run.run_benchmark", lambda config: seen.append(config.out) or
                        {"agents": {}, "figures": {}, "meta": {"wall_s": 0.0}, "notes": [], "results": []})
    monkeypatch.chdir(tmp_path)
    assert cli.main([*TINY]) == 0 and cli.main([*TINY, "--reference"]) == 0
    assert seen == [Path("runs/benchmark"), ROOT / "results"]


def test_a_first_run_writes_only_under_runs_benchmark(tmp_path, monkeypatch):
    from f3r_bench.cli import main

    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(HERE))  # the test agents
    assert main(TINY) == 0
    written = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert written == ["runs/benchmark/benchmark.json", "runs/benchmark/benchmark.md"]


def test_benchmark_py_is_a_thin_front_end():
    text = (ROOT / "benchmark.py").read_text()
    assert len(text.splitlines()) < 30 and "sys.path" not in text and "from f3r_bench.cli import main" in text
    assert 'if __name__ == "__main__":' in text  # spawned workers import it without running it


# -- fairness: every agent gets the same episodes --------------------------------------------------


@pytest.mark.slow  # the tiny run: ~8 s
def test_every_agent_got_the_same_episodes(tiny_run):
    from f3r_bench.aggregate import unequal_episodes

    out, report = tiny_run
    data = json.loads((out / "benchmark.json").read_text())
    seeds = {}
    for row in data["results"]:
        seeds.setdefault(row["scenario"], {})[row["agent"]] = [e["seed"] for e in row["per_episode"]]
    for scenario, by_agent in seeds.items():  # the JSON records every agent's per-episode seeds
        assert len(by_agent) == 6 and len({tuple(s) for s in by_agent.values()}) == 1, scenario
        first, last = data["scenarios"][scenario]["seeds"]
        assert next(iter(by_agent.values())) == list(range(first, last + 1))
    assert unequal_episodes(data["results"], data["scenarios"]) == []
    committed = json.loads(_committed_text("results/benchmark.json"))  # the reference run too
    assert unequal_episodes(committed["results"], committed["scenarios"]) == []


@pytest.mark.parametrize("scenario, first", [("acquisition", 1_200_000), ("cam-in-view", 1_800_000)])
def test_an_agent_given_shifted_seeds_is_caught(tmp_path, monkeypatch, capsys, scenario, first):
    """A bug that gives one agent the seeds shifted by one is reported (a note, exit status 1), on
    either track."""
    from f3r_bench import run as bench_run
    from f3r_bench.aggregate import unequal_episodes
    from f3r_bench.cli import main

    honest = bench_run.runner.build_tasks

    def shifted(config):
        tasks = honest(config)
        for task in tasks:
            if task["agent"] == "los":
                task["seeds"] = [seed + 1 for seed in task["seeds"]]
        return tasks

    monkeypatch.setattr(bench_run.runner, "build_tasks", shifted)
    monkeypatch.chdir(HERE)
    status = main(["--agents", "zero=_bench_agents:ZeroAgent", "los=_bench_agents:LOSAgent", "--scenarios",
                   scenario, "--episodes", "2", "--realistic-episodes", "2", "--workers", "1", "--bootstrap", "100",
                   "--quiet", "--no-frames", "--no-figures", "--out", str(tmp_path)])
    assert status == 1
    assert f"unequal episodes on {scenario}" in capsys.readouterr().err
    data = json.loads((tmp_path / "benchmark.json").read_text())
    problems = unequal_episodes(data["results"], data["scenarios"])
    assert len(problems) == 1 and f"los: 2 episode(s), seeds {first + 1}..{first + 2}" in problems[0]
    assert any("unequal episodes" in note for note in data["notes"])
    assert f"unequal episodes on {scenario}" in (tmp_path / "benchmark.md").read_text()
    # every agent shifted alike is caught too: the seeds are not the documented ones
    for row in data["results"]:
        row["per_episode"] = [{**e, "seed": e["seed"] + 5} for e in row["per_episode"]]
    assert unequal_episodes(data["results"], data["scenarios"])


def test_an_agent_runs_only_on_the_tracks_it_acts_on(tmp_path, monkeypatch):
    """An agent of AGENT_TRACKS (here the line-of-sight agent, restricted to the realistic track)
    gets no ideal-track or margin episodes and no frame strip: its glance cells there are "—" with
    the note saying why, its rows, comparisons and sweeps exist only where it ran, and the others
    still run everything on the same seeds."""
    from f3r_bench import config as bench_config
    from f3r_bench.aggregate import unequal_episodes
    from f3r_bench.cli import main

    monkeypatch.setitem(bench_config.AGENT_TRACKS, "_bench_agents:LOSAgent", ("realistic",))
    monkeypatch.chdir(HERE)
    status = main(["--agents", "zero=_bench_agents:ZeroAgent", "los=_bench_agents:LOSAgent", "--scenarios",
                   "seed-example-2", "cam-in-view", "--margins", "--realistic-episodes", "2", "--margin-episodes", "1",
                   "--workers", "1", "--bootstrap", "100", "--quiet", "--no-figures", "--out", str(tmp_path)])
    assert status == 0
    data = json.loads((tmp_path / "benchmark.json").read_text())
    ran = {(row["agent"], data["scenarios"][row["scenario"]]["track"]) for row in data["results"]}
    assert ran == {("zero", "ideal"), ("zero", "realistic"), ("zero", "margins"), ("los", "realistic"),
                   ("los", "margins")}
    assert {(c["a"], c["b"], c["scenario"]) for c in data["comparisons"]} == {("zero", "los", "cam-in-view")}
    # the ideal arm's sweeps are the margins track's; the camera arm's are the realistic track's agents'
    assert {quantity: set(sweep["agents"]) for quantity, sweep in data["margins"].items()} == {
        "delay": {"zero"}, "saturation": {"zero"}, "latency": {"zero", "los"}, "frame_rate": {"zero", "los"},
        "target_speed": {"zero", "los"}}
    assert unequal_episodes(data["results"], data["scenarios"]) == []
    markdown = (tmp_path / "benchmark.md").read_text()
    assert "| seed-example-2 | 0 % · " in markdown and " | — |" in markdown.split("## Ideal track: at a glance")[1]
    assert "—: not run on this track: los" in markdown.split("## Realistic track: at a glance")[0]
    assert "—: not run on this track" not in markdown.split("## Realistic track: at a glance")[1].split("\n## ")[0]
    assert bench_config.Config.acts_on("_bench_agents:ZeroAgent", "margins")
    # two episodes cannot decide anything after Holm's correction, and the report says so
    assert "the smallest exact McNemar p is 2·0.5^2 = 0.5, not below Holm's first threshold 0.05/1" in markdown


# -- the margins and the default run ----------------------------------------------------------------


@pytest.mark.slow  # ~25 s: up to 29 settings x 3 episodes
def test_the_margin_sweep_finds_a_known_threshold(tmp_path):
    """A constructed agent that acts only while the delay is <= 2 steps and the saturation >= 0.35:
    the sweep finds exactly those margins, in the JSON and the Markdown."""
    config = Config(agents=[("limited", "_bench_agents:ActuationLimited"), ("zero", "_bench_agents:ZeroAgent")],
                    scenarios=parse_scenarios(["seed-example-2"]), margins=True, margin_episodes=3, out=tmp_path,
                    workers=1, frames=False, progress=False, bootstrap=100)
    report = run_benchmark(config)
    margins = report["margins"]
    limited = margins["delay"]["agents"]["limited"]
    # delays 0-2 held, 3 and 4 not: the sweep stops there (6 and 8 not run)
    assert limited["success_rate"] == [1.0, 1.0, 1.0, 0.0, 0.0, None, None] and limited["margin"] == 2
    saturation = margins["saturation"]["agents"]["limited"]
    assert saturation["margin"] == 0.35 and saturation["success_rate"] == [1.0, 1.0, 1.0, 1.0, 0.0, 0.0, None]
    assert margins["delay"]["agents"]["zero"]["margin"] is None
    assert margins["delay"]["agents"]["zero"]["success_rate"] == [0.0, 0.0] + [None] * 5
    data = json.loads((tmp_path / "benchmark.json").read_text())
    assert data["margins"]["delay"]["agents"]["limited"]["margin"] == 2
    markdown = (tmp_path / "benchmark.md").read_text()
    assert "| limited † | **2** | 100 | 100 | 100 | 0 | 0 | — | — |" in markdown
    assert "| limited † | **0.35** | 100 | 100 | 100 | 100 | 0 | 0 | — |" in markdown
    assert "| zero | **none** | 0 | 0 | — |" in markdown
    assert (tmp_path / "figures" / "margins.png").exists()
    seeds = {(row["agent"], row["scenario"]): [e["seed"] for e in row["per_episode"]] for row in data["results"]
             if (data["scenarios"][row["scenario"]]["sweep"] or [None])[0] in ("delay", "saturation")}
    assert len(seeds) == 5 + 6 + 2 + 2  # the settings each sweep ran
    assert len({tuple(v) for v in seeds.values()}) == 1  # every setting, every agent: the same episodes


@pytest.mark.parametrize("argv, sizes, camera, agents", [
    ([], (10, 10, 8), 5, "default"),
    (["--reference"], tuple(REFERENCE_EPISODES.values()), 20, "all"),
    (["--reference", "--agents", "pd", "--realistic-episodes", "3"], (40, 3, 20), 20, ["pd"]),
    (["--full", "--agents", "all"], (100, 100, 40), 40, "all"),
    (["--margin-episodes", "3"], (10, 10, 3), 3, "default"),
])
def test_the_commands_sizes_and_agents(argv, sizes, camera, agents, monkeypatch):
    """The default run, ``--reference`` (every agent, the reference size) and ``--full``, with explicit
    options winning; the camera arm's sweeps take fewer episodes per setting in the default run only
    (``camera``); the run itself is stopped as it starts (nothing is written)."""
    from f3r_bench import cli, run

    seen = []

    def stop(config):
        seen.append(config)
        raise KeyboardInterrupt

    monkeypatch.setattr(run, "run_benchmark", stop)
    assert cli.main(argv) == 130
    (config,) = seen
    assert (config.episodes, config.realistic_episodes, config.margin_episodes) == sizes
    by_sweep = {spec.sweep[0]: config.episodes_of(spec) for spec in bench_scenarios.margin_scenarios()}
    assert by_sweep == {"delay": sizes[2], "saturation": sizes[2], "latency": camera, "frame_rate": camera,
                        "target_speed": camera}
    expected = agents if isinstance(agents, list) else [label for label, _ in parse_agents([agents])]
    assert [label for label, _ in config.agents] == expected
    assert config.margins and config.out.name == ("results" if "--reference" in argv else "benchmark")


@pytest.mark.slow  # ~1-2 min: every default agent, every scenario of both tracks and the margins, 1 episode each
def test_the_default_command_runs_both_tracks_and_the_margins(tmp_path, monkeypatch, capsys):
    """``python benchmark.py`` with no arguments (here at one episode per scenario and setting):
    both tracks, the margins and the paired comparisons, every default agent on the same episodes."""
    from f3r_bench import cli
    from f3r_bench.aggregate import unequal_episodes

    for name in ("DEFAULT_EPISODES", "DEFAULT_REALISTIC_EPISODES", "DEFAULT_MARGIN_EPISODES",
                 "DEFAULT_CAMERA_MARGIN_EPISODES"):
        monkeypatch.setattr(cli, name, 1)
    monkeypatch.chdir(tmp_path)
    assert cli.main([]) == 0
    data = json.loads((tmp_path / "runs" / "benchmark" / "benchmark.json").read_text())
    tracks = {info["track"] for info in data["scenarios"].values()}
    assert tracks == {"ideal", "realistic", "margins"}
    assert set(data["agents"]) == set(DEFAULT_AGENTS) and all(info["loaded"] for info in data["agents"].values())
    assert all(row["status"] == "ok" for row in data["results"]), [row["errors"] for row in data["results"]]
    assert unequal_episodes(data["results"], data["scenarios"]) == []
    assert len(data["comparisons"]) == 6 * 17
    assert list(data["margins"]) == ["delay", "saturation", "latency", "frame_rate", "target_speed"]
    # the default run's learned agent (PPO) against the best observation-only classical law: every realistic scenario
    found = data["learned_vs_classical"]
    assert set(found["best"]["realistic"]) == {s.name for s in bench_scenarios.REALISTIC_SCENARIOS}
    learned = [label for label, info in data["agents"].items() if info["learned"]]
    assert learned and {(c["a"], c["scenario"]) for c in found["comparisons"] if c["family"] == "realistic"} == {
        (label, s.name) for label in learned for s in bench_scenarios.REALISTIC_SCENARIOS}
    markdown = (tmp_path / "runs" / "benchmark" / "benchmark.md").read_text()
    for heading in ("## Ideal track: at a glance", "## Realistic track: at a glance", "## Margins",
                    "## Learned agents against the best observation-only classical law", "## Paired comparisons"):
        assert heading in markdown

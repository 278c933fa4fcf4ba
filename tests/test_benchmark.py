"""benchmark.py: a tiny run writes the report and figures, reproducibly; failures are reported, not fatal."""

import copy
import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium
import mujoco
import numpy as np
import pytest

import benchmark
import f3r_env
from f3r_env import Params
from f3r_env.wrappers import BaseImpulse, NominalModelView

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
}


def _config(tmp_path, agents, scenarios, episodes=2, **kwargs):
    kwargs.setdefault("workers", 1)
    kwargs.setdefault("progress", False)
    kwargs.setdefault("bootstrap", 200)
    return benchmark.Config(agents=[(a, TEST_AGENTS[a]) for a in agents],
                            scenarios=benchmark.parse_scenarios(scenarios), episodes=episodes, out=tmp_path,
                            **kwargs)


def _rows(report):
    return {(row["agent"], row["scenario"]): row for row in report["results"]}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    """One small run with working and failing agents, every figure and the frame strip."""
    out = tmp_path_factory.mktemp("bench")
    config = _config(out, ["zero", "los", "nan", "raises", "broken", "priv"],
                     ["seed-example-1", "moving-circular", "mismatch", "disturbance"], episodes=2)
    return out, benchmark.run_benchmark(config)


def test_tiny_run_writes_markdown_json_and_figures(tiny_run):
    out, report = tiny_run
    markdown = (out / "benchmark.md").read_text()
    data = json.loads((out / "benchmark.json").read_text())
    assert "| seed-example-1 | zero |" in markdown and "## Pointing accuracy" in markdown
    assert data["meta"]["base_seed"] == 1_000_000 and data["meta"]["wall_s"] > 0
    names = {"seed-example-1.png", "final_errors.png", "tracking.png", "eye_frames.png"}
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


def test_failing_agents_are_reported_and_the_others_written(tiny_run):
    out, report = tiny_run
    rows = _rows(report)
    markdown = (out / "benchmark.md").read_text()
    for label, message in (("nan", "NaN"), ("raises", "exploded on purpose")):
        for scenario in ("seed-example-1", "moving-circular", "mismatch", "disturbance"):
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


def test_privileged_agents_are_labelled_and_see_the_nominal_model(tiny_run):
    out, report = tiny_run
    assert report["agents"]["priv"]["privileged"] is True and report["agents"]["zero"]["privileged"] is False
    markdown = (out / "benchmark.md").read_text()
    assert "| mismatch | privileged-zero † |" in markdown and "† privileged" in markdown
    # PrivilegedZero raises if it is shown the perturbed parameters; it ran every episode
    assert _rows(report)[("priv", "mismatch")]["status"] == "ok"


def test_same_seeds_give_the_same_numbers_in_process_and_in_parallel(tmp_path):
    args = ["--agents", "zero=_bench_agents:ZeroAgent", "rnd=_bench_agents:RandomAgent", "los=_bench_agents:LOSAgent",
            "--scenarios", "acquisition,disturbance,mismatch", "--episodes", "3", "--no-frames", "--no-figures",
            "--bootstrap", "300", "--quiet"]
    env = dict(os.environ, PYTHONPATH=str(HERE))
    runs = []
    for k, workers in enumerate((2, 1, 1)):
        out = tmp_path / f"run{k}"
        result = subprocess.run([sys.executable, str(ROOT / "benchmark.py"), *args, "--workers", str(workers),
                                 "--out", str(out)], capture_output=True, text=True, env=env, timeout=240)
        assert result.returncode == 0, result.stderr[-2000:]
        assert "wall time" in result.stdout
        runs.append(json.loads((out / "benchmark.json").read_text()))
    for run in runs:  # the agents' compute time is measured, not simulated: the one field that may differ
        for row in run["results"]:
            assert row.pop("agent_ms_per_step") >= 0
    assert runs[0]["results"] == runs[1]["results"] == runs[2]["results"]
    assert all(row["status"] == "ok" for row in runs[0]["results"])
    # ...and different seeds give different numbers
    finals = {row["agent"]: [e["final_error_deg"] for e in row["per_episode"]] for row in runs[0]["results"]
              if row["scenario"] == "acquisition"}
    assert len(set(finals["zero"])) == 3


def test_a_failing_scenario_is_reported_and_the_others_written(tmp_path):
    bad = benchmark.ScenarioSpec("bad-scenario", "target_motion the env refuses", env_kwargs={"target_motion": "zigzag"})
    config = _config(tmp_path, ["zero"], ["seed-example-2"], figures=True, frames=False)
    config.scenarios.append(bad)
    report = benchmark.run_benchmark(config)
    rows = _rows(report)
    assert rows[("zero", "seed-example-2")]["status"] == "ok"
    assert rows[("zero", "bad-scenario")]["status"] == "failed"
    assert "scenario set-up" in rows[("zero", "bad-scenario")]["errors"][0]
    assert "bad-scenario" in (tmp_path / "benchmark.md").read_text()


def test_a_failing_figure_is_noted_and_the_report_still_written(tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("no plotting today")

    monkeypatch.setattr(benchmark, "_figure_tracking", broken)
    report = benchmark.run_benchmark(_config(tmp_path, ["zero"], ["moving-linear"], episodes=1, frames=False))
    assert any("tracking.png failed" in note for note in report["notes"])
    assert (tmp_path / "figures" / "final_errors.png").exists() and not (tmp_path / "figures" / "tracking.png").exists()
    assert "no plotting today" in (tmp_path / "benchmark.md").read_text()


def test_report_files_are_replaced_atomically(tmp_path, monkeypatch):
    (tmp_path / "benchmark.md").write_text("old report\n")
    (tmp_path / "benchmark.json").write_text("{}\n")

    def broken(report):
        raise RuntimeError("rendering failed")

    monkeypatch.setattr(benchmark, "render_markdown", broken)
    with pytest.raises(RuntimeError):
        benchmark.write_report(tmp_path, {"meta": {}, "results": []})
    assert (tmp_path / "benchmark.md").read_text() == "old report\n"  # both untouched, nothing half-written
    assert (tmp_path / "benchmark.json").read_text() == "{}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["benchmark.json", "benchmark.md"]
    with pytest.raises(ZeroDivisionError):
        benchmark.atomic_write(tmp_path / "x.txt", lambda f: (f.write(b"partial"), 1 / 0))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["benchmark.json", "benchmark.md"]


def test_seeds_are_disjoint_and_in_the_benchmark_range():
    seen = set()
    for spec in benchmark.SCENARIOS:
        seeds = benchmark.episode_seeds(spec, 1000)
        assert min(seeds) >= 1_000_000 and not seen.intersection(seeds)
        seen.update(seeds)
    assert benchmark.episode_seeds(benchmark.SCENARIOS[0], 50) == [1_000_000]  # seed examples: one episode


def test_mismatch_parameters_are_within_bounds_and_follow_the_seed():
    params, factors = benchmark.perturbed_params(1_234_567, 0.2)
    again, _ = benchmark.perturbed_params(1_234_567, 0.2)
    other, _ = benchmark.perturbed_params(1_234_568, 0.2)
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
    assert benchmark.parse_agents(["pd", "mine=pkg.mod:Agent", "pkg.other:Thing"]) == [
        ("pd", benchmark.DEFAULT_AGENTS["pd"]), ("mine", "pkg.mod:Agent"), ("Thing", "pkg.other:Thing")]
    with pytest.raises(ValueError):
        benchmark.parse_agents(["nonsense"])
    with pytest.raises(ValueError):
        benchmark.parse_agents(["pd", "pd"])
    assert [s.name for s in benchmark.parse_scenarios(["all"])] == [s.name for s in benchmark.SCENARIOS]
    with pytest.raises(ValueError):
        benchmark.parse_scenarios(["nowhere"])


def test_every_default_agent_is_reported_even_when_missing(tmp_path):
    """The default registry loads lazily: an agent whose module or policy file is absent is
    reported as not available and the rest is written (here: one episode of the seed examples)."""
    agents = list(benchmark.DEFAULT_AGENTS.items()) + [("missing", "agents.does_not_exist:Nothing")]
    config = benchmark.Config(agents=agents, scenarios=benchmark.parse_scenarios(["seed-example-2"]), episodes=1,
                              out=tmp_path, workers=1, figures=False, frames=False, progress=False, bootstrap=100)
    report = benchmark.run_benchmark(config)
    assert report["agents"]["missing"]["load_error"]
    assert _rows(report)[("missing", "seed-example-2")]["status"] == "failed"
    assert "**missing** not available" in (tmp_path / "benchmark.md").read_text()
    for label in benchmark.DEFAULT_AGENTS:  # all present here (the policy ships, SB3 is installed): all ran
        info = report["agents"][label]
        assert info["loaded"] and not info["load_error"], info
        assert _rows(report)[(label, "seed-example-2")]["status"] == "ok"


def test_a_worker_that_dies_is_reported_and_the_report_still_written(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(HERE))
    result = subprocess.run([sys.executable, str(ROOT / "benchmark.py"), "--agents", "zero=_bench_agents:ZeroAgent",
                             "dies=_bench_agents:DyingAgent", "--scenarios", "seed-example-2,acquisition", "--episodes",
                             "2", "--workers", "2", "--no-figures", "--no-frames", "--quiet", "--bootstrap", "100",
                             "--out", str(tmp_path)], capture_output=True, text=True, env=env, timeout=240)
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


def test_readme_shows_the_committed_benchmark_report():
    """The README's benchmark tables are the committed results/benchmark.md's, from one real run."""
    readme = (ROOT / "README.md").read_text()
    start, end = readme.find("<!-- benchmark:start -->"), readme.find("<!-- benchmark:end -->")
    if start < 0 or not (ROOT / "results" / "benchmark.md").exists():
        pytest.skip("no benchmark section or no committed report")
    section = readme[start:end]
    report = _committed_text("results/benchmark.md")
    data = json.loads(_committed_text("results/benchmark.json"))
    glance = report.split("## At a glance")[1].split("\n\n", 1)[1].split("\n## ")[0].strip()
    accuracy = report.split("## Pointing accuracy")[1].split("\n\n", 1)[1].split("\n## ")[0].strip()
    assert glance in section and accuracy in section
    assert f"wall time **{data['meta']['wall_s']} s**" in section
    for path in data["figures"].values():
        assert f"(results/{path})" in section and (ROOT / "results" / path).exists()

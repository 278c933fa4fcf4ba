"""The margin sweeps (f3r_bench.scenarios.margin_scenarios, f3r_bench.runner._run_sweep,
f3r_bench.compare.margins): each delay or saturation setting's actuators ideal but for the swept
quantity, each camera-arm setting (latency, frame rate, target speed) the realistic arm but for
it, each sweep's seeds, the sweep stopping after two settings in a row below the margin's rate, the
margins computed from the rows, and what the report keeps of a sweep that stopped."""

from __future__ import annotations

import json
import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the envs)
from agents.evaluation import EpisodeResult
from f3r_bench import runner
from f3r_bench.scenarios import (
    CAMERA_SWEEPS,
    MARGIN_DELAYS,
    MARGIN_FRAME_RATES,
    MARGIN_LATENCIES,
    MARGIN_SATURATIONS,
    MARGIN_SUCCESS,
    MARGIN_TARGET_SPEEDS,
    acting_track,
    margin_scenarios,
)
from f3r_env.actuation import ActuationConfig
from f3r_env.params import Params

T = np.round(np.arange(501) * 0.02, 10)


def _sweep(quantity):
    return [spec for spec in margin_scenarios() if spec.sweep[0] == quantity]


@pytest.mark.parametrize("quantity, values, field", [
    ("delay", MARGIN_DELAYS, "delay_steps"),
    ("saturation", MARGIN_SATURATIONS, "torque_saturation"),
])
def test_each_setting_is_ideal_but_for_the_swept_quantity(quantity, values, field):
    """The env a setting builds: ideal sensors, the actuators exactly ActuationConfig.ideal() but
    for the swept field (so a field added to the config later, at its realistic default, fails
    here), no friction in the simulated joints, the target starting in view."""
    specs = _sweep(quantity)
    assert [spec.sweep[1] for spec in specs] == [float(v) for v in values]
    for spec, value in zip(specs, values):
        assert spec.track == "margins" and spec.mismatch == 0 and spec.impulse is None and spec.start is None
        swept = int(value) if field == "delay_steps" else (float(value),) * 3
        expected = ActuationConfig.ideal(**{field: swept})
        env = gymnasium.make(spec.env_id, **spec.env_kwargs)
        try:
            _, info = env.reset(seed=3)
            base = env.unwrapped
            assert base.sensing is None and base.observation_space.shape == (18,)  # the ideal sensors
            assert base.actuation == expected and info["actuation"] == expected
            np.testing.assert_array_equal(base.model.dof_frictionloss, 0.0)
            np.testing.assert_array_equal(base.model.dof_damping[-3:], Params().joint_damping)
            assert math.degrees(info["pointing_angle"]) <= 25.0 + 1e-9
        finally:
            env.close()


def _episode(seed: int, success: bool, status: str = "ok") -> EpisodeResult:
    angle = math.radians(0.1 if success else 5.0)
    return EpisodeResult(seed=seed, time=T, angle=np.full(T.shape, angle), status=status, steps=500, ctrl_dt=0.02,
                         torque=np.zeros((500, 3)), base_omega=np.zeros((501, 3)), agent_seconds=0.01)


@pytest.fixture
def scripted(monkeypatch):
    """``script({setting name: successes of 10 episodes})``: _run_seeds gives those episodes (the
    rest succeed) and records the settings run."""
    ran = []

    def install(successes):
        def run_seeds(agent, spec, seeds):
            ran.append(spec.name)
            wins = successes.get(spec.name, len(seeds))
            return [_episode(seed, i < wins) for i, seed in enumerate(seeds)]

        monkeypatch.setattr(runner, "_run_seeds", run_seeds)
        return ran

    return install


@pytest.mark.parametrize("successes, settings_run", [
    ({}, 7),                                                  # every setting holds: the whole sweep
    ({"delay-1": 8}, 7),                                      # one setting below, then above again: goes on
    ({"delay-1": 8, "delay-3": 8}, 7),                        # two below, not in a row
    ({"delay-1": 8, "delay-2": 8}, 3),                        # two in a row: stops after the second
    ({"delay-0": 0, "delay-1": 0}, 2),                        # at the mildest already
    ({"delay-1": 9, "delay-2": 9, "delay-3": 9}, 7),          # 9 of 10 is the margin's rate itself: holds
    ({"delay-3": 8, "delay-4": 0, "delay-6": 0}, 5),
])
def test_a_sweep_stops_after_two_settings_in_a_row_below_the_margins_rate(scripted, successes, settings_run):
    assert MARGIN_SUCCESS == 0.9 and runner.SWEEP_STOP_AFTER == 2
    ran = scripted(successes)
    specs = _sweep("delay")
    done = runner._run_sweep(None, specs, list(range(500, 510)))
    assert [name for name, _ in done] == [spec.name for spec in specs[:settings_run]] == ran
    assert all(len(episodes) == 10 for _, episodes in done)


def test_failed_and_diverged_episodes_count_below_the_rate(monkeypatch):
    specs = _sweep("saturation")

    def run_seeds(agent, spec, seeds):
        if spec.name in (specs[1].name, specs[2].name):  # 8 successes, a failed and a diverged episode
            return [_episode(s, True) for s in seeds[:8]] + [_episode(seeds[8], True, "failed"),
                                                              _episode(seeds[9], True, "diverged")]
        return [_episode(s, True) for s in seeds]

    monkeypatch.setattr(runner, "_run_seeds", run_seeds)
    assert len(runner._run_sweep(None, specs, list(range(10)))) == 3


def test_the_report_keeps_the_settings_run_and_marks_the_rest_not_run(scripted, tmp_path):
    """A whole (fast, scripted) run: the delay sweep holds at 0-2, falls below at 3 and 4 and
    stops (6 and 8 never run, though they would hold); the saturation sweep holds to 0.35, falls
    below at 0.25, holds again at 0.15 (the margin stays 0.35) and falls below at 0.1. The
    report has rows for the settings run only, None rates (and '—' in the Markdown) for the
    others, and the margin before the first setting below."""
    from f3r_bench.config import Config
    from f3r_bench.run import run_benchmark
    from f3r_bench.scenarios import parse_scenarios

    ran = scripted({"delay-3": 5, "delay-4": 8, "saturation-0.25": 0, "saturation-0.1": 0})
    config = Config(agents=[("zero", "_bench_agents:ZeroAgent")], scenarios=parse_scenarios(["seed-example-2"]),
                    margins=True, margin_episodes=10, out=tmp_path, workers=1, figures=False, frames=False,
                    progress=False, bootstrap=100)
    report = run_benchmark(config)
    assert "delay-6" not in ran and "delay-8" not in ran and "saturation-0.1" in ran
    delay = report["margins"]["delay"]["agents"]["zero"]
    assert delay["success_rate"] == [1.0, 1.0, 1.0, 0.5, 0.8, None, None] and delay["margin"] == 2
    assert delay["episodes"] == [10] * 5 + [0, 0] and delay["success_ci"][5:] == [None, None]
    saturation = report["margins"]["saturation"]["agents"]["zero"]
    assert saturation["success_rate"] == [1.0, 1.0, 1.0, 1.0, 0.0, 1.0, 0.0] and saturation["margin"] == 0.35
    rows = {row["scenario"] for row in report["results"] if row["scenario"].startswith(("delay", "saturation"))}
    assert rows == {spec.name for spec in _sweep("delay") + _sweep("saturation")} - {"delay-6", "delay-8"}
    markdown = (tmp_path / "benchmark.md").read_text()
    assert "| zero | **2** | 100 | 100 | 100 | 50 | 80 | — | — |" in markdown
    assert "| zero | **0.35** | 100 | 100 | 100 | 100 | 0 | 100 | 0 |" in markdown


def test_a_setting_without_results_ends_the_margin_there():
    """A setting whose row has no metrics (its aggregation failed) is not a setting held: the
    margin cannot pass it, though the settings after it held."""
    from f3r_bench.compare import margins

    def row(name, rate):
        return {"agent": "A", "scenario": name, "episodes": 10,
                "metrics": {} if rate is None else {"success_rate": {"value": rate, "ci_low": rate, "ci_high": rate}}}

    rows = [row("delay-0", 1.0), row("delay-1", None), row("delay-2", 1.0), row("delay-3", 1.0)]
    result = margins(rows, _sweep("delay"), ["A"])["delay"]["agents"]["A"]
    assert result["success_rate"] == [1.0, None, 1.0, 1.0, None, None, None]
    assert result["margin"] == 0 and result["episodes"] == [10, 0, 10, 10, 0, 0, 0]


# -- the camera arm's sweeps: the camera's latency and frame rate, the target's speed ------------------


@pytest.mark.parametrize("quantity, values", [
    ("latency", MARGIN_LATENCIES), ("frame_rate", MARGIN_FRAME_RATES), ("target_speed", MARGIN_TARGET_SPEEDS),
])
def test_each_camera_setting_is_the_realistic_arm_but_for_the_swept_quantity(quantity, values):
    """The env a camera-arm setting builds: Floating3RCamera-v0 with every sensor and actuator at its
    realistic default (the "camera" sensing preset, the "realistic" actuation) but for the swept
    field, the target starting in view; the target static but in the target-speed sweep, where it
    goes round its circle at the swept rate."""
    from f3r_env.sensing import SENSING_PRESETS

    specs = _sweep(quantity)
    assert [spec.sweep[1] for spec in specs] == [float(v) for v in values] and specs
    realistic = gymnasium.make("Floating3RCamera-v0").unwrapped
    for spec in specs:
        assert spec.track == "margins" and spec.env_id == "Floating3RCamera-v0" and acting_track(spec) == "realistic"
        assert spec.mismatch == 0 and spec.impulse is None and spec.start is None
        env = gymnasium.make(spec.env_id, **spec.env_kwargs)
        try:
            _, info = env.reset(seed=3)
            base = env.unwrapped
            camera = SENSING_PRESETS["camera"].camera
            if quantity == "latency":
                camera = camera.replace(latency_frames=int(spec.sweep[1]))
            elif quantity == "frame_rate":
                camera = camera.replace(frame_rate=spec.sweep[1])
            assert base.sensing == SENSING_PRESETS["camera"].replace(camera=camera)
            assert base.actuation == realistic.actuation
            assert base.target_motion == ("circular" if quantity == "target_speed" else "static")
            if quantity == "target_speed":
                assert base.target_angular_speed == spec.sweep[1]
            assert math.degrees(info["pointing_angle"]) <= 25.0 + 1e-9
        finally:
            env.close()
    realistic.close()


def test_each_camera_sweep_has_a_seed_block_of_its_own():
    """Every setting of a sweep runs the same episodes; each camera sweep's are its own block's,
    apart from the delay and saturation sweeps' block 17 (whose seeds do not move) and from every
    suite scenario's."""
    from f3r_bench.scenarios import BENCHMARK_SCENARIOS, SEED_BLOCKS, episode_seeds, sweep_block

    suite = {seed for spec in BENCHMARK_SCENARIOS for seed in episode_seeds(spec, 100)}
    firsts = {}
    for quantity in ("delay", "saturation", *CAMERA_SWEEPS):
        seeds = {tuple(episode_seeds(spec, 40)) for spec in _sweep(quantity)}
        assert len(seeds) == 1, quantity
        (firsts[quantity],) = seeds
        assert not suite.intersection(firsts[quantity]), quantity
    assert firsts["delay"] == firsts["saturation"] == tuple(range(2_700_000, 2_700_040))
    camera = [firsts[q] for q in CAMERA_SWEEPS]
    assert len({seeds[0] for seeds in camera}) == 3 and not set(camera[0]) & set(firsts["delay"])
    assert [sweep_block(q) for q in CAMERA_SWEEPS] == [SEED_BLOCKS[f"sweep-{q}"] for q in CAMERA_SWEEPS] == [19, 20, 21]
    with pytest.raises(ValueError, match="unknown margin sweep 'speed'.*target_speed"):
        sweep_block("speed")


def test_a_camera_sweeps_margin_is_computed_from_its_rows():
    """compare.margins on each camera sweep's rows: the largest latency and target speed, the
    smallest frame rate, that holds there and at every milder setting."""
    from f3r_bench.compare import margins

    def row(name, rate):
        return {"agent": "A", "scenario": name, "episodes": 10,
                "metrics": {"success_rate": {"value": rate, "ci_low": rate, "ci_high": rate}}}

    rates = {"latency": [1.0, 0.9, 0.8, 1.0, 0.0], "frame_rate": [1.0, 1.0, 1.0, 0.5, 0.0],
             "target_speed": [0.8, 1.0, 1.0, 1.0, 1.0]}
    specs = [spec for q in CAMERA_SWEEPS for spec in _sweep(q)]
    rows = [row(spec.name, rate) for q in CAMERA_SWEEPS for spec, rate in zip(_sweep(q), rates[q])]
    result = margins(rows, specs, ["A"])
    assert list(result) == list(CAMERA_SWEEPS)
    assert result["latency"]["values"] == [1.0, 2.0, 3.0, 4.0, 6.0] and result["latency"]["agents"]["A"]["margin"] == 2
    assert result["frame_rate"]["agents"]["A"]["margin"] == 15  # 30, 20, 15 held; 10 not
    assert result["target_speed"]["agents"]["A"]["margin"] is None  # not at the mildest
    assert result["frame_rate"]["scenarios"] == ["frame-rate-30", "frame-rate-20", "frame-rate-15", "frame-rate-10",
                                                 "frame-rate-5"]


def test_a_scripted_run_reports_the_camera_sweeps_and_skips_privileged_agents_on_camera_properties(scripted, tmp_path):
    """A whole (fast, scripted) run with an observation-only, a privileged and a learned agent: the
    camera sweeps' margins in the JSON and the Markdown; the privileged agent runs the target-speed
    sweep but not the latency and frame-rate sweeps (it does not read the camera), and the realistic-
    only agents (``realistic`` tracks) run the camera sweeps but not the ideal arm's."""
    from f3r_bench import config as bench_config
    from f3r_bench.config import Config
    from f3r_bench.run import run_benchmark
    from f3r_bench.scenarios import parse_scenarios

    scripted({"latency-3": 5, "latency-4": 5, "frame-rate-10": 0, "frame-rate-5": 0, "target-speed-0.4": 8,
              "target-speed-0.5": 0, "delay-0": 0, "delay-1": 0, "saturation-1": 0, "saturation-0.7": 0})
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(bench_config.AGENT_TRACKS, "_bench_agents:LearnedZero", ("realistic",))
        config = Config(agents=[("zero", "_bench_agents:ZeroAgent"), ("priv", "_bench_agents:PrivilegedZero"),
                                ("learned", "_bench_agents:LearnedZero")],
                        scenarios=parse_scenarios(["seed-example-2"]), margins=True, margin_episodes=10, out=tmp_path,
                        workers=1, figures=True, frames=False, progress=False, bootstrap=100)
        report = run_benchmark(config)
    data = json.loads((tmp_path / "benchmark.json").read_text())
    margins = data["margins"]
    assert list(margins) == ["delay", "saturation", *CAMERA_SWEEPS]
    assert set(margins["delay"]["agents"]) == {"zero", "priv"}  # the learned one acts on the realistic track only
    assert set(margins["latency"]["agents"]) == set(margins["frame_rate"]["agents"]) == {"zero", "learned"}
    assert set(margins["target_speed"]["agents"]) == {"zero", "priv", "learned"}
    zero = {q: margins[q]["agents"]["zero"] for q in CAMERA_SWEEPS}
    assert zero["latency"]["success_rate"] == [1.0, 1.0, 0.5, 0.5, None] and zero["latency"]["margin"] == 2
    assert zero["frame_rate"]["success_rate"] == [1.0, 1.0, 1.0, 0.0, 0.0] and zero["frame_rate"]["margin"] == 15
    assert zero["target_speed"]["margin"] == 0.3 and margins["target_speed"]["agents"]["priv"]["margin"] == 0.3
    ran = {(row["agent"], row["scenario"]) for row in data["results"]}
    assert ("priv", "target-speed-0.1") in ran and not any(a == "priv" and s.startswith(("latency", "frame-rate"))
                                                           for a, s in ran)
    assert data["scenarios"]["latency-2"]["seeds"] == [2_900_000, 2_900_009]
    assert data["scenarios"]["target-speed-0.5"]["sweep"] == ["target_speed", 0.5]
    markdown = (tmp_path / "benchmark.md").read_text()
    assert "| Agent | Largest camera latency (frames of 33.3 ms) | latency 1 | latency 2 |" in markdown
    assert "| zero | **2** | 100 | 100 | 50 | 50 | — |" in markdown
    assert "| zero | **15** | 100 | 100 | 100 | 0 | 0 |" in markdown
    assert "| Agent | Smallest frame rate (frames/s) | frame rate 30 | frame rate 20 |" in markdown
    assert "| zero | **0.3** | 100 | 100 | 100 | 80 | 0 |" in markdown
    assert (tmp_path / "figures" / "margins.png").exists() and report["figures"]
    # the learned agent against the best observation-only classical law, per setting it ran (not the ideal arm's)
    found = data["learned_vs_classical"]
    assert found["best"]["margins/latency"]["latency-3"] == {"agent": "zero", "success_rate": 0.5,
                                                              "candidates": {"zero": 0.5}}
    assert found["best"]["margins/delay"]["delay-0"]["agent"] == "zero"
    compared = {(c["family"], c["scenario"]) for c in found["comparisons"]}
    assert compared == {(f"margins/{q}", name) for q in CAMERA_SWEEPS for name in ran_names(data, "learned", q)}
    assert all(c["a"] == "learned" and c["b"] == "zero" and c["success"]["p_value"] == 1.0 for c in found["comparisons"])
    assert "## Learned agents against the best observation-only classical law" in markdown
    assert "| latency sweep | learned-zero | 4 | none | none | 2 | 2 (zero) |" in markdown  # settings 1-4 compared
    assert "| target speed sweep | learned-zero | 5 | none | none | 0.3 | 0.3 (zero) |" in markdown


def ran_names(data, agent, quantity):
    """The settings of ``quantity``'s sweep that ``agent`` ran (its rows in the report)."""
    names = set(data["margins"][quantity]["scenarios"])
    return {row["scenario"] for row in data["results"] if row["agent"] == agent and row["scenario"] in names}

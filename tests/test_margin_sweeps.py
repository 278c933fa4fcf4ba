"""The margin sweeps (f3r_bench.scenarios.margin_scenarios, f3r_bench.runner._run_sweep,
f3r_bench.compare.margins): each setting's actuators ideal but for the swept quantity, the sweep
stopping after two settings in a row below the margin's rate, and what the report keeps of a sweep
that stopped."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the envs)
from agents.evaluation import EpisodeResult
from f3r_bench import runner
from f3r_bench.scenarios import MARGIN_DELAYS, MARGIN_SATURATIONS, MARGIN_SUCCESS, margin_scenarios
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
    assert rows == {spec.name for spec in margin_scenarios()} - {"delay-6", "delay-8"}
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

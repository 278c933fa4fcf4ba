"""The documented seed ranges (f3r_env.seeds) are disjoint where they must be, and the users of
each range draw from it; the benchmark's seed blocks (f3r_bench.scenarios.SEED_BLOCKS) go by the
scenario's name, not its place in the suite."""

import json
from pathlib import Path

import pytest

from f3r_bench import scenarios
from f3r_eval import seeds


def _overlap(a: range, b: range) -> bool:
    return max(a.start, b.start) < min(a.stop, b.stop)


def test_evaluation_held_out_and_benchmark_ranges_are_disjoint_from_training_and_each_other():
    benchmark = range(seeds.BENCHMARK_START, seeds.BENCHMARK_START + 100 * seeds.BENCHMARK_BLOCK)
    judged = [seeds.EVALUATION, seeds.HELD_OUT, benchmark]
    for i, a in enumerate(judged):
        assert not _overlap(a, seeds.TRAINING)
        for b in judged[i + 1:]:
            assert not _overlap(a, b)


def test_tuning_seeds_are_not_judged_on():
    for judged in (seeds.EVALUATION, seeds.HELD_OUT):
        assert not _overlap(seeds.TUNING, judged)
    assert seeds.TUNING.stop <= seeds.BENCHMARK_START


def test_the_ranges_are_the_documented_values():
    assert (seeds.TRAINING.start, seeds.TRAINING.stop) == (0, 500_000)
    assert (seeds.TUNING.start, seeds.TUNING.stop) == (10_000, 11_000)
    assert (seeds.EVALUATION.start, seeds.EVALUATION.stop) == (500_000, 900_000)
    assert (seeds.HELD_OUT.start, seeds.HELD_OUT.stop) == (900_000, 1_000_000)
    assert (seeds.BENCHMARK_START, seeds.BENCHMARK_BLOCK) == (1_000_000, 100_000)


# -- the benchmark's seed blocks: keyed by the scenario's name, not its place in the suite --------

TODAY = {  # each suite scenario's first seed, as the committed reference run used them
    "seed-example-1": 1_000_000, "acquisition": 1_200_000, "disturbance": 1_700_000, "cam-in-view": 1_800_000,
    "cam-outside-view": 1_900_000, "cam-linear-0.3": 2_100_000, "cam-mixed": 2_600_000,
}


def test_a_scenarios_seeds_are_those_of_its_name():
    by_name = {spec.name: spec for spec in scenarios.BENCHMARK_SCENARIOS}
    for name, first in TODAY.items():
        assert scenarios.episode_seeds(by_name[name], 3)[0] == first, name
    assert scenarios.episode_seeds(by_name["tumbling"], 3) == [1_500_000, 1_500_001, 1_500_002]
    assert scenarios.episode_seeds(by_name["seed-example-2"], 40) == [1_100_000]  # one deterministic episode
    assert scenarios.episode_seeds(by_name["cam-mismatch"], 2, base_seed=7) == [7 + 15 * 100_000, 7 + 15 * 100_000 + 1]
    first = {}  # each margin sweep's first seed: the delay and saturation sweeps' block 17, each camera sweep its own
    for spec in scenarios.margin_scenarios():
        first.setdefault(spec.sweep[0], set()).add(scenarios.episode_seeds(spec, 1)[0])
    assert first == {"delay": {2_700_000}, "saturation": {2_700_000}, "latency": {2_900_000},
                     "frame_rate": {3_000_000}, "target_speed": {3_100_000}}
    assert scenarios.episode_seeds(scenarios.ScenarioSpec("mine", "a user's own"), 1) == [2_800_000]


def test_the_reference_runs_seeds_are_todays():
    """Every scenario of results/benchmark.json (the suite and the margin settings) ran on the seeds
    that episode_seeds gives it now: the committed numbers stay reproducible."""
    reference = json.loads((Path(__file__).resolve().parents[1] / "results" / "benchmark.json").read_text())
    base = reference["meta"]["base_seed"]
    specs = {spec.name: spec for spec in (*scenarios.BENCHMARK_SCENARIOS, *scenarios.margin_scenarios())}
    camera_sweeps = {spec.name for spec in scenarios.margin_scenarios() if spec.sweep[0] in scenarios.CAMERA_SWEEPS}
    # every scenario is in the reference run, but the camera-arm sweeps, which a reference run recorded before
    # them lacks (they have blocks of their own, so nothing recorded moved)
    assert set(reference["scenarios"]) <= set(specs) and set(specs) - set(reference["scenarios"]) <= camera_sweeps
    for name, recorded in reference["scenarios"].items():
        first, last = recorded["seeds"]
        assert scenarios.episode_seeds(specs[name], last - first + 1, base) == list(range(first, last + 1)), name


def test_reordering_or_inserting_scenarios_moves_no_seeds(monkeypatch):
    before = {spec.name: scenarios.episode_seeds(spec, 5) for spec in scenarios.BENCHMARK_SCENARIOS}
    new = scenarios.ScenarioSpec("inserted", "a new scenario at the front")
    monkeypatch.setitem(scenarios.SEED_BLOCKS, "inserted", 22)
    reordered = (new, *reversed(scenarios.BENCHMARK_SCENARIOS))
    scenarios.check_seed_blocks(reordered)
    monkeypatch.setattr(scenarios, "BENCHMARK_SCENARIOS", reordered)
    assert {spec.name: scenarios.episode_seeds(spec, 5) for spec in reordered[1:]} == before
    assert scenarios.episode_seeds(new, 2) == [3_200_000, 3_200_001]


def test_a_scenario_without_a_block_or_a_shared_block_is_refused():
    suite = scenarios.BENCHMARK_SCENARIOS
    with pytest.raises(ValueError, match=r"\['new-one'\] have no seed block.*SEED_BLOCKS.*22 onward"):
        scenarios.check_seed_blocks((*suite, scenarios.ScenarioSpec("new-one", "x")))
    shared = {**scenarios.SEED_BLOCKS, "new-one": 4}
    with pytest.raises(ValueError, match=r"one block to several scenarios: \{4: \['moving-circular', 'new-one'\]\}"):
        scenarios.check_seed_blocks((*suite, scenarios.ScenarioSpec("new-one", "x")), shared)
    with pytest.raises(ValueError, match=r"one block to several scenarios: \{19: \['sweep-latency', 'new-one'\]\}"):
        scenarios.check_seed_blocks(suite, {**scenarios.SEED_BLOCKS, "new-one": 19})  # a camera sweep's block
    with pytest.raises(ValueError, match=r"blocks 17 \(the delay and saturation sweeps\) and 18"):
        scenarios.check_seed_blocks(suite, {**scenarios.SEED_BLOCKS, "new-one": 17})
    with pytest.raises(ValueError, match=r"SEED_BLOCKS\['new-one'\] must be a whole number >= 0, got -1"):
        scenarios.check_seed_blocks(suite, {**scenarios.SEED_BLOCKS, "new-one": -1})
    with pytest.raises(ValueError, match=r"unique, got \['acquisition'\]"):
        scenarios.check_seed_blocks((*suite, suite[2]))


def test_the_module_built_with_its_suite_reordered_gives_the_same_seeds():
    """f3r_bench/scenarios.py run with the realistic track first and each track reversed: every
    scenario keeps its seeds (a block taken from the position would move all of them)."""
    import importlib.util
    import sys

    source = Path(scenarios.__file__).read_text()
    suite = "BENCHMARK_SCENARIOS: tuple[ScenarioSpec, ...] = IDEAL_SCENARIOS + REALISTIC_SCENARIOS\n"
    assert source.count(suite) == 1
    spec = importlib.util.spec_from_loader("_reordered_scenarios", loader=None)
    reordered = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = reordered  # dataclasses look their module up
    try:
        exec(compile(source.replace(suite, suite.replace("IDEAL_SCENARIOS + REALISTIC_SCENARIOS",
                                                         "REALISTIC_SCENARIOS[::-1] + IDEAL_SCENARIOS[::-1]")),
                     scenarios.__file__, "exec"), reordered.__dict__)
    finally:
        del sys.modules[spec.name]
    assert reordered.BENCHMARK_SCENARIOS[0].name == "cam-mixed"
    for spec_now in scenarios.BENCHMARK_SCENARIOS:
        moved = next(s for s in reordered.BENCHMARK_SCENARIOS if s.name == spec_now.name)
        assert reordered.episode_seeds(moved, 4) == scenarios.episode_seeds(spec_now, 4), spec_now.name

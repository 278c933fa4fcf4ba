"""Every documented seed range, in one place.

Each use of the environment draws its episodes from its own range of ``reset(seed=...)`` values,
so that no tuning, training or evaluation ever sees the episodes another one is judged on. The
ranges are disjoint (``tests/test_seeds.py``).

==================  ==========================  =================================================
range               values                      used by
==================  ==========================  =================================================
``TRAINING``        0 .. 499_999                PPO training: env ``i`` is first reset with ``seed + i``
``TUNING``          10_000 .. 10_999            classical gain tuning, agent cost timing
``EVALUATION``      500_000 .. 899_999          PPO evaluations during training
``HELD_OUT``        900_000 .. 999_999          the shipped policy's held-out evaluation
``BENCHMARK``       1_000_000 ..                the benchmark, ``BENCHMARK_BLOCK`` per scenario
==================  ==========================  =================================================

A training env is seeded once; its later episodes continue its own generator, so training never
replays an evaluation, held-out or benchmark episode. ``TUNING`` lies inside ``TRAINING``'s span
(training's default seeds are 1 .. n_envs) and is reserved for the classical agents by convention.
"""

from __future__ import annotations

__all__ = ["TRAINING", "TUNING", "EVALUATION", "HELD_OUT", "BENCHMARK_START", "BENCHMARK_BLOCK"]

TRAINING = range(0, 500_000)
TUNING = range(10_000, 11_000)
EVALUATION = range(500_000, 900_000)
HELD_OUT = range(900_000, 1_000_000)
BENCHMARK_START = 1_000_000
"""The first benchmark seed; the benchmark scenario whose seed block is ``k`` (by its name:
``f3r_bench.scenarios.SEED_BLOCKS``) uses seeds from ``BENCHMARK_START + k * BENCHMARK_BLOCK``."""
BENCHMARK_BLOCK = 100_000

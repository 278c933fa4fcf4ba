"""The moving-target scenarios say what their targets do (issue 25): the number in
``cam-linear-0.1`` is the apparent rate at the start, and a linear target's rate decays as
w/(1 + (w t)^2), so its final second is slower than the name reads. Checked against the env's own
target, seen from the camera's starting position over a whole episode."""

import inspect
import math

import gymnasium
import numpy as np
import pytest

import f3r_env
from f3r_bench.scenarios import BENCHMARK_SCENARIOS, CIRCLE_ANGLE, linear_apparent_rate, parse_scenarios
from f3r_env.env import Floating3REnv

MOVING = [spec.name for spec in BENCHMARK_SCENARIOS if spec.env_kwargs.get("target_motion") in ("linear", "circular")]


def _line_of_sight(spec, seed=7):
    """(times [s], unit lines of sight from the camera's starting position) over one episode of
    ``spec``'s env, the agent still."""
    env = gymnasium.make(spec.env_id, **spec.env_kwargs)
    _, info = env.reset(seed=seed)
    unwrapped = env.unwrapped
    camera = unwrapped.data.site_xpos[unwrapped.camera_site_id].copy()
    times, sights = [info["time"]], [unwrapped.target_position - camera]
    for _ in range(f3r_env.MAX_EPISODE_STEPS):
        _, _, _, _, info = env.step(np.zeros(env.action_space.shape))
        times.append(info["time"])
        sights.append(unwrapped.target_position - camera)
    sights = np.array(sights)
    return np.array(times), sights / np.linalg.norm(sights, axis=1, keepdims=True)


def _rates(times, sights):
    """The apparent angular rate [rad/s] between consecutive samples, at their midpoints."""
    turned = np.arccos(np.clip(np.sum(sights[1:] * sights[:-1], axis=1), -1.0, 1.0))
    return 0.5 * (times[1:] + times[:-1]), turned / np.diff(times)


def _observed(name: str):
    """Scenario ``name``: its spec, its target_angular_speed [rad/s] and, over one episode with the
    agent still, the sample times [s], the lines of sight, the rates' midpoints [s] and the rates [rad/s]."""
    spec = parse_scenarios([name])[0]
    times, sights = _line_of_sight(spec)
    return (spec, spec.env_kwargs.get("target_angular_speed", 0.1), times, sights, *_rates(times, sights))


def test_the_moving_scenarios_are_the_ones_described_here():
    assert MOVING == ["moving-linear", "moving-circular", "cam-linear-0.1", "cam-linear-0.3",
                      "cam-circular-0.1", "cam-circular-0.3"]
    default = inspect.signature(Floating3REnv.__init__).parameters["target_circle_angle"].default
    assert CIRCLE_ANGLE == default  # the scenarios keep the env's circle angle
    assert not any("target_circle_angle" in spec.env_kwargs for spec in BENCHMARK_SCENARIOS)


@pytest.mark.parametrize("name", ["moving-linear", "cam-linear-0.1", "cam-linear-0.3"])
def test_a_linear_target_slows_as_described_and_as_the_env_moves_it(name):
    spec, speed, times, sights, middle, rates = _observed(name)
    assert rates[0] == pytest.approx(speed, rel=1e-3)  # the name's number: the rate at the start
    final = middle > times[-1] - 1.0
    expected = [linear_apparent_rate(speed, t) for t in middle[final]]
    assert rates[final] == pytest.approx(expected, rel=1e-6)
    turned = math.acos(float(np.clip(sights[0] @ sights[-1], -1.0, 1.0)))
    assert turned == pytest.approx(math.atan(speed * times[-1]), rel=1e-9)
    late, end = linear_apparent_rate(speed, 9.0), linear_apparent_rate(speed, 10.0)
    assert f"{speed:g} rad/s apparent at the start" in spec.description
    assert f"{late:.3f}-{end:.3f} rad/s in the final second" in spec.description
    assert end < 0.6 * speed


def test_the_final_second_is_fastest_for_the_slowest_named_start():
    assert linear_apparent_rate(0.3, 10.0) < linear_apparent_rate(0.1, 10.0)
    assert linear_apparent_rate(0.5, 9.5) < linear_apparent_rate(0.3, 9.5) < linear_apparent_rate(0.1, 9.5)


@pytest.mark.parametrize("name", ["moving-circular", "cam-circular-0.1", "cam-circular-0.3"])
def test_a_circular_target_keeps_its_rate_within_2_percent(name):
    spec, speed, _, sights, _, rates = _observed(name)
    assert np.all(rates <= speed * (1 + 1e-3)) and np.all(rates >= 0.98 * speed)
    off = np.degrees(np.arccos(np.clip(sights @ sights[0], -1.0, 1.0)))
    assert off.max() == pytest.approx(math.degrees(math.atan(2 * CIRCLE_ANGLE)), abs=0.05)  # 11.3 deg
    period = 2 * math.pi * CIRCLE_ANGLE / speed
    assert f"{speed:g} rad/s apparent throughout (within 2 %), once round every {period:.1f} s" in spec.description

"""The benchmark's two tracks, their scenarios and seeds, the margin sweeps, and the mismatch
scenarios' perturbed parameters.

- **Ideal track** (:data:`IDEAL_SCENARIOS`): ``Floating3R-v0`` as it is, an ideal instrument (the
  exact line of sight on the whole sphere, perfect encoders and gyro, every torque applied at once):
  the eight scenarios the benchmark always had, unchanged, so that their numbers stay comparable.
- **Realistic track** (:data:`REALISTIC_SCENARIOS`): ``Floating3RCamera-v0``, the realistic camera
  arm of :mod:`f3r_env.sensing` and :mod:`f3r_env.actuation` (a 640 x 480 px, 60 deg camera at
  30 fps, one frame late, 0.25 px centroid noise, whole-pixel centroids, the target measured only
  inside the image; 14-bit encoders with noise; a MEMS gyro with bias; one control step of command
  delay, torques saturating at 90 % of the limit, joint friction).
- **Margin sweeps** (:func:`margin_scenarios`): on the ideal arm, the command delay and the torque
  saturation swept, one at a time, on the in-view starts with ideal sensors and otherwise ideal
  actuators; on the realistic camera arm (``Floating3RCamera-v0``, every other imperfection at its
  default), the camera's latency, the camera's frame rate and the circular target's angular rate.

Seeds: episode ``i`` of the scenario whose seed block is ``k`` (:data:`SEED_BLOCKS`, keyed by
the scenario's name, not its place in a list) uses seed ``base_seed + BENCHMARK_BLOCK k + i``,
``base_seed`` = :data:`f3r_eval.seeds.BENCHMARK_START` (1_000_000): disjoint from PPO training, its
periodic and held-out evaluations and the classical controllers' tuning seeds
(:mod:`f3r_eval.seeds`). Every setting of the delay and saturation sweeps uses the same seeds, those
of block :data:`MARGIN_INDEX`; each sweep of the camera arm has a block of its own, named
``"sweep-<quantity>"`` in :data:`SEED_BLOCKS`, the same at each of its settings. Every agent sees
the same episodes. A new scenario needs a new entry in
:data:`SEED_BLOCKS` (the next unused block; the module refuses at import a suite scenario without
one or two names sharing a block), so adding one anywhere in the suite moves no other's seeds.

(The seed's two worked examples, ``f3r_env.SCENARIOS``, are reset options the first two scenarios
here use; :data:`BENCHMARK_SCENARIOS` is this benchmark's suite.)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from typing import Any

import numpy as np

from f3r_env.sensing import EPISODE_S
from f3r_eval.seeds import BENCHMARK_BLOCK, BENCHMARK_START

__all__ = ["ScenarioSpec", "TRACKS", "IDEAL_SCENARIOS", "REALISTIC_SCENARIOS", "BENCHMARK_SCENARIOS",
           "MARGIN_DELAYS", "MARGIN_SATURATIONS", "MARGIN_LATENCIES", "MARGIN_FRAME_RATES",
           "MARGIN_TARGET_SPEEDS", "CAMERA_SWEEPS", "CAMERA_PROPERTY_SWEEPS", "SWEEPS", "sweep_block", "acting_track", "SEED_BLOCKS", "MARGIN_INDEX", "OUTSIDE_INDEX",
           "check_seed_blocks", "MARGIN_SUCCESS", "margin_scenarios",
           "FRAME_SCENARIO", "FRAME_TIMES", "IN_VIEW_DEG", "episode_seeds", "reset_options", "perturbed_params",
           "parse_scenarios", "PIXELS_PER_RAD", "linear_apparent_rate", "CIRCLE_ANGLE"]


@dataclasses.dataclass(frozen=True)
class ScenarioSpec:
    """One benchmark scenario.

    Attributes:
        name: short label (tables, figures, ``--scenarios``).
        description: one line for the report.
        env_kwargs: keyword arguments of ``gymnasium.make("Floating3R-v0", ...)``.
        reset_options: ``env.reset(options=...)``, e.g. ``{"scenario": "seed-example-1"}``.
        episodes: fixed number of episodes (1 for the deterministic seed examples), or None for
            the run's ``--episodes``.
        mismatch: if > 0, each episode's masses, inertias and lengths are scaled by factors drawn
            uniformly in [1 - mismatch, 1 + mismatch] from the episode seed; agents are shown
            the nominal model (:class:`f3r_eval.wrappers.NominalModelView`).
        impulse: keyword arguments of :class:`f3r_eval.wrappers.BaseImpulse`, or None.
        full_traces: keep error1/error2/torque traces (for the seed's closed-loop figures).
        track: ``"ideal"``, ``"realistic"`` or ``"margins"`` (a margin sweep's setting).
        env_id: the registered env (``Floating3R-v0``; the realistic track ``Floating3RCamera-v0``).
        start: ``"outside-view"``: each episode's target is drawn outside the camera's view
            (:func:`agents.search.outside_view_target`, from the episode seed); None: the env's own.
        sweep: for a margin setting, ``(quantity, value)``: ``("delay", steps)``,
            ``("saturation", fraction of the limit)``, ``("latency", frames)``, ``("frame_rate", Hz)``
            or ``("target_speed", rad/s)`` (:data:`SWEEPS`).
    """

    name: str
    description: str
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    reset_options: dict[str, Any] | None = None
    episodes: int | None = None
    mismatch: float = 0.0
    impulse: dict[str, Any] | None = None
    full_traces: bool = False
    track: str = "ideal"
    env_id: str = "Floating3R-v0"
    start: str | None = None
    sweep: tuple[str, float] | None = None


def linear_apparent_rate(speed: float, time: float) -> float:
    """The apparent angular rate [rad/s] at ``time`` [s] of the env's ``"linear"`` target of
    ``target_angular_speed=speed`` [rad/s], seen from the camera's starting position.

    The target moves at the constant velocity ``speed * d`` across the starting line of sight, at
    the distance ``d``, so the line of sight turns by ``atan(speed t)`` at the rate
    ``speed / (1 + (speed t)^2)``: ``speed`` only at the start, then slower as the target recedes
    (0.1 rad/s: 0.055-0.050 rad/s in the final second of the 10 s episode; 0.3 rad/s:
    0.036-0.030 rad/s). In that final second, where success is judged, the rate is largest at
    ``speed`` = 0.1 rad/s: a faster start ends slower."""
    return speed / (1.0 + (speed * time) ** 2)


CIRCLE_ANGLE = 0.1
"""The env's default ``target_circle_angle`` [rad], which the circular scenarios keep: the circle's
radius over the target's distance. Its target goes round a circle through the starting line of
sight, at most ``atan(2 CIRCLE_ANGLE)`` = 11.3 deg off it, once every ``2 pi CIRCLE_ANGLE / speed``
s, its apparent rate within 2 % of ``speed`` throughout."""


def _motion(motion: str, speed: float) -> str:
    """What a moving target of ``target_angular_speed=speed`` [rad/s] does over the episode."""
    if motion == "linear":
        end = linear_apparent_rate(speed, EPISODE_S)
        late = linear_apparent_rate(speed, EPISODE_S - 1.0)
        return (f"target at constant velocity across the line of sight, {speed:g} rad/s apparent at the start and "
                f"slowing as it recedes, {late:.3f}-{end:.3f} rad/s in the final second")
    period = 2.0 * math.pi * CIRCLE_ANGLE / speed
    return f"target on a circle, {speed:g} rad/s apparent throughout (within 2 %), once round every {period:.1f} s"


IN_VIEW_DEG = 25.0
"""Starts "inside the view": the target within this angle [deg] of the optical axis (inside the
60 deg camera's image, whose narrower half-extent is 30 deg)."""

_IN_VIEW = {"max_initial_pointing_error_deg": 20.0}  # the ideal track's "starts <= 20 deg off"
_CAMERA_IN_VIEW = {"max_initial_pointing_error_deg": IN_VIEW_DEG}
CAMERA_ENV = "Floating3RCamera-v0"

IDEAL_SCENARIOS: tuple[ScenarioSpec, ...] = (
    ScenarioSpec("seed-example-1", "the seed's example 1: target (300, 400, -900) m, all states zero",
                 reset_options={"scenario": "seed-example-1"}, episodes=1, full_traces=True),
    ScenarioSpec("seed-example-2", "the seed's example 2: target (300, 400, 5) m, base at z = 500 m",
                 reset_options={"scenario": "seed-example-2"}, episodes=1, full_traces=True),
    ScenarioSpec("acquisition", "random starts of the default distribution (target anywhere on the sphere)"),
    ScenarioSpec("moving-linear", f"{_motion('linear', 0.1)}; starts <= 20 deg off",
                 env_kwargs={"target_motion": "linear", **_IN_VIEW}),
    ScenarioSpec("moving-circular", f"{_motion('circular', 0.1)}; starts <= 20 deg off",
                 env_kwargs={"target_motion": "circular", **_IN_VIEW}),
    ScenarioSpec("tumbling", "tumbling base: initial base angular velocity ~ N(0, 0.2^2) rad/s per axis",
                 env_kwargs={"base_angular_velocity_std": 0.2}),
    ScenarioSpec("mismatch", "default starts; masses, inertias, lengths each perturbed by up to +-20 %",
                 mismatch=0.2),
    ScenarioSpec("disturbance", "angular impulse of 0.3 N m s on the base at t = 4 s; starts <= 20 deg off",
                 env_kwargs=dict(_IN_VIEW), impulse={"time": 4.0, "magnitude": 0.3}),
)
"""The ideal track: ``Floating3R-v0``, the benchmark's original eight scenarios, unchanged."""


def _camera(name: str, description: str, **fields: Any) -> ScenarioSpec:
    kwargs = fields.pop("env_kwargs", {})
    return ScenarioSpec(name, description, env_kwargs=kwargs, track="realistic", env_id=CAMERA_ENV, **fields)


def _moving(motion: str, speed: float) -> ScenarioSpec:
    # The name's number is target_angular_speed, the apparent rate at the start; a linear target's
    # slows as it recedes, and the description says how much (linear_apparent_rate).
    return _camera(f"cam-{motion}-{speed:g}", f"{_motion(motion, speed)}; starts in view",
                   env_kwargs={"target_motion": motion, "target_angular_speed": speed, **_CAMERA_IN_VIEW})


REALISTIC_SCENARIOS: tuple[ScenarioSpec, ...] = (
    _camera("cam-in-view", f"acquisition, the target starting inside the view (<= {IN_VIEW_DEG:g} deg off axis)",
            env_kwargs=dict(_CAMERA_IN_VIEW)),
    _camera("cam-outside-view", "acquisition, the target starting outside the view (>= 45 deg off axis, uniform on "
            "the rest of the sphere): it must be found", start="outside-view"),
    _moving("linear", 0.1),
    _moving("linear", 0.3),
    _moving("circular", 0.1),
    _moving("circular", 0.3),
    _camera("cam-tumbling", "strong tumble: initial base angular velocity ~ N(0, 0.5^2) rad/s per axis; starts in view",
            env_kwargs={"base_angular_velocity_std": 0.5, **_CAMERA_IN_VIEW}),
    _camera("cam-mismatch", "masses, inertias, lengths each perturbed by up to +-30 %; starts in view",
            env_kwargs=dict(_CAMERA_IN_VIEW), mismatch=0.3),
    _camera("cam-mixed", "every imperfection drawn per episode from its randomisation range (sensing "
            "'camera-randomised', actuation 'realistic-randomised') and +-30 % mismatch; starts in view",
            env_kwargs={"sensing": "camera-randomised", "actuation": "realistic-randomised", **_CAMERA_IN_VIEW},
            mismatch=0.3),
)
"""The realistic track: ``Floating3RCamera-v0`` (module docstring)."""

BENCHMARK_SCENARIOS: tuple[ScenarioSpec, ...] = IDEAL_SCENARIOS + REALISTIC_SCENARIOS
"""The benchmark's suite, in report order (the ideal track first); each scenario's seeds come from its
name's block in :data:`SEED_BLOCKS`, not from its place here."""

TRACKS = {"ideal": IDEAL_SCENARIOS, "realistic": REALISTIC_SCENARIOS}
"""The tracks by name."""

MARGIN_DELAYS = (0, 1, 2, 3, 4, 6, 8)
"""The command delays of the delay sweep [control steps of 20 ms]."""
MARGIN_SATURATIONS = (1.0, 0.7, 0.5, 0.35, 0.25, 0.15, 0.1)
"""The torque saturations of the saturation sweep [fraction of each joint's torque limit]."""
MARGIN_LATENCIES = (1, 2, 3, 4, 6)
"""The camera latencies of the latency sweep [frames at the realistic 30 frames/s: 33.3 ms each];
1 is the realistic camera's own."""
MARGIN_FRAME_RATES = (30.0, 20.0, 15.0, 10.0, 5.0)
"""The camera frame rates of the frame-rate sweep [frames/s], one frame late; 30 is the realistic
camera's own."""
MARGIN_TARGET_SPEEDS = (0.1, 0.2, 0.3, 0.4, 0.5)
"""The circular target's angular rates of the target-speed sweep [rad/s] (``target_angular_speed``,
the apparent rate, within 2 % throughout: :data:`CIRCLE_ANGLE`)."""
SWEEPS: dict[str, str] = {
    "delay": "the command delay [control steps of 20 ms]; the margin is the largest that holds",
    "saturation": "the torque saturation [fraction of each joint's limit]; the margin is the smallest that holds",
    "latency": "the camera's latency [frames of 33.3 ms]; the margin is the largest that holds",
    "frame_rate": "the camera's frame rate [frames/s]; the margin is the smallest that holds",
    "target_speed": "the circular target's angular rate [rad/s]; the margin is the largest that holds",
}
"""The margin sweeps by quantity (the ``sweep`` of their settings), in the report's order: what
is swept, in which unit, and which way is harder."""
CAMERA_SWEEPS = ("latency", "frame_rate", "target_speed")
"""The sweeps on the realistic camera arm (``Floating3RCamera-v0``); the others are on the ideal arm."""
CAMERA_PROPERTY_SWEEPS = ("latency", "frame_rate")
"""The sweeps of a property of the camera: a privileged agent (``Agent.privileged``: it reads the
simulator's state, not the camera) is not run on them, since what they change it does not read."""
MARGIN_SUCCESS = 0.9
"""A margin is the largest delay, latency or target speed / smallest saturation or frame rate at
which an agent still succeeds in at least this fraction of the sweep's episodes (and at every
milder setting)."""
SEED_BLOCKS: dict[str, int] = {
    # the ideal track
    "seed-example-1": 0, "seed-example-2": 1, "acquisition": 2, "moving-linear": 3, "moving-circular": 4,
    "tumbling": 5, "mismatch": 6, "disturbance": 7,
    # the realistic track
    "cam-in-view": 8, "cam-outside-view": 9, "cam-linear-0.1": 10, "cam-linear-0.3": 11, "cam-circular-0.1": 12,
    "cam-circular-0.3": 13, "cam-tumbling": 14, "cam-mismatch": 15, "cam-mixed": 16,
    # the margin sweeps of the camera arm, one block per sweep (every setting of a sweep the same seeds)
    "sweep-latency": 19, "sweep-frame_rate": 20, "sweep-target_speed": 21,
}
"""Each suite scenario's seed block, by name, and each camera-arm margin sweep's
(``"sweep-<quantity>"``, :func:`sweep_block`): its episodes use seeds from
``BENCHMARK_START + BENCHMARK_BLOCK * block``. Blocks are never reused: a new scenario takes the
next unused block (22 onward), a retired one keeps its entry."""
MARGIN_INDEX = 17
"""The seed block of the delay and saturation sweeps, every setting of both the same."""
OUTSIDE_INDEX = 18
"""The seed block of a scenario outside the suite (a user's own :class:`ScenarioSpec`)."""


def check_seed_blocks(scenarios: Iterable[ScenarioSpec], blocks: dict[str, int] | None = None) -> None:
    """Refuse (``ValueError``) a scenario name given twice, a scenario without an entry in
    ``blocks`` (default :data:`SEED_BLOCKS`), a block that is not a whole number >= 0, two names
    sharing a block, or a block equal to :data:`MARGIN_INDEX` or :data:`OUTSIDE_INDEX`."""
    blocks = SEED_BLOCKS if blocks is None else blocks
    names = [spec.name for spec in scenarios]
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise ValueError(f"scenario names must be unique, got {twice} more than once")
    missing = [name for name in names if name not in blocks]
    if missing:
        raise ValueError(f"scenarios {missing} have no seed block: add each to SEED_BLOCKS with the next unused "
                         f"block, {max([*blocks.values(), MARGIN_INDEX, OUTSIDE_INDEX]) + 1} onward")
    owners: dict[int, list[str]] = {}
    for name, block in blocks.items():
        if isinstance(block, bool) or not isinstance(block, int) or block < 0:
            raise ValueError(f"SEED_BLOCKS[{name!r}] must be a whole number >= 0, got {block!r}")
        owners.setdefault(block, []).append(name)
    shared = {block: owner for block, owner in owners.items() if len(owner) > 1}
    if shared:
        raise ValueError(f"SEED_BLOCKS gives one block to several scenarios: {shared}; each needs its own")
    reserved = {name: block for name, block in blocks.items() if block in (MARGIN_INDEX, OUTSIDE_INDEX)}
    if reserved:
        raise ValueError(f"SEED_BLOCKS {reserved}: blocks {MARGIN_INDEX} (the delay and saturation sweeps) and {OUTSIDE_INDEX} "
                         "(scenarios outside the suite) are taken")


check_seed_blocks(BENCHMARK_SCENARIOS)
if any(f"sweep-{quantity}" not in SEED_BLOCKS for quantity in CAMERA_SWEEPS):
    raise ValueError(f"every camera-arm sweep needs its own seed block in SEED_BLOCKS ('sweep-<quantity>' for each of "
                     f"{CAMERA_SWEEPS})")


def sweep_block(quantity: str) -> int:
    """The seed block of the margin sweep of ``quantity``: :data:`MARGIN_INDEX` for the delay and
    saturation sweeps, ``SEED_BLOCKS["sweep-<quantity>"]`` for a camera-arm sweep."""
    if quantity not in SWEEPS:
        raise ValueError(f"unknown margin sweep {quantity!r}; known: {', '.join(SWEEPS)}")
    return SEED_BLOCKS.get(f"sweep-{quantity}", MARGIN_INDEX)


def acting_track(spec: ScenarioSpec) -> str:
    """The track whose agents act on ``spec``: its own, but a margin setting on the camera arm is
    the realistic track's (its agents read the camera sensor, as there; the delay and saturation
    sweeps' ideal sensors are the ``"margins"`` track's)."""
    if spec.track == "margins" and spec.env_id == CAMERA_ENV:
        return "realistic"
    return spec.track


def _camera_setting(quantity: str, value: float, name: str, description: str, **env_kwargs: Any) -> ScenarioSpec:
    return ScenarioSpec(name, description, env_kwargs={**env_kwargs, **_CAMERA_IN_VIEW}, track="margins",
                        env_id=CAMERA_ENV, sweep=(quantity, float(value)))


def margin_scenarios() -> tuple[ScenarioSpec, ...]:
    """The margin sweeps' settings, each sweep mildest first, the target starting inside the view
    (<= 25 deg):

    - ``delay``, ``saturation``: ``Floating3R-v0`` with the ideal sensors, the target static; the
      actuators ideal (no friction, no scale error) but for the swept quantity: the command delay
      (torques at their full limit) or the saturation (no delay);
    - ``latency``, ``frame_rate``, ``target_speed``: the realistic camera arm
      (``Floating3RCamera-v0``, every sensor and actuator at its realistic default) but for the
      swept quantity: the camera's latency (at 30 frames/s), its frame rate (one frame late), or
      the angular rate of a circular target (:data:`CIRCLE_ANGLE`)."""
    specs = []
    for delay in MARGIN_DELAYS:
        specs.append(ScenarioSpec(
            f"delay-{delay}", f"command delay {delay} control step(s) ({20 * delay} ms)",
            env_kwargs={**_CAMERA_IN_VIEW, "actuation": {"delay_steps": delay, "torque_saturation": (1.0,) * 3,
                                                          "torque_scale": (1.0,) * 3, "viscous_friction": (0.0,) * 3,
                                                          "coulomb_friction": (0.0,) * 3}},
            track="margins", sweep=("delay", float(delay))))
    for saturation in MARGIN_SATURATIONS:
        specs.append(ScenarioSpec(
            f"saturation-{saturation:g}", f"torques saturating at {100 * saturation:g} % of the limit",
            env_kwargs={**_CAMERA_IN_VIEW, "actuation": {"delay_steps": 0, "torque_saturation": (saturation,) * 3,
                                                          "torque_scale": (1.0,) * 3, "viscous_friction": (0.0,) * 3,
                                                          "coulomb_friction": (0.0,) * 3}},
            track="margins", sweep=("saturation", float(saturation))))
    for latency in MARGIN_LATENCIES:
        specs.append(_camera_setting("latency", latency, f"latency-{latency}",
                                     f"camera {latency} frame(s) late at 30 frames/s ({1000 * latency / 30:.0f} ms)",
                                     sensing={"camera": {"latency_frames": latency}}))
    for rate in MARGIN_FRAME_RATES:
        specs.append(_camera_setting("frame_rate", rate, f"frame-rate-{rate:g}",
                                     f"camera at {rate:g} frames/s, one frame late ({1000 / rate:.0f} ms)",
                                     sensing={"camera": {"frame_rate": float(rate)}}))
    for speed in MARGIN_TARGET_SPEEDS:
        specs.append(_camera_setting("target_speed", speed, f"target-speed-{speed:g}", _motion("circular", speed),
                                     target_motion="circular", target_angular_speed=float(speed)))
    return tuple(specs)


FRAME_SCENARIO = "seed-example-1"
"""The scenario of the eye-camera frame strip (one episode per agent)."""
FRAME_TIMES = (0.0, 0.5, 1.0, 2.0, 4.0, 10.0)
"""The frame strip's times [s]."""

PIXELS_PER_RAD = 240.0 / math.tan(math.radians(30.0))
"""The realistic camera's focal length [px] (480 px high, 60 deg vertical field of view): a
pointing error of ``angle`` is ``PIXELS_PER_RAD tan(angle)`` px from the image centre."""


def episode_seeds(spec: ScenarioSpec, episodes: int, base_seed: int = BENCHMARK_START) -> list[int]:
    """The seeds of ``spec``'s episodes (the module docstring): from its block in
    :data:`SEED_BLOCKS`; a margin setting uses its sweep's block (:func:`sweep_block`), a scenario
    outside the suite :data:`OUTSIDE_INDEX`."""
    count = spec.episodes if spec.episodes is not None else episodes
    if spec.track == "margins":
        index = sweep_block(spec.sweep[0]) if spec.sweep is not None else MARGIN_INDEX
    else:
        index = SEED_BLOCKS.get(spec.name, OUTSIDE_INDEX)
    return [base_seed + BENCHMARK_BLOCK * index + i for i in range(count)]


def reset_options(spec: ScenarioSpec, env: Any, seed: int) -> dict[str, Any] | None:
    """The ``reset`` options of ``spec``'s episode from ``seed`` in ``env``: the spec's own, plus
    for an ``"outside-view"`` start a target outside the view (which resets ``env`` once to find
    the camera's starting pose)."""
    options = dict(spec.reset_options) if spec.reset_options else {}
    if spec.start == "outside-view":
        from agents.search import outside_view_target

        options["target"] = outside_view_target(env, seed)
    elif spec.start is not None:
        raise ValueError(f"unknown start {spec.start!r} (known: 'outside-view')")
    return options or None


def perturbed_params(seed: int, bound: float):
    """Nominal ``Params`` with masses, inertias (per link) and lengths each scaled by a factor
    uniform in [1 - bound, 1 + bound], drawn from ``seed`` (a stream separate from the env's).
    Returns ``(params, factors)``."""
    from f3r_env import Params

    nominal = Params()
    rng = np.random.default_rng([seed, 0x6D69736D])
    factors = {
        "base_mass": float(rng.uniform(1 - bound, 1 + bound)),
        "base_inertia": float(rng.uniform(1 - bound, 1 + bound)),
        "link_masses": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
        "link_inertias": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
        "link_lengths": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
    }
    params = nominal.replace(
        base_mass=nominal.base_mass * factors["base_mass"],
        base_inertia=nominal.base_inertia * factors["base_inertia"],
        link_masses=tuple(np.multiply(nominal.link_masses, factors["link_masses"])),
        link_inertias=tuple(tuple(row * f) for row, f in zip(np.asarray(nominal.link_inertias), factors["link_inertias"])),
        link_lengths=tuple(np.multiply(nominal.link_lengths, factors["link_lengths"])),
    )
    return params, factors


def parse_scenarios(items: Iterable[str]) -> list[ScenarioSpec]:
    """Scenario names, track names (``"ideal"``, ``"realistic"``: all of that track's) or ``"all"``
    to their specs, in the order given, each once; ValueError naming the valid names for an
    unknown one."""
    by_name = {spec.name: spec for spec in BENCHMARK_SCENARIOS}
    groups = {"all": BENCHMARK_SCENARIOS, **TRACKS}
    chosen: list[ScenarioSpec] = []
    for item in items:
        name = item.strip()
        if not name:
            continue
        if name in groups:
            chosen.extend(s for s in groups[name] if s not in chosen)
            continue
        if name not in by_name:
            raise ValueError(f"unknown scenario {name!r}; valid: {', '.join(groups)}, {', '.join(by_name)}")
        if by_name[name] not in chosen:
            chosen.append(by_name[name])
    if not chosen:
        raise ValueError("no scenarios given")
    return chosen

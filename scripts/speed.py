"""Speed benchmark: Floating3R's step against its own physics, with Gymnasium's Reacher-v5 as anchor.

Needs the ``train`` extra for the SB3 vector envs and the PPO agent (Reacher-v5 comes with
``gymnasium[mujoco]``, a core dependency).

Usage::

    python scripts/speed.py                 # prints a table, writes runs/speed/speed.json and .md
    python scripts/speed.py --reference     # the same into results/ (the committed reference figures)
    python scripts/speed.py --quick         # fewer repetitions (what the tests run)
    python scripts/speed.py --interfaces --reference   # only the action interfaces: results/speed_interfaces.*

Everything is measured in one run, side by side. The step overhead is the env's ``step`` (as
``gymnasium.make`` returns it, wrappers included) minus a raw ``mujoco.mj_step(m, d, frame_skip)``
loop on the same model: the two are timed in alternating blocks of steps and the overhead is the
median of the per-block differences. The raw loop starts from the env's reset state and replays
the env's actions (writing ``data.ctrl`` before each ``mj_step``), so both integrate the same
trajectory: with a constant control instead, Reacher's arm runs into its joint limit and its raw
physics costs far more than the env's, which would hide most of Reacher's overhead.
``Floating3RCamera-v0`` (the realistic camera arm: ``sensing="camera", actuation="realistic"``) is
timed the same way; its raw loop runs on the env's model, joint friction included (MuJoCo's
``frictionloss`` runs the constraint solver), and replays the commanded actions, so its overhead is
the sensor and actuator models' Python and the physics column carries the friction's cost.
The action interfaces are timed side by side too (:func:`interface_steps`: each v1 id's
``env.step``, the realistic camera arm on torques and on camera rates), and the camera-rate step
once more with the layer as it was before its speed-up (``f3r_env/camera_rate.py`` at
:data:`LAYER_BEFORE`, read from git, in today's servo), interleaved with it on the same seeds and
actions: the "before" and "now" columns of one run (``--interfaces``, written to
speed_interfaces.json and .md).
Single-process timings use this process's CPU time
(``time.process_time``), so other jobs on a shared machine do not inflate them; the vector-env
throughputs, which span processes, are wall-clock. Absolute times are for the machine the script
ran on; compare ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent

import f3r_env  # noqa: E402  (registers the id; make_env)
from f3r_eval.files import atomic_write_text  # noqa: E402
from f3r_eval.machine import machine_info  # noqa: E402

clock = time.process_time  # CPU time of this process: immune to other jobs taking the cores


def _median_us(samples: list[float]) -> float:
    return 1e6 * statistics.median(samples)


def _per_step_time(step, actions) -> float:
    """CPU seconds per call of ``step(action)`` over ``actions``."""
    start = clock()
    for action in actions:
        step(action)
    return (clock() - start) / len(actions)


def _raw_step_time(model, data, actions, frame_skip: int) -> float:
    """CPU seconds per raw ``mj_step(model, data, frame_skip)``, replaying ``actions`` into ``ctrl``."""
    ctrl = data.ctrl
    start = clock()
    for action in actions:  # inline, not through _per_step_time: no Python call added to the physics
        ctrl[:] = action
        mujoco.mj_step(model, data, frame_skip)
    return (clock() - start) / len(actions)


def _observation_mujoco_calls(model, data, site_id: int, velocity: np.ndarray) -> None:
    """The four MuJoCo calls an observation of the new state needs, through the Python bindings."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_comVel(model, data)
    mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_SITE, site_id, velocity, 1)


def step_overhead(env_id: str, blocks: int, block_steps: int, seed: int = 0, **env_kwargs) -> dict[str, float]:
    """Median per-step time of the env (wrapped) and of the raw mj_step loop, and their difference."""
    env = gymnasium.make(env_id, **env_kwargs)
    unwrapped = env.unwrapped
    model, frame_skip = unwrapped.model, unwrapped.frame_skip
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (block_steps,) + env.action_space.shape).astype(np.float32)
    env.reset(seed=seed)
    raw_data = mujoco.MjData(model)
    env_times, raw_times, differences = [], [], []
    for block in range(blocks):
        env.reset(seed=seed + block)
        mujoco.mj_copyData(raw_data, model, unwrapped.data)
        env_time = _per_step_time(env.step, actions)
        raw_time = _raw_step_time(model, raw_data, actions, frame_skip)
        env_times.append(env_time)
        raw_times.append(raw_time)
        differences.append(env_time - raw_time)
    env.close()
    return {"env_step_us": _median_us(env_times), "raw_mj_step_us": _median_us(raw_times),
            "overhead_us": _median_us(differences), "frame_skip": frame_skip,
            "ratio_raw_over_env": statistics.median(raw_times) / statistics.median(env_times)}


def reset_cost(repeats: int) -> float:
    env = gymnasium.make("Floating3R-v0")
    samples = []
    for seed in range(repeats):
        start = clock()
        env.reset(seed=seed)
        samples.append(clock() - start)
    return _median_us(samples)


OBSERVATION_PART = "observation (Observer.observe: MuJoCo calls + the rest)"


def step_parts(repeats: int) -> dict[str, float]:
    """Median µs of the parts of one step, each timed alone in a loop on a mid-episode state."""
    env = gymnasium.make("Floating3R-v0")
    unwrapped = env.unwrapped
    env.reset(seed=0)
    for _ in range(10):
        env.step(env.action_space.sample())
    model, data = unwrapped.model, unwrapped.data
    velocity = np.zeros(6)
    observe = unwrapped._observer.observe
    quantities = observe()

    parts = {OBSERVATION_PART: observe,
             "the 4 MuJoCo calls through the Python bindings":
                 lambda: _observation_mujoco_calls(model, data, unwrapped.camera_site_id, velocity),
             "info dict": lambda: unwrapped._info(quantities),
             "reward": lambda: unwrapped._get_rew(quantities.pointing_cost, quantities.pointing_angle, 0.1)}
    result = {}
    for name, part in parts.items():
        samples = []
        for _ in range(repeats):
            start = clock()
            for _ in range(200):
                part()
            samples.append((clock() - start) / 200)
        result[name] = _median_us(samples)
    return result


ATTRIBUTION = ("overhead", "observation (MuJoCo calls + the rest)", "info dict",
               "the rest (wrappers, action check, observation copy, reward)",
               "floor: wrappers + ctrl write + a constant observation and empty info",
               "floor + the observation's 4 MuJoCo calls (Python bindings)")


def step_attribution(blocks: int, block_steps: int, seed: int = 0) -> dict[str, float]:
    """Where the step's overhead goes *inside* the step, where the parts run slower than alone (the
    physics between them evicts the interpreter's caches): the wrapped env's overhead over the raw
    loop, in interleaved blocks, as it is, with the observation left out (``Observer.observe``
    returning the quantities of the block's first state without measuring anything) and with the
    ``info`` dict replaced by a constant; the differences are the in-step cost of each. Also the
    floor: the overhead of a step that only writes the control, steps and returns a copied constant
    observation and an empty ``info``, through the same wrappers, with and without the four MuJoCo
    calls that any observation of the new state needs, made through the Python bindings."""
    env = gymnasium.make("Floating3R-v0")
    unwrapped = env.unwrapped
    model, data, frame_skip, site = unwrapped.model, unwrapped.data, unwrapped.frame_skip, unwrapped.camera_site_id
    observer = unwrapped._observer
    actions = np.random.default_rng(seed).uniform(-1, 1, (block_steps, 3)).astype(np.float32)
    info = unwrapped._info
    constant = np.zeros(18, dtype=np.float32)
    velocity = np.zeros(6)

    def floor_step(action):  # the least a step can do: write the control, step, return fresh values
        data.ctrl[:] = action
        mujoco.mj_step(model, data, frame_skip)
        return constant.copy(), 0.0, False, False, {}

    def floor_step_with_kinematics(action):  # ... plus the 4 MuJoCo calls the observation needs
        data.ctrl[:] = action
        mujoco.mj_step(model, data, frame_skip)
        _observation_mujoco_calls(model, data, site, velocity)
        return constant.copy(), 0.0, False, False, {}

    raw_data = mujoco.MjData(model)
    variants = ("as is", "no observation", "constant info", "floor", "floor with kinematics")
    overheads: dict[str, list[float]] = {name: [] for name in variants}
    for block in range(blocks):
        env.reset(seed=seed + block)
        mujoco.mj_copyData(raw_data, model, data)
        raw_time = _raw_step_time(model, raw_data, actions, frame_skip)
        for name in variants:
            env.reset(seed=seed + block)
            if name == "no observation":
                fixed = observer.observe()
                observer.observe = lambda fixed=fixed: fixed  # the instance attribute wins
            elif name == "constant info":
                unwrapped._info = lambda *arguments: {}
            elif name == "floor":
                unwrapped.step = floor_step  # the wrappers call env.step: the instance attribute wins
            elif name == "floor with kinematics":
                unwrapped.step = floor_step_with_kinematics
            overheads[name].append(_per_step_time(env.step, actions) - raw_time)
            unwrapped._info = info
            unwrapped.__dict__.pop("step", None)
            observer.__dict__.pop("observe", None)
    env.close()
    total = _median_us(overheads["as is"])
    observation = total - _median_us(overheads["no observation"])
    info_cost = total - _median_us(overheads["constant info"])
    return dict(zip(ATTRIBUTION, (total, observation, info_cost, total - observation - info_cost,
                                  _median_us(overheads["floor"]), _median_us(overheads["floor with kinematics"]))))


def render_cost(size: int, repeats: int, camera: str = "eye", shadows: bool = False) -> float:
    """Median µs of one ``render`` (``shadows=True`` turns the light's shadow casting back on)."""
    env = gymnasium.make("Floating3R-v0", render_mode="rgb_array", width=size, height=size, camera_name=camera)
    if shadows:
        env.unwrapped.model.light_castshadow[:] = 1
    env.reset(seed=0)
    env.render()  # the first call creates the GL context
    samples = []
    for _ in range(repeats):
        env.step(env.action_space.sample())
        start = clock()
        env.render()
        samples.append(clock() - start)
    env.close()
    return _median_us(samples)


def agent_costs(steps: int) -> dict[str, float]:
    """Median µs per ``predict`` of each default agent in closed loop on the default task
    (``agents.cost.measure``, in this process's CPU time)."""
    from agents.cost import measure
    from agents.pd import SeedPD
    from agents.pointing import PointingController

    factories = {"seed-pd": SeedPD, "pointing": PointingController}
    try:
        from agents.zoo import ppo_v0_agent  # the earlier default PPO (agents/policies/ppo_v0) through ZooAgent

        factories["ppo"] = ppo_v0_agent
    except Exception as error:  # noqa: BLE001 - a missing learning stack is reported, not fatal
        print(f"PPO agent skipped: {error}", file=sys.stderr)
    return {name: float(np.median(measure(factory(), steps, clock=clock)[0])) for name, factory in factories.items()}


def simulated_time_rate(steps: int, seed: int = 0) -> dict[str, float]:
    """Simulated seconds per wall-clock second and per CPU second of one default env
    (``gymnasium.make("Floating3R-v0")``, random actions, reset at each episode's end)."""
    env = gymnasium.make("Floating3R-v0")
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    env.reset(seed=seed)
    wall, cpu = time.perf_counter(), clock()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    wall, cpu = time.perf_counter() - wall, clock() - cpu
    simulated = steps * env.unwrapped.dt
    env.close()
    return {"per_wall_second": simulated / wall, "per_cpu_second": simulated / cpu}


def vector_throughput(n_envs: int, kind: str, steps: int) -> float:
    """Env steps per second of ``steps`` vector steps (start-up excluded)."""
    thunks = [f3r_env.make_env] * n_envs
    if kind == "gymnasium-sync":
        vec = gymnasium.vector.SyncVectorEnv(thunks)
    elif kind == "gymnasium-async":
        vec = gymnasium.vector.AsyncVectorEnv(thunks)
    elif kind == "sb3-dummy":
        from stable_baselines3.common.vec_env import DummyVecEnv

        vec = DummyVecEnv(thunks)
    elif kind == "sb3-subproc":
        from stable_baselines3.common.vec_env import SubprocVecEnv

        vec = SubprocVecEnv(thunks)
    else:
        raise ValueError(kind)
    actions = np.zeros((n_envs, 3), dtype=np.float32)
    if kind.startswith("gymnasium"):
        vec.reset(seed=0)
    else:
        vec.seed(0)
        vec.reset()
    step = vec.step
    for _ in range(20):
        step(actions)
    start = time.perf_counter()
    for _ in range(steps):
        step(actions)
    elapsed = time.perf_counter() - start
    vec.close()
    return n_envs * steps / elapsed


# -- the action interfaces, and the camera-rate layer before and after its speed-up -------------------

INTERFACE_IDS = ("Floating3R-v1", "Floating3RJointRate-v1", "Floating3RCameraRate-v1", "Floating3RCamera-v1",
                 "Floating3RCameraCameraRate-v1")
"""The ids whose step :func:`interface_steps` times: each action interface on the ideal arm, the
realistic camera arm on torques and on camera rates (the v1 ids, the ones to learn on)."""

LAYER_BEFORE = "955b6e3"
"""The commit whose ``f3r_env/camera_rate.py`` is the camera-rate layer before its speed-up
(``mj_fullM`` blocks, ``np.linalg.solve``, ``np.linalg.svd``): the "before" column."""


def layer_module_at(revision: str):
    """``f3r_env/camera_rate.py`` as it was at a git ``revision`` of this repository, imported as a
    module of its own (None, with a note on stderr, where git or the revision is not at hand)."""
    import subprocess
    import types

    try:
        source = subprocess.run(["git", "show", f"{revision}:f3r_env/camera_rate.py"], cwd=ROOT, check=True,
                                capture_output=True, text=True, timeout=60).stdout
    except (OSError, subprocess.SubprocessError) as error:
        print(f"the layer at {revision} is not at hand ({error}): no 'before' column", file=sys.stderr)
        return None
    module = types.ModuleType(f"camera_rate_at_{revision}")
    exec(compile(source, f"{revision}:f3r_env/camera_rate.py", "exec"), module.__dict__)  # noqa: S102 - our own file
    return module


class _LayerBefore:
    """The layer of another revision in today's :class:`f3r_env.interfaces.CameraRateServo`: its
    public ``action`` (with that revision's own checks) behind the servo's ``_action`` call."""

    def __init__(self, module, servo):
        self._layer = module.CameraRateLayer(servo.nominal_params, servo.unwrapped.ctrl_dt,
                                             sight_feedforward=servo.sight_feedforward)

    def _action(self, observation, rate_x, rate_y, last_command):
        return self._layer.action(observation, np.array((rate_x, rate_y)), last_command)


def _servo(env):
    """The :class:`f3r_env.interfaces.CameraRateServo` inside ``env``, or None."""
    from f3r_env.interfaces import CameraRateServo

    while env is not None and not isinstance(env, CameraRateServo):
        env = getattr(env, "env", None)
    return env


def interface_steps(blocks: int, block_steps: int, seed: int = 0, before: str | None = LAYER_BEFORE) -> dict:
    """Median CPU µs per ``env.step`` (``gymnasium.make``, wrappers included) of each id of
    :data:`INTERFACE_IDS`, random actions, in interleaved blocks of ``block_steps`` steps from a
    seeded reset; for the ideal camera-rate id also with the layer of the git revision ``before``
    (:func:`layer_module_at`) in the same servo, interleaved with it, on the same seeds and actions
    (both integrate the same trajectory). Also the camera-rate servo's ``action`` alone (the layer
    and the servo's checks, no physics) at a mid-episode observation, after and before."""
    module = layer_module_at(before) if before else None
    envs = {env_id: gymnasium.make(env_id) for env_id in INTERFACE_IDS}
    timed = dict(envs)
    if module is not None:
        slow = gymnasium.make("Floating3RCameraRate-v1")
        servo = _servo(slow)
        servo.layer = _LayerBefore(module, servo)
        timed["Floating3RCameraRate-v1, layer before"] = slow
    rng = np.random.default_rng(seed)
    actions = {name: rng.uniform(-1, 1, (block_steps,) + env.action_space.shape).astype(np.float32)
               for name, env in timed.items()}
    samples: dict[str, list[float]] = {name: [] for name in timed}
    for block in range(blocks):
        for name, env in timed.items():
            env.reset(seed=seed + block)
            samples[name].append(_per_step_time(env.step, actions[name]))
    result = {"env_step_us": {name: _median_us(values) for name, values in samples.items()}}

    layer_calls = {"after": _servo(envs["Floating3RCameraRate-v1"])}
    if module is not None:
        layer_calls["before"] = _servo(timed["Floating3RCameraRate-v1, layer before"])
    command = np.array([0.3, -0.2])
    calls: dict[str, list[float]] = {name: [] for name in layer_calls}
    for block in range(blocks):
        for name, servo in layer_calls.items():
            servo.reset(seed=seed + block)
            for _ in range(10):
                servo.step(command)
            calls[name].append(_per_step_time(servo.action, [command] * block_steps))
    result["servo_action_us"] = {name: _median_us(values) for name, values in calls.items()}
    result["before_revision"] = before if module is not None else None
    for env in timed.values():
        env.close()
    return result


INTERFACE_ACTIONS = {"Floating3R-v1": "joint torques", "Floating3RJointRate-v1": "joint rates (servo)",
                     "Floating3RCameraRate-v1": "camera rate (model-based layer)",
                     "Floating3RCamera-v1": "joint torques, realistic camera arm",
                     "Floating3RCameraCameraRate-v1": "camera rate, realistic camera arm"}


def _interface_lines(figures: dict) -> list[str]:
    """The Markdown tables of :func:`interface_steps`' figures."""
    steps = figures["env_step_us"]
    torque = steps["Floating3R-v1"]
    lines = ["", "| interface (v1 ids) | action | env.step, µs | over Floating3R-v1's |", "|---|---|---|---|"]
    lines += [f"| {env_id} | {INTERFACE_ACTIONS[env_id]} | {steps[env_id]:.2f} | {steps[env_id] / torque:.2f} |"
              for env_id in INTERFACE_IDS]
    before = figures["before_revision"]
    if before is None:
        return lines
    after_step, before_step = steps["Floating3RCameraRate-v1"], steps["Floating3RCameraRate-v1, layer before"]
    after_call, before_call = figures["servo_action_us"]["after"], figures["servo_action_us"]["before"]
    lines += ["", f"| Floating3RCameraRate-v1 | layer now | layer of {before} | before / now |", "|---|---|---|---|",
              f"| env.step, µs | {after_step:.2f} | {before_step:.2f} | {before_step / after_step:.2f} |",
              f"| the servo's action alone (layer + checks), µs | {after_call:.2f} | {before_call:.2f} | "
              f"{before_call / after_call:.2f} |",
              f"| env.step over Floating3R-v1's | {after_step / torque:.2f} | {before_step / torque:.2f} | |"]
    return lines


def interfaces_main(out: Path, blocks: int, block_steps: int, quick: bool) -> dict:
    """``--interfaces``: :func:`interface_steps` alone, its tables printed and written to
    ``out``/speed_interfaces.json and .md."""
    results: dict = {"machine": machine_info(), "python": platform.python_version(), "mujoco": mujoco.__version__,
                     "gymnasium": gymnasium.__version__, "quick": quick, "blocks": blocks, "block_steps": block_steps,
                     "load_average_before": os.getloadavg()[0]}
    results["interfaces"] = interface_steps(blocks, block_steps)
    results["load_average_after"] = os.getloadavg()[0]
    machine = results["machine"]
    lines = [f"Machine: {machine['cpu']}, {machine['cores']} CPUs, {machine['platform']}; Python {results['python']}, "
             f"MuJoCo {results['mujoco']}, Gymnasium {results['gymnasium']}. Load average (1 min) "
             f"{results['load_average_before']:.2f} before the run, {results['load_average_after']:.2f} after. CPU time "
             f"of this process, medians of {blocks} interleaved blocks of {block_steps} steps (random actions from "
             "seeded resets)."]
    table = "\n".join(lines + _interface_lines(results["interfaces"]))
    print(table)
    atomic_write_text(out / "speed_interfaces.json", json.dumps(results, indent=2))
    atomic_write_text(out / "speed_interfaces.md", table + "\n")
    return results


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (for tests)")
    parser.add_argument("--interfaces", action="store_true",
                        help="only the action interfaces' steps, the camera-rate layer now and before its speed-up "
                             f"(at {LAYER_BEFORE}), into speed_interfaces.json and .md")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--out", type=Path, default=ROOT / "runs" / "speed",
                       help="folder for speed.json and speed.md (default: the repository's runs/speed)")
    where.add_argument("--reference", action="store_true",
                       help="write into the repository's results/ instead: the committed reference figures")
    args = parser.parse_args(argv)
    out = ROOT / "results" if args.reference else args.out
    blocks, block_steps = (6, 100) if args.quick else (40, 400)
    repeats = 10 if args.quick else 100
    vector_steps = 100 if args.quick else 1500
    if args.interfaces:
        return interfaces_main(out, blocks, block_steps, args.quick)

    results: dict = {"machine": machine_info(),
                     "python": platform.python_version(), "mujoco": mujoco.__version__,
                     "gymnasium": gymnasium.__version__, "quick": args.quick,
                     "load_average_before": os.getloadavg()[0]}
    floating = step_overhead("Floating3R-v0", blocks, block_steps)
    camera = step_overhead(f3r_env.CAMERA_ENV_ID, blocks, block_steps)
    reacher = step_overhead("Reacher-v5", blocks, block_steps)
    results["step"] = {"Floating3R-v0": floating, f3r_env.CAMERA_ENV_ID: camera, "Reacher-v5": reacher,
                       "overhead_ratio_vs_reacher": floating["overhead_us"] / reacher["overhead_us"],
                       "camera_step_ratio_vs_floating3r": camera["env_step_us"] / floating["env_step_us"]}
    results["reset_us"] = reset_cost(repeats)
    results["step_parts_us"] = step_parts(max(5, repeats // 5))
    results["step_attribution_us"] = step_attribution(blocks, block_steps)
    results["render_us"] = {f"eye {s}x{s}": render_cost(s, max(5, repeats // 4)) for s in (84, 480)}
    results["render_us"].update({f"eye {s}x{s}, shadows on": render_cost(s, max(5, repeats // 4), shadows=True)
                                 for s in (84, 480)})
    results["predict_us"] = agent_costs(200 if args.quick else 1000)
    results["vector_env_steps_per_s"] = {
        f"{kind} x{n}": vector_throughput(n, kind, vector_steps)
        for kind in ("gymnasium-sync", "gymnasium-async", "sb3-dummy", "sb3-subproc") for n in (1, 2, 4)}
    results["simulated_seconds"] = simulated_time_rate(1000 if args.quick else 20_000)
    results["load_average_after"] = os.getloadavg()[0]

    machine = results["machine"]
    lines = [f"Machine: {machine['cpu']}, {machine['cores']} CPUs, {machine['platform']}; Python {results['python']}, MuJoCo {results['mujoco']}, "
             f"Gymnasium {results['gymnasium']}. Load average (1 min) {results['load_average_before']:.2f} before the "
             f"run, {results['load_average_after']:.2f} after (the vector-env rates are wall-clock: other jobs lower them).",
             "",
             f"| measurement | Floating3R-v0 | {f3r_env.CAMERA_ENV_ID} | Reacher-v5 |",
             "|---|---|---|---|"]
    for key, label in (("env_step_us", "env.step, µs (gymnasium.make, wrappers included)"),
                       ("raw_mj_step_us", "raw mj_step(m, d, frame_skip), µs"),
                       ("overhead_us", "overhead per step, µs"), ("frame_skip", "frame skip")):
        lines.append(f"| {label} | {floating[key]:.2f} | {camera[key]:.2f} | {reacher[key]:.2f} |")
    lines.append(f"| overhead ratio (Floating3R / Reacher) | {results['step']['overhead_ratio_vs_reacher']:.2f} | | 1 |")
    lines.append(f"| env.step over Floating3R-v0's | 1 | {results['step']['camera_step_ratio_vs_floating3r']:.2f} | |")
    for title, key in (("step part (each timed alone)", "step_parts_us"),
                       ("overhead inside the step (interleaved blocks)", "step_attribution_us")):
        lines += ["", f"| {title} | µs |", "|---|---|"]
        lines += [f"| {part} | {value:.2f} |" for part, value in results[key].items()]
    lines += ["", "| other | value |", "|---|---|", f"| reset, µs | {results['reset_us']:.1f} |"]
    lines += [f"| render {k}, µs | {v:.0f} |" for k, v in results["render_us"].items()]
    lines += [f"| {k}.predict, µs | {v:.1f} |" for k, v in results["predict_us"].items()]
    lines += [f"| simulated s per wall-clock s (default env, random actions) | "
              f"{results['simulated_seconds']['per_wall_second']:.0f} |",
              f"| simulated s per CPU s (the same run) | {results['simulated_seconds']['per_cpu_second']:.0f} |"]
    lines += ["", "| vector env | env steps/s |", "|---|---|"]
    lines += [f"| {k} | {v:.0f} |" for k, v in results["vector_env_steps_per_s"].items()]
    table = "\n".join(lines)
    print(table)
    atomic_write_text(out / "speed.json", json.dumps(results, indent=2))
    atomic_write_text(out / "speed.md", table + "\n")
    return results


if __name__ == "__main__":
    main()

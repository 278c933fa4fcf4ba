"""Cheap measurements behind docs/reports/learning_v0.md: why standard PPO learns nothing on the torque interface.

Each subcommand prints one table; none trains anything. Seeds come from ``f3r_env.seeds.TRAINING``
(offset 200_000: measurements, not training), never from the held-out or benchmark ranges.

    python scripts/learnability.py starts      # where the targets start: in front, in view, behind
    python scripts/learnability.py reward      # the reward's curvature and scale against the angle
    python scripts/learnability.py slew        # full-torque joint accelerations and slew times
    python scripts/learnability.py random      # random policies: returns, their spread, how the arm spins up
    python scripts/learnability.py noise       # a good controller plus PPO-like Gaussian action noise
    python scripts/learnability.py predictable # how much of a random policy's return its state predicts
    python scripts/learnability.py servo [--gain 1,1,0.2]   # the joint-rate servo's step response
    python scripts/learnability.py all
    python scripts/learnability.py evaluate logs/ppo/Floating3R-v0_1 [--seeds held-out]   # a zoo run
    python scripts/learnability.py evaluate runs/<run>/final                            # a train.py run

The camera's field of view is the eye camera's ``fovy`` (assets/floating3r.xml), a square image,
so a target is "in view" when both |error1| and |error2| are below tan(fovy / 2).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Sequence
from pathlib import Path

import gymnasium
import mujoco
import numpy as np

import f3r_env  # noqa: F401  (registers the env)
from f3r_eval import seeds as seed_ranges

MEASUREMENT_SEEDS = range(seed_ranges.TRAINING.start + 200_000, seed_ranges.TRAINING.start + 201_000)
"""Inside TRAINING's span, away from training's default seeds (1 .. n_envs) and TUNING."""
EYE_FOVY_DEG = 60.0
STEPS = f3r_env.MAX_EPISODE_STEPS
Policy = Callable[[np.ndarray, object, np.random.Generator], np.ndarray]


def _env(**kwargs):
    return gymnasium.make(f3r_env.ENV_ID, **kwargs)


def starts(n: int = 1000) -> None:
    env = _env()
    half_view = math.tan(math.radians(EYE_FOVY_DEG / 2))
    angles, in_view, in_front = [], 0, 0
    for seed in MEASUREMENT_SEEDS[:n]:
        _, info = env.reset(seed=seed)
        e = info["target_in_camera"]
        angles.append(math.degrees(info["pointing_angle"]))
        in_front += e[2] > 0
        in_view += e[2] > 0 and abs(e[0] / e[2]) < half_view and abs(e[1] / e[2]) < half_view
    angles = np.array(angles)
    print(f"starts ({n} resets, default task): in front (e3 > 0) {in_front / n:.1%}, "
          f"in view (fovy {EYE_FOVY_DEG:g} deg) {in_view / n:.1%}, behind {1 - in_front / n:.1%}")
    print("  initial angle quantiles [deg] 10/25/50/75/90 %: "
          + " ".join(f"{q:.0f}" for q in np.percentile(angles, [10, 25, 50, 75, 90])))


def reward() -> None:
    print("reward_pointing = -2 (1 - cos angle) per step (pointing_weight 1); its slope d/d(angle) = -2 sin(angle)")
    print(f"{'angle deg':>10} {'reward/step':>12} {'slope /rad':>11} {'500-step return':>16}")
    for deg in (0.1, 0.5, 1, 2, 5, 10, 30, 90, 150, 175, 180):
        a = math.radians(deg)
        r = -2 * (1 - math.cos(a))
        print(f"{deg:>10g} {r:>12.3g} {-2 * math.sin(a):>11.3g} {STEPS * r:>16.4g}")
    scale = math.radians(1.0)
    print("precision term (precision_weight 1, scale 1 deg): exp(-(angle/scale)^2) - 1 at 0.5 / 1 / 2 deg: "
          + " ".join(f"{math.exp(-(math.radians(d) / scale) ** 2) - 1:.3f}" for d in (0.5, 1, 2)))


def slew(n: int = 200) -> None:
    """Joint accelerations at full torque from the free-floating (Schur-complement) inertia
    H* = M_mm - M_mb M_bb^-1 M_bm over random arm configurations, and the bang-bang time
    2 sqrt(angle / accel) to turn one joint by 90 / 180 deg from rest."""
    env = _env()
    model, data = env.unwrapped.model, env.unwrapped.data
    limits = np.array(env.unwrapped.params.torque_limits)
    rng = np.random.default_rng(MEASUREMENT_SEEDS[0])
    accels = []
    full = np.zeros((model.nv, model.nv))
    for _ in range(n):
        data.qpos[:] = 0
        data.qpos[3] = 1
        data.qpos[7:10] = rng.uniform(-math.pi, math.pi, 3)
        data.qvel[:] = 0
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        mbb, mbm, mmm = full[:6, :6], full[:6, 6:], full[6:, 6:]
        h_star = mmm - mbm.T @ np.linalg.solve(mbb, mbm)
        accels.append(np.abs(np.linalg.solve(h_star, np.diag(limits))).diagonal())  # joint i alone at its limit
    accels = np.array(accels)
    print(f"full-torque joint acceleration (one joint at its limit {limits.tolist()} N m, the others at zero torque), "
          f"over {n} configurations [rad/s^2]:")
    for i in range(3):
        lo, med, hi = np.percentile(accels[:, i], [5, 50, 95])
        print(f"  joint {i + 1}: median {med:.1f} (5-95 %: {lo:.1f}-{hi:.1f}); bang-bang 90 deg "
              f"{2 * math.sqrt(math.pi / 2 / med):.2f} s, 180 deg {2 * math.sqrt(math.pi / med):.2f} s; "
              f"rate gained in one 0.02 s step {med * 0.02:.2f} rad/s")


def _episode(env, seed: int, policy: Policy, rng: np.random.Generator) -> dict[str, float]:
    obs, info = env.reset(seed=seed)
    total, discounted, g = 0.0, 0.0, 1.0
    while True:
        obs, r, terminated, truncated, info = env.step(policy(obs, env, rng))
        total += r
        discounted += g * r
        g *= 0.99
        if terminated or truncated:
            break
    return {"return": total, "discounted": discounted, "final_deg": math.degrees(info["pointing_angle"]),
            "joint_rate": float(np.linalg.norm(obs[12:15])), "los_rate": float(np.linalg.norm(obs[3:6]))}


def _table(rows: Sequence[tuple[str, list[dict[str, float]]]]) -> None:
    print(f"{'policy':>34} {'return mean':>11} {'std':>7} {'disc. 0.99 mean':>15} {'std':>6} "
          f"{'final deg median':>16} {'< 0.5 deg':>9} {'|joint rate| end':>16} {'|los rate| end':>14}")
    for label, episodes in rows:
        col = {k: np.array([e[k] for e in episodes]) for k in episodes[0]}
        print(f"{label:>34} {col['return'].mean():>11.1f} {col['return'].std():>7.1f} "
              f"{col['discounted'].mean():>15.1f} {col['discounted'].std():>6.1f} "
              f"{np.median(col['final_deg']):>16.3g} {np.mean(col['final_deg'] < 0.5):>9.0%} "
              f"{np.median(col['joint_rate']):>16.2f} {np.median(col['los_rate']):>14.2f}")


def _gaussian(std: float) -> Policy:
    return lambda obs, env, rng: np.clip(rng.normal(0.0, std, 3), -1, 1).astype(np.float32)


def random_policies(n: int = 100) -> None:
    """What PPO's initial policy does: a mean near 0 and Gaussian noise exp(log_std_init), clipped."""
    env = _env()
    rows = [("zero torque", lambda obs, env, rng: np.zeros(3, np.float32)),
            ("uniform [-1, 1]", lambda obs, env, rng: rng.uniform(-1, 1, 3).astype(np.float32))]
    rows += [(f"N(0, {s:.3g}) clipped (log_std {ls:g})", _gaussian(s)) for ls in (0.0, -1.0, -2.0, -3.0)
             for s in [math.exp(ls)]]
    print(f"random policies, {n} episodes each (seeds {MEASUREMENT_SEEDS[0]}..), default task:")
    _table([(label, [_episode(env, s, p, np.random.default_rng(s)) for s in MEASUREMENT_SEEDS[:n]])
            for label, p in rows])


def noise(n: int = 50) -> None:
    """The classical PointingController's action plus clipped Gaussian noise: the states a stochastic
    policy with a good mean visits in training, and how precisely it can still point."""
    from agents.pointing import PointingController

    env = _env()
    rows = []
    for std in (0.0, 0.01, 0.05, 0.135, 0.37, 1.0):
        controller = PointingController()

        def policy(obs, env, rng, controller=controller, std=std):
            if env.unwrapped.data.time == 0.0:
                controller.reset(env)
            action, _ = controller.predict(obs)
            return np.clip(action + rng.normal(0.0, std, 3), -1, 1).astype(np.float32)

        rows.append((f"classical + N(0, {std:g})",
                     [_episode(env, s, policy, np.random.default_rng(s)) for s in MEASUREMENT_SEEDS[:n]]))
    print(f"classical controller (privileged) + action noise, {n} episodes each:")
    _table(rows)


def evaluate(run: str, episodes: int = 100, seeds: str = "evaluation", env_kwargs: dict | None = None) -> dict:
    """The final model of an rl-zoo3 run folder (``<log folder>/<algo>/<env id>_<n>``) or of a
    ``train.py`` model folder (``runs/<run>/final``; both name the algorithm and env id in their
    ``<env id>/args.yml``) on the default
    task (``env_kwargs`` None: shaping is for training only; the interface's own settings, the
    servo's ``max_joint_rate`` and ``servo_gain``, and the run's ``env_wrapper`` are the policy's and
    kept), deterministic actions, one episode per seed from ``seeds.EVALUATION`` (for choices) or
    ``seeds.HELD_OUT`` (for reported results)."""
    import pickle

    from stable_baselines3 import PPO, SAC

    from f3r_env.interfaces import register_variants
    from f3r_eval import metrics

    register_variants()
    folder = Path(run)
    recorded = sorted(folder.glob("*/args.yml"))  # the run's own record: a zoo run's and a train.py model folder's
    if recorded:
        args = _saved_hyperparams(recorded[0])
        algo, env_id = args["algo"], args["env"]
    else:
        algo, env_id = folder.parent.name, folder.name.rsplit("_", 1)[0]
    model = {"ppo": PPO, "sac": SAC}[algo].load(folder / f"{env_id}.zip", device="cpu")
    stats = folder / env_id / "vecnormalize.pkl"
    normalizer = None
    if stats.exists():
        with open(stats, "rb") as f:
            normalizer = pickle.load(f)
        normalizer.training = False
    first = (seed_ranges.EVALUATION if seeds == "evaluation" else seed_ranges.HELD_OUT).start
    saved = _saved_hyperparams(folder / env_id / "config.yml")
    interface = {k: v for k, v in (saved.get("env_kwargs") or {}).items() if k in ("max_joint_rate", "servo_gain")}
    envs = [_wrapped(gymnasium.make(env_id, **{**interface, **(env_kwargs or {})}), saved.get("env_wrapper"))
            for _ in range(episodes)]
    resets = [env.reset(seed=first + i) for i, env in enumerate(envs)]
    observations = np.stack([obs for obs, _ in resets])
    traces = [[info["time"]] for _, info in resets]
    angles = [[math.degrees(info["pointing_angle"])] for _, info in resets]
    diverged = [False] * episodes
    for _ in range(STEPS):
        seen = observations if normalizer is None else normalizer.normalize_obs(observations)
        actions, _ = model.predict(seen.astype(np.float32), deterministic=True)
        for i, env in enumerate(envs):
            if not diverged[i]:
                observations[i], _, _, _, info = env.step(actions[i])
                diverged[i] = info["diverged"]
                traces[i].append(info.get("time", math.nan))
                angles[i].append(math.degrees(info.get("pointing_angle", math.pi)))
    final, held = zip(*[(180.0, False) if bad else metrics.pointing_metrics(t, angle_deg=a)[:2]
                        for t, a, bad in zip(traces, angles, diverged)])
    final = np.array(final)
    result = {"run": str(folder), "env_kwargs": {**interface, **(env_kwargs or {})}, "seeds": f"{seeds} {first}..{first + episodes - 1}",
              "success": float(np.mean(held)), "median_final_deg": float(np.median(final)),
              "p90_final_deg": float(np.percentile(final, 90))}
    print(result)
    return result


def servo(gain: tuple[float, float, float] | None = None, trials: int = 100) -> None:
    """The joint-rate servo's response from a default reset to a step command ``u`` (every
    ``|u_i| <= bound``, one at the bound), over ``trials`` random starts and commands: the time from
    which every joint stays within ``tol`` of the largest commanded rate (inf: not within by 2 s),
    and the largest such error 1-2 s after the step (the steady error)."""
    from f3r_env.interfaces import JOINT_RATE_ID, MAX_JOINT_RATE, SERVO_GAIN, register_variants

    register_variants()
    gain = tuple(gain or SERVO_GAIN)
    env = gymnasium.make(JOINT_RATE_ID, servo_gain=gain)
    data = env.unwrapped.data
    print(f"servo_gain {gain}, {trials} random steps from rest per row (seeds {seed_ranges.TUNING.start}..):")
    for bound in (0.2, 0.4, 1.0):
        rng = np.random.default_rng(0)
        commands = []
        for _ in range(trials):
            u = rng.uniform(-bound, bound, 3)
            u[rng.integers(3)] = rng.choice([-bound, bound])
            commands.append(u)
        errors = np.zeros((trials, 100))
        for i, u in enumerate(commands):
            env.reset(seed=seed_ranges.TUNING.start + i)
            target = u * np.asarray(MAX_JOINT_RATE)
            for k in range(100):
                env.step(u.astype(np.float32))
                errors[i, k] = np.max(np.abs(data.qvel[6:9] - target)) / np.max(np.abs(target))
        for tol in (0.05, 0.1):
            inside = errors <= tol
            # sample k is at (k + 1) * 0.02 s; settled from the sample after the last one outside
            last_out = [np.flatnonzero(~row)[-1] if (~row).any() else -1 for row in inside]
            settled = [(k + 2) * 0.02 if row[-1] else math.inf for k, row in zip(last_out, inside)]
            print(f"  |u| <= {bound}: within {tol:.0%} from {max(settled):.2f} s at most (median "
                  f"{np.median(settled):.2f} s), never by 2 s in {int(np.isinf(settled).sum())}; "
                  f"steady error (1-2 s) up to {errors[:, 50:].max():.1%}")


def _saved_hyperparams(config: Path) -> dict:
    """A zoo run's hyperparameters (its config.yml, an OrderedDict), {} if it has none."""
    import yaml

    return dict(yaml.load(config.read_text(), Loader=yaml.UnsafeLoader)) if config.exists() else {}


def _wrapped(env, wrappers):
    """``env`` inside a run's ``env_wrapper`` classes (rl-zoo3's forms), as the zoo trained it."""
    import importlib

    wrappers = wrappers or []
    for wrapper in [wrappers] if isinstance(wrappers, str) else wrappers:
        path, kwargs = (wrapper, {}) if isinstance(wrapper, str) else next(iter(wrapper.items()))
        module, _, name = path.rpartition(".")
        env = getattr(importlib.import_module(module), name)(env, **(kwargs or {}))
    return env


def predictable(states: int = 16, repeats: int = 16, horizon: int = 300) -> None:
    """How much of the discounted return under PPO's initial policy (mean 0, N(0, 1) clipped) the
    state predicts, on the torque and the joint-rate interface: from each of ``states`` states,
    ``repeats`` continuations with fresh noise for ``horizon`` steps. The share of the return's
    variance between states is the most a value function can remove from the advantage; the rest is
    noise the policy gradient must average out. States at t = 0 (the reset) and at t = 2 s (after
    100 steps of the policy)."""
    from f3r_env.interfaces import JOINT_RATE_ID, register_variants

    register_variants()
    print(f"share of Var(discounted return) between states, N(0, 1) policy, {states} states x {repeats} "
          f"continuations of {horizon} steps:")
    print(f"{'interface':>10} {'t [s]':>5} {'gamma 0.98':>10} {'gamma 0.99':>10} {'|joint rate| at t':>17}")
    for env_id in (f3r_env.ENV_ID, JOINT_RATE_ID):
        env = gymnasium.make(env_id)
        data, model = env.unwrapped.data, env.unwrapped.model
        label = "torque" if env_id == f3r_env.ENV_ID else "joint rate"
        for prefix in (0, 100):
            returns = {g: np.zeros((states, repeats)) for g in (0.98, 0.99)}
            rates = []
            for i, seed in enumerate(MEASUREMENT_SEEDS[:states]):
                env.reset(seed=seed)
                rng = np.random.default_rng(seed)
                for _ in range(prefix):
                    env.step(np.clip(rng.normal(0, 1, 3), -1, 1).astype(np.float32))
                saved = data.qpos.copy(), data.qvel.copy(), data.time  # a static target: this is the state
                rates.append(np.linalg.norm(data.qvel[6:9]))
                for j in range(repeats):
                    data.qpos[:], data.qvel[:], data.time = saved
                    mujoco.mj_forward(model, data)
                    noise = np.random.default_rng([seed, j, 7])
                    rewards = [env.step(np.clip(noise.normal(0, 1, 3), -1, 1).astype(np.float32))[1]
                               for _ in range(horizon)]
                    for gamma, table in returns.items():
                        table[i, j] = np.dot(gamma ** np.arange(horizon), rewards)
            shares = {g: np.var(t.mean(axis=1)) / np.var(t) for g, t in returns.items()}
            print(f"{label:>10} {prefix * 0.02:>5.1f} {shares[0.98]:>10.0%} {shares[0.99]:>10.0%} "
                  f"{np.median(rates):>17.2f}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("what", choices=("starts", "reward", "slew", "random", "noise", "predictable", "all",
                                           "evaluate", "servo"))
    parser.add_argument("run", nargs="?", help="evaluate: an rl-zoo3 run folder or a train.py model folder (runs/<run>/final)")
    parser.add_argument("--episodes", type=int, default=None,
                        help="episodes per row (random: 100, noise: 50, evaluate: 100)")
    parser.add_argument("--seeds", choices=("evaluation", "held-out"), default="evaluation",
                        help="evaluate: seeds.EVALUATION (choices) or seeds.HELD_OUT (reported results)")
    parser.add_argument("--env-kwargs", default=None, help="evaluate: env keywords as JSON (default: the default task)")
    parser.add_argument("--gain", default=None, help="servo: the servo_gain to measure, e.g. 3,3,0.6 (default: the servo's)")
    args = parser.parse_args(argv)
    if args.what == "servo":
        servo(tuple(float(x) for x in args.gain.split(",")) if args.gain else None)
        return 0
    if args.what == "evaluate":
        import json

        evaluate(args.run, args.episodes or 100, args.seeds, json.loads(args.env_kwargs) if args.env_kwargs else None)
        return 0
    todo = ("starts", "reward", "slew", "random", "noise", "predictable") if args.what == "all" else (args.what,)
    for what in todo:
        if what == "starts":
            starts()
        elif what == "reward":
            reward()
        elif what == "slew":
            slew()
        elif what == "predictable":
            predictable()
        elif what == "random":
            random_policies(args.episodes or 100)
        else:
            noise(args.episodes or 50)
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

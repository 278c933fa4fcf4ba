"""Standard RL clients, run as an outside user would, on the env ids' own reward and observation.

Each client is trained with nothing set but what its library needs, on one env id, then evaluated
on held-out seeds (``f3r_env.seeds.HELD_OUT``, never trained on) with the project's success metric
(the pointing angle below 0.5 degrees over the final 1 s, ``agents.evaluation.rollout``):

- ``sb3-ppo``: ``PPO("MlpPolicy", make_vec_env(env_id, n_envs=8, seed=seed), seed=seed)``;
- ``sb3-sac``: ``SAC("MlpPolicy", gymnasium.make(env_id), seed=seed)``;
- ``cleanrl``: ``scripts/cleanrl_ppo.py``, CleanRL's continuous PPO and its standard settings;
- ``zoo-ppo``: ``python -m rl_zoo3.train --algo ppo --conf-file hyperparams/ppo.yml``, the shipped recipe;
- ``cleanrl-no-reward-norm``: ``cleanrl`` without CleanRL's ``NormalizeReward`` (an ablation, not a client).

    python scripts/outside_clients.py --clients sb3-ppo --envs Floating3RCameraRate-v1 --steps 1000000 --seeds 1,2,3
    python scripts/outside_clients.py --clients sb3-sac --envs Floating3RJointRate-v1 --steps 100000 --seeds 1

Every (client, env id, seed) run is one row of ``results/outside_clients.json`` (kept across
invocations: a row is replaced only by a run of the same client, env id, seed and steps) and the
table ``results/outside_clients.md`` is rewritten from all rows: steps, training wall time, steps/s,
where the training time went (the vector env's step, the gradient updates, and the rest: policy
forward passes, buffers, callbacks), the machine, held-out success with its 95 % Wilson interval and
the median final error. Torch runs on one thread. ``--out`` writes elsewhere (the tests use a temporary folder).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

import f3r_env  # registers the env ids
from agents.evaluation import rollout
from f3r_eval import seeds as seed_ranges
from f3r_eval.machine import machine_info

ROOT = Path(__file__).resolve().parent.parent

CLIENTS = ("sb3-ppo", "sb3-sac", "cleanrl", "zoo-ppo", "cleanrl-no-reward-norm")
DEFAULT_ENVS = tuple(env_id for env_id in f3r_env.V1_IDS if env_id != "Floating3RCamera-v1")
DEFAULT_OUT = ROOT / "results"
Policy = Callable[..., tuple[np.ndarray, object]]


class Timer:
    """Seconds spent inside the functions it wraps, by part (``env_step``, ``update``)."""

    def __init__(self):
        self.seconds = {"env_step": 0.0, "update": 0.0}

    def wrap(self, part: str, function: Callable) -> Callable:
        def timed(*args, **kwargs):
            started = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                self.seconds[part] += time.perf_counter() - started

        return timed


def train(client: str, env_id: str, steps: int, seed: int, timer: Timer | None = None,
          keep: Path | None = None) -> tuple[Policy, int]:
    """Train ``client`` on ``env_id`` for ``steps`` environment steps; (policy for rollout, steps run).
    ``timer`` (optional) gets the time in the vector env's step and in the gradient updates."""
    import torch

    torch.set_num_threads(1)
    if client == "sb3-ppo":
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env

        model = PPO("MlpPolicy", make_vec_env(env_id, n_envs=8, seed=seed), seed=seed, verbose=0)
    elif client == "sb3-sac":
        import gymnasium
        from stable_baselines3 import SAC

        model = SAC("MlpPolicy", gymnasium.make(env_id), seed=seed, verbose=0)
    elif client == "zoo-ppo":
        return _zoo(env_id, steps, seed, keep)
    elif client in ("cleanrl", "cleanrl-no-reward-norm"):
        cleanrl_ppo = _cleanrl()
        settings = cleanrl_ppo.Args(env_id=env_id, seed=seed, total_timesteps=steps, norm_reward=client == "cleanrl")
        trained = cleanrl_ppo.train(settings, log=lambda _: None, timings=None if timer is None else timer.seconds)
        return trained.predict, trained.steps
    else:
        raise ValueError(f"client must be one of {CLIENTS}, got {client!r}")
    if timer is not None:  # VecEnv.step calls step_wait, learn calls train: the instance attributes win
        model.env.step_wait = timer.wrap("env_step", model.env.step_wait)
        model.train = timer.wrap("update", model.train)
    model.learn(total_timesteps=steps)

    def policy(observations, state, episode_start):
        return model.predict(observations, state, episode_start, deterministic=True)

    return policy, int(model.num_timesteps)


def _zoo(env_id: str, steps: int, seed: int, keep: Path | None = None,
         conf: Path = ROOT / "hyperparams" / "ppo.yml") -> tuple[Policy, int]:
    """rl-zoo3 with the shipped ``hyperparams/ppo.yml`` (or ``conf``; a subprocess; its run in a
    temporary folder, or under ``keep`` as the zoo lays it out: ``keep/ppo/<env id>_<n>/``), and its
    final model acting through the run's ``VecNormalize`` statistics."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as scratch:
        folder = str(keep) if keep is not None else scratch
        subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages",
                        "f3r_env", "--conf-file", str(conf), "-n", str(steps),
                        "--seed", str(seed), "--num-threads", "1", "--eval-freq", "-1", "-f", folder, "--verbose", "0"],
                       check=True, capture_output=True)
        run = max((Path(folder) / "ppo").glob(f"{env_id}_*"), key=lambda path: int(path.name.rsplit("_", 1)[1]))
        return zoo_policy(run, env_id)


def zoo_policy(run: Path, env_id: str) -> tuple[Policy, int]:
    """A finished zoo PPO run (``run/<env id>.zip``, ``run/<env id>/vecnormalize.pkl`` if it normalized) as a
    deterministic policy of the env's observations, and the steps it trained for."""
    import pickle

    from stable_baselines3 import PPO

    model = PPO.load(run / f"{env_id}.zip", device="cpu", custom_objects={"learning_rate": 0.0,
                                                                          "lr_schedule": lambda _: 0.0})
    normalizer = None
    if (run / env_id / "vecnormalize.pkl").exists():
        with open(run / env_id / "vecnormalize.pkl", "rb") as handle:
            normalizer = pickle.load(handle)  # noqa: S301  (the run's own statistics)
        normalizer.training = False

    def policy(observations, state, episode_start):
        seen = observations if normalizer is None else normalizer.normalize_obs(observations)
        return model.predict(np.asarray(seen, dtype=np.float32), state, episode_start, deterministic=True)

    return policy, int(model.num_timesteps)


def _cleanrl():
    """scripts/cleanrl_ppo.py, the single-file PPO beside this script, as a module."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("cleanrl_ppo", Path(__file__).with_name("cleanrl_ppo.py"))
    module = importlib.util.module_from_spec(spec)
    sys.modules["cleanrl_ppo"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


def wilson(successes: int, n: int) -> tuple[float, float]:
    """The 95 % Wilson score interval of a success rate."""
    from scipy.stats import binomtest

    interval = binomtest(successes, n).proportion_ci(0.95, method="wilson")
    return float(interval.low), float(interval.high)


def run(client: str, env_id: str, steps: int, seed: int, episodes: int, keep: Path | None = None) -> dict:
    """One training run and its held-out evaluation, as a row of the results (``keep``: the zoo's log
    folder to keep its run in)."""
    timer = Timer()
    started = time.perf_counter()
    policy, steps_run = train(client, env_id, steps, seed, timer, keep)
    wall = time.perf_counter() - started
    share = None  # the zoo trains in a subprocess: not timed by part
    if any(timer.seconds.values()):
        share = {part: round(seconds / wall, 3) for part, seconds in timer.seconds.items()}
        share["policy_and_rest"] = round(1.0 - sum(share.values()), 3)
    summary = rollout(policy, seed_ranges.HELD_OUT[:episodes], env_id)
    successes = int(np.sum(summary.held))
    low, high = wilson(successes, episodes)
    return {"client": client, "env_id": env_id, "seed": seed, "steps": steps, "steps_run": steps_run,
            "train_wall_s": round(wall, 1), "steps_per_s": round(steps_run / wall, 1), "time_share": share,
            "episodes": episodes,
            "success_rate": successes / episodes, "success_ci95": [low, high],
            "median_final_error_deg": summary.median_final_error_deg, "machine": machine_info(),
            "torch_threads": 1, "measured": time.strftime("%Y-%m-%d")}


def _key(row: dict) -> tuple:
    return row["client"], row["env_id"], row["seed"], row["steps"]


def table(rows: Sequence[dict]) -> str:
    """The markdown table of every row, grouped by env id and client."""
    lines = ["| env id | client | seed | steps | train wall time | steps/s | env / update / rest | "
             "held-out success (95 % CI) | median final |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in sorted(rows, key=lambda r: (r["env_id"], r["client"], r["steps"], r["seed"])):
        low, high = row["success_ci95"]
        lines.append(f"| {row['env_id']} | {row['client']} | {row['seed']} | {row['steps_run']:,} | "
                     f"{row['train_wall_s']:.0f} s | {row['steps_per_s']:.0f} | {_shares(row)} | {row['success_rate']:.0%} "
                     f"({low:.0%}-{high:.0%}) of {row['episodes']} | {row['median_final_error_deg']:.3g} deg |")
    machines = sorted({f"{r['machine']['cpu']}, {r['machine']['cores']} cores" for r in rows})
    return ("Held-out seeds (`f3r_env.seeds.HELD_OUT`), success: pointing angle < 0.5 deg over the final 1 s. "
            f"Written by `python scripts/outside_clients.py`; machine(s): {'; '.join(machines)}; torch on 1 thread.\n\n"
            + "\n".join(lines) + "\n")


def _shares(row: dict) -> str:
    share = row.get("time_share")
    if not share:
        return "-"
    return " / ".join(f"{share[k]:.0%}" for k in ("env_step", "update", "policy_and_rest"))


def write(rows_new: Sequence[dict], out: Path) -> None:
    """Merge ``rows_new`` into ``out/outside_clients.json`` and rewrite ``out/outside_clients.md``."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "outside_clients.json"
    rows = {_key(r): r for r in (json.loads(path.read_text()) if path.exists() else [])}
    rows.update({_key(r): r for r in rows_new})
    ordered = sorted(rows.values(), key=lambda r: (r["env_id"], r["client"], r["steps"], r["seed"]))
    path.write_text(json.dumps(ordered, indent=1) + "\n")
    (out / "outside_clients.md").write_text(table(ordered))


def _names(text: str, valid: Sequence[str], what: str) -> list[str]:
    names = [name.strip() for name in text.split(",") if name.strip()]
    bad = [name for name in names if name not in valid]
    if bad or not names:
        raise SystemExit(f"outside_clients.py: error: --{what} must be names from {', '.join(valid)}, got {text!r}")
    return names


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="outside_clients.py", description=__doc__.split("\n")[0])
    parser.add_argument("--clients", default=",".join(CLIENTS[:4]),
                        help="comma-separated, from " + ", ".join(CLIENTS) + " (default: all but the ablation)")
    parser.add_argument("--envs", default=",".join(DEFAULT_ENVS), help="comma-separated env ids")
    parser.add_argument("--steps", type=int, default=1_000_000, help="training steps per run (>= 1)")
    parser.add_argument("--seeds", default="1,2,3", help="training seeds, comma-separated")
    parser.add_argument("--episodes", type=int, default=100, help="held-out episodes per run (>= 1)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="folder of the json and md (default results/)")
    parser.add_argument("--keep-runs", type=Path, default=None, metavar="FOLDER",
                        help="zoo-ppo: keep each run under FOLDER (the zoo's log folder layout: ppo/<env id>_<n>/)")
    args = parser.parse_args(argv)
    clients = _names(args.clients, CLIENTS, "clients")
    envs = _names(args.envs, tuple(f3r_env.V1_IDS) + ("Floating3R-v0", "Floating3RJointRate-v0",
                                                      "Floating3RCameraRate-v0"), "envs")
    if args.keep_runs is not None and clients != ["zoo-ppo"]:
        parser.error("--keep-runs is for --clients zoo-ppo only")
    if args.steps < 1 or args.episodes < 1:
        parser.error("--steps and --episodes must be >= 1")
    try:
        seeds = [int(s) for s in args.seeds.split(",")]
    except ValueError:
        parser.error(f"--seeds must be integers, comma-separated, got {args.seeds!r}")
    for env_id in envs:
        for client in clients:
            for seed in seeds:
                row = run(client, env_id, args.steps, seed, args.episodes, args.keep_runs)
                write([row], args.out)  # after each run: a stopped sweep keeps what it measured
                print(f"{client} {env_id} seed {seed}: {row['success_rate']:.0%} of {args.episodes}, median "
                      f"{row['median_final_error_deg']:.3g} deg, {row['train_wall_s']:.0f} s "
                      f"({row['steps_per_s']:.0f} steps/s)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

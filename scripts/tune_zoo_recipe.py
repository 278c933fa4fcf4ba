"""Candidate rl-zoo3 PPO recipes for one v1 env id, compared on the evaluation seeds (never the held-out ones).

Each candidate is a set of hyperparameters (the zoo's keys, no ``env_wrapper`` or ``env_kwargs``: the
v1 recipes hold hyperparameters only). It is trained once by ``python -m rl_zoo3.train`` (training
seed ``--seed``, one torch thread) and its final model evaluated on ``f3r_env.seeds.EVALUATION``
(deterministic actions, the project's success metric), so the held-out seeds that
``scripts/outside_clients.py`` reports stay unseen by the choice. Rows go to
``results/zoo_recipe_tuning.json`` (a row is replaced only by a rerun of the same env id,
candidate, seed and steps)::

    python scripts/tune_zoo_recipe.py --env Floating3RJointRate-v1 --candidates shipped-v1,obs-only,sb3-defaults

A candidate's run is kept under ``--runs`` (default ``runs/zoo_tuning/``, git-ignored) as
``<runs>/<env id>/<candidate>/seed<seed>/`` (the zoo's log layout below it); a run that already finished
there is evaluated without training again (its row's ``train_wall_s`` is then null).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

import f3r_env  # registers the env ids
from agents.evaluation import rollout
from f3r_eval import seeds as seed_ranges
from f3r_eval.machine import machine_info

_spec = importlib.util.spec_from_file_location("outside_clients", Path(__file__).resolve().parent / "outside_clients.py")
outside_clients = importlib.util.module_from_spec(_spec)  # the script beside this one: its zoo-run loader
_spec.loader.exec_module(outside_clients)
ROOT, zoo_policy = outside_clients.ROOT, outside_clients.zoo_policy

SHIPPED_V1 = {"normalize": True, "n_envs": 8, "n_steps": 256, "learning_rate": "lin_3e-4", "policy": "MlpPolicy"}
CANDIDATES: dict[str, dict] = {
    "shipped-v1": SHIPPED_V1,
    "obs-only": {**SHIPPED_V1, "normalize": "{'norm_obs': True, 'norm_reward': False}"},
    "sb3-defaults": {"n_envs": 8, "policy": "MlpPolicy"},
}
"""The candidates by name: the v1 recipe shared by the ids, the same with the observations normalized
but not the rewards, and SB3's PPO defaults (2048 steps per env a rollout, no normalization)."""
OUT = ROOT / "results" / "zoo_recipe_tuning.json"


def evaluate_candidate(env_id: str, name: str, seed: int, steps: int, episodes: int, runs: Path) -> dict:
    """Train (unless already trained under ``runs``) and evaluate one candidate; its row."""
    folder = runs / env_id / name / f"seed{seed}"
    conf = folder / "candidate.yml"
    run = folder / "ppo" / f"{env_id}_1"
    wall = None
    if not (run / f"{env_id}.zip").exists():
        folder.mkdir(parents=True, exist_ok=True)
        conf.write_text(yaml.safe_dump({env_id: {**CANDIDATES[name], "n_timesteps": float(steps)}}))
        started = time.perf_counter()
        subprocess.run([sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", env_id, "--gym-packages",
                        "f3r_env", "--conf-file", str(conf), "--seed", str(seed), "--num-threads", "1",
                        "--eval-freq", "-1", "-f", str(folder), "--verbose", "0"], check=True, cwd=ROOT)
        wall = round(time.perf_counter() - started, 1)
    policy, steps_run = zoo_policy(run, env_id)
    summary = rollout(policy, seed_ranges.EVALUATION[:episodes], env_id)
    return {"env_id": env_id, "candidate": name, "hyperparameters": CANDIDATES[name], "seed": seed, "steps": steps,
            "steps_run": steps_run, "train_wall_s": wall, "episodes": episodes,
            "evaluated_on": f"f3r_env.seeds.EVALUATION[:{episodes}]",
            "success_rate": float(np.mean(summary.held)), "median_final_error_deg": summary.median_final_error_deg,
            "machine": machine_info(), "measured": time.strftime("%Y-%m-%d")}


def write(rows_new: Sequence[dict], out: Path = OUT) -> None:
    """Merge ``rows_new`` into ``out``, keyed by (env id, candidate, seed, steps)."""
    def key(row):
        return row["env_id"], row["candidate"], row["seed"], row["steps"]

    rows = {key(r): r for r in (json.loads(out.read_text()) if out.exists() else [])}
    rows.update({key(r): r for r in rows_new})
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(sorted(rows.values(), key=key), indent=1) + "\n")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="tune_zoo_recipe.py", description=__doc__.split("\n")[0])
    parser.add_argument("--env", required=True, choices=[i for i in f3r_env.V1_IDS if i != "Floating3RCamera-v1"])
    parser.add_argument("--candidates", default=",".join(CANDIDATES),
                        help="comma-separated, from " + ", ".join(CANDIDATES))
    parser.add_argument("--seed", type=int, default=1, help="the training seed (default 1)")
    parser.add_argument("--steps", type=int, default=300_000, help="training steps (>= 1, default 300000)")
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes (>= 1, default 50)")
    parser.add_argument("--runs", type=Path, default=Path("runs") / "zoo_tuning", help="where the runs are kept")
    parser.add_argument("--out", type=Path, default=OUT, help="the JSON file of the rows")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.candidates.split(",") if n.strip()]
    if not names or any(n not in CANDIDATES for n in names):
        parser.error(f"--candidates must be names from {', '.join(CANDIDATES)}, got {args.candidates!r}")
    if args.steps < 1 or args.episodes < 1:
        parser.error("--steps and --episodes must be >= 1")
    for name in names:
        row = evaluate_candidate(args.env, name, args.seed, args.steps, args.episodes, args.runs)
        write([row], args.out)
        print(f"{args.env} {name} seed {args.seed}: {row['success_rate']:.0%} of {args.episodes} evaluation episodes, "
              f"median {row['median_final_error_deg']:.3g} deg", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

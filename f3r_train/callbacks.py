"""The callbacks of a training run (Stable-Baselines3's ``BaseCallback`` API): periodic
checkpoints, the first actions (for the reproducibility test), the periodic pointing evaluation,
which keeps the best model, and the progress bar. Every model they keep is a run folder
(:mod:`f3r_train.checkpoints`); every other file goes through :mod:`f3r_eval.files`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common import callbacks as sb3_callbacks
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback

from agents.evaluation import make_env, run_lockstep, summarize_episodes
from agents.zoo import ZooAgent
from f3r_eval import seeds as seed_ranges
from f3r_eval.files import atomic_write

__all__ = ["CheckpointCallback", "FirstActionsCallback", "PointingEvalCallback", "RolloutProgressBar",
           "steps_to_run", "evaluation_seeds", "evaluation_env_id", "EVAL_KEYS"]

EVAL_KEYS = ("timesteps", "success_rate", "median_error_deg", "mean_error_deg", "errors_deg")
"""The arrays of ``evaluations.npz``, one row per evaluation."""

SaveSet = Callable[[Any, Path], Path]
"""``save(model, folder)``: the model as a run folder (:func:`f3r_train.checkpoints.save_set`); its model path."""


class CheckpointCallback(BaseCallback):
    """The model every ``freq`` env steps (0: never) as the run folder ``checkpoints/<steps>_steps/``."""

    def __init__(self, run_dir: Path, freq: int, save: SaveSet):
        super().__init__()
        self.run_dir, self.freq, self.save, self.last = Path(run_dir), int(freq), save, 0

    def _init_callback(self) -> None:
        self.last = self.model.num_timesteps  # a resumed run starts counting at its steps

    def _on_step(self) -> bool:
        if self.freq and self.num_timesteps - self.last >= self.freq:
            self.last = self.num_timesteps
            self.save(self.model, self.run_dir / "checkpoints" / f"{self.num_timesteps}_steps")
        return True


class FirstActionsCallback(BaseCallback):
    """Records the first rollout step's actions as ``first_actions.npy`` (the reproducibility
    test compares them); a resume into a run directory that has them keeps the original's."""

    def __init__(self, run_dir: Path, resumed: bool = False):
        super().__init__()
        self.path = Path(run_dir) / "first_actions.npy"
        self.done = resumed and self.path.exists()

    def _on_step(self) -> bool:
        if not self.done:
            self.done = True
            actions = np.asarray(self.locals["actions"])
            atomic_write(self.path, lambda f: np.save(f, actions))
        return True


def evaluation_env_id(env_id: str) -> str:
    """The env a run of ``env_id`` is evaluated on: the torque env of its version (a
    :class:`agents.zoo.ZooAgent` acts in the torque env's action space, its interface agent-side),
    or the camera env itself for a camera run."""
    if env_id.startswith("Floating3RCamera") and not env_id.startswith("Floating3RCameraRate"):
        return env_id
    return "Floating3R-v1" if env_id.endswith("-v1") else "Floating3R-v0"


def evaluation_seeds(n_episodes: int) -> list[int]:
    """The periodic evaluation's seeds: the first ``n_episodes`` of :data:`f3r_eval.seeds.EVALUATION`."""
    return list(seed_ranges.EVALUATION[:n_episodes])


class PointingEvalCallback(BaseCallback):
    """Every ``eval_freq`` env steps, the current model saved as the run folder ``latest/`` and
    evaluated as a user loads it (:class:`agents.zoo.ZooAgent`, the run's wrappers and statistics)
    on one episode per seed of the default task, logging the success rate and pointing error to
    ``evaluations.npz`` and the logger; the best so far (success, then median error) is kept as
    ``best/``. A run resumed into the same run directory continues its history and its best."""

    def __init__(self, run_dir: Path, env_id: str, eval_freq: int, seeds: list[int], save: SaveSet):
        super().__init__()
        self.run_dir, self.env_id, self.eval_freq, self.seeds = Path(run_dir), env_id, int(eval_freq), list(seeds)
        self.save = save
        self.envs = [make_env(evaluation_env_id(env_id)) for _ in self.seeds]
        self.history: dict[str, list] = {key: [] for key in EVAL_KEYS}
        self.best_key: tuple[float, float] | None = None
        self.last = 0

    def _init_callback(self) -> None:
        self.last = self.model.num_timesteps  # a resumed run starts counting at its steps
        path = self.run_dir / "evaluations.npz"
        if path.exists():  # resumed into the same run directory
            with np.load(path) as data:
                self.history = {k: list(data[k]) for k in self.history}
            keys = [self._key(s, e) for s, e in zip(self.history["success_rate"], self.history["median_error_deg"])]
            self.best_key = max(keys) if keys else None

    def _on_training_end(self) -> None:
        for env in self.envs:
            env.close()

    @staticmethod
    def _key(success_rate: float, median_error_deg: float) -> tuple[float, float]:
        return (float(success_rate), -float(median_error_deg))

    def evaluate(self) -> tuple[Any, Path]:
        """The current model saved as ``latest/`` and run for one episode per seed through
        ZooAgent; (the :func:`agents.evaluation.summarize_episodes` summary, the saved model)."""
        saved = self.save(self.model, self.run_dir / "latest")
        agent = ZooAgent(saved)
        return summarize_episodes(run_lockstep(agent, self.envs, self.seeds, batch=True)), saved

    def _on_step(self) -> bool:
        if not self.eval_freq or self.num_timesteps - self.last < self.eval_freq:
            return True
        self.last = self.num_timesteps
        summary, saved = self.evaluate()
        errors = np.asarray(summary.final_error_deg, dtype=float)
        row = {"timesteps": self.num_timesteps, "success_rate": summary.success_rate,
               "median_error_deg": summary.median_final_error_deg, "mean_error_deg": float(np.mean(errors)),
               "errors_deg": errors}
        for key in EVAL_KEYS:
            self.history[key].append(row[key])
        arrays = {k: np.array(v) for k, v in self.history.items()}
        atomic_write(self.run_dir / "evaluations.npz", lambda f: np.savez(f, **arrays))  # a file: no suffix added
        self.logger.record("eval/success_rate", summary.success_rate)
        self.logger.record("eval/median_pointing_error_deg", summary.median_final_error_deg)
        self.logger.record("eval/mean_pointing_error_deg", row["mean_error_deg"])
        key = self._key(summary.success_rate, summary.median_final_error_deg)
        if self.best_key is None or key > self.best_key:
            self.best_key = key
            self.save(self.model, self.run_dir / "best")
        self.logger.dump(self.num_timesteps)
        return True


def steps_to_run(start: int, total: int, chunk: int) -> int:
    """The env steps a run takes from ``start`` steps to ``total`` when it collects ``chunk``
    steps at a time (PPO: whole rollouts of n_steps x n_envs, so ``--n-timesteps 5000`` with
    2048-step rollouts runs 6144 steps; an off-policy algorithm: n_envs steps); 0 if the count is
    there already."""
    return -(-max(total - start, 0) // chunk) * chunk


class RolloutProgressBar(ProgressBarCallback):
    """SB3's progress bar (tqdm + rich) whose total is the steps the run will take
    (:func:`steps_to_run`), not the steps asked for: it ends full (6,144/6,144), not past its
    total (6,144/5,000 with SB3's own)."""

    def _on_training_start(self) -> None:
        chunk = getattr(self.model, "n_steps", 1) * self.model.n_envs
        total = steps_to_run(self.model.num_timesteps, self.locals["total_timesteps"], chunk)
        self.pbar = sb3_callbacks.tqdm(total=total)

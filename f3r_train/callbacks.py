"""The callbacks of a training run (Stable-Baselines3's ``BaseCallback`` API): periodic
checkpoints, the first actions (for the reproducibility test), the periodic pointing
evaluation, which keeps the best model, and the progress bar. Every file they write goes
through :mod:`f3r_eval.files`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common import callbacks as sb3_callbacks
from stable_baselines3.common.callbacks import BaseCallback, ProgressBarCallback

from agents.evaluation import rollout
from agents.ppo import policy_action
from f3r_eval import seeds as seed_ranges
from f3r_eval.files import atomic_write
from f3r_train.checkpoints import save_model
from f3r_train.config import Config

__all__ = ["CheckpointCallback", "FirstActionsCallback", "PointingEvalCallback", "RolloutProgressBar", "make_callbacks",
           "steps_to_run", "EVAL_KEYS"]

EVAL_KEYS = ("timesteps", "success_rate", "median_error_deg", "mean_error_deg", "mean_return", "errors_deg", "returns")
"""The arrays of ``evaluations.npz``, one row per evaluation."""


class CheckpointCallback(BaseCallback):
    """Model + statistics every ``freq`` env steps (0: never) as ``checkpoints/ppo_<steps>_steps.zip``."""

    def __init__(self, run_dir: Path, freq: int):
        super().__init__()
        self.run_dir, self.freq, self.last = Path(run_dir), int(freq), 0

    def _init_callback(self) -> None:
        self.last = self.model.num_timesteps  # a resumed run starts counting at its steps

    def _on_step(self) -> bool:
        if self.freq and self.num_timesteps - self.last >= self.freq:
            self.last = self.num_timesteps
            save_model(self.model, self.run_dir / "checkpoints" / f"ppo_{self.num_timesteps}_steps.zip")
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


class PointingEvalCallback(BaseCallback):
    """Evaluation on fixed seeds every ``eval_freq`` env steps, logging the pointing error and
    success rate, not only the return, to ``evaluations.npz`` and the logger; keeps
    ``best_model.zip`` (success, then median error). Episodes run in lockstep on plain envs of the
    default task (no reward shaping), the policy seeing observations through the training
    VecNormalize statistics. A run resumed into the same run directory continues its history and
    its best so far."""

    def __init__(self, run_dir: Path, env_id: str, eval_freq: int, seeds: list[int]):
        super().__init__()
        from agents.evaluation import make_env

        self.run_dir, self.env_id, self.eval_freq, self.seeds = Path(run_dir), env_id, int(eval_freq), list(seeds)
        self.envs = [make_env(env_id) for _ in self.seeds]
        self.history: dict[str, list] = {key: [] for key in EVAL_KEYS}
        self.best_key: tuple[float, float] | None = None
        self.last = 0

    def _init_callback(self) -> None:
        self.last = self.model.num_timesteps  # a resumed run starts counting at its steps
        path = self.run_dir / "evaluations.npz"
        if path.exists():  # resumed into the same run directory
            with np.load(path) as data:
                self.history = {k: list(data[k]) for k in self.history}
            # the best so far, so that best_model.zip is replaced only by a better evaluation
            keys = [self._key(s, e) for s, e in zip(self.history["success_rate"], self.history["median_error_deg"])]
            self.best_key = max(keys) if keys else None

    def _on_training_end(self) -> None:
        for env in self.envs:
            env.close()

    @staticmethod
    def _key(success_rate: float, median_error_deg: float) -> tuple[float, float]:
        return (float(success_rate), -float(median_error_deg))

    def evaluate(self) -> Any:
        """One episode per seed with the current policy (an :func:`agents.evaluation.rollout` summary)."""
        venv, policy = self.model.get_vec_normalize_env(), self.model.policy
        interface = getattr(self.model, "f3r_interface", None)
        return rollout(lambda obs, state, start: policy_action(policy, venv, interface, obs, state, start),
                       self.seeds, env_id=self.env_id, envs=self.envs)

    def _on_step(self) -> bool:
        if not self.eval_freq or self.num_timesteps - self.last < self.eval_freq:
            return True
        self.last = self.num_timesteps
        summary = self.evaluate()
        mean_error = float(np.mean(summary.final_error_deg))
        row = {"timesteps": self.num_timesteps, "success_rate": summary.success_rate,
               "median_error_deg": summary.median_final_error_deg, "mean_error_deg": mean_error,
               "mean_return": summary.mean_return, "errors_deg": summary.final_error_deg, "returns": summary.returns}
        for key in EVAL_KEYS:
            self.history[key].append(row[key])
        arrays = {k: np.array(v) for k, v in self.history.items()}
        atomic_write(self.run_dir / "evaluations.npz", lambda f: np.savez(f, **arrays))  # a file: no suffix added
        self.logger.record("eval/success_rate", summary.success_rate)
        self.logger.record("eval/median_pointing_error_deg", summary.median_final_error_deg)
        self.logger.record("eval/mean_pointing_error_deg", mean_error)
        self.logger.record("eval/mean_reward", summary.mean_return)
        key = self._key(summary.success_rate, summary.median_final_error_deg)
        if self.best_key is None or key > self.best_key:
            self.best_key = key
            save_model(self.model, self.run_dir / "best_model.zip")
        self.logger.dump(self.num_timesteps)
        return True


def steps_to_run(start: int, total: int, rollout: int) -> int:
    """The env steps a run takes from ``start`` steps to ``total``: PPO collects whole rollouts of
    ``rollout`` (n_steps x n_envs) steps until its count reaches ``total``, so the last rollout
    may run past it (``--total-timesteps 5000`` with 2048-step rollouts: 6144 steps); 0 if the
    count is there already."""
    return -(-max(total - start, 0) // rollout) * rollout


class RolloutProgressBar(ProgressBarCallback):
    """SB3's progress bar (tqdm + rich) whose total is the steps the run will take
    (:func:`steps_to_run`), not the steps asked for: it ends full (6,144/6,144), not past its
    total (6,144/5,000 with SB3's own)."""

    def _on_training_start(self) -> None:
        total = steps_to_run(self.model.num_timesteps, self.locals["total_timesteps"],
                             self.model.n_steps * self.model.n_envs)
        self.pbar = sb3_callbacks.tqdm(total=total)


def evaluation_seeds(n_episodes: int) -> list[int]:
    """The periodic evaluation's seeds: the first ``n_episodes`` of :data:`f3r_eval.seeds.EVALUATION`."""
    return list(seed_ranges.EVALUATION[:n_episodes])


def make_callbacks(config: Config, run_dir: Path) -> list[BaseCallback]:
    """The run's callbacks: checkpoints, first actions, the evaluation and the progress bar when
    they are asked for."""
    callbacks: list[BaseCallback] = [CheckpointCallback(run_dir, config.checkpoint_freq),
                                     FirstActionsCallback(run_dir, resumed=bool(config.resume))]
    if config.eval_freq:
        callbacks.append(PointingEvalCallback(run_dir, config.env_id, config.eval_freq,
                                              evaluation_seeds(config.n_eval_episodes)))
    if config.progress_bar:
        callbacks.append(RolloutProgressBar())  # last, as SB3 places its own
    return callbacks

"""PPO hyperparameters for ``train.py``, keyed by env id (as rl-baselines3-zoo keeps its ``ppo.yml``).

Each entry is what ``python train.py --env-id <id>`` uses; a command-line option overrides the
entry's value of the same name. Every value carries its provenance: ``zoo`` = rl-baselines3-zoo's
``hyperparams/ppo.yml`` MuJoCo entries (HalfCheetah/Ant/Reacher-v4), ``sb3`` = Stable-Baselines3's
default, ``measured`` = chosen here by a measurement named in the comment (``docs/ppo.md``),
``chosen`` = a judgement not backed by a comparison.

This module imports nothing heavy (no torch), so tools may read it freely.
"""

from __future__ import annotations

import copy
from typing import Any

__all__ = ["HYPERPARAMS", "hyperparams_for"]

HYPERPARAMS: dict[str, dict[str, Any]] = {
    "Floating3R-v0": {
        # -- budget and parallelism ---------------------------------------------------------
        "total_timesteps": 300_000,     # measured: 300k against 1M steps on held-out seeds 900_000-900_099
                                        # (results/ppo/variants.json); 1M was no better
        "n_envs": 16,                   # measured: steps/s against 8 envs (scripts/ppo_throughput.py, results/ppo/throughput.json)
        "vec_env": "dummy",             # measured: DummyVecEnv against SubprocVecEnv on 2 cores (results/ppo/throughput.json)
        "torch_threads": 1,             # measured: a second thread gains nothing (results/ppo/throughput.json)
        # -- PPO (SB3 names) ----------------------------------------------------------------
        "n_steps": 128,                 # measured (with n_envs, batch_size): 16 x 128 = sb3's 2048 steps per rollout
        "batch_size": 512,              # measured: steps/s against 64 (sb3 default) and 256 (results/ppo/throughput.json),
                                        # and 16 x 128 / 512 against 8 x 256 / 256 on the joint-rate interface (docs/ppo.md)
        "n_epochs": 10,                 # sb3 default / zoo MuJoCo
        "learning_rate": 3e-4,          # sb3 default (zoo MuJoCo: 3e-4 .. 1e-4)
        "lr_schedule": "linear",        # zoo (lin_3e-4 on HalfCheetah/Ant): decay to 0 helps fine pointing
        "gamma": 0.99,                  # sb3 default; horizon ~100 steps = 2 s, the acquisition time
        "gae_lambda": 0.95,             # sb3 default / zoo MuJoCo
        "clip_range": 0.2,              # sb3 default / zoo MuJoCo
        "ent_coef": 0.0,                # sb3 default / zoo MuJoCo
        "vf_coef": 0.5,                 # sb3 default
        "max_grad_norm": 0.5,           # sb3 default / zoo MuJoCo
        "net_arch": [128, 128],         # chosen, not compared with sb3's [64, 64]
        "activation": "tanh",           # sb3 default for PPO MlpPolicy
        "log_std_init": -1.0,           # chosen (not compared): less initial command noise than sb3's 0.0
        "ortho_init": True,             # sb3 default
        "action_mode": "camera_rate",   # measured (results/ppo/variants.json): the camera's angular velocity through
                                        # agents.pointing.CameraRateLayer and a centred policy, against the joint-rate
                                        # interface ("rate", 2.5 rad/s, fine_scale 0.01, normalized observations, 1M steps)
        "rate_max": 1.0,                # measured (results/ppo/variants.json): against 2.5 rad/s
        "fine_scale": 0.1,              # measured (results/ppo/variants.json): against 0.01
        # -- normalization ------------------------------------------------------------------
        "normalize_obs": False,         # required by camera_rate (its policy centres the raw observation, all in [-1, 1]);
                                        # zoo MuJoCo normalizes (the rate interface's default was True)
        "normalize_reward": True,       # zoo MuJoCo (normalize: true)
        "clip_obs": 10.0,               # sb3 VecNormalize default
        # -- reward shaping: env keywords for training only (evaluation uses the default task) --
        "env_kwargs": {
            "precision_weight": 1.0,     # chosen: a sharp reward near 0 for the 0.5 deg target (on in every run)
            "precision_scale_deg": 1.0,  # measured: 0.3 acquired more slowly (rate interface); 3 and 5 did no better on
                                         # camera_rate (results/ppo/variants.json)
        },
    },
}


def hyperparams_for(env_id: str) -> dict[str, Any]:
    """A deep copy of the entry for ``env_id``; ``KeyError`` naming the known ids if none."""
    if env_id not in HYPERPARAMS:
        raise KeyError(f"no PPO hyperparameters for {env_id!r}; known: {sorted(HYPERPARAMS)}")
    return copy.deepcopy(HYPERPARAMS[env_id])

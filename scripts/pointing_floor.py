#!/usr/bin/env python
"""Where the fine-pointing floors come from: the model-based controller's against its gain, and the
shipped PPO policy's local gain at the centre.

    python scripts/pointing_floor.py [--policy agents/policies/ppo_floating3r.zip] [--episodes 30]

1. ``PointingController(k_p=...)`` for k_p in 3, 6 (its default), 12 [1/s] on the held-out seeds
   900_000 .. + episodes - 1: the median final pointing error. Its floor is the lag of the tumble
   compensation, so it falls as 1/k_p.
2. The PPO policy's mean camera-rate command per radian of line-of-sight error at the centre,
   ``d w / d los`` [rad/s per rad], by a finite difference (1e-5) of its centred mean at the
   centred observation of three reset states (seeds 0-2): the stiffness of its fine-pointing loop.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from agents.evaluation import evaluate_agent
from agents.pointing import PointingController
from agents.ppo import DEFAULT_POLICY
from f3r_eval.seeds import HELD_OUT


def controller_floor(episodes: int) -> None:
    seeds = HELD_OUT[:episodes]
    for k_p in (3.0, 6.0, 12.0):
        result = evaluate_agent(PointingController(k_p=k_p), seeds)
        print(f"PointingController k_p = {k_p:g} /s: median final error {result.median_final_error_deg:.2e} deg "
              f"(seeds {seeds.start}-{seeds.stop - 1})", flush=True)


def policy_gain(policy: Path, step: float = 1e-5) -> None:
    import gymnasium
    import torch

    import f3r_env  # noqa: F401
    from agents.ppo import PPOAgent, normalized_observation

    agent = PPOAgent(policy)
    if agent.interface.get("mode") != "camera_rate":
        raise SystemExit(f"{policy}: not a camera_rate policy (its command is not a camera rate)")
    env = gymnasium.make("Floating3R-v0")
    for seed in range(3):
        obs, _ = env.reset(seed=seed)
        centred = obs.astype(np.float64)
        centred[0:3] = (0.0, 0.0, 1.0)
        columns = []
        for index in (0, 1):  # los_x, los_y
            shifted = centred.copy()
            shifted[index] = step
            x = torch.as_tensor(normalized_observation(shifted, agent.obs_normalizer, agent.interface))[None]
            with torch.no_grad():
                columns.append(agent.model.policy.mean_action(x).numpy()[0] * agent.interface["rate_max"] / step)
        gain = np.array(columns, dtype=float).T  # rows: w_x, w_y; columns: los_x, los_y
        print(f"PPO local gain, state of seed {seed}: d w / d los = {np.round(gain, 1).tolist()} rad/s per rad "
              f"(w_x from los_y {gain[0, 1]:.1f}, w_y from los_x {gain[1, 0]:.1f})")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--policy", type=Path, default=DEFAULT_POLICY, help="a camera_rate PPO model .zip")
    parser.add_argument("--episodes", type=int, default=30, help="held-out episodes per controller gain")
    args = parser.parse_args()
    controller_floor(args.episodes)
    policy_gain(args.policy)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

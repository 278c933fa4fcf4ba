"""Removed: every learned agent is :class:`agents.zoo.ZooAgent`, and ``train.py`` trains through
rl-zoo3's recipe files. Where each part of this module went:

- ``PPOAgent()`` (the shipped ``ppo_floating3r.zip``): ``agents.zoo.ppo_v0_agent()``, the same
  policy in the zoo's layout (``agents/policies/ppo_v0``), bit for bit; ``searching_ppo``:
  ``agents.zoo.searching_ppo_v0`` (the benchmark's ``ppo-v0``);
- ``PPOAgent(path)`` of a run of the earlier ``train.py``: retrain it with ``train.py --env
  Floating3RCameraRate-v1`` (or ``-v0``) and load ``runs/<run>/final/<env id>.zip`` with ``ZooAgent``;
- ``python -m agents.ppo --evaluate``: ``python benchmark.py --agents ppo-v0`` (or a run's agent,
  ``--agents module:Factory``).
"""

import sys

MOVED = ("every learned agent is agents.zoo.ZooAgent: PPOAgent() is agents.zoo.ppo_v0_agent() (the same policy, "
         "agents/policies/ppo_v0), searching_ppo is agents.zoo.searching_ppo_v0, a train.py run loads as "
         "ZooAgent('runs/<run>/final/<env id>.zip'), and python -m agents.ppo --evaluate is "
         "python benchmark.py --agents ppo-v0 (agents/ppo.py's docstring)")


def __getattr__(name: str):
    if name.startswith("__"):
        raise AttributeError(name)
    raise ImportError(f"agents.ppo.{name} was removed: {MOVED}")


if __name__ == "__main__":
    sys.exit(f"python -m agents.ppo was removed: {MOVED}")

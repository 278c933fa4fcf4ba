"""Controllers for Floating3R, all behind one interface (:class:`agents.base.Agent`, which declares
what each agent is: privileged or observation-only, learned or classical), the one table of named
agents (:mod:`agents.registry`) and the one episode driver every evaluation uses
(:func:`agents.evaluation.run_lockstep`).

The agents are imported on first use (``agents.SeedPD``, ``from agents import ZooAgent``), so
``import agents`` stays light (it never imports torch) and ``python -m agents.pd`` (or
``agents.pointing``, ``agents.cost``) runs its module without importing it twice. Every learned
agent is a :class:`agents.zoo.ZooAgent` (the earlier ``PPOAgent`` is gone: its policy is
``agents.zoo.ppo_v0_agent()``).
"""

import importlib

from agents.base import Agent, load_agent

__all__ = ["Agent", "load_agent", "SeedPD", "PointingController", "ProportionalPointing", "PredictivePointing",
           "ZooAgent"]

_LAZY = {"SeedPD": "agents.pd", "PointingController": "agents.pointing", "ProportionalPointing": "agents.proportional",
         "PredictivePointing": "agents.predictive", "ZooAgent": "agents.zoo"}


def __getattr__(name):
    """The agents of :data:`_LAZY`, imported on first use (torch only for ``ZooAgent``)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if name == "PPOAgent":
        raise AttributeError("agents.PPOAgent was removed: every learned agent is agents.ZooAgent; the policy it "
                             "loaded is agents.zoo.ppo_v0_agent() (agents/policies/ppo_v0), a train.py run loads as "
                             "ZooAgent('runs/<run>/final/<env id>.zip')")
    raise AttributeError(f"module 'agents' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))

"""Controllers for Floating3R, all behind one interface (:class:`agents.base.Agent`).

``import agents`` never imports torch; the PPO agent imports it only when one is created.
"""

from agents.base import Agent, load_agent

__all__ = ["Agent", "load_agent"]

from agents.pd import SeedPD  # noqa: E402  (classical agents: numpy + mujoco only)
from agents.pointing import PointingController  # noqa: E402

__all__ += ["SeedPD", "PointingController"]


def __getattr__(name):
    """Lazy access to ``agents.PPOAgent`` (imports torch only then)."""
    if name == "PPOAgent":
        from agents.ppo import PPOAgent

        return PPOAgent
    raise AttributeError(f"module 'agents' has no attribute {name!r}")

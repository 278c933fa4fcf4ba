"""Controllers for Floating3R, all behind one interface (:class:`agents.base.Agent`).

``import agents`` never imports torch; the PPO agent imports it only when one is created.
"""

from agents.base import Agent, load_agent

__all__ = ["Agent", "load_agent"]

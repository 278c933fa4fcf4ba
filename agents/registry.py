"""The named agents: one table, name -> factory, with the set each belongs to and the tracks it acts on.

A name is what a user types (``python benchmark.py --agents pd``); its factory is an import path
``"module:Factory"`` (:func:`agents.base.load_agent`), called with no arguments, so that the table
is read without importing any agent (the learned ones import torch when they are built) and a
benchmark's worker processes build their agents from the path. :func:`make` builds one by name.

The sets (:attr:`Named.group`):

- ``"default"``: the agents a benchmark run uses when none are named. The observation-only ones
  come with the scripted search of :mod:`agents.search` (it acts only on the camera sensor, while
  the target is not in view; on the ideal observation each is the plain agent). Its learned row,
  ``ppo``, is the rl-zoo3 PPO of ``hyperparams/ppo.yml``'s ``Floating3RCameraRate-v1`` entry
  (:func:`agents.zoo.searching_zoo_camera_rate`).
- ``"learned"``: outside the default run (``--agents all`` and the reference run add them): the
  PPO policies trained by rl-zoo3 from ``hyperparams/ppo.yml`` on the torque and the joint-rate
  interface (:mod:`agents.zoo`; the versions they were trained on are in their descriptions), with
  the same scripted search on the camera, and the domain-randomised realistic-track policy of
  ``hyperparams/realistic.yml``.
- ``"extra"``: only by name, in neither ``default`` nor ``all`` (so the committed reference run
  keeps its agents): the observation-only predictive law of :mod:`agents.predictive`, and the
  learned rows' earlier policies under names ending ``-v0`` (``ppo-v0``: the default learned row
  before the v1 policies, ``f3r_train``'s PPO, loaded by :class:`agents.zoo.ZooAgent` from its zoo-layout
  copy ``agents/policies/ppo_v0``, acting as the earlier ``agents.ppo.PPOAgent`` did, bit for bit), the
  others' factories unchanged.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from agents.base import Agent, load_agent

__all__ = ["Named", "NAMED", "TRACKS", "GROUPS", "names", "factory", "make"]

TRACKS = ("ideal", "realistic", "margins")
"""The benchmark's tracks; an agent acts on all of them unless its entry says otherwise."""
GROUPS = ("default", "learned", "extra")


@dataclasses.dataclass(frozen=True)
class Named:
    """One named agent.

    Attributes:
        factory: its import path ``"module:Factory"`` (a class or a function returning an
            :class:`agents.base.Agent`, called with no arguments).
        group: the set it belongs to (:data:`GROUPS`; module docstring).
        tracks: the benchmark tracks it acts on (:data:`TRACKS`).
        about: what it is, in a line.
    """

    factory: str
    group: str
    about: str
    tracks: tuple[str, ...] = TRACKS

    def __post_init__(self):
        if self.group not in GROUPS:
            raise ValueError(f"group must be one of {', '.join(GROUPS)}, got {self.group!r}")
        if not self.tracks or any(track not in TRACKS for track in self.tracks):
            raise ValueError(f"tracks must be a non-empty subset of {', '.join(TRACKS)}, got {self.tracks!r}")
        module, sep, attribute = self.factory.partition(":")
        if not (module and sep and attribute):
            raise ValueError(f"factory must be 'module:Factory', got {self.factory!r}")


NAMED: dict[str, Named] = {
    "pd": Named("agents.pd:searching_pd", "default", "the seed's decoupled PD law with the scripted search"),
    "pointing": Named("agents.pointing:PointingController", "default",
                      "the model-based pointing controller (privileged: reads the simulator state)"),
    "proportional": Named("agents.proportional:searching_proportional", "default",
                          "the proportional law on the camera-rate layer with the scripted search"),
    "ppo": Named("agents.zoo:searching_zoo_camera_rate", "default",
                 "rl-zoo3 PPO of Floating3RCameraRate-v1 (hyperparams/ppo.yml) with the scripted search"),
    "zoo-torque": Named("agents.zoo:searching_zoo_torque_v1", "learned",
                        "rl-zoo3 PPO of Floating3R-v1 (the torque interface) with the scripted search"),
    "zoo-joint-rate": Named("agents.zoo:searching_zoo_joint_rate_v1", "learned",
                            "rl-zoo3 PPO of Floating3RJointRate-v1 with the scripted search"),
    "zoo-realistic": Named("agents.zoo:realistic_agent", "learned",
                           "the domain-randomised realistic-track policy; it reads the camera sensor's 17 values, "
                           "which neither the ideal track nor the margins give", tracks=("realistic",)),
    "predictive": Named("agents.predictive:searching_predictive", "extra",
                        "the observation-only predictive law (latency-compensating Kalman filter, Smith predictor, "
                        "feed-forward of the target's motion; it runs the scripted search itself)"),
    "ppo-v0": Named("agents.zoo:searching_ppo_v0", "extra",
                    "the earlier default learned row: f3r_train's PPO of Floating3RCameraRate-v0 (the camera-rate "
                    "interface; agents/policies/ppo_v0) with the scripted search"),
    "zoo-torque-v0": Named("agents.zoo:searching_zoo_torque", "extra",
                           "rl-zoo3 PPO of Floating3R-v0 (the torque interface) with the scripted search"),
    "zoo-joint-rate-v0": Named("agents.zoo:searching_zoo_joint_rate", "extra",
                               "rl-zoo3 PPO of Floating3RJointRate-v0 with the scripted search"),
}
"""Every named agent, in the order the benchmark lists them."""


def names(group: str | None = None) -> list[str]:
    """The names of ``group`` (all names if None), in :data:`NAMED`'s order."""
    if group is not None and group not in GROUPS:
        raise ValueError(f"group must be one of {', '.join(GROUPS)}, got {group!r}")
    return [name for name, entry in NAMED.items() if group is None or entry.group == group]


def _entry(name: str) -> Named:
    try:
        return NAMED[name]
    except KeyError:
        raise ValueError(f"unknown agent {name!r}: the named agents are {', '.join(NAMED)}") from None


def factory(name: str) -> str:
    """The import path of the agent named ``name`` (ValueError naming the known ones if unknown)."""
    return _entry(name).factory


def make(name: str, **kwargs: Any) -> Agent:
    """The agent named ``name``, built by its factory with ``kwargs``."""
    return load_agent(_entry(name).factory, **kwargs)


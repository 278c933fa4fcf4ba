"""A benchmark run's configuration: the agents, the scenarios, the episodes, the limits of each setting.

Agents are looked up by name in :mod:`agents.registry` (import paths, imported in the worker
processes; :data:`KNOWN_AGENTS`) or given as ``module:Factory`` (optionally ``label=module:Factory``); the
factory is called with no arguments and must return an :class:`agents.base.Agent`
(:func:`agents.base.load_agent`, which also finds modules in the working directory).

The default run: :data:`DEFAULT_EPISODES` episodes per random scenario of the ideal track,
:data:`DEFAULT_REALISTIC_EPISODES` per scenario of the realistic track and
:data:`DEFAULT_MARGIN_EPISODES` per setting of the margin sweeps; ``--reference``:
:data:`REFERENCE_EPISODES`; ``--full``: :data:`FULL_EPISODES`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from pathlib import Path

from agents import registry
from f3r_bench.scenarios import CAMERA_SWEEPS, ScenarioSpec, margin_scenarios
from f3r_eval.seeds import BENCHMARK_BLOCK, BENCHMARK_START

__all__ = ["Config", "DEFAULT_AGENTS", "LEARNED_AGENTS", "EXTRA_AGENTS", "KNOWN_AGENTS", "AGENT_SETS", "AGENT_TRACKS",
           "DEFAULT_EPISODES", "DEFAULT_REALISTIC_EPISODES", "DEFAULT_MARGIN_EPISODES", "DEFAULT_CAMERA_MARGIN_EPISODES",
           "REFERENCE_EPISODES",
           "FULL_EPISODES", "DEFAULT_OUT", "DEFAULT_BOOTSTRAP", "EPISODES_RANGE", "WORKERS_RANGE", "BOOTSTRAP_RANGE",
           "reference_folder", "parse_agents"]

DEFAULT_AGENTS: dict[str, str] = {name: registry.factory(name) for name in registry.names("default")}
"""The agents a run uses when none are named: label -> import path ``module:Factory``
(:mod:`agents.registry`'s ``"default"`` set)."""

LEARNED_AGENTS: dict[str, str] = {name: registry.factory(name) for name in registry.names("learned")}
"""Named agents outside the default run that ``--agents all`` and the reference run add
(:mod:`agents.registry`'s ``"learned"`` set)."""

EXTRA_AGENTS: dict[str, str] = {name: registry.factory(name) for name in registry.names("extra")}
"""Named agents only by name, in neither ``default`` nor ``all`` (:mod:`agents.registry`'s
``"extra"`` set), so the committed reference run keeps its agents."""

AGENT_TRACKS: dict[str, tuple[str, ...]] = {entry.factory: entry.tracks for entry in registry.NAMED.values()
                                            if entry.tracks != registry.TRACKS}
"""The tracks an agent acts on, by import path, for the named agents that cannot act on every one
(any other: ``"ideal"``, ``"realistic"`` and ``"margins"``; :attr:`agents.registry.Named.tracks`)."""

KNOWN_AGENTS: dict[str, str] = {**DEFAULT_AGENTS, **LEARNED_AGENTS, **EXTRA_AGENTS}

AGENT_SETS: dict[str, list[str]] = {"default": list(DEFAULT_AGENTS), "all": [*DEFAULT_AGENTS, *LEARNED_AGENTS]}
"""Names for several agents at once in ``--agents``."""

DEFAULT_EPISODES = 10
"""Episodes per random scenario of the ideal track by default: with the realistic track's
:data:`DEFAULT_REALISTIC_EPISODES` and the margins' :data:`DEFAULT_MARGIN_EPISODES`, sized so that
``python benchmark.py`` finishes in minutes on 2 cores (its wall time is in each report); the committed
reference run (``results/``) is larger (:data:`REFERENCE_EPISODES`)."""
DEFAULT_REALISTIC_EPISODES = 10
DEFAULT_MARGIN_EPISODES = 8
DEFAULT_CAMERA_MARGIN_EPISODES = 5
"""Episodes per setting of the camera arm's margin sweeps (latency, frame rate, target speed) in
the default run, fewer than the ideal arm's :data:`DEFAULT_MARGIN_EPISODES` (a camera episode
costs more), so that the default run stays minutes long; ``--reference``, ``--full`` and an
explicit ``--margin-episodes`` give every sweep the same number."""
REFERENCE_EPISODES = {"ideal": 40, "realistic": 40, "margins": 20}
"""``--reference``: episodes per random scenario of each track and per margin setting (with every
agent of ``AGENT_SETS["all"]``): the committed run the README quotes."""
FULL_EPISODES = {"ideal": 100, "realistic": 100, "margins": 40}
"""``--full``: episodes per random scenario of each track and per margin setting."""
DEFAULT_BOOTSTRAP = 2000
DEFAULT_OUT = Path("runs") / "benchmark"
"""Where a run writes unless told otherwise (relative to the working directory; git-ignored)."""

EPISODES_RANGE = (1, BENCHMARK_BLOCK)
"""Episodes per random scenario: at least one, at most one seed block."""
WORKERS_RANGE = (1, 256)
BOOTSTRAP_RANGE = (100, 1_000_000)
"""Bootstrap resamples per confidence interval: fewer than 100 give no usable 95 % interval."""


def reference_folder() -> Path:
    """The committed reference run's folder, ``results/`` of the source checkout this package
    lives in (what the README quotes); RuntimeError outside a checkout (an installed wheel)."""
    root = Path(__file__).resolve().parent.parent
    if not ((root / "pyproject.toml").is_file() and (root / "results").is_dir()):
        raise RuntimeError(f"--reference writes the results/ folder of a source checkout; {root} is not one "
                           "(give --out instead)")
    return root / "results"


@dataclasses.dataclass
class Config:
    """A benchmark run.

    Attributes:
        agents: (label, import path) pairs.
        scenarios: the scenarios to run (either track's).
        episodes: episodes per random scenario of the ideal track (the seed examples have one each).
        realistic_episodes: episodes per scenario of the realistic track.
        margins: run the margin sweeps (:func:`f3r_bench.scenarios.margin_scenarios`).
        margin_episodes: episodes per setting of the margin sweeps.
        camera_margin_episodes: episodes per setting of the camera arm's margin sweeps
            (:data:`f3r_bench.scenarios.CAMERA_SWEEPS`); None: ``margin_episodes``.
        out: output folder (``benchmark.md``, ``benchmark.json``, ``figures/``).
        replace: replace a report already in ``out`` (False: such a folder is refused,
            :func:`f3r_bench.output.check_no_report`).
        workers: worker processes (1 = run in this process).
        base_seed: first benchmark seed.
        figures: draw the figures.
        frames: render the eye-camera frame strip (one episode per agent).
        progress: show a progress bar.
        bootstrap: bootstrap resamples per confidence interval.
        command: the command line, for the report.
    """

    agents: list[tuple[str, str]]
    scenarios: list[ScenarioSpec]
    episodes: int = DEFAULT_EPISODES
    realistic_episodes: int = DEFAULT_REALISTIC_EPISODES
    margins: bool = False
    margin_episodes: int = DEFAULT_MARGIN_EPISODES
    camera_margin_episodes: int | None = None
    out: Path = DEFAULT_OUT
    replace: bool = False
    workers: int = 2
    base_seed: int = BENCHMARK_START
    figures: bool = True
    frames: bool = True
    progress: bool = True
    bootstrap: int = DEFAULT_BOOTSTRAP
    command: str = "python benchmark.py"

    @staticmethod
    def acts_on(agent_spec: str, track: str) -> bool:
        """Whether the agent of import path ``agent_spec`` runs on ``track`` (:data:`AGENT_TRACKS`)."""
        return track in AGENT_TRACKS.get(agent_spec, registry.TRACKS)

    def episodes_of(self, spec: ScenarioSpec) -> int:
        """Episodes of ``spec`` in this run (its own fixed number, or its track's)."""
        if spec.episodes is not None:
            return spec.episodes
        if spec.track == "margins" and spec.sweep is not None and spec.sweep[0] in CAMERA_SWEEPS:
            return self.margin_episodes if self.camera_margin_episodes is None else self.camera_margin_episodes
        return {"realistic": self.realistic_episodes, "margins": self.margin_episodes}.get(spec.track, self.episodes)

    def all_scenarios(self) -> list[ScenarioSpec]:
        """The scenarios, then the margin sweeps' settings if asked for."""
        return list(self.scenarios) + (list(margin_scenarios()) if self.margins else [])


def parse_agents(items: Iterable[str]) -> list[tuple[str, str]]:
    """``["pd", "mine=pkg.mod:Cls", "pkg.mod:Other"]`` -> (label, import path) pairs (a set name of
    :data:`AGENT_SETS` stands for its agents); ValueError for an unknown name, a label given twice,
    or none."""
    agents: list[tuple[str, str]] = []
    for item in items:
        item = item.strip()
        if not item:
            continue
        label, sep, spec = item.partition("=")
        if not sep:
            label, spec = item, item
        if not sep and spec in AGENT_SETS:
            for name in AGENT_SETS[spec]:
                if any(name == existing for existing, _ in agents):
                    raise ValueError(f"agent label {name!r} given twice")
                agents.append((name, KNOWN_AGENTS[name]))
            continue
        if spec in KNOWN_AGENTS:
            spec = KNOWN_AGENTS[spec]
        elif ":" not in spec:
            raise ValueError(f"unknown agent {spec!r}: give a named agent ({', '.join(KNOWN_AGENTS)}), a set "
                             f"({', '.join(AGENT_SETS)}) or an import path 'module:Factory'")
        if not sep and ":" in label:
            label = label.rpartition(":")[2]
        if any(label == existing for existing, _ in agents):
            raise ValueError(f"agent label {label!r} given twice")
        agents.append((label, spec))
    if not agents:
        raise ValueError("no agents given")
    return agents

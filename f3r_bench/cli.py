"""Benchmark: learned (PPO) against classical pointing on Floating3R, ideal and realistic tracks.

Runs every agent on two tracks of scenarios (the ideal env, and the realistic camera arm of
``Floating3RCamera-v0``) and the margin sweeps (command delay and torque saturation on the ideal
arm; the camera's latency and frame rate and the target's speed on the camera arm), episodes in
parallel, compares the agents pair by pair on the same episodes (and each learned agent with the
best observation-only classical law of each realistic scenario and margin setting), and writes a
report a person can look at: ``benchmark.md`` (tables), ``benchmark.json`` (the same numbers, plus every episode) and
``figures/``, in ``runs/benchmark/`` (git-ignored) unless ``--out`` names another folder;
``--reference`` refreshes the committed reference run in ``results/`` (what the README quotes)::

    python benchmark.py                          # the default run (both tracks, the margins, the default agents)
    python benchmark.py --agents all             # with the zoo-trained learned agents too
    python benchmark.py --full                   # the full size (100 episodes per scenario, 40 per margin setting)
    python benchmark.py --list                   # scenarios and named agents
    python benchmark.py --scenarios realistic --realistic-episodes 50
    python benchmark.py --episodes 100 --scenarios acquisition,tumbling --agents pd,ppo
    python benchmark.py --agents pd,mine=my_package.my_module:MyAgent --out /tmp/bench
    python benchmark.py --ray auto               # the episodes on the Ray cluster of this machine (docs/cluster.md)

(``floating3r-benchmark`` is the same command, installed.) Agents are names, sets or
``[label=]module:Factory`` (:mod:`f3r_bench.config`; ``--agents`` and ``--scenarios`` may be given
several times, each adding to the list); an agent that cannot be built, raises, or returns an
invalid action is reported as failed for the episodes concerned and the rest is still written.
Seeds: :mod:`f3r_bench.scenarios`; metrics: :mod:`f3r_eval.metrics`.

The default folder ``runs/benchmark/`` holds the latest default run: a run there replaces the
report of the one before (the last line says so), as ``--reference`` refreshes ``results/``. Any
other ``--out`` that already holds a report is refused unless ``--force`` is given: a named
folder's report is not replaced without a word.

Exit status: 0; 1 if an agent never loaded (its import or factory failed: one line on stderr per
agent, naming it and why; the report is written, with its episodes failed), if the agents were not
given the same episodes (the report says where), or with ``--strict`` if an episode failed or
diverged; 2 for a refused command line or output folder (one line on stderr, before any episode
runs: among them a folder that already holds a report, without ``--force``) or a report that could
not be written; 130 when interrupted by Ctrl-C, SIGINT or SIGTERM (also when started in the
background, where the shell leaves SIGINT ignored): the worker processes are stopped, nothing is
written and the folder's lock is released, with one line on stderr.

``--ray [ADDRESS]`` runs the same tasks, with the same seeds, as Ray tasks
(:mod:`f3r_bench.ray_pool`, docs/cluster.md): on the cluster at ADDRESS (``auto``: the one this
machine joined with ``ray start``), or without one on a Ray of ``--workers`` CPUs started here
for the run. The report is the same but for its timing and ``meta.ray``. Without Ray installed
(the ``cluster`` extra), or when Ray cannot be started or reached, it is one line on stderr and
exit 2, before any episode runs. A task whose Ray worker dies is run again, and fails its own
episodes if it dies every time; Ctrl-C, SIGINT and SIGTERM cancel the tasks still running and
shut Ray down (a local Ray ends with the run) before exit 130.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from pathlib import Path

from f3r_bench.config import (
    AGENT_SETS,
    BOOTSTRAP_RANGE,
    DEFAULT_AGENTS,
    DEFAULT_BOOTSTRAP,
    DEFAULT_CAMERA_MARGIN_EPISODES,
    DEFAULT_EPISODES,
    DEFAULT_MARGIN_EPISODES,
    DEFAULT_OUT,
    DEFAULT_REALISTIC_EPISODES,
    EPISODES_RANGE,
    FULL_EPISODES,
    KNOWN_AGENTS,
    REFERENCE_EPISODES,
    WORKERS_RANGE,
    Config,
    parse_agents,
    reference_folder,
)
from f3r_bench.output import OutputError, holds_report
from f3r_bench.ray_pool import EXTRA_HINT
from f3r_bench.ray_pool import LOCAL as LOCAL_RAY
from f3r_bench.ray_pool import available as ray_available
from f3r_bench.scenarios import BENCHMARK_SCENARIOS, margin_scenarios, parse_scenarios
from f3r_eval.cli import ArgumentParser, fail, int_in
from f3r_eval.seeds import BENCHMARK_START

__all__ = ["main", "build_parser", "program"]

PROG = "benchmark.py"
"""The command's name when it cannot be told from how it was run (``main`` called from Python)."""
INSTALLED = "floating3r-benchmark"


def program() -> str:
    """The name the command was run by, for its usage line and messages: ``benchmark.py``
    (``python benchmark.py``) or ``floating3r-benchmark`` (the installed command); :data:`PROG`
    otherwise (``main`` called from Python, e.g. the tests)."""
    name = os.path.basename(sys.argv[0]) if sys.argv and sys.argv[0] else ""
    return INSTALLED if name.startswith(INSTALLED) else PROG


def _split(values: Sequence[str] | None) -> list[str]:
    return [part for value in values or () for part in value.split(",")]


class _Extend(argparse.Action):
    """``nargs="+"`` whose every use adds to the list (``--agents pd --agents pointing``: both);
    the first use replaces the default."""

    def __call__(self, parser, namespace, values, option_string=None):
        items = getattr(namespace, self.dest, None)
        items = [] if items is None or items is self.default else items
        setattr(namespace, self.dest, [*items, *values])


def build_parser(prog: str | None = None) -> argparse.ArgumentParser:
    """The options; ``prog`` names the command in its usage line and messages (default: :func:`program`)."""
    parser = ArgumentParser(prog=prog or program(), description=__doc__.split("\n\n")[0],
                            formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--scenarios", nargs="+", action=_Extend, default=["all"],
                        help="scenario names (comma- or space-separated), a track ('ideal', 'realistic') or 'all'; "
                             "see --list")
    parser.add_argument("--episodes", type=int_in(*EPISODES_RANGE), default=None,
                        help=f"episodes per random scenario of the ideal track, in [{EPISODES_RANGE[0]}, "
                             f"{EPISODES_RANGE[1]}] (the seed examples have one each; default {DEFAULT_EPISODES}, "
                             f"--full {FULL_EPISODES['ideal']})")
    parser.add_argument("--realistic-episodes", type=int_in(*EPISODES_RANGE), default=None,
                        help=f"episodes per scenario of the realistic track, in [{EPISODES_RANGE[0]}, "
                             f"{EPISODES_RANGE[1]}] (default {DEFAULT_REALISTIC_EPISODES}, --full "
                             f"{FULL_EPISODES['realistic']})")
    parser.add_argument("--margin-episodes", type=int_in(*EPISODES_RANGE), default=None,
                        help=f"episodes per setting of the margin sweeps, in [{EPISODES_RANGE[0]}, "
                             f"{EPISODES_RANGE[1]}] (default {DEFAULT_MARGIN_EPISODES}, and "
                             f"{DEFAULT_CAMERA_MARGIN_EPISODES} on the camera arm's sweeps; given, every sweep's; "
                             f"--full {FULL_EPISODES['margins']})")
    parser.add_argument("--full", action="store_true",
                        help="the full size: more episodes everywhere (explicit --*episodes options still win)")
    parser.add_argument("--margins", action=argparse.BooleanOptionalAction, default=None,
                        help="run the margin sweeps (default: with the default --scenarios only)")
    parser.add_argument("--agents", nargs="+", action=_Extend, default=None,
                        help=f"agent names ({', '.join(KNOWN_AGENTS)}), sets ({', '.join(AGENT_SETS)}), "
                             "'module:Factory' or 'label=module:Factory' (default: 'default', with --reference 'all')")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT,
                        help="output folder (relative paths: from the working directory); one that already holds "
                             "a report is refused without --force, except the default folder (it keeps the latest "
                             "default run)")
    parser.add_argument("--force", action="store_true",
                        help="replace the report already in --out")
    parser.add_argument("--reference", action="store_true",
                        help="the committed reference run: every agent ('all'), the reference size "
                             f"({REFERENCE_EPISODES['ideal']}, {REFERENCE_EPISODES['realistic']} and "
                             f"{REFERENCE_EPISODES['margins']} episodes; explicit options still win), into the "
                             "checkout's results/ folder (not with --out)")
    parser.add_argument("--workers", type=int_in(*WORKERS_RANGE), default=max(1, min(2, os.cpu_count() or 1)),
                        help=f"worker processes, in [{WORKERS_RANGE[0]}, {WORKERS_RANGE[1]}] (1: run in this process)")
    parser.add_argument("--ray", nargs="?", const=LOCAL_RAY, default=None, metavar="ADDRESS",
                        help="run the episodes as Ray tasks (the same tasks and seeds, so the same report): ADDRESS "
                             "as for ray.init ('auto': the cluster this machine joined with 'ray start'; "
                             "'ray://HOST:10001'); without one, a Ray of --workers CPUs started on this machine for "
                             f"the run. Needs the cluster extra ({EXTRA_HINT}); docs/cluster.md")
    parser.add_argument("--base-seed", type=int_in(0, 2**32 - 1), default=BENCHMARK_START,
                        help=f"first benchmark seed (keep >= {BENCHMARK_START:_}: below, it overlaps training, "
                             "evaluation and tuning seeds)")
    parser.add_argument("--bootstrap", type=int_in(*BOOTSTRAP_RANGE), default=DEFAULT_BOOTSTRAP,
                        help=f"bootstrap resamples per confidence interval, in [{BOOTSTRAP_RANGE[0]}, "
                             f"{BOOTSTRAP_RANGE[1]}]")
    parser.add_argument("--no-figures", action="store_true", help="skip the plots")
    parser.add_argument("--no-frames", action="store_true", help="skip the eye-camera frame strip")
    parser.add_argument("--quiet", action="store_true", help="no progress bar and no table on stdout")
    parser.add_argument("--strict", action="store_true", help="exit with status 1 if any episode failed or diverged")
    parser.add_argument("--list", action="store_true", help="list the scenarios and named agents, then exit")
    return parser


@contextlib.contextmanager
def _stopped_by_signals() -> Iterator[list[int]]:
    """A block that SIGINT and SIGTERM stop cleanly, as Ctrl-C does: the first raises
    KeyboardInterrupt (so the worker processes are stopped and the folder's lock released on the
    way out), and any further one is ignored until the block is left. SIGINT too where it was
    inherited ignored (a run started in the background with ``&`` or ``nohup``), as ``train.py``
    does. Yields the list of the signals received. Outside the main thread (no signal handlers
    there) the block runs as it is."""
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return

    def on_signal(signum, frame):
        received.append(signum)
        for sig in previous:  # a second signal must not break the stop half-way
            signal.signal(sig, signal.SIG_IGN)
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield received
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (module docstring); returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    prog = parser.prog
    if args.list:
        for k, spec in enumerate(BENCHMARK_SCENARIOS):
            print(f"{k:2d}  {spec.track:9s} {spec.name:16s} {spec.description}")
        for spec in margin_scenarios():
            print(f"    margins   {spec.name:16s} {spec.description}")
        for label, spec in KNOWN_AGENTS.items():
            print(f"agent {label:14s} {spec}{'' if label in DEFAULT_AGENTS else '  (not in the default run)'}")
        return 0
    if args.reference and args.out != DEFAULT_OUT:
        parser.error("--reference writes results/; give it or --out, not both")
    if args.ray is not None and not args.ray.strip():
        parser.error("--ray: give a Ray address ('auto', 'ray://HOST:10001') or none (a local Ray)")
    command = "python benchmark.py" if prog == PROG else prog
    try:
        out = reference_folder() if args.reference else args.out
        sizes = (FULL_EPISODES if args.full else REFERENCE_EPISODES if args.reference else
                 {"ideal": DEFAULT_EPISODES, "realistic": DEFAULT_REALISTIC_EPISODES, "margins": DEFAULT_MARGIN_EPISODES})
        agents = args.agents or (["all"] if args.reference else ["default"])
        config = Config(agents=parse_agents(_split(agents)), scenarios=parse_scenarios(_split(args.scenarios)),
                        episodes=args.episodes or sizes["ideal"],
                        realistic_episodes=args.realistic_episodes or sizes["realistic"],
                        margins=args.scenarios == ["all"] if args.margins is None else args.margins,
                        margin_episodes=args.margin_episodes or sizes["margins"],
                        camera_margin_episodes=args.margin_episodes or (
                            DEFAULT_CAMERA_MARGIN_EPISODES if not (args.full or args.reference) else None),
                        out=out, replace=args.force or args.reference or Path(out).resolve() == DEFAULT_OUT.resolve(),
                        workers=args.workers, base_seed=args.base_seed,
                        figures=not args.no_figures, frames=not args.no_frames, progress=not args.quiet,
                        bootstrap=args.bootstrap,
                        command=" ".join([command, *(argv if argv is not None else sys.argv[1:])]))
    except (ValueError, RuntimeError) as error:
        parser.error(str(error))
    if args.base_seed < BENCHMARK_START:
        print(f"warning: --base-seed {args.base_seed} < {BENCHMARK_START:_} overlaps training, evaluation and "
              "tuning seeds", file=sys.stderr)

    if args.ray is not None and not ray_available():
        return fail(prog, f"--ray needs Ray, which is not installed: {EXTRA_HINT} (the 'cluster' extra)")

    from f3r_bench.ray_pool import ClusterError
    from f3r_bench.report import render_markdown
    from f3r_bench.run import run_benchmark  # numpy, the env and the agents' modules come in here

    replacing = holds_report(config.out)
    with _stopped_by_signals() as received:
        try:
            report = run_benchmark(config) if args.ray is None else run_benchmark(config, ray=args.ray)
        except OutputError as error:
            return fail(prog, str(error))
        except ClusterError as error:  # before any episode ran
            return fail(prog, f"{error}; nothing was written")
        except OSError as error:  # writing the report (the episodes ran; nothing was written)
            return fail(prog, f"could not write the report to {config.out}: {error.strerror or error}; nothing was "
                        "written (any previous report there is unchanged)")
        except KeyboardInterrupt:
            by = f" by {signal.Signals(received[0]).name}" if received else ""
            print(f"{prog}: interrupted{by}; nothing written to {config.out}", file=sys.stderr)
            return 130
    if not args.quiet:
        print(render_markdown(report).split("\n## Figures")[0].split("\n## Definitions")[0])
    out = Path(config.out)
    print(f"wrote {out / 'benchmark.md'}, {out / 'benchmark.json'} and "
          f"{len(report['figures'])} figure(s) in {report['meta']['wall_s']:.1f} s (wall time)"
          + ("; the previous report there was replaced" if replacing else ""))
    status = 0
    for label, info in report["agents"].items():
        if not info["loaded"] and info["load_error"]:
            print(f"{prog}: error: agent {label} never loaded, every one of its episodes failed: "
                  f"{' '.join(str(info['load_error']).split())}", file=sys.stderr)
            status = 1
    for note in report["notes"]:
        if note.startswith("unequal episodes"):
            print(f"{prog}: error: {note}", file=sys.stderr)
            return 1
    if args.strict and any(row["failed"] or row["diverged"] for row in report["results"]):
        return 1
    return status

"""The ``train.py`` / ``floating3r-train`` command line: :func:`main`.

An error the user can cause (an option out of range, a recipe entry out of range, a path that
cannot be written, a damaged checkpoint, a run directory in use, a full disk) is printed as one
line, ``<prog>: error: ...``, with exit status 2 and no traceback; Ctrl-C or SIGTERM saves the
model and exits with 130.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from f3r_eval import seeds
from f3r_train.config import SEED_RULE, Config, UsageError, build_parser

__all__ = ["main", "DESCRIPTION"]

DESCRIPTION = f"""\
Train a Floating3R pointing policy with rl-baselines3-zoo's recipe files (the project's one
learning path; Stable-Baselines3 / sb3-contrib algorithms).

python train.py trains the env id --env (default Floating3RCameraRate-v1) with the entry of
hyperparams/<algo>.yml keyed by it, as python -m rl_zoo3.train --conf-file does (the same
wrappers, normalization, schedules and seeding); --hyperparams key:value overrides entries for
one run. A run writes to runs/<env>__<algo>__<seed>__<time>/:

    final/<env>.zip, final/<env>/{{config.yml,args.yml,vecnormalize.pkl}}   the trained run, zoo layout
    checkpoints/<steps>_steps/   best/   latest/   interrupted/          the same layout
    evaluations.npz, progress.csv, tb/, *.monitor.csv               evaluation, SB3 logger, TensorBoard
    run_info.json                                                   command, versions, machine, times

Each model folder loads with agents.zoo.ZooAgent (python benchmark.py --agents my:Agent, or
ZooAgent("runs/.../final/<env>.zip")) and with rl-zoo3's own tools. A fresh run refuses a
non-empty run directory, and a run directory is claimed by one run at a time (.train.lock,
released when the run ends, however it ends). Every model folder is written whole in a temporary
folder and moved into place by renames, the old one moved aside first, so a crash leaves the old
folder or the new one.

Seeds: training env i starts from reset seed seed + i (SB3's and the zoo's convention); the
periodic evaluation uses the fixed seeds {seeds.EVALUATION.start:_} .. on the default task, the
policy loaded as a user loads it. Seed rule: {SEED_RULE}.

Ctrl-C or SIGTERM saves interrupted/ before exiting with status 130 (a second signal during that
save is ignored until it is done). --resume <checkpoints/<steps>_steps/<env>.zip> continues a run
with its step count, normalization statistics, optimizer state and learning-rate schedule; it
keeps the checkpoint's recipe (a different one is refused) and --n-timesteps gives the new total;
an off-policy algorithm's (SAC's) replay buffer is not kept with a checkpoint: it restarts empty.

The shipped policies are made with --export (a folder in agents/policies/ and its record JSON):

    python train.py --env Floating3RCameraRate-v1 --export agents/policies/zoo_ppo_camera_rate_v1

The options of the earlier train.py (--n-steps, --action-mode, ...) are refused with where their
value lives now: a recipe key (--hyperparams, --conf-file) or an env id.
"""


PROG = "train.py"
"""The command's name when it cannot be told from how it was run (``main`` called from Python)."""


def _program() -> str:
    """The name the command was run by, for its usage line and messages: ``train.py``,
    ``floating3r-train`` (installed) or ``python -m f3r_train``; :data:`PROG` otherwise (``main``
    called from Python, e.g. the tests)."""
    path = Path(sys.argv[0]) if sys.argv and sys.argv[0] else Path()
    if path.name == "__main__.py" and path.parent.name == "f3r_train":
        return "python -m f3r_train"
    return "floating3r-train" if path.name.startswith("floating3r-train") else PROG


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the options, train; returns 0, or exits with 2 (a usage error) or 130 (interrupted)."""
    parser = build_parser(DESCRIPTION, prog=_program())
    args = parser.parse_args(argv)
    from f3r_train.run import train  # torch and SB3 come in here, after the options are checked

    try:
        train(Config(**vars(args)))
    except UsageError as error:
        parser.exit(2, f"{parser.prog}: error: {' '.join(str(error).split())}\n")
    except OSError as error:  # a folder that cannot be written, a full disk: nothing is left half-written
        where = f" ({error.filename})" if error.filename else ""
        parser.exit(2, f"{parser.prog}: error: {' '.join(str(error.strerror or error).split())}{where}\n")
    except KeyboardInterrupt:  # Ctrl-C outside the training loop (which saves, then exits 130 itself)
        parser.exit(130, f"{parser.prog}: interrupted (the files written so far are whole)\n")
    return 0

"""The ``train.py`` / ``floating3r-train`` command line: :func:`main`.

An error the user can cause (an option out of range, a path that cannot be written, a damaged
checkpoint, a run directory in use, a full disk) is printed as one line, ``<prog>: error: ...``,
with exit status 2 and no traceback; Ctrl-C or SIGTERM saves the model and exits with 130.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path

from f3r_eval import seeds
from f3r_train.config import SEED_RULE, Config, UsageError, build_parser

__all__ = ["main", "DESCRIPTION"]

DESCRIPTION = f"""\
Train a PPO pointing policy on Floating3R (Stable-Baselines3; MlpPolicy, or its centred variant
agents.ppo_policy.CentredMlpPolicy for the default camera_rate interface).

python train.py trains with the hyperparameters of agents/ppo_hyperparams.py for the env id
(rl-baselines3-zoo style); every option below overrides its entry. A run writes to
runs/<env>__<exp>__<seed>__<time>/:

    final_model.zip, final_model_vecnormalize.pkl   the policy and its normalization statistics
    checkpoints/ppo_<steps>_steps.zip (+ _vecnormalize.pkl)   periodic
    best_model.zip (+ _vecnormalize.pkl)            best periodic evaluation (success, then error)
    evaluations.npz, progress.csv, tb/              evaluation log, SB3 logger, TensorBoard
    config.json, run_info.json                      the resolved config; command, versions, times

A fresh run refuses a non-empty run directory, and a run directory is claimed by one run at a
time (.train.lock, released when the run ends, however it ends). Every file above but the
logs is written to a temporary file, flushed to disk and moved into place with os.replace; a model
moves in after its statistics, the old pair moved aside first, so a crash leaves the old pair or
the new one.

Seeds: training env i starts from reset seed seed + i (SB3's convention) and then continues its own
random stream; the periodic evaluation uses the fixed seeds {seeds.EVALUATION.start:_} .. on the default task (no
shaping). Seed rule: {SEED_RULE}.

Ctrl-C or SIGTERM saves interrupted_model.zip (+ statistics) before exiting with status 130 (a
second signal during that save is ignored until it is done). --resume <checkpoint.zip> continues a
run with its step count, normalization statistics, optimizer state, policy interface (action mode,
rate_max, fine_scale) and PPO settings: options that would change those are refused; the run
length, learning rate, seed, envs and env keywords may be given. An invalid option, path or
checkpoint is refused before anything is written (exit status 2, one line).

The shipped policy is reproduced in two steps (the second adds the held-out evaluation to the JSON):

    python train.py --export agents/policies/ppo_floating3r.zip && python -m agents.ppo --document

--export merges the run's information into an existing JSON beside the .zip, keeping the entries
that python -m agents.ppo --document wrote (they describe the previous policy until it is rerun).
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

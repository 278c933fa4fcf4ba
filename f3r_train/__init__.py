"""Training for Floating3R: the logic behind ``train.py`` and ``floating3r-train``, rl-zoo3's
recipe files run with what a long run needs around them (the project's one learning path).

- :mod:`f3r_train.config`: the options (:class:`~f3r_train.config.Config`), the recipe they select
  and their checks;
- :mod:`f3r_train.run`: :func:`~f3r_train.run.train`, one run into one run directory;
- :mod:`f3r_train.rundir`: the run directory's claim (one run at a time);
- :mod:`f3r_train.checkpoints`: every kept model a run folder in the zoo's layout, written as one set;
- :mod:`f3r_train.callbacks`: checkpoints, first actions, the periodic evaluation (SB3 callbacks);
- :mod:`f3r_train.cli`: the command line (:func:`~f3r_train.cli.main`).

Importing this package does not import torch (it comes in when a run starts).
"""

from f3r_train.config import Config, UsageError

__all__ = ["Config", "UsageError", "train"]


def train(config: Config):
    """:func:`f3r_train.run.train` (imported on first use)."""
    from f3r_train.run import train as run

    return run(config)

"""How Floating3R's episodes are judged, on which episodes, and how a measurement is kept.

Modules:

- :mod:`f3r_eval.metrics`: the benchmark's episode metrics (success, settling time, RMS tracking
  error, control effort) as pure numpy functions of recorded trajectories, and their summaries;
- :mod:`f3r_eval.seeds`: every documented seed range (training, tuning, evaluation, held-out,
  benchmark), disjoint;
- :mod:`f3r_eval.wrappers`: the Gymnasium wrappers of the benchmark's scenarios (a base impulse,
  the nominal-model view of a mismatch scenario).

and how a measurement is kept, by every command that writes one (validation, the agents' tuning,
the benchmark, training, the scripts):

- :mod:`f3r_eval.files`: result files written atomically, and the lock that claims an output folder;
- :mod:`f3r_eval.machine`: what machine a measurement ran on;
- :mod:`f3r_eval.cli`: the commands' option parsing (one-line errors, options that name their range).

The episode driver that records the trajectories these functions read is
:func:`agents.evaluation.run_lockstep`. This package imports ``f3r_env`` and nothing above it
(``agents``, ``f3r_bench``, ``f3r_train``); ``f3r_env`` never imports it (``tests/test_layout.py``).
The old paths (``f3r_env.metrics``, ``f3r_env.seeds``, ``f3r_env.wrappers``, ``f3r_env.files``,
``f3r_env.machine``, ``f3r_env.cli``) are aliases of these modules, kept for existing imports.
"""

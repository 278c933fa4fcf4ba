"""Validation of Floating3R's simulation: MuJoCo against an independent model and the conservation laws.

Modules:

- :mod:`f3r_validate.reference`: the seed's Lagrangian model, restated in its own coordinates with
  numpy and scipy only (no MuJoCo, nothing of ``f3r_env``): the independent side of every check;
- :mod:`f3r_validate.run`: the checks (mass matrix, accelerations, trajectories, convergence,
  conservation, the seed's examples, integrator x timestep) and the command,
  ``python -m f3r_validate`` (also ``floating3r-validate`` and ``python -m f3r_env.validate``);
- :mod:`f3r_validate.report`: its verdict table, Markdown and figures.

This package imports ``f3r_env`` and ``f3r_eval`` (files, machine, command line) and nothing above
them; neither imports it (``tests/test_layout.py``). The old paths ``f3r_env.validate``,
``f3r_env.validation_report`` and ``f3r_env.reference`` are aliases of these modules, kept for
existing imports.
"""

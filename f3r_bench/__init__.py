"""The Floating3R benchmark: learned (PPO) against classical pointing (the seed's PD law, a
proportional law on the camera-rate layer, the model-based controller), on two tracks (the ideal
env and the realistic camera arm), with margin sweeps and paired statistics.

Modules, in the order the data flows:

- :mod:`f3r_bench.scenarios`: the two tracks' scenarios (:data:`~f3r_bench.scenarios.IDEAL_SCENARIOS`,
  :data:`~f3r_bench.scenarios.REALISTIC_SCENARIOS`), the margin sweeps, their seeds, the outside-view
  starts and the mismatch scenarios' perturbed parameters;
- :mod:`f3r_bench.config`: a run's configuration and the default agents;
- :mod:`f3r_bench.runner`: one episode, or a batched agent's episodes in lockstep (both through
  the one episode driver, :func:`agents.evaluation.run_lockstep`), the tasks (a margin sweep is one) and their worker processes;
  :mod:`f3r_bench.ray_pool`: the same tasks on a Ray cluster (``--ray``, the ``cluster`` extra);
- :mod:`f3r_bench.aggregate`: statistics over episodes and the fairness check;
- :mod:`f3r_bench.compare`: the paired comparisons of agents (McNemar, paired bootstrap) and the margins;
- :mod:`f3r_bench.report`: the Markdown and JSON report; :mod:`f3r_bench.figures`: the figures;
- :mod:`f3r_bench.output`: the output folder (checked first, locked, every file written at the end);
- :mod:`f3r_bench.run`: a whole run; :mod:`f3r_bench.cli`: the command line (``benchmark.py``,
  ``floating3r-benchmark``).

Importing the package sets ``MUJOCO_GL=egl`` (headless rendering of the eye camera) and one BLAS
thread per process (the worker processes are the parallelism) unless they are set already.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
del _var

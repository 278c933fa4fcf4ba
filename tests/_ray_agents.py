"""Agents that kill their Ray worker process, for tests/test_benchmark_ray.py (importable as
``_ray_agents:...`` from the working directory, as the workers find it).

The folder named by the environment variable ``RAY_DEATHS`` keeps count: each death leaves a file
there first, so the test can tell how many times a task was run."""

from __future__ import annotations

import os
import sys
from pathlib import Path

from _bench_agents import ZeroAgent  # tests/ is the working directory: on the workers' path too


def _in_a_ray_worker() -> bool:
    ray = sys.modules.get("ray")  # a Ray worker has imported it; this agent does not
    return ray is not None and ray.is_initialized() and ray._private.worker.global_worker.mode == ray.WORKER_MODE


def _die(name: str) -> None:
    if not _in_a_ray_worker():
        raise RuntimeError("this agent only dies inside a Ray worker")
    (Path(os.environ["RAY_DEATHS"]) / f"{name}-{os.getpid()}").touch()
    os._exit(3)  # as a crashing native library would: no exception, no clean-up


class DiesOnce(ZeroAgent):
    """Zero torque; the first episode it is given anywhere in the run kills its worker (only the
    first: the file ``first`` in ``RAY_DEATHS`` is claimed once). Retried, its task succeeds."""

    name = "dies-once"

    def reset(self, env=None):
        try:
            os.close(os.open(Path(os.environ["RAY_DEATHS"]) / "first", os.O_CREAT | os.O_EXCL | os.O_WRONLY))
        except FileExistsError:
            return
        _die("once")


class AlwaysDies(ZeroAgent):
    """Kills its worker on every episode: every retry of its task dies too."""

    name = "always-dies"

    def reset(self, env=None):
        _die("always")

"""The benchmark's tasks on a Ray cluster (``benchmark.py --ray [ADDRESS]``, docs/cluster.md).

The same tasks as the process pool (:func:`f3r_bench.runner.build_tasks`, the same per-episode
seeds), each one a Ray task running the same function (:func:`f3r_bench.runner.run_task`), so a
run gives the same report whichever way it ran, apart from its timing and where it ran. Ray is
the ``cluster`` extra (``pip install -e ".[cluster]"``); nothing here imports it before a Ray run.

- :func:`cluster`: ``ray.init(address)`` for the run (``"local"``: a Ray of ``workers`` CPUs on
  this machine, started and ended by the run; ``"auto"`` or ``"ray://host:10001"``: a running
  cluster), :class:`ClusterError` if that fails; ``ray.shutdown()`` when the run ends, however.
- :func:`run_phases`: the runner's phases of tasks on it. A task whose worker process dies is run
  again by Ray (:data:`MAX_RETRIES` times); one that still dies fails its own episodes
  ("worker failed"), the tasks beside it untouched. Interrupted (KeyboardInterrupt: Ctrl-C, or
  the SIGINT/SIGTERM that :mod:`f3r_bench.cli` turns into one), it cancels every task not done
  (``ray.cancel(force=True)``: their workers are killed) before raising again, and
  :func:`cluster` then shuts Ray down: a local Ray's processes all end with it.

Every node of a cluster needs the project installed (the same Python packages, and any agent
module named by ``--agents``): the tasks are sent as references to ``f3r_bench.runner.run_task``.
This module imports only the standard library until a Ray run starts (the command line reads its
constants).
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
import signal
import threading
import time
from collections.abc import Iterator
from typing import Any

__all__ = ["LOCAL", "MAX_RETRIES", "EXTRA_HINT", "RayUnavailable", "ClusterError", "available", "require", "cluster",
           "run_phases"]

LOCAL = "local"
"""``--ray`` without an address: a Ray started on this machine for the run (``ray.init(address="local")``)."""
MAX_RETRIES = 2
"""Times Ray runs a task again whose worker process died, before its episodes are failed."""
LOCAL_OBJECT_STORE = 512 * 1024**2
"""A local Ray's object store, bytes (the tasks' results pass through it; not 30 % of the memory)."""
LOCAL_NICENESS = "0"
"""A local Ray's workers' niceness (``RAY_worker_niceness``, unless set): the pool's, not Ray's 15,
which on a machine shared with other work leaves them only what that work does not take."""
WAIT_S = 0.5
"""The longest the driver waits in Ray at a time, so that its signal handlers run in between."""
EXTRA_HINT = "pip install -e \".[cluster]\""
"""How to install Ray, for the messages."""


class RayUnavailable(RuntimeError):
    """Ray is not installed (``--ray`` needs the ``cluster`` extra)."""


class ClusterError(RuntimeError):
    """Ray could not be started or reached at the address given."""


def available() -> bool:
    """Whether Ray can be imported (checked without importing it)."""
    return importlib.util.find_spec("ray") is not None


def require():
    """The ``ray`` module; :class:`RayUnavailable`, naming the extra, if it is not installed."""
    if not available():
        raise RayUnavailable(f"--ray needs Ray, which is not installed: {EXTRA_HINT} (the 'cluster' extra)")
    import ray

    return ray


@contextlib.contextmanager
def _signals_kept() -> Iterator[None]:
    """``ray.init`` installs a SIGTERM handler of its own in the driver (it exits at once): put
    back the handlers the run had (the command line's, which stop the run cleanly)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    handlers = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in handlers.items():
            if handler is not None:
                signal.signal(sig, handler)


@contextlib.contextmanager
def _environment(**values: str | None) -> Iterator[None]:
    """These environment variables for the processes a local Ray starts (the ones not set already;
    None: left alone), the process's environment as it was afterwards."""
    added = [name for name, value in values.items() if value is not None and name not in os.environ]
    for name in added:
        os.environ[name] = str(values[name])
    try:
        yield
    finally:
        for name in added:
            os.environ.pop(name, None)


@contextlib.contextmanager
def cluster(address: str = LOCAL, workers: int = 2) -> Iterator[dict[str, Any]]:
    """Ray for one run: ``address`` as for ``ray.init`` (:data:`LOCAL`: a new Ray on this machine
    with ``workers`` CPUs, no dashboard, its workers at the niceness of the pool's,
    :data:`LOCAL_NICENESS`); yields what the run ran on (``address``, ``nodes``,
    ``cpus``: the cluster's CPUs, the tasks in flight at most; ``start_s``: the seconds Ray took
    to start or connect) and shuts Ray down on the way out,
    unless Ray was already initialised in this process (then it is left as it was).
    :class:`ClusterError` if Ray cannot be started or reached."""
    ray = require()
    owned = not ray.is_initialized()
    started = time.perf_counter()
    if owned:
        options: dict[str, Any] = {"logging_level": logging.WARNING}
        if address == LOCAL:
            options.update(address=LOCAL, num_cpus=workers, include_dashboard=False,
                           object_store_memory=LOCAL_OBJECT_STORE)
        else:
            options["address"] = address
        with _signals_kept(), _environment(RAY_worker_niceness=LOCAL_NICENESS if address == LOCAL else None):
            try:
                ray.init(**options)
            except KeyboardInterrupt:
                ray.shutdown()
                raise
            except Exception as error:  # noqa: BLE001  (ConnectionError, ValueError, RuntimeError, ...)
                from agents.evaluation import describe

                ray.shutdown()
                what = "start a local Ray" if address == LOCAL else f"connect to the Ray cluster at {address}"
                raise ClusterError(f"could not {what}: {' '.join(describe(error).split())}") from error
    try:
        nodes = [node for node in ray.nodes() if node.get("Alive")]
        cpus = int(ray.cluster_resources().get("CPU", 0))
        if cpus < 1:  # no task could ever start
            raise ClusterError(f"the Ray cluster at {address} has no CPU to run the episodes on")
        yield {"address": address, "nodes": len(nodes), "cpus": cpus,
               "start_s": round(time.perf_counter() - started, 1)}
    finally:
        if owned:
            ray.shutdown()


def _result(ray, ref, task: dict[str, Any]) -> dict[str, Any]:
    """The task's result, or the task failed: by an exception out of the task ("task failed",
    as in the pool), or by its worker dying after every retry, its node lost, ... ("worker failed")."""
    from agents.evaluation import describe
    from f3r_bench import runner

    try:
        return ray.get(ref)
    except ray.exceptions.RayTaskError as error:
        cause = getattr(error, "cause", None)
        return runner._failed_task(task, f"task failed: {describe(cause if cause is not None else error)}")
    except ray.exceptions.RayError as error:
        message = " ".join(str(error).split())
        return runner._failed_task(task, f"worker failed (run {MAX_RETRIES + 1} times): "
                                         f"{type(error).__name__}: {message[:240]}")


def run_phases(phases: list[list[dict[str, Any]]], done: list[dict[str, Any]], bar) -> None:
    """Each phase's tasks as Ray tasks (one CPU each), one phase after the other, on the Ray of
    :func:`cluster`: each result into ``done`` as it comes (a failed task as its failed episodes),
    ``bar`` advanced by the task's episodes. Interrupted, every task not done is cancelled (its
    worker killed) before KeyboardInterrupt goes on."""
    from f3r_bench import runner

    ray = require()
    remote = ray.remote(num_cpus=1, max_retries=MAX_RETRIES, retry_exceptions=False)(runner.run_task)
    for phase in phases:
        pending: dict[Any, dict[str, Any]] = {}
        try:
            for task in phase:
                pending[remote.remote(task)] = task
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=WAIT_S)
                for ref in ready:
                    task = pending.pop(ref)
                    done.append(_result(ray, ref, task))
                    bar.update(runner.task_size(task))
        except KeyboardInterrupt:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            raise

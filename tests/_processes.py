"""Test helper: a benchmark run in a subprocess stopped by a signal mid-run (the worker pool's and
the Ray pool's signal tests): wait until its gated workers are each in an episode, send the signal,
wait for the run and every process it started to end, and kill whatever a failing run left behind."""

from __future__ import annotations

import contextlib
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from _timing import HANG_GUARD


def alive(processes) -> list:
    """The ``psutil.Process`` es of ``processes`` that still run (neither gone nor zombies)."""
    import psutil

    running = []
    for process in processes:
        try:
            if process.status() != psutil.STATUS_ZOMBIE:
                running.append(process)
        except psutil.NoSuchProcess:
            pass
    return running


def wait_for_gate(proc: subprocess.Popen, gate: Path, workers: int = 2) -> None:
    """Wait until ``workers`` gated episodes have started (a ``started-<pid>`` file each in
    ``gate``, which stays shut: each worker holds one); fail with the run's stderr if it ended."""
    deadline = time.monotonic() + HANG_GUARD
    while len(list(gate.glob("started-*"))) < workers and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.poll() is None, proc.communicate()[1][-3000:]


@contextlib.contextmanager
def cleaned_up(proc: subprocess.Popen) -> Iterator[list]:
    """The run's ``psutil.Process`` es to track (a list: add its children to it); on leaving, the
    run and each of them is killed if still there, and the run is waited for."""
    import psutil

    processes = [psutil.Process(proc.pid)]
    try:
        yield processes
    finally:
        for process in processes:
            try:
                process.kill()
            except psutil.Error:
                pass
        proc.wait()


def stop(proc: subprocess.Popen, processes, send: Callable[[], None]) -> tuple[str, str, list]:
    """``send()`` (the signal), then wait for the run to exit and for ``processes`` to end:
    ``(stdout, stderr, the command lines of those still alive)``."""
    send()
    stdout, stderr = proc.communicate(timeout=HANG_GUARD)
    deadline = time.monotonic() + HANG_GUARD
    while alive(processes) and time.monotonic() < deadline:
        time.sleep(0.05)
    return stdout, stderr, [p.cmdline() for p in alive(processes)]

"""One training run per run directory: an exclusive claim of the folder for the run's lifetime.

The claim is an exclusive ``flock`` on ``<run_dir>/.train.lock``, taken without waiting: a second
``train.py`` into the same folder (fresh, or ``--resume`` into it) is refused at once, naming the
process that holds it. The kernel releases the lock when its process ends, however it ends (a
normal exit, an exception, SIGKILL, a crash), so a claim is never stale: the file a killed run
leaves behind is simply reused by the next run, and the folder's emptiness check ignores it. A
run that exits normally removes the file (and the folder, if the claim created it and nothing
else was written there). POSIX only (``fcntl``); on a network filesystem the lock is as good as
its lock daemon.
"""

from __future__ import annotations

import datetime as _dt
import os
import socket
import sys
from pathlib import Path

from f3r_eval.files import LockHeld, release_lock, take_lock
from f3r_train.config import UsageError

__all__ = ["LOCK_NAME", "RunDirInUse", "RunDirClaim", "is_empty"]

LOCK_NAME = ".train.lock"


class RunDirInUse(UsageError):
    """Another live process holds the run directory's claim."""


def is_empty(run_dir: Path) -> bool:
    """Whether ``run_dir`` holds nothing but (possibly) a claim file."""
    return all(p.name == LOCK_NAME for p in Path(run_dir).iterdir())


class RunDirClaim:
    """``with RunDirClaim(run_dir):`` creates the folder if needed and holds its claim inside the
    block; :class:`RunDirInUse` if another process holds it."""

    def __init__(self, run_dir: str | os.PathLike):
        self.run_dir = Path(run_dir)
        self.lock_path = self.run_dir / LOCK_NAME
        self._fd: int | None = None
        self._created = False

    def __enter__(self) -> RunDirClaim:
        self._created = not self.run_dir.exists()
        self.run_dir.mkdir(parents=True, exist_ok=True)
        command = " ".join(sys.argv) if sys.argv and sys.argv[0] else "train()"
        holder = (f"pid {os.getpid()} on {socket.gethostname()}, since "
                  f"{_dt.datetime.now().isoformat(timespec='seconds')}: {command}")
        try:
            self._fd = take_lock(self.lock_path, holder)
        except LockHeld as held:
            raise RunDirInUse(f"run directory {self.run_dir} is in use by another training run ({held.holder}); "
                              "wait for it to end or give another --run-dir") from None
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def release(self) -> None:
        """Give the claim up (the file removed while it is still locked); idempotent."""
        if self._fd is None:
            return
        fd, self._fd = self._fd, None
        release_lock(self.lock_path, fd)
        if self._created:
            try:
                self.run_dir.rmdir()  # only if empty: a run that wrote nothing leaves nothing
            except OSError:
                pass

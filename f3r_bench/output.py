"""The output folder of a run: checked before any episode runs, locked for the run, and written
all at the end.

- :func:`check_folder`: the folder (created if missing) must be a writable folder with room for
  the report, or :class:`OutputError` says why, before any work.
- :func:`lock_folder`: one run at a time per folder (``fcntl.flock`` on ``.benchmark.lock``, held
  by the process, so a run that dies frees it); a second run is refused with :class:`OutputError`.
- :func:`check_no_report`: a folder that already holds a report (a finished earlier run) is
  refused with :class:`OutputError` unless the run is to replace it (``--force``).
- :func:`write_files`: every file of the report is written to a temporary file beside its target
  first; only when all are written are they synced and renamed into place, figures first and
  ``benchmark.md`` last. A failure while writing (a full disk) removes the temporary
  files and leaves the previous report as it was: never half a report.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path

from f3r_eval.files import LockHeld, release_lock, replacing, take_lock

try:
    import fcntl
except ImportError:  # not on Windows: runs there are not locked
    fcntl = None

__all__ = ["OutputError", "check_folder", "lock_folder", "holds_report", "check_no_report", "write_files", "LOCK_NAME",
           "REPORT_FILES", "MIN_FREE_BYTES"]

LOCK_NAME = ".benchmark.lock"
REPORT_FILES = ("benchmark.md", "benchmark.json")
"""The files whose presence says a folder holds a report (an earlier run's)."""
MIN_FREE_BYTES = 8 * 1024 * 1024
"""Free space a run needs in its output folder: the default report is about 1 MB (the JSON
~0.3 MB, five figures ~0.6 MB); 8 MB leaves room for larger runs."""


class OutputError(Exception):
    """The output folder cannot take the report (one line, naming the folder and why)."""


def check_folder(out: Path) -> Path:
    """``out`` created if missing, then checked: a folder, writable, with at least
    :data:`MIN_FREE_BYTES` free. Returns it; :class:`OutputError` otherwise."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(f"--out {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out) as probe:
            probe.write(b"probe")
            probe.flush()
            os.fsync(probe.fileno())
    except OSError as error:
        raise OutputError(f"--out {out} is not a writable folder: {error.strerror or error}") from None
    free = shutil.disk_usage(out).free
    if free < MIN_FREE_BYTES:
        raise OutputError(f"--out {out}: only {free / 1e6:.1f} MB free on its disk, a report needs up to "
                          f"{MIN_FREE_BYTES / 1e6:.0f} MB")
    return out


@contextlib.contextmanager
def lock_folder(out: Path) -> Iterator[None]:
    """Hold ``out/.benchmark.lock`` for the block: OutputError at once if another run holds it.
    The lock is :func:`f3r_eval.files.take_lock`'s (removed on release, never stale)."""
    path = Path(out) / LOCK_NAME
    if fcntl is None:
        yield
        return
    try:
        fd = take_lock(path, f"pid {os.getpid()}")
    except LockHeld:
        raise OutputError(f"--out {out} is in use by another benchmark run (lock {path}); wait for it "
                          "or give another --out") from None
    except OSError as error:
        raise OutputError(f"--out {out}: cannot lock {path}: {error.strerror or error}") from None
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            release_lock(path, fd)


def holds_report(out: Path) -> bool:
    """Whether ``out`` holds a report (either of :data:`REPORT_FILES`)."""
    return any((Path(out) / name).exists() for name in REPORT_FILES)


def check_no_report(out: Path) -> None:
    """:class:`OutputError` if ``out`` already holds a report: a run does not replace another's
    report unless it is told to (``--force``, :attr:`f3r_bench.config.Config.replace`)."""
    if holds_report(out):
        raise OutputError(f"--out {out} already holds a report ({', '.join(REPORT_FILES)}); give --force to replace "
                          "it, or an unused --out")


def write_files(out: Path, files: Mapping[str, bytes]) -> list[Path]:
    """Write ``files`` (path relative to ``out`` -> content) so that either all of them replace
    their targets or none does: each goes to a temporary file beside its target first
    (:func:`f3r_eval.files.replacing`, the project's one atomic writer); once all are written
    they are synced and renamed into place, figures first, ``benchmark.json`` next,
    ``benchmark.md`` last. An error while writing (a full disk) removes every temporary file and
    is raised again, the targets left as they were. Returns the paths written."""
    out = Path(out)
    # entered in reverse of the rename order: an ExitStack finishes its contexts last-in first-out
    order = sorted(files, key=lambda relative: ({"benchmark.json": 1, "benchmark.md": 2}.get(relative, 0), relative))
    with contextlib.ExitStack() as stack:
        for relative in reversed(order):
            tmp = stack.enter_context(replacing(out / relative))
            with open(tmp, "wb") as f:
                _write_all(f, files[relative])
    return [out / relative for relative in order]


def _write_all(f, data: bytes) -> None:
    """``f.write(data)`` (a seam for the tests' full disk)."""
    f.write(data)

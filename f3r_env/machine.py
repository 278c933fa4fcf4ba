"""What machine a measurement ran on, and atomic writes, for the records that scripts write beside their figures."""

from __future__ import annotations

import os
import platform
import tempfile
from pathlib import Path

__all__ = ["machine_info", "atomic_write", "atomic_write_text"]


def machine_info() -> dict[str, object]:
    """CPU model, core count and platform string of this machine."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": platform.platform()}


_UMASK = os.umask(0o022)  # read the process umask (os.umask can only set it), then restore it
os.umask(_UMASK)


def atomic_write(path: Path, write) -> None:
    """Write through ``write(file_object)`` to a temporary file beside ``path``, then rename it
    over ``path`` (``os.replace``): a reader sees the old file or the new one, never half of one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes it 0600; give it a normal file's mode
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """``text`` (UTF-8) to ``path``, atomically (:func:`atomic_write`)."""
    atomic_write(path, lambda f: f.write(text.encode("utf-8")))

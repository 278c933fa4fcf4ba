"""Writing files so that a crash, a full disk or Ctrl-C never leaves one half-written.

:func:`replacing` is the one way this project writes a result file; :func:`atomic_write`,
:func:`atomic_write_text` and :func:`atomic_copy` are built on it. Its guarantees:

1. the new content goes to a temporary file in the target's own folder (same filesystem, so the
   move is a rename), named ``.<name>.<random>.tmp``: hidden, and unique, so two writers of one
   name never share a temporary file;
2. the temporary file is flushed to the disk (``fsync``) before it is moved, so after a power
   cut the name holds the old content or the whole new content, never an empty file;
3. ``os.replace`` moves it onto the name: a reader sees the old file or the new one, never half;
4. the folder is fsync'ed after the move, so the move itself survives a power cut;
5. on any failure (an exception, Ctrl-C, a full disk) the temporary file is removed and the
   target is untouched;
6. the file gets the permissions of any new file under the process umask (``0o666 & ~umask``),
   not the ``0o600`` of ``tempfile.mkstemp``.

:func:`replacing_together` writes several files that belong together (a model and its
normalization statistics) the same way and moves them in as a set, the key file (the model) last,
with the old set moved aside first: a crash at any point (SIGKILL or a power cut included) leaves
the old complete set, the new complete set, or no key file and the old set in the folder
``<key>.previous/``, which :func:`restore_interrupted` (called by the next write of that set) puts
back. A reader never finds a key file beside another set's files. :func:`replacing_folder` does the
same for a whole folder (a trained model's run folder), by renames of the folder.

:func:`take_lock` and :func:`release_lock` claim an output folder for one run at a time (the
benchmark's ``--out``, training's ``--run-dir``).
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import BinaryIO

__all__ = ["replacing", "atomic_write", "atomic_write_text", "atomic_copy", "replacing_together",
           "restore_interrupted", "previous_folder", "replacing_folder", "restore_folder", "LockHeld", "take_lock", "release_lock"]


def _umask() -> int:
    """The process umask, read without changing it (Linux: /proc; elsewhere set and restored)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _fsync_path(path: Path) -> None:
    """Flush a file's or a folder's content to the disk."""
    flags = os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if path.is_dir() else 0)
    fd = os.open(path, flags)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _temporary_beside(path: Path) -> Path:
    """A new, empty, uniquely named temporary file in ``path``'s folder (created, closed)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    return Path(name)


def _make_durable(tmp: Path) -> None:
    """A finished temporary file on the disk, with a new file's permissions."""
    _fsync_path(tmp)
    os.chmod(tmp, 0o666 & ~_umask())


@contextlib.contextmanager
def replacing(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary path beside ``path`` for the block to write the new file to (by name, for
    writers such as SB3's ``model.save`` that take a path); when the block ends without an
    exception it becomes ``path`` with the guarantees of the module docstring, otherwise it is
    removed and ``path`` is left as it was."""
    path = Path(path)
    tmp = _temporary_beside(path)
    try:
        yield tmp
        _make_durable(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_path(path.parent)


def atomic_write(path: str | os.PathLike, write: Callable[[BinaryIO], object]) -> None:
    """``write(file_object)`` (a binary file) makes the new content of ``path``, through
    :func:`replacing`: ``path`` holds its old content or the whole new one, never half."""
    with replacing(path) as tmp, open(tmp, "wb") as f:
        write(f)


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """``text`` (UTF-8) to ``path`` through :func:`replacing`."""
    atomic_write(path, lambda f: f.write(text.encode("utf-8")))


def atomic_copy(source: str | os.PathLike, path: str | os.PathLike) -> None:
    """A copy of the file ``source`` (its bytes) at ``path`` through :func:`replacing`."""
    with replacing(path) as tmp:
        shutil.copyfile(source, tmp)


_ASIDE_DONE = ".aside-complete"
"""Marker in the previous folder: every file of the old set has been moved aside."""


def previous_folder(key: str | os.PathLike) -> Path:
    """Where :func:`replacing_together` keeps the old set of ``key`` while the new one moves in."""
    key = Path(key)
    return key.with_name(key.name + ".previous")


def restore_interrupted(paths: Sequence[str | os.PathLike]) -> bool:
    """Finish what a :func:`replacing_together` of ``paths`` (the key last) that was killed left:
    if the key is in place the new set is complete and the old one is dropped; otherwise the old
    set is moved back (and any file of the new set that had moved in is removed). Returns whether
    there was anything to restore."""
    paths = [Path(p) for p in paths]
    key = paths[-1]
    aside = previous_folder(key)
    if not aside.is_dir():
        return False
    if not key.exists():
        if (aside / _ASIDE_DONE).exists():  # every file now at one of the paths belongs to the new set
            for path in paths:
                path.unlink(missing_ok=True)
        for path in paths:  # the key was moved aside first; a file not aside is still in place
            if (aside / path.name).exists():
                os.replace(aside / path.name, path)
        _fsync_path(key.parent)
    shutil.rmtree(aside)
    _fsync_path(key.parent)
    return True


@contextlib.contextmanager
def replacing_together(paths: Sequence[str | os.PathLike]) -> Iterator[list[Path]]:
    """Temporary paths, one per path of ``paths`` (all in one folder; the last is the set's key,
    e.g. the model after its statistics), for the block to write the new set to. A temporary
    file that the block deletes stands for "no such file in the new set": the old file of that
    name is removed with the old set. When the block ends without an exception:

    1. every new file is fsync'ed and given a new file's permissions;
    2. the old set's files (the key first) are moved into :func:`previous_folder`, then marked
       complete there;
    3. the new files are moved into place in the order of ``paths``, the key last;
    4. the previous folder is removed.

    On an exception the temporary files are removed and the old set is left (or put back) as it
    was, unless the key had already moved in (then the new set is complete). A process
    killed between the steps leaves a state :func:`restore_interrupted` repairs (see the module
    docstring); it is called first, so a new write finishes an old interrupted one."""
    paths = [Path(p) for p in paths]
    if len({p.parent.resolve() for p in paths}) != 1 or len(set(paths)) != len(paths):
        raise ValueError(f"paths must be distinct files in one folder, got {[str(p) for p in paths]}")
    key = paths[-1]
    key.parent.mkdir(parents=True, exist_ok=True)
    restore_interrupted(paths)
    tmps: list[Path] = []
    try:
        for path in paths:
            tmps.append(_temporary_beside(path))
        yield list(tmps)
        new = [(tmp, path) for tmp, path in zip(tmps, paths) if tmp.exists()]
        if not any(path == key for _, path in new):
            raise ValueError(f"the new set has no {key.name} (its key file)")
        for tmp, _ in new:
            _make_durable(tmp)
        old = [path for path in [key, *paths[:-1]] if path.exists()]
        aside = previous_folder(key)
        if old:
            aside.mkdir()
            _fsync_path(key.parent)
            for path in old:
                os.replace(path, aside / path.name)
            (aside / _ASIDE_DONE).touch()
            _fsync_path(aside)
            _fsync_path(key.parent)
        for tmp, path in new:
            os.replace(tmp, path)
        _fsync_path(key.parent)
    except BaseException:
        for tmp in tmps:
            tmp.unlink(missing_ok=True)
        with contextlib.suppress(OSError):  # a failure after the old set moved aside: put it back
            restore_interrupted(paths)
        raise
    if old:
        shutil.rmtree(aside)
        _fsync_path(key.parent)


def restore_folder(path: str | os.PathLike) -> bool:
    """Finish what a :func:`replacing_folder` of ``path`` that was killed left: the old folder put
    back if the new one had not moved in, the old one dropped if it had, unfinished temporary
    folders removed. Returns whether there was anything to restore."""
    path = Path(path)
    aside = previous_folder(path)
    stale = list(path.parent.glob(f".{path.name}.*.tmp")) if path.parent.is_dir() else []
    for tmp in stale:
        shutil.rmtree(tmp, ignore_errors=True)
    if not aside.is_dir():
        return bool(stale)
    if path.exists():
        shutil.rmtree(aside)
    else:
        os.replace(aside, path)
    _fsync_path(path.parent)
    return True


@contextlib.contextmanager
def replacing_folder(path: str | os.PathLike) -> Iterator[Path]:
    """A temporary folder beside ``path`` for the block to fill with a new set of files (a model,
    its statistics, its run files); when the block ends without an exception every file in it is
    flushed to the disk and the folder replaces ``path`` by renames (the old folder moved aside to
    ``<path>.previous`` first, removed last), so a reader or a crash finds the old folder or the
    new one, whole (:func:`restore_folder`, called first, finishes a killed replacement). On an
    exception the temporary folder is removed and ``path`` is left as it was."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    restore_folder(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent))
    try:
        yield tmp
        for item in sorted(tmp.rglob("*"), key=lambda p: len(p.parts), reverse=True):
            if item.is_file():
                _make_durable(item)
            _fsync_path(item)
        os.chmod(tmp, 0o777 & ~_umask())
        _fsync_path(tmp)
        aside = previous_folder(path)
        if path.exists():
            os.replace(path, aside)
            _fsync_path(path.parent)
        os.replace(tmp, path)
        _fsync_path(path.parent)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        with contextlib.suppress(OSError):
            restore_folder(path)
        raise
    if aside.exists():
        shutil.rmtree(aside)
        _fsync_path(path.parent)


class LockHeld(Exception):
    """Another live process holds the lock; ``holder`` is what it wrote into the lock file."""

    def __init__(self, path: Path, holder: str):
        super().__init__(f"{path} is held by {holder}")
        self.path, self.holder = path, holder


def take_lock(path: str | os.PathLike, holder: str) -> int:
    """An exclusive ``flock`` on ``path`` (created if needed), taken without waiting, with
    ``holder`` (who takes it) written into the file; returns the open descriptor, which holds the
    lock until :func:`release_lock`. :class:`LockHeld` if another process holds it; other errors
    are the ``OSError`` of the system call. The kernel drops the lock when its process ends however
    it ends, so a lock is never stale. POSIX only (``fcntl``)."""
    import fcntl

    path = Path(path)
    while True:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            held_by = os.pread(fd, 4096, 0).decode("utf-8", "replace").strip() or "unknown process"
            os.close(fd)
            raise LockHeld(path, held_by) from None
        except BaseException:
            os.close(fd)
            raise
        # The previous holder removes the file as it releases it: a lock taken on a file removed
        # meanwhile locks nothing, so take it again on the file now at that name.
        try:
            current = os.stat(path)
        except FileNotFoundError:
            current = None
        if current is not None and os.path.samestat(current, os.fstat(fd)):  # same device and inode
            break
        os.close(fd)
    os.ftruncate(fd, 0)
    os.pwrite(fd, (holder + "\n").encode("utf-8"), 0)
    return fd


def release_lock(path: str | os.PathLike, fd: int) -> None:
    """Give up a lock of :func:`take_lock`: the file is removed while still locked, then closed
    (closing the last descriptor releases the ``flock``)."""
    try:
        Path(path).unlink(missing_ok=True)
    finally:
        os.close(fd)

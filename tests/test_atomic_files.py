"""f3r_env.files, the one atomic writer: each guarantee of its docstring checked by what a reader
of the target sees -- while the new content is being written, after the writer fails, and after
the writing process is killed (fork + os._exit, so no clean-up runs) at each step of a set's move.

An in-place writer (opening the target itself), a temporary file in another folder, a missing
fsync, mkstemp's 0600 left on the file, or a set whose key file (the model) moves in before its
other files (the statistics) each fail a test here."""

from __future__ import annotations

import os
import stat
from pathlib import Path

import pytest
from _crash import killed_at_move, killed_child  # noqa: E402  (tests/ is on sys.path)

from f3r_eval import files
from f3r_eval.files import (
    atomic_copy,
    atomic_write,
    atomic_write_text,
    previous_folder,
    replacing,
    replacing_together,
    restore_interrupted,
)


def _listing(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}


def test_the_target_keeps_its_old_content_until_the_new_one_is_complete(tmp_path):
    path = tmp_path / "report.json"
    path.write_bytes(b"old")
    seen = []

    def write(f):
        f.write(b"new, first half ")
        f.flush()
        seen.append(path.read_bytes())  # an in-place writer would show the half-written file here
        f.write(b"second half")

    atomic_write(path, write)
    assert seen == [b"old"]
    assert path.read_bytes() == b"new, first half second half"
    assert _listing(tmp_path) == {"report.json": b"new, first half second half"}  # no temporary file left


@pytest.mark.parametrize("error", [ZeroDivisionError, KeyboardInterrupt, OSError])
def test_a_failed_write_leaves_the_old_file_and_no_temporary_file(tmp_path, error):
    path = tmp_path / "report.json"
    path.write_bytes(b"old")

    def write(f):
        f.write(b"partial")
        raise error(28, "No space left on device") if error is OSError else error()

    with pytest.raises(error):
        atomic_write(path, write)
    assert _listing(tmp_path) == {"report.json": b"old"}
    with pytest.raises(ZeroDivisionError):
        atomic_write(tmp_path / "fresh.txt", lambda f: (f.write(b"x"), 1 / 0))
    assert not (tmp_path / "fresh.txt").exists()


def test_a_writer_killed_mid_write_leaves_the_old_content_in_place(tmp_path):
    path = tmp_path / "model.zip"
    path.write_bytes(b"the good old model")

    def write(f):
        f.write(b"PK half a zip")
        f.flush()
        os._exit(9)

    killed_child(lambda: atomic_write(path, write))
    assert path.read_bytes() == b"the good old model"
    # a killed writer cannot clean up: its temporary file is hidden, named after the target
    leftovers = [p.name for p in tmp_path.iterdir() if p != path]
    assert len(leftovers) == 1 and leftovers[0].startswith(".model.zip.") and leftovers[0].endswith(".tmp")


def test_the_temporary_file_is_beside_the_target_and_unique(tmp_path, monkeypatch):
    moves = []
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda src, dst: (moves.append((Path(src), Path(dst))), real_replace(src, dst)))
    path = tmp_path / "sub" / "a.txt"
    with replacing(path) as first, replacing(path) as second:
        assert first != second  # two writers of one name never share a temporary file
        first.write_text("first")
        second.write_text("second")
    assert [(src.parent, dst) for src, dst in moves] == [(path.parent, path)] * 2
    assert path.read_text() == "first"  # the outer block ends last


def test_the_file_and_its_folder_are_flushed_to_disk(tmp_path, monkeypatch):
    synced = []
    real_fsync = os.fsync

    def fsync(fd):
        synced.append(os.readlink(f"/proc/self/fd/{fd}"))
        real_fsync(fd)

    if not Path("/proc/self/fd").is_dir():
        pytest.skip("needs /proc to name the synced descriptors")
    monkeypatch.setattr(os, "fsync", fsync)
    path = tmp_path / "run_info.json"
    atomic_write_text(path, "{}\n")
    assert len(synced) == 2
    assert Path(synced[0]).parent == tmp_path and Path(synced[0]).name.startswith(".run_info.json.")  # the data...
    assert Path(synced[1]) == tmp_path  # ...then the folder, after the rename
    assert path.read_text() == "{}\n"


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
def test_the_file_gets_a_new_files_permissions_under_the_umask(tmp_path, umask):
    previous = os.umask(umask)
    try:
        atomic_write_text(tmp_path / "a.txt", "x")
        (tmp_path / "plain.txt").write_text("x")  # what open() gives a new file
    finally:
        os.umask(previous)
    mode = stat.S_IMODE((tmp_path / "a.txt").stat().st_mode)
    assert mode == 0o666 & ~umask == stat.S_IMODE((tmp_path / "plain.txt").stat().st_mode)


def test_atomic_copy_copies_the_bytes(tmp_path):
    source = tmp_path / "source.bin"
    source.write_bytes(bytes(range(256)) * 10)
    atomic_copy(source, tmp_path / "out" / "copy.bin")
    assert (tmp_path / "out" / "copy.bin").read_bytes() == source.read_bytes()


# -- a set of files moved into place together ------------------------------------------------------

def _write_set(folder: Path, generation: str, with_stats: bool = True) -> None:
    """One set, tagged by ``generation`` in each file: statistics, then the key (the model)."""
    stats, model = folder / "m_vecnormalize.pkl", folder / "m.zip"
    with replacing_together([stats, model]) as (tmp_stats, tmp_model):
        tmp_model.write_text(f"model {generation}")
        if with_stats:
            tmp_stats.write_text(f"stats {generation}")
        else:
            tmp_stats.unlink()


def _visible_set(folder: Path) -> tuple[str | None, str | None]:
    """The generations a loader finds at the set's names (model, statistics)."""
    model, stats = folder / "m.zip", folder / "m_vecnormalize.pkl"
    return (model.read_text().split()[1] if model.exists() else None,
            stats.read_text().split()[1] if stats.exists() else None)


def _crash_states(tmp_path: Path, old_stats: bool, write_new) -> list[tuple]:
    """For k = 1, 2, ...: a fresh folder holding the old set, ``write_new(folder)`` killed at its
    k-th move; the set a loader sees then and after restore_interrupted, until a write completes."""
    states = []
    for k in range(1, 12):
        folder = tmp_path / f"crash{k}"
        folder.mkdir()
        _write_set(folder, "old", old_stats)
        killed_at_move(k, lambda folder=folder: write_new(folder))
        seen = _visible_set(folder)
        restore_interrupted([folder / "m_vecnormalize.pkl", folder / "m.zip"])
        states.append((seen, _visible_set(folder), previous_folder(folder / "m.zip").exists()))
        if seen[0] == "new" and not any(p.name.endswith(".tmp") for p in folder.iterdir()):
            return states  # this write ran to its end before the k-th move
    pytest.fail("the write never completed within 11 moves")


@pytest.mark.parametrize("old_stats, new_stats", [(True, True), (False, True), (True, False)],
                         ids=["stats-both", "stats-new-only", "stats-old-only"])
def test_a_set_killed_at_any_move_leaves_the_old_set_or_the_new_one(tmp_path, old_stats, new_stats):
    """The shape of every crash: before each os.replace of the set's write, in turn. What a loader
    sees is a model with its own statistics (old or new) or no model; after restore_interrupted
    (run by the next write) it is always a complete set, old or new."""
    new = ("new", "new" if new_stats else None)
    old = ("old", "old" if old_stats else None)
    states = _crash_states(tmp_path, old_stats, lambda folder: _write_set(folder, "new", new_stats))
    assert len(states) >= 3  # crashes in the middle: the old set aside, the new files half moved in
    for k, (seen, restored, aside_left) in enumerate(states, 1):
        assert seen[0] is None or seen in (old, new), (k, seen)  # never a model beside other statistics
        assert restored in (old, new) and not aside_left, (k, restored)


def test_a_set_whose_model_moves_first_is_caught(tmp_path):
    """Control: the crash test above fails on the bug it is there for, the model moved into place
    before its statistics (here: the statistics given as the set's key)."""
    def buggy_write(folder):
        with replacing_together([folder / "m.zip", folder / "m_vecnormalize.pkl"]) as (tmp_model, tmp_stats):
            tmp_model.write_text("model new")
            tmp_stats.write_text("stats new")

    states = _crash_states(tmp_path, True, buggy_write)
    assert any(seen[0] is not None and seen not in (("old", "old"), ("new", "new")) for seen, _, _ in states)


def test_a_failed_set_write_leaves_the_old_set(tmp_path, monkeypatch):
    folder = tmp_path
    _write_set(folder, "old")
    real = os.replace
    calls = []

    def replace(src, dst):  # the third move (the new statistics) fails: a full disk, say
        calls.append(dst)
        if len(calls) == 3:
            raise OSError(28, "No space left on device")
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(OSError):
        _write_set(folder, "new")
    monkeypatch.setattr(os, "replace", real)
    assert _visible_set(folder) == ("old", "old")
    assert sorted(p.name for p in folder.iterdir()) == ["m.zip", "m_vecnormalize.pkl"]


def test_a_set_without_its_key_is_refused_and_a_set_spans_one_folder(tmp_path):
    with pytest.raises(ValueError, match="key"):
        with replacing_together([tmp_path / "a", tmp_path / "b"]) as (_, key):
            key.unlink()
    with pytest.raises(ValueError, match="one folder"):
        with replacing_together([tmp_path / "a", tmp_path / "sub" / "b"]):
            pass
    assert list(tmp_path.iterdir()) == []


def test_the_module_names_no_private_umask_reader_that_changes_the_umask():
    before = os.umask(0o027)
    try:
        assert files._umask() == 0o027
        assert os.umask(0o027) == 0o027  # reading it left it as it was
    finally:
        os.umask(before)


def test_a_lock_is_refused_while_held_naming_its_holder_and_free_after_release(tmp_path):
    path = tmp_path / ".lock"
    fd = files.take_lock(path, "pid 1 (the first run)")
    with pytest.raises(files.LockHeld) as held:  # a second open file description: flock conflicts
        files.take_lock(path, "pid 2")
    assert held.value.holder == "pid 1 (the first run)"
    files.release_lock(path, fd)
    assert not path.exists()
    again = files.take_lock(path, "pid 2")
    assert path.read_text() == "pid 2\n"
    files.release_lock(path, again)


def test_replacing_folder_swaps_a_whole_folder_or_leaves_the_old_one(tmp_path):
    from f3r_eval.files import previous_folder, replacing_folder

    target = tmp_path / "set"
    with replacing_folder(target) as tmp:
        (tmp / "a").write_text("old a")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b").write_text("old b")
    assert (target / "a").read_text() == "old a" and (target / "sub" / "b").read_text() == "old b"
    with pytest.raises(RuntimeError), replacing_folder(target) as tmp:
        (tmp / "a").write_text("new a")
        raise RuntimeError("disk full")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["set"]  # no temporary folder left
    assert (target / "a").read_text() == "old a" and (target / "sub" / "b").exists()
    with replacing_folder(target) as tmp:
        (tmp / "a").write_text("new a")
    assert sorted(p.name for p in target.iterdir()) == ["a"] and (target / "a").read_text() == "new a"
    assert not previous_folder(target).exists()
    assert target.stat().st_mode & 0o777 == 0o777 & ~files._umask()  # a new folder's, not mkdtemp's 0o700

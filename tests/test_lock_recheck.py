"""f3r_env.files.take_lock when the lock file is replaced or removed between its ``open`` and its
``flock`` (the previous holder releasing it, another run creating it afresh): the lock must end up
on the file now at the name, or it locks nothing."""

from __future__ import annotations

import fcntl
import os

import pytest

from f3r_eval import files


def _open_fds() -> int:
    return len(os.listdir("/proc/self/fd"))


@pytest.fixture
def swap_before_first_flock(monkeypatch):
    """``swap(path, action)``: run ``action(path)`` just before the first ``flock`` takes effect."""
    real = fcntl.flock
    calls = []

    def install(path, action):
        def flock(fd, operation):
            calls.append(fd)
            if len(calls) == 1:
                action(path)
            return real(fd, operation)

        monkeypatch.setattr(fcntl, "flock", flock)
        return calls

    return install


def _replace(path):
    fresh = path.with_name("fresh")
    fresh.write_text("someone else\n")
    os.replace(fresh, path)


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd"), reason="counts open descriptors in /proc")
@pytest.mark.parametrize("change", [_replace, os.unlink], ids=["replaced", "removed"])
def test_a_lock_taken_on_a_file_replaced_meanwhile_is_taken_again_on_the_new_one(tmp_path, swap_before_first_flock,
                                                                                 change):
    path = tmp_path / ".lock"
    path.write_text("old holder\n")
    before = _open_fds()
    calls = swap_before_first_flock(path, change)
    fd = files.take_lock(path, "pid 7")
    try:
        assert len(calls) == 2  # locked the orphaned file, saw it, locked the new one
        assert os.path.samestat(os.fstat(fd), os.stat(path))  # the lock is on the file at the name
        assert path.read_text() == "pid 7\n"  # and the holder is written there
        assert _open_fds() == before + 1  # the first descriptor was closed
        with pytest.raises(files.LockHeld) as held:  # so it excludes another run
            files.take_lock(path, "pid 8")
        assert held.value.holder == "pid 7"
    finally:
        files.release_lock(path, fd)
    assert not path.exists()

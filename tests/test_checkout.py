"""The checkout and its test suite as a new user meets them: no test depends on how fast the
machine is (every timeout and deadline is the hang guard of tests/_timing.py), what the README's
commands write is git-ignored, and the downgrades that installing ``.[dev]`` makes are the upstream
pins docs/reliability.md names, none of ours."""

from __future__ import annotations

import re
import subprocess
from importlib import metadata
from pathlib import Path

import pytest
from _timing import HANG_GUARD

ROOT = Path(__file__).resolve().parent.parent
TESTS = ROOT / "tests"

_NUMBER = r"([0-9][0-9_]*(?:\.[0-9]*)?(?:e[0-9]+)?)"
TIMEOUT = re.compile(r"\btimeout\s*=\s*" + _NUMBER)
"""A timeout given as a number (subprocess.run, Popen.wait, communicate, ...)."""
DEADLINE = re.compile(r"\btime\.(?:time|monotonic|perf_counter)\(\)\s*\+\s*" + _NUMBER)
WAIT = re.compile(r"\.(?:wait|join|communicate)\(\s*" + _NUMBER)
SLEEP = re.compile(r"\bsleep\(\s*" + _NUMBER + r"\s*\)")


def _wall_time_dependencies(text: str) -> list[str]:
    """The places in a test's source where its verdict would depend on the machine's speed: a
    timeout, deadline or wait shorter than :data:`HANG_GUARD` given as a number, or a sleep of a
    second or more (a wait that races real work, where the test should wait for an event)."""
    found = []
    for pattern, too_short in ((TIMEOUT, True), (DEADLINE, True), (WAIT, True), (SLEEP, False)):
        for match in pattern.finditer(text):
            value = float(match.group(1).replace("_", ""))
            if (value < HANG_GUARD) if too_short else (value >= 1):
                line = text.count("\n", 0, match.start()) + 1
                found.append(f"line {line}: {match.group(0)}")
    return found


def test_no_test_depends_on_the_machines_speed():
    """A test waits for what it waits for (a file, an exit, a line of output), with at most the
    hang guard as a limit: on a loaded machine it is slower, never failed (a test that failed with
    TimeoutExpired after 60 s under load passed alone in 27 s)."""
    offenders = {path.name: found for path in sorted(TESTS.glob("*.py"))
                 if path.name != Path(__file__).name  # this file's examples of what is caught
                 and (found := _wall_time_dependencies(path.read_text()))}
    assert not offenders, offenders


def test_the_wall_time_check_catches_a_speed_check():
    assert _wall_time_dependencies("subprocess.run(cmd, timeout=60)\nproc.communicate(timeout=240)\n"
                                   "deadline = time.time() + 90\nproc.wait(30)\ntime.sleep(120)\n") == [
        "line 1: timeout=60", "line 2: timeout=240", "line 3: time.time() + 90", "line 4: .wait(30",
        "line 5: sleep(120)"]
    assert _wall_time_dependencies("run(timeout=HANG_GUARD)\nrun(timeout=1800)\ntime.sleep(0.05)\n"
                                   "deadline = time.monotonic() + HANG_GUARD\n") == []
    assert HANG_GUARD >= 1800


@pytest.mark.skipif(not (ROOT / ".git").exists(), reason="not a git checkout")
@pytest.mark.parametrize("path", [
    "logs/ppo/Floating3R-v0_1/Floating3R-v0.zip",  # python -m rl_zoo3.train (its default --log-folder)
    "runs/benchmark/benchmark.json",  # python benchmark.py
    "runs/Floating3R-v0__ppo__1__20260101-000000/final_model.zip",  # python train.py
])
def test_what_the_readmes_commands_write_is_git_ignored(path):
    assert subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT, timeout=HANG_GUARD).returncode == 0, path
    # only the checkout's own logs/ folder: a folder of that name elsewhere (a shipped zoo run's) is kept
    assert subprocess.run(["git", "check-ignore", "-q", "agents/policies/logs/x.zip"], cwd=ROOT,
                          timeout=HANG_GUARD).returncode == 1


def _requirements(distribution: str) -> list[str]:
    try:
        return metadata.requires(distribution) or []
    except metadata.PackageNotFoundError:
        pytest.skip(f"{distribution} is not installed (pip install -e '.[dev]')")


def test_the_dev_installs_downgrades_are_upstream_pins_named_in_the_docs():
    """Installing ``.[dev]`` gives pillow < 12 and python-dateutil < 3 (an environment that had the
    newest sees them downgraded): neither is pinned by us; they are rl-zoo3's (the ``zoo`` extra)
    through sb3-team-hf-integration -> moviepy (pillow) and pytablewriter -> typepy[datetime]
    (python-dateutil), as docs/reliability.md says; the env, benchmark and train extras take the newest."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        tomllib = pytest.importorskip("tomli")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    ours = [*project["dependencies"], *(d for extra in project["optional-dependencies"].values() for d in extra)]
    assert not [d for d in ours if re.match(r"(pillow|python-dateutil)\b", d, re.I)], ours
    page = (ROOT / "docs" / "reliability.md").read_text()
    for name in ("moviepy", "pillow<12", "sb3-team-hf-integration", "pytablewriter", "typepy", "python-dateutil<3"):
        assert name in page, name
    # the chain, as installed: each link a hard requirement (no extra), the pins where the page says
    chain = {"rl-zoo3": ("sb3-team-hf-integration", "pytablewriter"), "sb3-team-hf-integration": ("moviepy",),
             "pytablewriter": ("typepy",)}
    for distribution, needs in chain.items():
        hard = [r for r in _requirements(distribution) if "extra ==" not in r]
        for name in needs:
            assert any(re.match(rf"{name}\b", r, re.I) for r in hard), (distribution, name, hard)
    pins = {"moviepy": r"pillow\s*[<>=,.0-9\s]*<\s*12", "typepy": r"python-dateutil\s*[<>=,.0-9\s]*<\s*3"}
    for distribution, pin in pins.items():
        assert any(re.match(pin, r, re.I) for r in _requirements(distribution)), (
            f"{distribution} no longer pins what docs/reliability.md says: update the page", _requirements(distribution))

"""Mutation testing of the core modules with mutmut 3 (docs/reports/mutation.md). Not part of CI: slow.

    nice -n 10 .venv/bin/python scripts/mutation.py metrics geometry      # run, then report
    .venv/bin/python scripts/mutation.py --report-only metrics geometry   # report the last run

The configuration is the ``[tool.mutmut]`` table of pyproject.toml: the files that may be mutated
(``only_mutate``) and the tests that may run (``pytest_add_cli_args_test_selection``, the fast
subset ``-m "not slow" -x``). mutmut records which of those tests call each function and runs only
them against that function's mutants. This script runs the mutants of the chosen modules (names
as in ``f3r_env/<name>.py`` or ``f3r_eval/metrics.py``; default: every module of ``only_mutate``), then prints per module the
killed / survived / timeout / no-test counts, the kill rate of the non-equivalent mutants, and the
diff of every survivor that is not argued equivalent.

Equivalent mutants (they cannot change behaviour) are the mutant names written in backticks in
the "Equivalent mutants" section of results/mutation.md; the names (``<package>.<module>.x_<function>
__mutmut_<k>``) hold for the source they were generated from, so a changed module needs its
equivalents checked again. Exit status: 0 if every reported module kills at least ``--target``
of its non-equivalent mutants, 1 if not, 2 on bad arguments.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import tomllib
from mutmut.stats import status_by_exit_code

ROOT = Path(__file__).resolve().parents[1]
EQUIVALENTS_DOC = ROOT / "results" / "mutation.md"
STATUSES = ("killed", "survived", "equivalent", "timeout", "no tests", "other", "not run")


def configured_files() -> dict[str, str]:
    """``{module name: its package}`` (``{"metrics": "f3r_eval", ...}``) of the ``only_mutate`` files in pyproject.toml."""
    table = tomllib.loads((ROOT / "pyproject.toml").read_text("utf-8"))["tool"]["mutmut"]
    return {Path(pattern).stem: Path(pattern).parent.name for pattern in table["only_mutate"]}


def configured_modules() -> list[str]:
    """Module names (``metrics``, ...) of the ``only_mutate`` files in pyproject.toml."""
    return list(configured_files())


def mutmut_command() -> list[str]:
    """The ``mutmut`` executable beside this interpreter (a venv's bin/), else the one on PATH."""
    beside = Path(sys.executable).with_name("mutmut")
    found = str(beside) if beside.exists() else shutil.which("mutmut")
    if found is None:
        sys.exit("mutation.py: mutmut is not installed (pip install 'mutmut==3.8.1')")
    return [found]


def equivalent_names(doc: Path = EQUIVALENTS_DOC) -> set[str]:
    """Mutant names in backticks under the doc's "Equivalent mutants" heading (to the next ``## ``)."""
    if not doc.exists():
        return set()
    text = doc.read_text("utf-8")
    match = re.search(r"^## Equivalent mutants\b(.*?)(?=^## |\Z)", text, flags=re.M | re.S)
    if match is None:
        return set()
    return set(re.findall(r"`(f3r_\w+\.[\w.ǁ]+__mutmut_\d+)`", match.group(1)))


def results(module: str) -> dict[str, str]:
    """``{mutant name: status}`` of one module from mutmut's record (mutants/<package>/<module>.py.meta)."""
    meta = ROOT / "mutants" / configured_files()[module] / f"{module}.py.meta"
    if not meta.exists():
        return {}
    exit_codes = json.loads(meta.read_text("utf-8"))["exit_code_by_key"]
    return {name: status_by_exit_code[code] for name, code in exit_codes.items()}


def classify(status: str, name: str, equivalents: set[str]) -> str:
    if status == "survived" and name in equivalents:
        return "equivalent"
    if status == "suspicious":  # ran far longer than its tests do: counted with the timeouts
        return "timeout"
    if status == "not checked":  # generated, never run (an interrupted run: --resume)
        return "not run"
    if status == "segfault":  # the mutant crashed the test process (e.g. None handed to MuJoCo)
        return "killed"
    return status if status in STATUSES else "other"


def kill_rate(counts: Counter) -> float:
    """Killed (timeouts count as killed, as in mutmut) over the non-equivalent mutants that ran
    (a module with mutants not run is reported incomplete and does not reach the target)."""
    detected = counts["killed"] + counts["timeout"]
    relevant = detected + counts["survived"] + counts["no tests"] + counts["other"]
    return detected / relevant if relevant else float("nan")


def show(name: str) -> str:
    done = subprocess.run([*mutmut_command(), "show", name], cwd=ROOT, capture_output=True, text=True)
    return done.stdout.strip() or done.stderr.strip()


def main(argv: list[str] | None = None) -> int:
    known = configured_modules()
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("modules", nargs="*", metavar="MODULE", help=f"modules to test (default all: {', '.join(known)})")
    parser.add_argument("--report-only", action="store_true", help="report the last run, run nothing")
    rerun = parser.add_mutually_exclusive_group()
    rerun.add_argument("--resume", action="store_true",
                       help="run only the mutants without a result yet (after an interrupted run; tests unchanged)")
    rerun.add_argument("--survivors", action="store_true",
                       help="run only the mutants that survived or had no test (after adding tests to kill them)")
    parser.add_argument("--max-children", type=int, default=2, help="parallel test processes (default 2)")
    parser.add_argument("--target", type=float, default=0.90, help="kill rate each module must reach (default 0.90)")
    parser.add_argument("--no-diffs", action="store_true", help="do not print the survivors' diffs")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.modules) - set(known))
    if unknown:
        parser.error(f"unknown module(s) {', '.join(unknown)}: choose from {', '.join(known)} "
                     "(the only_mutate list of [tool.mutmut] in pyproject.toml)")
    if args.max_children < 1:
        parser.error(f"--max-children must be >= 1, got {args.max_children}")
    if not 0 < args.target <= 1:
        parser.error(f"--target must be in (0, 1], got {args.target}")
    modules = args.modules or known

    if not args.report_only:
        if args.resume or args.survivors:
            wanted = {"not checked"} if args.resume else {"survived", "no tests"}
            patterns = [name for module in modules for name, status in results(module).items() if status in wanted]
        else:
            patterns = [f"{configured_files()[module]}.{module}.*" for module in modules]
        # One BLAS thread: a forked mutant process inherits OpenBLAS's thread pool locked and can
        # hang in np.linalg forever (asleep, so mutmut's CPU-time limit never fires).
        single_thread = {name: "1" for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
        env = {**os.environ, **single_thread}
        command = [*mutmut_command(), "run", "--max-children", str(args.max_children), *patterns]
        done = subprocess.run(command, cwd=ROOT, env=env) if patterns else None
        if done is not None and done.returncode != 0:
            print(f"mutation.py: mutmut run failed (exit status {done.returncode})", file=sys.stderr)
            return 1

    equivalents = equivalent_names()
    all_reached = True
    print(f"\n{'module':<12}" + "".join(f"{s:>11}" for s in STATUSES) + f"{'total':>7}{'kill rate':>11}")
    survivors: list[str] = []
    for module in modules:
        statuses = results(module)
        counts = Counter(classify(status, name, equivalents) for name, status in statuses.items())
        rate = kill_rate(counts)
        complete = bool(statuses) and counts["not run"] == 0
        all_reached &= complete and rate >= args.target
        note = "" if complete else ("  (incomplete)" if statuses else "  (not run)")
        print(f"{module:<12}" + "".join(f"{counts[s]:>11}" for s in STATUSES)
              + f"{len(statuses):>7}{rate:>10.1%}" + note)
        survivors += [name for name, status in statuses.items()
                      if classify(status, name, equivalents) in ("survived", "no tests", "other")]
    if survivors:
        print(f"\n{len(survivors)} mutants not killed and not argued equivalent:")
        for name in survivors:
            print(f"\n{show(name)}" if not args.no_diffs else f"  {name}")
    return 0 if all_reached else 1


if __name__ == "__main__":
    sys.exit(main())

"""The documentation (README.md, docs/*.md, CHANGELOG.md) against the repository, the code and the
committed results: every link resolves inside the repo, the README stays short, the tables quote
the files and the code they come from, every command, path and env id a page names exists, the
test counts are what pytest collects, and the option-range table is the commands' parsers."""

import argparse
import dataclasses
import json
import re
import subprocess
import sys
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

import f3r_env
from f3r_bench.config import AGENT_SETS, REFERENCE_EPISODES
from f3r_eval import seeds

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    tomllib = pytest.importorskip("tomli")

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
PAGES = [README, ROOT / "CHANGELOG.md", *sorted(DOCS.glob("*.md")), *sorted(DOCS.glob("reports/*.md"))]
README_MAX_LINES = 250

_FENCE = re.compile(r"^```.*?^```", re.M | re.S)
_INLINE_CODE = re.compile(r"`[^`\n]*`")
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_HEADING = re.compile(r"^(#{1,6})\s+(.+?)\s*#*\s*$", re.M)


def _committed_text(relative: str) -> str:
    """The file as committed (``git show HEAD:...``), so that rerunning a script, which rewrites
    its output, does not change what the docs are checked against; the file itself outside a git
    checkout."""
    result = subprocess.run(["git", "show", f"HEAD:{relative}"], cwd=ROOT, capture_output=True, text=True)
    return result.stdout if result.returncode == 0 else (ROOT / relative).read_text()


def _prose(text: str) -> str:
    """The text without fenced code blocks and inline code (where '#' and '](' are not Markdown)."""
    return _INLINE_CODE.sub("", _FENCE.sub("", text))


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*_]|<[^>]+>", "", heading).strip().lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    anchors, seen = set(), {}
    for _, title in _HEADING.findall(_prose(path.read_text())):
        slug = _slug(title)
        count = seen.get(slug, 0)
        anchors.add(slug if count == 0 else f"{slug}-{count}")
        seen[slug] = count + 1
    return anchors


def _links(path: Path) -> list[str]:
    return [link for link in _LINK.findall(_prose(path.read_text()))
            if not re.match(r"^[a-z][a-z0-9+.-]*:", link)]  # http:, https:, mailto: are not files


def _section(text: str, heading: str) -> str:
    """The body under a Markdown heading, up to the next heading of any level."""
    return re.split(r"\n#{1,6} ", text.split(heading, 1)[1], maxsplit=1)[0]


def _table_rows(text: str) -> list[list[str]]:
    """The cells of every Markdown table row (header and separator rows included)."""
    return [[cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", line.strip()[1:-1])]
            for line in text.splitlines() if line.lstrip().startswith("|")]


def _report_table(report: str, heading: str) -> str:
    """The text under ``## <heading>`` of the benchmark report (its tables and their notes)."""
    return report.split(f"## {heading}")[1].split("\n\n", 1)[1].split("\n## ")[0].strip()


def _first_table(text: str) -> str:
    """The first table of ``text`` (its consecutive ``|`` lines)."""
    return _report_table(f"## x\n\n{text}", "x").split("\n\n")[0]


def _ignored(paths: list[Path], root: Path) -> set[Path]:
    """Those of ``paths`` that git ignores (so a fresh clone lacks them); none outside a checkout."""
    result = subprocess.run(["git", "check-ignore", "--stdin"], cwd=root, capture_output=True, text=True,
                            input="\n".join(str(p.relative_to(root)) for p in paths))
    if result.returncode not in (0, 1):  # 128: not a git checkout
        return set()
    return {root / line for line in result.stdout.splitlines() if line}


def _broken_links(page: Path, root: Path = ROOT) -> list[str]:
    """Each relative link or image of ``page`` that does not resolve to a file of the repository
    at ``root`` (or to a heading of it, for an anchor), with the reason."""
    broken, targets = [], []
    for link in _links(page):
        path, _, anchor = link.partition("#")
        target = (page.parent / path).resolve() if path else page
        if root not in target.parents:
            broken.append(f"{link}: outside the repository")
        elif not target.exists():
            broken.append(f"{link}: no such file")
        elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
            broken.append(f"{link}: no heading #{anchor} in {target.relative_to(root)}")
        else:
            targets.append(target)
    return broken + [f"{t.relative_to(root)}: ignored by git, so a fresh clone lacks it"
                     for t in _ignored(targets, root)]


def _external_links(path: Path) -> list[str]:
    """The links and images of ``path`` to an address outside the repository (http:, https:, ...)."""
    return [link for link in _LINK.findall(_prose(path.read_text())) if re.match(r"^[a-z][a-z0-9+.-]*:", link)]


def _into_shared(page: Path) -> list[str]:
    return [link for link in _links(page) if re.match(r"^(\./|\.\./)*shared/", link)]


def test_every_page_exists():
    names = {path.name for path in DOCS.glob("*.md")}
    assert {"model.md", "environment.md", "validation.md", "agents.md", "training.md", "benchmark.md",
            "speed.md", "reliability.md"} <= names
    assert (ROOT / "CHANGELOG.md").is_file()


def test_readme_is_short():
    lines = README.read_text().splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines, at most {README_MAX_LINES}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_and_image_resolves_inside_the_repo(page):
    broken = _broken_links(page)
    assert not broken, "\n".join(broken)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_page_links_outside_the_repo(page):
    """Every link points at a file of the repository: an address outside it (in inline code it is
    text, not a link) is not one."""
    assert not _external_links(page)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_page_points_into_shared(page):
    """The repository stands alone: shared/ (the seed document, the design notes) is not part of it."""
    assert not _into_shared(page)
    text = page.read_text()
    assert "shared/seed" not in text and "shared/DESIGN" not in text


def test_link_checker_catches_broken_links_anchors_and_shared(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "README.md").write_text("# Readme\n")
    page = tmp_path / "docs" / "page.md"
    page.write_text("# A title\n\n[ok](../README.md) [bad](../no_such_file.md) [anchor](#a-title) "
                    "[heading](../README.md#readme) [gone](#no-such-heading) [out](../../elsewhere.md) "
                    "[web](https://example.org) [shared](../shared/DESIGN.md)\n"
                    "```\n[in code](nowhere.md)\n# not a heading\n```\n")
    assert _links(page) == ["../README.md", "../no_such_file.md", "#a-title", "../README.md#readme",
                            "#no-such-heading", "../../elsewhere.md", "../shared/DESIGN.md"]
    assert _broken_links(page, tmp_path) == [
        "../no_such_file.md: no such file", "#no-such-heading: no heading #no-such-heading in docs/page.md",
        "../../elsewhere.md: outside the repository", "../shared/DESIGN.md: no such file"]
    assert _into_shared(page) == ["../shared/DESIGN.md"]
    assert _external_links(page) == ["https://example.org"]
    assert _anchors(page) == {"a-title"}


def test_slug_is_githubs():
    assert _slug("Parameters: the seed's table") == "parameters-the-seeds-table"
    assert _slug("The environment: `Floating3R-v0`") == "the-environment-floating3r-v0"
    assert _slug("What the seed leaves open, and what this project chose") == \
        "what-the-seed-leaves-open-and-what-this-project-chose"


def test_benchmark_tables_are_the_committed_reports():
    """README's headline tables (each track's glance table) are the committed results/benchmark.md's,
    from one real run; docs/benchmark.md links that report and copies none of its result rows; the
    report shows every figure of the run; the reference-run report quotes the run's wall time."""
    report = _committed_text("results/benchmark.md")
    data = json.loads(_committed_text("results/benchmark.json"))
    readme, page = README.read_text(), (DOCS / "benchmark.md").read_text()
    for track in ("Ideal track", "Realistic track"):
        glance = _first_table(_report_table(report, f"{track}: at a glance, success rate and median final error"))
        assert glance in readme, track
        for heading in ("at a glance, success rate and median final error", "pointing accuracy, settling and effort",
                        "tracking and the base's reaction"):
            rows = _first_table(_report_table(report, f"{track}: {heading}")).splitlines()[2:]
            assert rows and not any(row in page for row in rows), (track, heading)
    assert "(../results/benchmark.md)" in page
    reading = (DOCS / "reports" / "benchmark_reference.md").read_text()
    assert f"wall time **{data['meta']['wall_s']} s**" in reading and "(../../results/benchmark.md)" in reading
    set_up = " ".join(_section(readme, "## Set-up: the two commands").split())
    assert (f"the committed reference run, `python benchmark.py --reference` with every agent and "
            f"{data['meta']['episodes_per_realistic_scenario']} episodes per scenario, took {data['meta']['wall_s']} s "
            "on the same machine") in set_up
    assert data["meta"]["command"].startswith("python benchmark.py --reference")
    assert set(data["agents"]) == set(AGENT_SETS["all"]) and all(info["loaded"] for info in data["agents"].values())
    meta = data["meta"]
    assert (meta["episodes_per_random_scenario"], meta["episodes_per_realistic_scenario"],
            meta["episodes_per_margin_setting"]) == tuple(REFERENCE_EPISODES.values())
    assert data["meta"]["workers"] == 2 and data["meta"]["machine"].startswith("2-core")
    for path in data["figures"].values():
        assert f"]({path})" in report and (ROOT / "results" / path).exists(), path
    shown = re.findall(r"!\[[^\]]*\]\(results/(figures/[^)]+)\)", readme)
    assert shown and set(shown) <= set(data["figures"].values())


def test_validation_table_is_the_committed_run():
    data = json.loads(_committed_text("results/validation/validation.json"))
    page = (DOCS / "validation.md").read_text()
    rows = [row for row in _table_rows(page) if len(row) == 4 and row[3] in ("yes", "no")]
    expected = [[check["measured"], check["required"], "yes" if check["passed"] else "no"]
                for check in data["summary"]]
    assert [row[1:] for row in rows] == expected
    for figure in data["figures"]:
        assert f"(../results/validation/{figure})" in page, figure


def test_speed_block_is_the_committed_file_verbatim():
    page = (DOCS / "reports" / "speed.md").read_text()
    block = page.split("<!-- speed-table:start -->")[1].split("<!-- speed-table:end -->")[0]
    assert block.strip() == _committed_text("results/speed.md").strip()


def test_classical_cost_table_is_the_committed_output():
    page_rows = _table_rows((DOCS / "agents.md").read_text())
    committed = _table_rows(_committed_text("results/classical/agent_cost.txt"))[2:]  # header, separator
    assert committed and all(row in page_rows for row in committed)


def test_ppo_v0_results_table_is_its_record():
    """The v0 PPO report's held-out table is the converted policy's record (its ``held_out``, copied
    from the record of the earlier trainer's policy)."""
    record = json.loads((ROOT / "agents" / "policies" / "ppo_v0.json").read_text())["held_out"]
    page = (DOCS / "reports" / "ppo.md").read_text()
    keys = {("static (default)", "PPO"): "ppo_static", ("static (default)", "classical"): "classical_static",
            ("linear, 0.1 rad/s", "PPO"): "ppo_linear", ("linear, 0.1 rad/s", "classical"): "classical_linear"}
    found = set()
    for row in _table_rows(_section(page, "## Results of the v0 policy")):
        key = keys.get(tuple(row[:2]))
        if key is None:
            continue
        found.add(key)
        r = record[key]
        cells = [cell.replace("**", "").replace("°", "").replace("−", "-") for cell in row[2:]]
        assert cells[0] == f"{round(100 * r['success_rate'])} %", key
        for cell, name in zip(cells[1:4], ("median_final_error_deg", "p90_final_error_deg",
                                            "median_steady_error_deg")):
            assert float(cell) == float(f"{r[name]:.2g}"), (key, name, cell)
        assert cells[4] == f"{r['median_settle_time_s']:.2f} s ({r['p90_settle_time_s']:.2f} s)", key
        assert cells[5] == f"{r['mean_return']:.1f}", key
    assert found == set(keys.values())


def test_ppo_throughput_table_is_the_committed_run():
    runs = json.loads(_committed_text("results/ppo/throughput.json"))
    assert runs
    rows = [[cell.replace("**", "").split(" ")[0] for cell in row]
            for row in _table_rows(_section((DOCS / "reports" / "ppo.md").read_text(),
                                            "## Throughput and the vec-env choice"))]
    for run in runs:
        expected = [str(run["n_envs"]), run["vec_env"].capitalize(), str(run["torch_threads"]),
                    str(run["n_steps"]), str(run["batch_size"]),
                    str(Decimal(str(run["steps_per_s"])).quantize(Decimal(1), ROUND_HALF_UP))]
        assert expected in rows, expected


def test_servo_gains_the_pages_state_are_the_codes():
    """The joint-rate servo's default gains (f3r_env.interfaces.SERVO_GAIN) where docs/reports/learning_v0.md
    and hyperparams/ppo.yml state them, and the encoder servo's (agents.zoo.ENCODER_SERVO_GAIN) in
    docs/reports/realistic_agent.md."""
    from agents.zoo import ENCODER_SERVO_GAIN
    from f3r_env.interfaces import SERVO_GAIN

    def written(gains):
        return "(" + ", ".join(f"{g:g}" for g in gains) + ")"

    learning = (DOCS / "reports" / "learning_v0.md").read_text()
    assert f"Gains `{written(SERVO_GAIN)}` normalized torque per rad/s" in learning
    default_rows = [row for row in _table_rows(learning) if row[0].endswith("(the default)")]
    assert [row[0] for row in default_rows] == [f"**{written(SERVO_GAIN)}** (the default)"]
    assert f"at its default\n# gains {written(SERVO_GAIN)}:" in (ROOT / "hyperparams" / "ppo.yml").read_text()
    assert (f"`agents.zoo.ENCODER_SERVO_GAIN` = {written(ENCODER_SERVO_GAIN)}"
            in " ".join((DOCS / "reports" / "realistic_agent.md").read_text().split()))


def test_seed_table_is_f3r_env_seeds():
    rows = {row[0]: row for row in _table_rows(_section((DOCS / "environment.md").read_text(), "## Seed ranges"))}
    ranges = {name: getattr(seeds, name) for name in seeds.__all__ if isinstance(getattr(seeds, name), range)}
    for name, values in ranges.items():
        first, last = (int(v.replace("_", "")) for v in rows[f"`{name}`"][1].split(".."))
        assert range(first, last + 1) == values, name
    benchmark = rows["`BENCHMARK_START`, `BENCHMARK_BLOCK`"]
    assert benchmark[1] == f"{seeds.BENCHMARK_START:_} .."
    assert f"{seeds.BENCHMARK_START:_} + {seeds.BENCHMARK_BLOCK:_}·*k*" in benchmark[2]
    assert f"{seeds.BENCHMARK_START:_} + {seeds.BENCHMARK_BLOCK:_}·*k* + *i*" in (DOCS / "benchmark.md").read_text()


def test_parameter_table_gives_the_defaults_of_params():
    rows = _table_rows(_section((DOCS / "environment.md").read_text(), "## Parameters: the seed's table"))
    defaults = f3r_env.Params()
    checked = set()
    for row in rows:
        match = re.fullmatch(r"`(\w+)`", row[1])
        if not match or not hasattr(defaults, match.group(1)):
            continue
        name, value = match.group(1), getattr(defaults, match.group(1))
        if name == "link_inertias":
            assert row[2] == f"{value[0][0]:g} I₃ each" and all(v == value[0][0] for axes in value for v in axes)
        else:
            assert row[2] == ", ".join(f"{v:g}" for v in (value if isinstance(value, tuple) else (value,))), name
        checked.add(name)
    assert checked == {field.name for field in dataclasses.fields(defaults)}


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def _names(requirements) -> set[str]:
    """Distribution names of requirement strings; ``floating3r[x]`` becomes the extra's name ``x``."""
    names = set()
    for requirement in requirements:
        own = re.fullmatch(r"floating3r\[(\w+)\]", requirement)
        names.add(own.group(1) if own else re.match(r"\s*([A-Za-z0-9_.-]+)", requirement).group(1).lower())
    return names


def test_readme_install_table_is_pyprojects_extras():
    project = _pyproject()["project"]
    extras = project["optional-dependencies"]
    rows = {row[0]: row for row in _table_rows(_section(README.read_text(), "## Set-up: the two commands"))}
    assert _names(re.split(r"[+,]", rows["`pip install .`"][1])) == _names(project["dependencies"])
    for extra, requirements in extras.items():
        documented = {name.strip().lower() for name in re.split(r"[+,]", rows[f"`.[{extra}]`"][1])}
        assert documented == _names(requirements), extra
    for page in PAGES:  # every extra the docs name exists
        for extra in re.findall(r"\.\[(\w+)\]", page.read_text()):
            assert extra in extras, (page.name, extra)


def test_readme_commands_are_pyprojects_entry_points():
    scripts = _pyproject()["project"]["scripts"]
    rows = _table_rows(_section(README.read_text(), "## Quick start"))
    documented = {row[1].strip("`") for row in rows if row[1].startswith("`floating3r-")}
    assert documented == set(scripts)


def test_readme_environment_table_matches_the_code():
    section = _section(README.read_text(), "## The environment: `Floating3R-v0`")
    defaults = f3r_env.Params()
    assert f"{f3r_env.MAX_EPISODE_STEPS} steps of 0.02 s" in section
    assert f"({', '.join(f'{v:g}' for v in defaults.torque_limits)} N m)" in section
    assert f"a {defaults.base_mass:g} kg free-floating base (J = {defaults.base_inertia:g} kg m²)" in section


def test_speed_prose_quotes_the_committed_run():
    """The figures docs/reports/speed.md quotes outside the verbatim block (the goal's verdict) are the
    committed results/speed.json's."""
    figures = json.loads(_committed_text("results/speed.json"))
    step, parts = figures["step"], figures["step_attribution_us"]
    page = (DOCS / "reports" / "speed.md").read_text().split("<!-- speed-table:end -->")[1]
    ratio = step["overhead_ratio_vs_reacher"]
    assert f"{ratio:.2f}× Reacher-v5's in the committed run" in page
    assert f"({step['Floating3R-v0']['overhead_us']:.2f} µs against {step['Reacher-v5']['overhead_us']:.2f} µs)" in page
    assert ("does not meet it" in page) == (ratio > 0.5)
    floors = [value for name, value in parts.items() if name.startswith("floor")]
    assert f"({floors[0]:.2f} µs and {floors[1]:.2f} µs in the committed run)" in page


# -- what the pages name exists: commands, files, env ids, test counts ----------------------------

CURRENT_PAGES = [README, *sorted(DOCS.glob("*.md")), *sorted(DOCS.glob("reports/*.md"))]  # CHANGELOG.md names what was, too
_PATH = re.compile(r"(?<![\w/.])((?:scripts|tests|agents|f3r_env|f3r_bench|f3r_train|results|assets)/[\w./*<>-]*\w)")


def _runnable_module(name: str) -> bool:
    """Whether ``python -m name`` runs something: a module with a ``__main__`` block, or a package
    with a ``__main__`` module."""
    import importlib.util

    try:
        spec = importlib.util.find_spec(name)
    except ModuleNotFoundError:
        return False
    if spec is None:
        return False
    if spec.submodule_search_locations is not None:
        return importlib.util.find_spec(f"{name}.__main__") is not None
    return spec.origin is not None and "__main__" in Path(spec.origin).read_text()


@pytest.mark.parametrize("page", CURRENT_PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_command_and_path_a_page_names_exists(page):
    """``python -m X`` runs a module, ``python X.py`` and every repository path named (scripts/,
    tests/, results/, ...) exist: a renamed script or module leaves no stale command in the docs."""
    text = page.read_text()
    modules = set(re.findall(r"python3? -m ([A-Za-z_][\w.]*)", text))
    missing = [f"python -m {m}" for m in sorted(modules) if not _runnable_module(m)]
    files = set(re.findall(r"python3? ((?:[\w-]+/)*[\w-]+\.py)\b", text)) | set(_PATH.findall(text))
    missing += [f for f in sorted(files) if "<" not in f and not any(ROOT.glob(f))]
    assert not missing, missing


def test_command_checker_catches_a_retired_script_and_module():
    assert _runnable_module("agents.pd") and _runnable_module("f3r_train") and _runnable_module("pytest")
    assert not _runnable_module("agents.no_such_module") and not _runnable_module("agents.base")
    assert _PATH.findall("`python scripts/seed_closed_loop.py --plain`, `tests/test_robust_*.py`") == \
        ["scripts/seed_closed_loop.py", "tests/test_robust_*.py"]
    assert not any(ROOT.glob("scripts/seed_closed_loop.py")) and any(ROOT.glob("tests/test_robust_*.py"))


def test_the_registered_env_ids_are_the_documented_ones():
    """Every id ``import f3r_env`` registers is in the README's env table and docs/environment.md,
    every Floating3R id a page names is registered, and the camera variant's documented keywords are
    its registration's."""
    import gymnasium

    registered = {env_id for env_id, spec in gymnasium.registry.items()
                  if str(spec.entry_point).startswith("f3r_env")}
    assert {"Floating3R-v0", "Floating3RCamera-v0", "Floating3RJointRate-v0"} <= registered
    readme_env = _section(README.read_text(), "## The environment: `Floating3R-v0`")
    environment = (DOCS / "environment.md").read_text()
    for env_id in registered:
        assert f"`{env_id}`" in readme_env and f"`{env_id}`" in environment, env_id
    for page in PAGES:
        for env_id in set(re.findall(r"\bFloating3R\w*-v\d+", page.read_text())):
            assert env_id in registered, (page.name, env_id)
    kwargs = gymnasium.registry["Floating3RCamera-v0"].kwargs
    written = ", ".join(f"{key}={value!r}".replace("'", '"') for key, value in kwargs.items())
    assert f"`Floating3R-v0` with `{written}`" in readme_env
    assert f"`Floating3R-v0` with `{written}`" in environment


_COUNTED = re.compile(r"`(tests/test_[\w*]+\.py)` \((\d+) tests")


@pytest.mark.slow
def test_documented_test_counts_are_what_pytest_collects():
    """Each "`tests/test_x.py` (N tests" of a page is the number pytest collects from those files."""
    claims = [(page.name, pattern, int(n)) for page in PAGES for pattern, n in _COUNTED.findall(page.read_text())]
    assert claims  # agents.md and reliability.md state counts
    files = sorted({str(path.relative_to(ROOT)) for _, pattern, _ in claims for path in ROOT.glob(pattern)})
    result = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *files],
                            cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    collected = [line.split("::")[0] for line in result.stdout.splitlines() if "::" in line]
    for page, pattern, documented in claims:
        count = sum(1 for path in collected if Path(path).match(pattern))
        assert count == documented, f"{page}: {pattern} has {count} tests, the page says {documented}"


# -- the option-range table of docs/reliability.md against the commands' parsers ------------------

RANGED_COMMANDS = {
    "benchmark.py": "f3r_bench.cli:main",
    "python -m f3r_validate": "f3r_validate.run:main",
    "python -m agents.pointing": "agents.pointing:main",
    "python -m agents.cost": "agents.cost:main",
    "train.py": "f3r_train.cli:main",
}
_RANGE = re.compile(r"(integer|number) (?:in ([\[(])(\S+), (\S+)\]|(>=|>) (\S+))")


class _Parser(Exception):
    """Raised by the patched ``parse_args`` to hand the command's parser back, before it runs."""


def _parser_of(command: str, monkeypatch) -> argparse.ArgumentParser:
    """The argparse parser a command's ``main`` builds, taken at its ``parse_args`` call (so
    nothing runs)."""
    import importlib

    from f3r_eval import cli

    def capture(self, *args, **kwargs):
        raise _Parser(self)

    module, _, function = RANGED_COMMANDS[command].partition(":")
    main = getattr(importlib.import_module(module), function)
    with monkeypatch.context() as patch:
        patch.setattr(cli.ArgumentParser, "parse_args", capture)
        with pytest.raises(_Parser) as caught:
            main([])
    return caught.value.args[0]


def _ranged_options(parser: argparse.ArgumentParser) -> set[str]:
    """The options whose type checks a range (``f3r_env.cli.int_in``/``float_in``, or training's
    bounded fields)."""
    return {action.option_strings[0] for action in parser._actions
            if getattr(action.type, "__name__", "") in ("integer", "number", "parse")}


def _range_table() -> list[tuple[str, str, str]]:
    text = (DOCS / "reliability.md").read_text()
    block = text.split("<!-- option-ranges:start -->")[1].split("<!-- option-ranges:end -->")[0]
    return [(row[0].strip("`"), row[1].strip("`"), row[2]) for row in _table_rows(block)[2:]]


def _edges(accepts: str) -> tuple[list[float], list[float]]:
    """Values a documented range accepts (its finite edges) and values just outside it."""
    match = _RANGE.fullmatch(accepts)
    assert match, accepts
    kind, bracket, low, high, sign, bound = match.groups()
    number = int if kind == "integer" else float

    def step(x):  # the next value beyond x: 1 for an integer, a relative 1e-6 for a number
        return 1 if kind == "integer" else 1e-6 * max(1.0, abs(x))

    if bracket:
        low, high, inclusive = number(low), number(high), bracket == "["
        inside, outside = [high], [high + step(high)]
    else:
        low, inclusive = number(bound), sign == ">="
        inside, outside = [low + 1000 * step(low)], []
    if inclusive:
        inside.append(low)
        outside.append(low - step(low))
    else:
        outside.append(low)
    return inside, outside


def test_option_range_table_is_the_commands_parsers(monkeypatch, capsys):
    """Every ranged option of every command is in the table, with the range its parser accepts:
    the edges are taken, a value just outside is refused in one line with status 2 naming it."""
    rows = _range_table()
    documented: dict[str, set[str]] = {}
    for command, option, _ in rows:
        documented.setdefault(command, set()).add(option)
    assert set(documented) == set(RANGED_COMMANDS)
    for command in RANGED_COMMANDS:
        parser = _parser_of(command, monkeypatch)
        assert _ranged_options(parser) == documented[command], command
        for row_command, option, accepts in rows:
            if row_command != command:
                continue
            inside, outside = _edges(accepts)
            dest = next(a.dest for a in parser._actions if option in a.option_strings)
            for value in inside:
                parsed = getattr(argparse.ArgumentParser.parse_args(parser, [option, repr(value)]), dest)
                assert parsed == value, (command, option, value)
            for value in outside:
                with pytest.raises(SystemExit) as refused:
                    argparse.ArgumentParser.parse_args(parser, [option, repr(value)])
                assert refused.value.code == 2, (command, option, value)
                message = capsys.readouterr().err.strip()
                assert len(message.splitlines()) == 1 and option in message, (command, option, message)


def test_training_ranges_are_its_configs_bounds():
    """The train.py rows are f3r_train.config.Config's bounds, word for word."""
    from f3r_train.config import Config, option_name

    expected = {option_name(field.name): field.metadata["bounds"].describe()
                .replace("an integer", "integer").replace("a finite number", "number")
                for field in dataclasses.fields(Config) if "bounds" in field.metadata}
    assert {option: accepts for command, option, accepts in _range_table() if command == "train.py"} == expected


def test_recipe_ranges_are_its_hyperparameter_bounds():
    """The recipe-key table of docs/reliability.md is f3r_train.config.HYPERPARAMETER_BOUNDS, word for word."""
    from f3r_train.config import HYPERPARAMETER_BOUNDS

    text = (DOCS / "reliability.md").read_text()
    block = text.split("<!-- recipe-ranges:start -->")[1].split("<!-- recipe-ranges:end -->")[0]
    documented = {row[0].strip("`"): row[1] for row in _table_rows(block)[2:]}
    assert documented == {key: bounds.describe().replace("an integer", "integer").replace("a finite number", "number")
                          for key, bounds in HYPERPARAMETER_BOUNDS.items()}
    for accepts in documented.values():
        _edges(accepts)  # in the forms the option table uses


def test_range_edges_read_the_documented_forms():
    assert _edges("integer in [1, 1000]") == ([1000, 1], [1001, 0])
    assert _edges("number in (0, 1]") == ([1], [1 + 1e-6, 0.0])
    assert _edges("integer >= 2") == ([1002, 2], [1])
    assert _edges("number > 0") == ([1e-3], [0.0])

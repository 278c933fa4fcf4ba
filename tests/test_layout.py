"""The layout shows the data flow params -> model -> env -> evaluation -> agents -> benchmark /
training: no module imports a package above its own, and the env installs without the extras'
packages. The modules moved out of ``f3r_env`` leave aliases at their old paths; those aliases are
the only modules of ``f3r_env`` that name a package above it, and nothing of the env imports them."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYER = {"f3r_env": 0, "f3r_eval": 1, "agents": 2, "f3r_validate": 2, "f3r_bench": 3, "f3r_train": 3}
"""Each package may import its own layer and those below; the agents and validation are siblings, so are the
benchmark and training."""

MOVED = {"f3r_env/metrics.py": "f3r_eval.metrics", "f3r_env/seeds.py": "f3r_eval.seeds",
         "f3r_env/files.py": "f3r_eval.files", "f3r_env/machine.py": "f3r_eval.machine", "f3r_env/cli.py": "f3r_eval.cli",
         "f3r_env/wrappers.py": "f3r_eval.wrappers", "f3r_env/validate.py": "f3r_validate.run",
         "f3r_env/validation_report.py": "f3r_validate.report", "f3r_env/reference.py": "f3r_validate.reference"}
"""The aliases left at the old paths (each *is* its new module once imported), and where each went."""


def _imported_packages(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def _upward_imports(package_dir: Path) -> list[str]:
    own = package_dir.name
    found = []
    for path in sorted(package_dir.rglob("*.py")):
        if str(path.relative_to(ROOT)) in MOVED:
            continue  # an alias of a moved module: checked by test_moved_modules_are_aliases
        for name in _imported_packages(path):
            if name in LAYER and name != own and LAYER[name] >= LAYER[own]:
                found.append(f"{path.relative_to(ROOT)} imports {name}")
    return found


@pytest.mark.parametrize("package", sorted(LAYER))
def test_no_package_imports_upward_or_sideways(package):
    assert _upward_imports(ROOT / package) == []


def test_the_check_sees_an_upward_import(tmp_path):
    (tmp_path / "f3r_env").mkdir()
    (tmp_path / "f3r_env" / "bad.py").write_text("def f():\n    from agents.pd import SeedPD\n")
    global ROOT
    saved, ROOT = ROOT, tmp_path
    try:
        assert _upward_imports(tmp_path / "f3r_env") == ["f3r_env/bad.py imports agents"]
    finally:
        ROOT = saved


@pytest.mark.parametrize("old", sorted(MOVED))
def test_moved_modules_are_aliases(old):
    """An alias module is a docstring and the one import that puts the new module under the old name:
    nothing else (no code that could drift from the new module's)."""
    tree = ast.parse((ROOT / old).read_text())
    body = tree.body[1:] if isinstance(tree.body[0], ast.Expr) else tree.body
    new = MOVED[old]
    alias = ["import sys", f"import {new}", f"sys.modules[__name__] = {new}"]
    if old == "f3r_env/validate.py":  # python -m f3r_env.validate: the command, under its old name
        alias.insert(2, f"if __name__ == '__main__':\n    sys.exit({new}.main(prog='python -m f3r_env.validate'))")
    assert [ast.unparse(node) for node in body] == alias
    name = old.removesuffix(".py").replace("/", ".")
    code = f"import importlib; assert importlib.import_module({name!r}) is importlib.import_module({new!r})"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr


def test_nothing_in_the_env_imports_a_moved_module():
    aliases = {old.removesuffix(".py").replace("/", ".") for old in MOVED}
    found = []
    for path in sorted((ROOT / "f3r_env").rglob("*.py")):
        if str(path.relative_to(ROOT)) in MOVED:
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                named = {node.module} | {f"{node.module}.{alias.name}" for alias in node.names}
            elif isinstance(node, ast.Import):
                named = {alias.name for alias in node.names}
            else:
                continue
            found += [f"{path.relative_to(ROOT)} imports {name}" for name in sorted(named & aliases)]
    assert found == []


def test_the_env_does_not_load_the_packages_above_it():
    """Making, resetting and stepping every registered id loads no module of the evaluation package
    (or any package above the env)."""
    code = (
        "import sys, gymnasium, f3r_env\n"
        "for env_id in sorted(i for i in gymnasium.registry if i.startswith('Floating3R')):\n"
        "    env = gymnasium.make(env_id); env.reset(seed=0); env.step(env.action_space.sample()); env.close()\n"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {sorted(set(LAYER) - {'f3r_env'})!r}))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                            env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_the_env_runs_without_the_extras_packages():
    """``pip install .`` installs mujoco, gymnasium and numpy only: making, resetting, stepping and
    rendering the env (ideal, camera and action-interface variants) must not import scipy, matplotlib, tqdm, torch or SB3."""
    code = (
        "import sys, gymnasium, f3r_env\n"
        "for env_id in ('Floating3R-v0', 'Floating3RCamera-v0', 'Floating3RJointRate-v0', 'Floating3RCameraRate-v0'):\n"
        "    env = gymnasium.make(env_id, render_mode='rgb_array', width=32, height=32)\n"
        "    env.reset(seed=0); env.step(env.action_space.sample()); env.render(); env.close()\n"
        "extras = ('scipy', 'matplotlib', 'tqdm', 'torch', 'stable_baselines3', 'tensorboard')\n"
        "print(sorted(m for m in extras if m in sys.modules))\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                            env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"


def test_no_source_file_edits_sys_path():
    """The package is installed; nothing finds the project's own modules by editing sys.path. The one
    exception is a user's agent given as 'module:Factory' from the working directory, which
    agents.base puts on sys.path only while that import runs."""
    allowed = {"agents/base.py"}
    offenders = []
    for folder in ("f3r_env", "agents", "f3r_bench", "f3r_train", "scripts", "tests"):
        for path in (ROOT / folder).rglob("*.py"):
            if path.name == "test_layout.py" or str(path.relative_to(ROOT)) in allowed:
                continue
            if "sys.path.insert" in path.read_text() or "sys.path.append" in path.read_text():
                offenders.append(str(path.relative_to(ROOT)))
    for name in ("benchmark.py", "train.py"):
        if "sys.path" in (ROOT / name).read_text():
            offenders.append(name)
    assert offenders == []

"""Packaging: a wheel built from the repo works in a fresh virtual environment, outside the repo,
and the packages stay free of torch."""

import shutil
import subprocess
import sys
import sysconfig
import textwrap
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    source = tmp_path_factory.mktemp("source")
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    for name in ("f3r_env", "f3r_eval", "f3r_validate", "agents", "assets", "f3r_bench", "f3r_train", "hyperparams"):  # without the editable install's in-place build
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyd"))
    dist = tmp_path_factory.mktemp("dist")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w",
                    str(dist), str(source)], check=True, capture_output=True)
    (path,) = dist.glob("floating3r-*.whl")
    return path


@pytest.mark.slow
def test_wheel_contains_the_model_xml(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    assert "f3r_env/assets/floating3r.xml" in names
    assert "f3r_env/env.py" in names and "agents/base.py" in names
    for package in ("f3r_eval", "f3r_validate"):  # the packages moved out of f3r_env, and the aliases at the old paths
        sources = {str(path.relative_to(ROOT)) for path in (ROOT / package).glob("*.py")}
        assert f"{package}/__init__.py" in sources and sources <= set(names), sorted(sources - set(names))
    assert {f"f3r_env/{name}.py" for name in ("metrics", "seeds", "wrappers", "files", "machine", "cli", "validate",
                                              "validation_report", "reference")} <= set(names)
    shipped = {str(path.relative_to(ROOT)) for path in (ROOT / "agents" / "policies").rglob("*") if path.is_file()}
    assert "agents/policies/realistic_ppo/Floating3RCamera-v0/config.yml" in shipped
    assert shipped <= set(names), sorted(shipped - set(names))  # every shipped policy file, the zoo runs' folders too


def _fresh_venv_with(wheel: Path, folder: Path) -> tuple[Path, Path]:
    """A fresh venv in ``folder`` with the wheel installed and this interpreter's site-packages
    (the dependencies) behind its own; its python and its site-packages."""
    env_dir = folder / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    site = Path(subprocess.run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                               check=True, capture_output=True, text=True).stdout.strip())
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target", str(site), str(wheel)],
                   check=True, capture_output=True)
    # The dependencies (mujoco, gymnasium, ...) come from this interpreter's site-packages, appended
    # after the fresh venv's own: a .pth line is not itself a site dir, so an editable install of
    # the repo there is not picked up; the tests assert on the modules' __file__.
    (site / "deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    return python, site


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_makes_and_steps_the_env_from_outside_the_repo(wheel, tmp_path):
    python, site = _fresh_venv_with(wheel, tmp_path)
    code = textwrap.dedent(f"""
        import gymnasium, f3r_env, agents, sys
        assert f3r_env.__file__.startswith({str(site)!r}), f3r_env.__file__
        from f3r_env import metrics
        assert metrics.__name__ == "f3r_eval.metrics" and metrics.__file__.startswith({str(site)!r}), metrics
        from f3r_env.model import XML_PATH
        assert str(XML_PATH).startswith({str(site)!r}), XML_PATH
        env = gymnasium.make("Floating3R-v0", render_mode="rgb_array", width=64, height=64)
        obs, info = env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert env.render().shape == (64, 64, 3)
        assert "torch" not in sys.modules
        print("ok", obs.shape)
    """)
    result = subprocess.run([str(python), "-c", code], capture_output=True, text=True, cwd=tmp_path,
                            env={"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"})
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == ["ok", "(18,)"]


@pytest.mark.slow
def test_wheel_carries_the_training_command_line_that_runs_outside_the_repo(wheel, tmp_path):
    names = set(zipfile.ZipFile(wheel).namelist())
    for module in ("__init__", "__main__", "cli", "config", "run", "rundir", "checkpoints", "callbacks"):
        assert f"f3r_train/{module}.py" in names, module
    assert {"f3r_train/hyperparams/ppo.yml", "f3r_train/hyperparams/sac.yml"} <= names  # the shipped recipes
    assert "f3r_eval/files.py" in names
    python, site = _fresh_venv_with(wheel, tmp_path)
    code = textwrap.dedent(f"""
        import sys
        from importlib.metadata import entry_points
        main = entry_points(group="console_scripts")["floating3r-train"].load()
        import f3r_train
        assert f3r_train.__file__.startswith({str(site)!r}), f3r_train.__file__
        main(sys.argv[1:])
    """)
    env = {"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"}
    shown = subprocess.run([str(python), "-c", code, "--help"], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert shown.returncode == 0, shown.stderr
    assert "--n-timesteps" in shown.stdout and "hyperparams/<algo>.yml" in shown.stdout
    refused = subprocess.run([str(python), "-c", code, "--run-dir", str(tmp_path / "r"), "--hyperparams", "gamma:5"],
                             capture_output=True, text=True, cwd=tmp_path, env=env)
    assert refused.returncode == 2 and "gamma" in refused.stderr and "[0, 1]" in refused.stderr, refused.stderr
    # the recipe the installed command read: the wheel's own copy, not the repository's
    assert "site-packages/f3r_train/hyperparams/ppo.yml" in refused.stderr, refused.stderr


def test_importing_the_packages_does_not_import_torch():
    code = "import sys, f3r_env, f3r_env.env, agents; assert 'torch' not in sys.modules, 'torch imported'"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr


def test_importing_the_training_package_does_not_import_torch():
    """train.py's options are checked (and refused) before torch is imported."""
    code = ("import sys, f3r_train, f3r_train.cli, f3r_train.run, f3r_train.checkpoints; "
            "assert 'torch' not in sys.modules, 'torch imported'")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr


@pytest.mark.slow
def test_wheel_carries_the_benchmark_and_validation_commands_that_run_outside_the_repo(wheel, tmp_path):
    python, site = _fresh_venv_with(wheel, tmp_path)
    env = {"MUJOCO_GL": "egl", "PATH": "/usr/bin:/bin"}

    def command(name: str, *args: str) -> subprocess.CompletedProcess:
        code = textwrap.dedent(f"""
            import sys
            from importlib.metadata import entry_points
            main = entry_points(group="console_scripts")[{name!r}].load()
            assert main.__module__.split(".")[0] in sys.modules
            assert sys.modules[main.__module__].__file__.startswith({str(site)!r})
            sys.exit(main(sys.argv[1:]))
        """)
        return subprocess.run([str(python), "-c", code, *args], capture_output=True, text=True, cwd=tmp_path, env=env)

    listed = command("floating3r-benchmark", "--list")
    assert listed.returncode == 0, listed.stderr
    assert "seed-example-1" in listed.stdout and "ppo" in listed.stdout
    refused = command("floating3r-benchmark", "--bootstrap", "0")
    assert refused.returncode == 2 and "--bootstrap" in refused.stderr, refused.stderr
    shown = command("floating3r-validate", "--help")
    assert shown.returncode == 0 and "--states" in shown.stdout, shown.stderr
    for module in ("f3r_validate", "f3r_env.validate"):  # the command's module, and its old name
        refused = subprocess.run([str(python), "-m", module, "--states", "0"], capture_output=True, text=True,
                                 cwd=tmp_path, env=env)
        assert refused.returncode == 2 and f"python -m {module}: error:" in refused.stderr, refused.stderr
    one_case = command("floating3r-benchmark", "--scenarios", "seed-example-1", "--agents", "pd", "--no-figures",
                       "--no-frames", "--quiet", "--workers", "1")
    assert one_case.returncode == 0, one_case.stderr
    assert (tmp_path / "runs" / "benchmark" / "benchmark.json").is_file()

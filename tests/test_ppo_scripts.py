"""The scripts behind the PPO figures run and print or write what they claim:
scripts/ppo_variants.py (the variants table), scripts/ppo_learning_curve.py (the learning curve),
scripts/ppo_throughput.py (the throughput table) and scripts/pointing_floor.py (the floors and the
shipped policy's local gain); each refuses bad input in one line, before any work."""

from __future__ import annotations

import importlib.util
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

pytest.importorskip("stable_baselines3")

from f3r_eval.seeds import HELD_OUT  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _script(*args: str) -> str:
    result = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


def _load(name: str):
    """A script in scripts/ as a module (they are not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "scripts" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    run = tmp_path_factory.mktemp("ppo_scripts") / "run"
    _script("train.py", "--run-dir", str(run), "--n-envs", "2", "--no-progress-bar", "--no-tensorboard",
            "--n-steps", "128", "--batch-size", "128", "--n-epochs", "1", "--net-arch", "16,16",
            "--total-timesteps", "1024", "--eval-freq", "512", "--n-eval-episodes", "1", "--checkpoint-freq", "0")
    return run  # (1024 steps: each env ends an episode, so the log has a training return)


@pytest.mark.slow
def test_ppo_variants_summarizes_a_run(run, tmp_path):
    out = tmp_path / "variants.json"
    printed = _script("scripts/ppo_variants.py", str(run), "--episodes", "2", "--json", str(out))
    data = json.loads(out.read_text())
    row, = data["runs"]
    assert row["run"] == "run" and row["model"] == "final_model.zip" and not row["interrupted"]
    assert row["settings"]["action_mode"] == "camera_rate" and row["settings"]["total_timesteps"] == 1024
    assert row["eval_history"]["timesteps"] == [512, 1024]
    held = row["held_out"]
    assert held["episodes"] == 2 and held["seed_first"] == HELD_OUT.start == data["seed_first"]
    assert len(held["failed_seeds"]) == round(2 * (1 - held["success_rate"]))
    assert set(held["failed_seeds"]) <= {HELD_OUT.start, HELD_OUT.start + 1}
    assert f"held-out success {100 * held['success_rate']:.0f} %" in printed


@pytest.mark.slow
def test_ppo_learning_curve_draws_the_run_and_its_earlier_logs(run, tmp_path):
    out = tmp_path / "figures" / "curve.png"
    assert "wrote" in _script("scripts/ppo_learning_curve.py", str(run), "--out", str(out))
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    curve = _load("ppo_learning_curve")
    rows = curve.training_log(run)
    assert rows and all(r["rollout/ep_rew_mean"] for r in rows)
    # a run resumed into its directory kept its earlier log as progress-1.csv: read first
    resumed = tmp_path / "resumed"
    resumed.mkdir()
    (resumed / "progress-1.csv").write_text("rollout/ep_rew_mean,time/total_timesteps\n-5.0,100\n")
    (resumed / "progress.csv").write_text("rollout/ep_rew_mean,time/total_timesteps\n-4.0,200\n")
    assert [r["time/total_timesteps"] for r in curve.training_log(resumed)] == ["100", "200"]


@pytest.mark.slow
def test_ppo_throughput_measures_a_setting(tmp_path):
    out = tmp_path / "throughput.json"
    printed = _script("scripts/ppo_throughput.py", "--steps", "256", "--only",
                      "n_envs=2,vec_env=dummy,torch_threads=1,n_steps=128,batch_size=128", "--json", str(out))
    row, = json.loads(out.read_text())
    assert row["n_envs"] == "2" and row["default"] is False and row["steps_per_s"] > 0
    assert f"steps_per_s={row['steps_per_s']}" in printed


@pytest.mark.parametrize("script, argv, words", [
    ("ppo_variants", ["{run}", "--episodes", "0"], ["--episodes", "[1, 100000]"]),
    ("ppo_variants", ["{missing}"], ["no such run directory"]),
    ("ppo_variants", ["{empty}"], ["no config.json"]),
    ("ppo_variants", ["{empty}", "--json", "{file}/x.json"], ["--json", "not a folder"]),
    ("ppo_learning_curve", ["{missing}"], ["evaluations.npz", "no such file"]),
    ("ppo_throughput", ["--steps", "0"], ["--steps", ">= 1"]),
    ("ppo_throughput", ["--only", "n_envs"], ["--only", "key=value"]),
    ("ppo_throughput", ["--only", "n_envs=2", "--json", "{file}/x.json"], ["--json", "not a folder"]),
])
def test_the_scripts_refuse_bad_input_in_one_line_before_any_work(tmp_path, capsys, script, argv, words):
    (tmp_path / "empty").mkdir()
    (tmp_path / "file").write_text("a file, not a folder")
    names = {"run": tmp_path / "empty", "missing": tmp_path / "missing", "empty": tmp_path / "empty",
             "file": tmp_path / "file"}
    with pytest.raises(SystemExit) as exit_:
        _load(script).main([a.format(**names) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2
    assert len(err) == 1 and ": error: " in err[0], err
    for word in words:
        assert word in err[0], (word, err)


@pytest.mark.slow
def test_pointing_floor_prints_the_floors_and_the_shipped_policys_gain():
    printed = _script("scripts/pointing_floor.py", "--episodes", "2")
    floors = [float(x) for x in re.findall(r"k_p = \S+ /s: median final error (\S+) deg", printed)]
    assert len(floors) == 3 and floors[0] > floors[1] > floors[2] > 0  # falls with the gain
    gains = [(float(a), float(b)) for a, b in re.findall(r"w_x from los_y (\S+), w_y from los_x (\S+)\)", printed)]
    assert len(gains) == 3
    for w_x, w_y in gains:  # docs/reports/ppo.md's 52-62 rad/s per rad, turning the camera toward the target
        assert 45 < -w_x < 70 and 45 < w_y < 70


def test_learning_curve_module_reads_no_run_at_import():
    assert callable(_load("ppo_learning_curve").training_log) and np is not None

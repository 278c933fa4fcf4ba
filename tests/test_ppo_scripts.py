"""The scripts behind the README's PPO figures run and print or write what they claim:
scripts/ppo_variants.py (the variants table) and scripts/pointing_floor.py (the floors and the
shipped policy's local gain)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("stable_baselines3")

ROOT = Path(__file__).resolve().parent.parent


def _script(*args: str) -> str:
    result = subprocess.run([sys.executable, *args], cwd=ROOT, capture_output=True, text=True, timeout=180)
    assert result.returncode == 0, result.stderr[-3000:]
    return result.stdout


def test_ppo_variants_summarizes_a_run(tmp_path):
    run = tmp_path / "run"
    _script("train.py", "--run-dir", str(run), "--n-envs", "2", "--no-progress-bar", "--no-tensorboard",
            "--n-steps", "128", "--batch-size", "128", "--n-epochs", "1", "--net-arch", "16,16",
            "--total-timesteps", "512", "--eval-freq", "256", "--n-eval-episodes", "1", "--checkpoint-freq", "0")
    out = tmp_path / "variants.json"
    printed = _script("scripts/ppo_variants.py", str(run), "--episodes", "2", "--json", str(out))
    data = json.loads(out.read_text())
    row, = data["runs"]
    assert row["run"] == "run" and row["model"] == "final_model.zip" and not row["interrupted"]
    assert row["settings"]["action_mode"] == "camera_rate" and row["settings"]["total_timesteps"] == 512
    assert row["eval_history"]["timesteps"] == [256, 512]
    held = row["held_out"]
    assert held["episodes"] == 2 and held["seed_first"] == 900_000
    assert len(held["failed_seeds"]) == round(2 * (1 - held["success_rate"]))
    assert set(held["failed_seeds"]) <= {900_000, 900_001}
    assert f"held-out success {100 * held['success_rate']:.0f} %" in printed


def test_pointing_floor_prints_the_floors_and_the_shipped_policys_gain():
    printed = _script("scripts/pointing_floor.py", "--episodes", "2")
    floors = [float(x) for x in re.findall(r"k_p = \S+ /s: median final error (\S+) deg", printed)]
    assert len(floors) == 3 and floors[0] > floors[1] > floors[2] > 0  # falls with the gain
    gains = [(float(a), float(b)) for a, b in re.findall(r"w_x from los_y (\S+), w_y from los_x (\S+)\)", printed)]
    assert len(gains) == 3
    for w_x, w_y in gains:  # the README's 52-62 rad/s per rad, turning the camera toward the target
        assert 45 < -w_x < 70 and 45 < w_y < 70

"""scripts/tune_zoo_recipe.py at a tiny budget: a candidate trains, is evaluated on the evaluation seeds
(not the held-out ones) and lands as a row; a finished run is evaluated again without training."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "tune_zoo_recipe.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=ROOT, capture_output=True, text=True)


@pytest.mark.slow
def test_a_candidate_is_trained_once_and_evaluated_on_the_evaluation_seeds(tmp_path):
    args = ("--env", "Floating3RJointRate-v1", "--candidates", "obs-only", "--steps", "300", "--episodes", "1",
            "--runs", str(tmp_path / "runs"), "--out", str(tmp_path / "rows.json"))
    first = _run(*args)
    assert first.returncode == 0, first.stderr[-2000:]
    [row] = json.loads((tmp_path / "rows.json").read_text())
    assert row["candidate"] == "obs-only" and row["evaluated_on"] == "f3r_env.seeds.EVALUATION[:1]"
    assert row["hyperparameters"]["normalize"] == "{'norm_obs': True, 'norm_reward': False}"
    assert row["steps_run"] == 8 * 256 and row["train_wall_s"] > 0 and 0.0 <= row["success_rate"] <= 1.0
    run = tmp_path / "runs" / "Floating3RJointRate-v1" / "obs-only" / "seed1" / "ppo" / "Floating3RJointRate-v1_1"
    assert (run / "Floating3RJointRate-v1.zip").is_file()
    second = _run(*args)  # the finished run is evaluated again, not retrained
    assert second.returncode == 0, second.stderr[-2000:]
    [again] = json.loads((tmp_path / "rows.json").read_text())
    assert again["train_wall_s"] is None and again["success_rate"] == row["success_rate"]
    assert not (run.parent / "Floating3RJointRate-v1_2").exists()


def test_unknown_candidates_are_refused_by_name(tmp_path):
    done = _run("--env", "Floating3RJointRate-v1", "--candidates", "bogus", "--out", str(tmp_path / "rows.json"))
    assert done.returncode == 2 and "--candidates must be names from shipped-v1" in done.stderr
    assert not (tmp_path / "rows.json").exists()

"""scripts/outside_clients.py at a tiny budget: every client trains on a v1 id, is evaluated on
held-out seeds, and lands as a row of the json and the markdown table (the measured targets come
from the script at full budget, not from here)."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "outside_clients.py"


def _script():
    """scripts/outside_clients.py as a module."""
    spec = importlib.util.spec_from_file_location("outside_clients", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(*args, cwd=ROOT):
    return subprocess.run([sys.executable, str(SCRIPT), *args], cwd=cwd, capture_output=True, text=True)


@pytest.mark.slow
def test_every_client_trains_evaluates_and_is_tabled(tmp_path):
    done = _run("--clients", "sb3-ppo,sb3-sac,cleanrl,zoo-ppo,cleanrl-no-reward-norm", "--envs", "Floating3RJointRate-v1", "--steps", "300",
                "--seeds", "1", "--episodes", "2", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr[-2000:]
    rows = json.loads((tmp_path / "outside_clients.json").read_text())
    assert sorted(row["client"] for row in rows) == ["cleanrl", "cleanrl-no-reward-norm", "sb3-ppo", "sb3-sac", "zoo-ppo"]
    for row in rows:
        assert row["env_id"] == "Floating3RJointRate-v1" and row["episodes"] == 2 and row["steps"] == 300
        assert row["steps_run"] >= 300 and row["train_wall_s"] > 0 and row["steps_per_s"] > 0
        assert 0.0 <= row["success_ci95"][0] <= row["success_rate"] <= row["success_ci95"][1] <= 1.0
        assert row["machine"]["cores"] >= 1 and row["torch_threads"] == 1
        if row["client"] == "zoo-ppo":  # a subprocess: not timed by part
            assert row["time_share"] is None
            continue
        assert sum(row["time_share"].values()) == pytest.approx(1.0, abs=0.01)
        assert row["time_share"]["env_step"] > 0
    assert next(r for r in rows if r["client"] == "sb3-ppo")["steps_run"] == 8 * 2048  # SB3's one rollout
    assert next(r for r in rows if r["client"] == "zoo-ppo")["steps_run"] == 8 * 256  # the recipe's rollout
    table = (tmp_path / "outside_clients.md").read_text()
    assert table.count("| Floating3RJointRate-v1 |") == 5 and "HELD_OUT" in table


def test_rows_merge_across_runs_and_a_rerun_replaces_its_own_row(tmp_path):
    outside_clients = _script()
    row = {"client": "sb3-sac", "env_id": "Floating3R-v1", "seed": 1, "steps": 10, "steps_run": 10,
           "train_wall_s": 1.0, "steps_per_s": 10.0, "episodes": 4, "success_rate": 0.25,
           "success_ci95": list(outside_clients.wilson(1, 4)), "median_final_error_deg": 3.0,
           "machine": {"cpu": "cpu", "cores": 2, "platform": "p"}, "time_share": {"env_step": 0.5, "update": 0.25,
                                                                            "policy_and_rest": 0.25}}
    outside_clients.write([row], tmp_path)
    outside_clients.write([{**row, "seed": 2}], tmp_path)
    outside_clients.write([{**row, "success_rate": 0.5}], tmp_path)
    rows = json.loads((tmp_path / "outside_clients.json").read_text())
    assert [(r["seed"], r["success_rate"]) for r in rows] == [(1, 0.5), (2, 0.25)]
    assert "| Floating3R-v1 | sb3-sac | 1 | 10 | 1 s | 10 | 50% / 25% / 25% | 50% " in (
        tmp_path / "outside_clients.md").read_text()


def test_the_wilson_interval_is_scipys():
    outside_clients = _script()
    low, high = outside_clients.wilson(45, 50)
    assert low == pytest.approx(0.7864, abs=1e-3) and high == pytest.approx(0.9565, abs=1e-3)
    assert outside_clients.wilson(0, 10)[0] == 0.0


def test_an_unknown_client_or_env_is_refused_naming_the_valid_ones(tmp_path):
    done = _run("--clients", "sb3-td3", "--out", str(tmp_path))
    assert done.returncode != 0 and "--clients must be names from sb3-ppo, sb3-sac, cleanrl, zoo-ppo, cleanrl-no-reward-norm" in done.stderr
    done = _run("--envs", "Nope-v0", "--out", str(tmp_path))
    assert done.returncode != 0 and "--envs must be names from" in done.stderr
    assert not (tmp_path / "outside_clients.json").exists()


@pytest.mark.slow
def test_zoo_runs_are_kept_where_asked_in_the_zoo_layout(tmp_path):
    done = _run("--clients", "zoo-ppo", "--envs", "Floating3RCameraRate-v1", "--steps", "300", "--seeds", "2",
                "--episodes", "1", "--out", str(tmp_path), "--keep-runs", str(tmp_path / "runs"))
    assert done.returncode == 0, done.stderr[-2000:]
    run = tmp_path / "runs" / "ppo" / "Floating3RCameraRate-v1_1"
    assert (run / "Floating3RCameraRate-v1.zip").is_file()
    assert (run / "Floating3RCameraRate-v1" / "config.yml").is_file()


def test_keep_runs_is_refused_for_clients_that_are_not_the_zoo(tmp_path):
    done = _run("--clients", "sb3-ppo", "--keep-runs", str(tmp_path), "--out", str(tmp_path))
    assert done.returncode == 2 and "--keep-runs is for --clients zoo-ppo only" in done.stderr
    assert not (tmp_path / "outside_clients.json").exists()


def test_the_reward_normalisation_ablation_differs_from_cleanrl_only_there():
    cleanrl_ppo = importlib.util.module_from_spec(importlib.util.spec_from_file_location(
        "cleanrl_ppo", ROOT / "scripts" / "cleanrl_ppo.py"))
    import sys

    sys.modules["cleanrl_ppo"] = cleanrl_ppo
    cleanrl_ppo.__spec__.loader.exec_module(cleanrl_ppo)

    def chain(norm_reward):
        env = cleanrl_ppo.make_env("Floating3R-v1", 0.99, norm_reward)()
        names = []
        while hasattr(env, "env"):
            names.append(type(env).__name__)
            env = env.env
        return names

    assert "NormalizeReward" in chain(True) and "NormalizeReward" not in chain(False)
    assert [n for n in chain(True) if n not in ("NormalizeReward", "TransformReward")] == chain(False)
    assert cleanrl_ppo.Args().norm_reward is True  # CleanRL's own setting is the client's

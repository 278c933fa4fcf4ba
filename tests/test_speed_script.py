"""The speed benchmark runs and writes its figures (a benchmark, not a timed test)."""

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_speed_script_writes_its_table_and_json(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "speed.py"), "--quick", "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stderr
    figures = json.loads((tmp_path / "speed.json").read_text())
    step = figures["step"]
    assert set(step) == {"Floating3R-v0", "Floating3RCamera-v0", "Reacher-v5", "overhead_ratio_vs_reacher",
                         "camera_step_ratio_vs_floating3r"}
    for env_id in ("Floating3R-v0", "Floating3RCamera-v0", "Reacher-v5"):
        assert step[env_id]["env_step_us"] > step[env_id]["raw_mj_step_us"] > 0
        assert math.isfinite(step[env_id]["overhead_us"])
    assert step["Floating3R-v0"]["frame_skip"] == step["Floating3RCamera-v0"]["frame_skip"] == 4
    assert step["Reacher-v5"]["frame_skip"] == 2
    assert step["camera_step_ratio_vs_floating3r"] == pytest.approx(
        step["Floating3RCamera-v0"]["env_step_us"] / step["Floating3R-v0"]["env_step_us"])
    # the realistic preset's friction runs MuJoCo's constraint solver: its physics costs more
    assert step["Floating3RCamera-v0"]["raw_mj_step_us"] > step["Floating3R-v0"]["raw_mj_step_us"]
    assert step["overhead_ratio_vs_reacher"] == pytest.approx(
        step["Floating3R-v0"]["overhead_us"] / step["Reacher-v5"]["overhead_us"])
    assert figures["load_average_before"] >= 0 and figures["load_average_after"] >= 0
    assert figures["reset_us"] > 0 and set(figures["render_us"]) == {"eye 84x84", "eye 480x480", "eye 84x84, shadows on", "eye 480x480, shadows on"}
    parts = figures["step_parts_us"]
    assert set(parts) == {"observation (Observer.observe: MuJoCo calls + the rest)",
                          "the 4 MuJoCo calls through the Python bindings", "info dict", "reward"}
    assert all(v > 0 for v in parts.values())
    attribution = figures["step_attribution_us"]
    assert list(attribution) == [
        "overhead", "observation (MuJoCo calls + the rest)", "info dict",
        "the rest (wrappers, action check, observation copy, reward)",
        "floor: wrappers + ctrl write + a constant observation and empty info",
        "floor + the observation's 4 MuJoCo calls (Python bindings)"]
    assert all(math.isfinite(v) for v in attribution.values())
    # the observation makes 4 MuJoCo calls through the bindings, > 1 µs alone
    assert attribution["observation (MuJoCo calls + the rest)"] > 1.0
    assert {"seed-pd", "pointing"} <= set(figures["predict_us"])
    assert len(figures["vector_env_steps_per_s"]) == 12
    assert all(v > 0 for v in figures["vector_env_steps_per_s"].values())
    assert figures["simulated_seconds"]["per_wall_second"] > 1 and figures["simulated_seconds"]["per_cpu_second"] > 1
    table = (tmp_path / "speed.md").read_text()
    assert "overhead per step" in table and "kernel" not in table and table.strip() in result.stdout
    assert "| measurement | Floating3R-v0 | Floating3RCamera-v0 | Reacher-v5 |" in table
    assert "interfaces" not in figures and "layer now" not in table  # --interfaces writes those (below)


def test_the_interfaces_run_writes_each_interfaces_step_now_and_before(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "speed.py"), "--quick", "--interfaces", "--out",
                             str(tmp_path)], capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["speed_interfaces.json", "speed_interfaces.md"]
    figures = json.loads((tmp_path / "speed_interfaces.json").read_text())
    interfaces = figures["interfaces"]
    assert interfaces["before_revision"] == "955b6e3"  # the layer before its speed-up, from git
    assert set(interfaces["env_step_us"]) == {"Floating3R-v1", "Floating3RJointRate-v1", "Floating3RCameraRate-v1",
                                              "Floating3RCamera-v1", "Floating3RCameraCameraRate-v1",
                                              "Floating3RCameraRate-v1, layer before"}
    assert all(v > 0 for v in interfaces["env_step_us"].values())
    assert set(interfaces["servo_action_us"]) == {"after", "before"}
    assert all(v > 0 for v in interfaces["servo_action_us"].values())
    assert figures["load_average_before"] >= 0 and figures["blocks"] == 6 and figures["block_steps"] == 100
    table = (tmp_path / "speed_interfaces.md").read_text()
    assert table.strip() in result.stdout
    assert "| Floating3RCameraRate-v1 | layer now | layer of 955b6e3 | before / now |" in table
    assert "| Floating3RCameraCameraRate-v1 | camera rate, realistic camera arm |" in table


def test_the_layer_before_its_speed_up_is_read_from_git_and_gives_the_same_steps():
    """The "before" column times the layer of LAYER_BEFORE: loaded from git, it is the old code
    (np.linalg.svd in it) and, in today's servo, integrates the trajectory the layer now does."""
    import gymnasium
    import numpy as np

    import f3r_env  # noqa: F401
    speed = _speed_module()
    module = speed.layer_module_at(speed.LAYER_BEFORE)
    source = subprocess.run(["git", "show", f"{speed.LAYER_BEFORE}:f3r_env/camera_rate.py"], cwd=ROOT,
                            capture_output=True, text=True, check=True).stdout
    assert "np.linalg.svd" in source and hasattr(module, "CameraRateLayer")
    now, before = gymnasium.make("Floating3RCameraRate-v1"), gymnasium.make("Floating3RCameraRate-v1")
    servo = speed._servo(before)
    servo.layer = speed._LayerBefore(module, servo)
    obs_now, _ = now.reset(seed=3)
    obs_before, _ = before.reset(seed=3)
    for action in np.random.default_rng(3).uniform(-1, 1, (60, 2)).astype(np.float32):
        obs_now, *_ = now.step(action)
        obs_before, *_ = before.step(action)
        np.testing.assert_allclose(obs_now, obs_before, rtol=0, atol=1e-6)
    assert speed.layer_module_at("0000000") is None  # no such revision: no "before" column, no crash


def _speed_module():
    import importlib.util

    spec = importlib.util.spec_from_file_location("speed_script", ROOT / "scripts" / "speed.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_speed_script_defaults_to_runs_and_refuses_two_destinations():
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "speed.py"), "--reference", "--out", "x"],
                            capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 2 and "not allowed with" in result.stderr
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "speed.py"), "--help"],
                            capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0 and "runs/speed" in result.stdout and "--reference" in result.stdout


def test_the_docs_interfaces_block_is_the_committed_file_verbatim():
    page = (ROOT / "docs" / "reports" / "speed.md").read_text()
    block = page.split("<!-- speed-interfaces:start -->")[1].split("<!-- speed-interfaces:end -->")[0]
    committed = subprocess.run(["git", "show", "HEAD:results/speed_interfaces.md"], cwd=ROOT, capture_output=True,
                               text=True)
    text = committed.stdout if committed.returncode == 0 else (ROOT / "results" / "speed_interfaces.md").read_text()
    assert block.strip() == text.strip()

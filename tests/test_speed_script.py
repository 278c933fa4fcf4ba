"""The speed benchmark runs and writes its figures (a benchmark, not a timed test)."""

import json
import math
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_speed_script_writes_its_table_and_json(tmp_path):
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "speed.py"), "--quick", "--out", str(tmp_path)],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    figures = json.loads((tmp_path / "speed.json").read_text())
    step = figures["step"]
    for env_id in ("Floating3R-v0", "Floating3R-v0, python kernel", "Reacher-v5"):
        assert step[env_id]["env_step_us"] > step[env_id]["raw_mj_step_us"] > 0
        assert math.isfinite(step[env_id]["overhead_us"])
    assert step["Floating3R-v0"]["frame_skip"] == 4 and step["Reacher-v5"]["frame_skip"] == 2
    assert set(figures["kernels"]) == {"auto", "python"} and figures["kernels"]["auto"] in ("compiled", "python")
    assert figures["reset_us"] > 0 and set(figures["render_us"]) == {"eye 84x84", "eye 480x480", "eye 84x84, shadows on", "eye 480x480, shadows on"}
    for kind in ("auto", "python"):
        parts = figures["step_parts_us"][kind]
        assert set(parts) == {"observation (kernel.observe: MuJoCo calls + the rest)",
                              "the 4 MuJoCo calls through the Python bindings", "info dict", "reward"}
        assert all(v > 0 for v in parts.values())
        attribution = figures["step_attribution_us"][kind]
        assert list(attribution) == [
            "overhead", "observation (MuJoCo calls + the rest)", "info dict",
            "the rest (wrappers, action check, observation copy, reward)",
            "floor: wrappers + ctrl write + a constant observation and empty info",
            "floor + the observation's 4 MuJoCo calls (Python bindings)"]
        assert all(math.isfinite(v) for v in attribution.values())
    # the Python kernel's observation makes 4 MuJoCo calls through the bindings, > 1 µs alone
    assert figures["step_attribution_us"]["python"]["observation (MuJoCo calls + the rest)"] > 1.0
    assert {"seed-pd", "pointing"} <= set(figures["predict_us"])
    assert len(figures["vector_env_steps_per_s"]) == 12
    assert all(v > 0 for v in figures["vector_env_steps_per_s"].values())
    assert figures["simulated_seconds"]["per_wall_second"] > 1 and figures["simulated_seconds"]["per_cpu_second"] > 1
    table = (tmp_path / "speed.md").read_text()
    assert "overhead per step" in table and table.strip() in result.stdout

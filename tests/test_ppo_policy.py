"""The shipped PPO policy loads through the agent interface and reaches its documented success rate
on a short seeded set (the documented figures are in agents/policies/ppo_floating3r.json); a damaged
or foreign policy file is refused at load with a message naming it; ``python -m agents.ppo`` refuses
bad options before it evaluates anything."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

pytest.importorskip("stable_baselines3")

from agents.evaluation import rollout  # noqa: E402
from agents.ppo import DEFAULT_POLICY, vecnormalize_path  # noqa: E402
from f3r_eval.seeds import HELD_OUT  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
META = DEFAULT_POLICY.with_suffix(".json")


def test_import_agents_stays_free_of_torch():
    code = ("import sys, agents, agents.ppo; assert 'torch' not in sys.modules, 'torch imported';"
            "assert 'stable_baselines3' not in sys.modules; agents.PPOAgent; print('ok')")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=HANG_GUARD)
    assert out.returncode == 0 and "ok" in out.stdout, out.stderr


def test_shipped_policy_files_are_small_and_documented():
    assert DEFAULT_POLICY.exists()  # (its _vecnormalize.pkl is needed only to resume training from it)
    assert DEFAULT_POLICY.stat().st_size < 1_000_000
    meta = json.loads(META.read_text())
    for key in ("command", "seed", "versions", "wall_time_s", "machine", "check"):
        assert key in meta, key


@pytest.mark.slow
def test_shipped_policy_reaches_its_documented_success_rate():
    import agents

    meta = json.loads(META.read_text())["check"]
    agent = agents.PPOAgent()
    # the shipped policy normalizes no observation (its record says so): its statistics are not unpickled
    assert agent.privileged is False and agent.obs_normalizer is None
    seeds = range(meta["seed_start"], meta["seed_start"] + meta["episodes"])
    summary = rollout(agent.predict, seeds)
    # Deterministic on one machine; the margin of one episode absorbs float differences elsewhere.
    assert summary.success_rate >= meta["success_rate"] - 1.0 / meta["episodes"] - 1e-9, summary.as_dict()
    assert summary.median_final_error_deg <= 2 * meta["median_final_error_deg"], summary.as_dict()
    assert not summary.diverged.any()


@pytest.mark.slow
def test_shipped_policy_points_within_2x_of_the_model_based_controller():
    """The issue's precision target on the same seeded set: PPO's median final error at most twice
    the privileged model-based controller's (docs/ppo.md, "Results of the shipped policy")."""
    import agents
    from agents.evaluation import evaluate_agent
    from agents.pointing import PointingController

    meta = json.loads(META.read_text())["check"]
    seeds = range(meta["seed_start"], meta["seed_start"] + meta["episodes"])
    ppo = rollout(agents.PPOAgent().predict, seeds)
    classical = evaluate_agent(PointingController(), seeds)
    assert ppo.median_final_error_deg <= 2 * classical.median_final_error_deg, (ppo.as_dict(), classical.as_dict())


@pytest.mark.slow
def test_agent_interface_matches_the_batched_rollout():
    import gymnasium

    import agents
    import f3r_env  # noqa: F401
    from agents.evaluation import evaluate_agent

    agent = agents.PPOAgent()
    one = evaluate_agent(agent, [HELD_OUT.start])
    batched = rollout(agent.predict, [HELD_OUT.start])
    np.testing.assert_allclose(one.final_error_deg, batched.final_error_deg, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(one.held, batched.held)
    np.testing.assert_allclose(one.settle_time_s, batched.settle_time_s, rtol=1e-9)
    env = gymnasium.make("Floating3R-v0")
    obs, _ = env.reset(seed=0)
    action, state = agent.predict(obs)
    assert env.action_space.contains(action) and state.shape == (3,)  # the camera_rate interface's command


def _episode(t, angle_deg, status="ok"):
    from agents.evaluation import EpisodeResult

    return EpisodeResult(seed=0, time=np.asarray(t, float), angle=np.radians(angle_deg), status=status)


def test_evaluation_summary_and_metrics_agree_on_one_trace():
    """The evaluations' summary (agents.evaluation.summarize_episodes) is f3r_env.metrics: the same
    50-sample hold window, settling time and 5 s RMS on a synthetic trace, and on one recorded
    episode of the one recorder; a diverged episode counts as a failure at 180 deg."""
    import math

    from agents import SeedPD
    from agents.evaluation import evaluate_agent, run_episodes, summarize_episodes
    from f3r_eval import metrics

    t = np.round(np.arange(501) * 0.02, 10)
    for bad_time, held in ((9.0, True), (9.02, False)):  # above 0.5 deg only at t_end - 1 s / the next sample
        angle_deg = np.where(np.isclose(t, bad_time), 2.0, 0.1)
        summary = summarize_episodes([_episode(t, angle_deg)])
        assert bool(summary.held[0]) is held is metrics.success(t, angle_deg=angle_deg)
        assert summary.settle_time_s[0] == pytest.approx(metrics.settling_time(t, angle_deg=angle_deg))
        assert summary.steady_error_deg[0] == pytest.approx(metrics.rms_over_window(t, angle_deg))
    diverged = summarize_episodes([_episode([0.0], [0.1], status="diverged")])
    assert math.isinf(diverged.settle_time_s[0]) and diverged.final_error_deg[0] == 180.0
    assert not diverged.held[0] and diverged.diverged[0]
    with pytest.raises(ValueError, match="no episodes"):
        summarize_episodes([])

    seed = HELD_OUT.start
    episode = run_episodes(SeedPD(), [seed])[0]
    assert episode.time[0] == 0.0 and episode.time.size == 501 and episode.steps == 500
    summary = evaluate_agent(SeedPD(), [seed])
    deg = episode.angle_deg
    assert bool(summary.held[0]) == metrics.success(episode.time, angle_deg=deg)
    assert summary.settle_time_s[0] == metrics.settling_time(episode.time, angle_deg=deg)
    assert summary.steady_error_deg[0] == metrics.rms_over_window(episode.time, deg)
    assert summary.final_error_deg[0] == metrics.final_value(deg)
    assert set(summary.as_dict()) >= {"success_rate", "median_final_error_deg", "p90_settle_time_s", "diverged"}


def test_the_recorder_options_record_what_the_benchmark_needs():
    """Torques (the actuator forces applied), the base's rate, the seed's errors and the agent's
    time are options of the one recorder; the plain recording is the same episode."""
    from agents import SeedPD
    from agents.evaluation import make_env, record_episode

    env = make_env()
    plain = record_episode(SeedPD(), env, 7)
    full = record_episode(SeedPD(), env, 7, torques=True, base_rate=True, seed_errors=True, timed=True)
    np.testing.assert_array_equal(plain.angle, full.angle)
    assert plain.torque is None and plain.base_omega is None and np.isnan(plain.agent_seconds)
    assert full.torque.shape == (500, 3) and full.base_omega.shape == (501, 3) and full.error1.shape == (501,)
    assert np.abs(full.torque).max() <= max(env.unwrapped.params.torque_limits) + 1e-12
    assert full.agent_seconds > 0 and full.ctrl_dt == env.unwrapped.ctrl_dt
    env.close()


def test_a_failing_agent_is_recorded_with_catch_and_raised_without():
    from agents.base import Agent
    from agents.evaluation import make_env, record_episode

    class Raises(Agent):
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            raise RuntimeError("broken policy")

    env = make_env()
    with pytest.raises(RuntimeError, match="broken policy"):
        record_episode(Raises(), env, 3)
    failed = record_episode(Raises(), env, 3, catch=True)
    assert failed.status == "failed" and failed.stage == "episode" and "broken policy" in failed.error
    assert failed.time.size == 1  # the reset's sample only
    env.close()


# -- a damaged or foreign policy is refused at load, naming the file -----------------------------


def test_a_missing_policy_names_the_file_given(tmp_path):
    from agents.ppo import PPOAgent

    for given in ("missing.zip", str(tmp_path / "nowhere" / "policy.zip"), str(tmp_path / "no_suffix")):
        with pytest.raises(FileNotFoundError) as error:
            PPOAgent(given)
        assert error.value.filename == given and given in str(error.value)
        assert ".zip.zip" not in str(error.value)


def _copy_policy(tmp_path, name="policy"):
    import shutil

    zip_path = tmp_path / f"{name}.zip"
    shutil.copyfile(DEFAULT_POLICY, zip_path)
    return zip_path


def test_a_corrupt_or_foreign_zip_is_refused_naming_the_file(tmp_path):
    import zipfile

    from agents.ppo import PPOAgent

    garbage = tmp_path / "garbage.zip"
    garbage.write_bytes(b"not a zip at all")
    with pytest.raises(ValueError, match=r"garbage\.zip: not a PPO model \(not a zip archive\)"):
        PPOAgent(garbage)
    truncated = tmp_path / "truncated.zip"
    truncated.write_bytes(DEFAULT_POLICY.read_bytes()[:2000])
    with pytest.raises(ValueError, match="truncated.zip"):
        PPOAgent(truncated)
    foreign = tmp_path / "foreign.zip"
    with zipfile.ZipFile(foreign, "w") as archive:
        archive.writestr("readme.txt", "a zip, but no model")
    with pytest.raises(ValueError, match=r"foreign\.zip: not a readable Stable-Baselines3 PPO model"):
        PPOAgent(foreign)


def _with_interface(tmp_path, interface, name="policy"):
    """A copy of the shipped policy whose ``f3r_interface`` is ``interface``."""
    import zipfile

    source = zipfile.ZipFile(DEFAULT_POLICY)
    path = tmp_path / f"{name}.zip"
    with zipfile.ZipFile(path, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "data":
                content = json.loads(data)
                content["f3r_interface"] = interface
                data = json.dumps(content).encode()
            target.writestr(item, data)
    return path


@pytest.mark.parametrize("interface, message", [
    ({"mode": "joint_velocity"}, "unknown interface mode 'joint_velocity'"),
    ({"mode": "camera_rate", "fine_scale": 0.1}, "needs 'rate_max'"),
    ({"mode": "camera_rate", "rate_max": -1.0, "fine_scale": 0.1}, "rate_max"),
    ({"mode": "rate", "rate_max": [1.0, 1.0, 1.0], "rate_gain": [0.5, 0.5, 0.5], "fine_scale": 0.01},
     "observes shape"),  # a valid rate interface, but this policy sees the camera_rate observation
    ("camera_rate", "must be a mapping"),
])
def test_an_unknown_or_broken_interface_is_refused_at_load(tmp_path, interface, message):
    from agents.ppo import PPOAgent

    path = _with_interface(tmp_path, interface)
    with pytest.raises(ValueError, match=message) as error:
        PPOAgent(path)
    assert str(path) in str(error.value)


def test_an_unknown_interface_mode_is_refused_when_acting_too():
    from agents.ppo import to_env_action

    with pytest.raises(ValueError, match="unknown policy interface mode 'joint_velocity'"):
        to_env_action(np.zeros(3), np.zeros(18), {"mode": "joint_velocity"})


def test_statistics_are_unpickled_only_when_the_policy_needs_them(tmp_path, monkeypatch):
    """No record saying the policy normalizes nothing: its statistics are read (and damaged ones
    refused naming the file); a record saying it normalizes nothing: never unpickled, even if
    damaged; a record saying it normalizes, with the statistics missing: refused."""
    import pickle
    import shutil

    from agents.ppo import PPOAgent

    path = _copy_policy(tmp_path)
    shutil.copyfile(vecnormalize_path(DEFAULT_POLICY), vecnormalize_path(path))
    assert PPOAgent(path).obs_normalizer is not None  # no record: read
    vecnormalize_path(path).write_bytes(b"\x80\x04garbage")
    with pytest.raises(ValueError, match="policy_vecnormalize.pkl: not readable VecNormalize statistics"):
        PPOAgent(path)
    vecnormalize_path(path).write_bytes(pickle.dumps({"not": "statistics"}))
    with pytest.raises(ValueError, match="not VecNormalize statistics"):
        PPOAgent(path)
    record = path.with_suffix(".json")
    record.write_text(json.dumps({"hyperparameters": {"normalize_obs": False}}))
    loads = []
    monkeypatch.setattr(pickle, "load", lambda *a, **k: loads.append(a) or pytest.fail("unpickled"))
    agent = PPOAgent(path)  # the damaged statistics are never read
    assert agent.obs_normalizer is None and loads == []
    monkeypatch.undo()
    record.write_text(json.dumps({"hyperparameters": {"normalize_obs": True}}))
    vecnormalize_path(path).unlink()
    with pytest.raises(FileNotFoundError, match="statistics are missing") as error:
        PPOAgent(path)
    assert error.value.filename == str(vecnormalize_path(path))


def test_the_shipped_record_says_no_observation_is_normalized():
    meta = json.loads(META.read_text())
    assert meta["hyperparameters"]["normalize_obs"] is False


# -- python -m agents.ppo: bad options refused before any episode, in one line ------------------


def _ppo_cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "agents.ppo", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=HANG_GUARD)


def _assert_one_line_error(result, *needles):
    assert result.returncode == 2, (result.stdout, result.stderr)
    err = result.stderr.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    assert err.startswith("python -m agents.ppo: error: "), err
    for needle in needles:
        assert needle in err, err


@pytest.mark.parametrize("args, needles", [
    (["--evaluate", "--episodes", "0"], ["argument --episodes", "[1, 100000]"]),
    (["--evaluate", "--episodes", "-4"], ["argument --episodes", "[1, 100000]"]),
    (["--evaluate", "--seed-start", "-1"], ["argument --seed-start"]),
    (["--evaluate", "--policy", "missing.zip"], ["missing.zip", "not found"]),
    (["--evaluate", "--compare", "agents.nowhere:Agent"], ["agents.nowhere"]),
])
def test_ppo_cli_refuses_bad_options_in_one_line(args, needles):
    _assert_one_line_error(_ppo_cli(*args), *needles)


def test_ppo_cli_checks_the_json_folder_before_evaluating(tmp_path, monkeypatch, capsys):
    """--json into a missing folder (or onto a folder) is refused before any episode runs."""
    import agents.ppo as ppo

    monkeypatch.setattr(ppo, "rollout", lambda *a, **k: pytest.fail("evaluated before the check"))
    missing = tmp_path / "no" / "such" / "folder" / "out.json"
    assert ppo.main(["--evaluate", "--episodes", "1", "--json", str(missing)]) == 2
    err = capsys.readouterr().err
    assert f"--json {missing}: the folder {missing.parent} does not exist" in err and err.count("\n") == 1
    assert ppo.main(["--evaluate", "--episodes", "1", "--json", str(tmp_path)]) == 2
    assert "is a folder" in capsys.readouterr().err


@pytest.mark.slow
def test_ppo_cli_writes_its_json(tmp_path):
    out = tmp_path / "eval.json"
    result = _ppo_cli("--evaluate", "--episodes", "2", "--json", str(out))
    assert result.returncode == 0, result.stderr[-2000:]
    data = json.loads(out.read_text())
    assert data["seeds"] == [HELD_OUT.start, HELD_OUT[1]] and data["ppo"]["episodes"] == 2

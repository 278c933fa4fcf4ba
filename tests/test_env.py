"""Floating3R-v0: API conformance, reward, reset, scenarios, actions, moving targets, docs."""

import inspect
import math
import re
import subprocess
import sys
import warnings

import gymnasium
import mujoco
import numpy as np
import pytest
from _state import full_state  # tests/_state.py: pytest puts tests/ on sys.path

import f3r_env
from f3r_env import Params, geometry
from f3r_env.env import OBSERVATION_NAMES, Floating3REnv
from f3r_env.observation import Observer


def make(**kwargs):
    return gymnasium.make("Floating3R-v0", **kwargs)


def test_make_reset_step_with_the_registered_time_limit():
    env = make()
    obs, info = env.reset(seed=0)
    assert env.spec.max_episode_steps == 500
    assert env.unwrapped.dt == pytest.approx(0.02)
    obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    assert obs.shape == (18,) and obs.dtype == np.float32
    assert type(reward) is float and type(terminated) is bool and type(truncated) is bool
    for _ in range(499):
        *_, terminated, truncated, info = env.step(env.action_space.sample())
    assert truncated and not terminated and info["time"] == pytest.approx(10.0)


def test_module_prefixed_id_works_without_importing_the_package():
    code = ("import gymnasium, sys; env = gymnasium.make('f3r_env:Floating3R-v0'); env.reset(seed=0); "
            "env.step(env.action_space.sample()); print('ok')")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/")
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


def test_gymnasium_check_env_with_an_explicit_allow_list():
    from gymnasium.utils.env_checker import check_env

    allowed = [r".*Box observation space (minimum|maximum) value is -?infinity.*"]
    env = make().unwrapped  # outside: gymnasium.make notes that v1 exists
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
    unexpected = [str(w.message) for w in caught if not any(re.match(p, str(w.message), re.S) for p in allowed)]
    assert unexpected == []


def test_sb3_check_env():
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_checker import check_env

    env = make().unwrapped  # outside: gymnasium.make notes that v1 exists
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env, warn=True)


def test_reward_is_the_sum_of_its_info_terms():
    env = make(precision_weight=0.5, ctrl_cost_weight=0.1)
    env.reset(seed=3)
    terms = set()
    for _ in range(50):
        _, reward, _, _, info = env.step(env.action_space.sample())
        parts = {k: v for k, v in info.items() if k.startswith("reward_")}
        terms |= set(parts)
        assert reward == pytest.approx(sum(parts.values()), abs=1e-12)
    assert terms == {"reward_pointing", "reward_ctrl", "reward_precision", "reward_sight_rate"}
    assert info["reward_sight_rate"] == 0.0  # off by default


@pytest.mark.parametrize("env_id", [f3r_env.ENV_ID, "Floating3RJointRate-v0", "Floating3RCameraRate-v0"])
def test_sight_rate_cost_weight_is_sight_rate_costs_term_bit_for_bit(env_id):
    """The env's keyword and f3r_env.interfaces.SightRateCost (what the zoo files name) give the same
    term and the same reward, to the last bit, on every interface; 0 adds nothing."""
    from f3r_env.interfaces import SightRateCost

    keyword = gymnasium.make(env_id, sight_rate_cost_weight=0.05, precision_weight=0.5)
    wrapper = SightRateCost(gymnasium.make(env_id, precision_weight=0.5), weight=0.05)
    plain = gymnasium.make(env_id, precision_weight=0.5)
    for env in (keyword, wrapper, plain):
        env.reset(seed=10_081)
    costs = []
    for action in np.random.default_rng(3).uniform(-1, 1, (60, keyword.action_space.shape[0])).astype(np.float32):
        obs_k, r_k, *_, info_k = keyword.step(action)
        obs_w, r_w, *_, info_w = wrapper.step(action)
        obs_p, r_p, *_, info_p = plain.step(action)
        np.testing.assert_array_equal(obs_k, obs_w)
        assert info_k["reward_sight_rate"] == info_w["reward_sight_rate"]
        assert r_k == r_w == r_p + info_k["reward_sight_rate"]
        assert r_p == info_p["reward_pointing"] + info_p["reward_ctrl"] + info_p["reward_precision"]
        rate = obs_k[3:6].astype(float)
        assert info_k["reward_sight_rate"] == pytest.approx(-0.05 * rate @ rate, rel=1e-12)
        costs.append(info_k["reward_sight_rate"])
    assert min(costs) < -1e-4  # the arm moved: the test saw a cost


def test_sight_rate_cost_on_divergence_is_that_of_the_last_observation():
    params = Params(torque_limits=(1e9, 1e9, 1e9), link_inertias=((1e-9,) * 3,) * 3, link_masses=(1e-6,) * 3)
    from f3r_env.interfaces import SightRateCost

    keyword = make(params=params, sight_rate_cost_weight=0.05)
    wrapper = SightRateCost(make(params=params), weight=0.05)
    keyword.reset(seed=0)
    wrapper.reset(seed=0)
    for _ in range(500):
        obs, reward, terminated, _, info = keyword.step(np.ones(3))
        assert (reward, terminated) == wrapper.step(np.ones(3))[1:3]
        if terminated:
            break
    assert info["diverged"]
    rate = obs[3:6].astype(float)
    assert info["reward_sight_rate"] == pytest.approx(-0.05 * rate @ rate, rel=1e-12)
    assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")))


def test_seeded_reset_reproduces_the_full_state_and_trajectory():
    a, b = make(), make()
    obs_a, _ = a.reset(seed=42)
    b.reset(seed=7)
    b.step(b.action_space.sample())
    obs_b, _ = b.reset(seed=42)
    np.testing.assert_array_equal(obs_a, obs_b)
    np.testing.assert_array_equal(full_state(a), full_state(b))
    np.testing.assert_array_equal(a.unwrapped.target_position, b.unwrapped.target_position)
    rng = np.random.default_rng(0)
    for _ in range(20):
        action = rng.uniform(-1, 1, 3).astype(np.float32)
        np.testing.assert_array_equal(a.step(action)[0], b.step(action)[0])
    c = make()
    obs_c, _ = c.reset(seed=43)
    assert not np.array_equal(obs_a, obs_c)


def test_observation_is_fresh_float32_and_no_element_is_constant():
    env = make()
    samples = []
    for seed in range(20):
        obs, _ = env.reset(seed=seed)
        samples.append(obs)
        for _ in range(5):
            obs, *_ = env.step(env.action_space.sample())
            samples.append(obs)
            assert obs.dtype == np.float32 and env.observation_space.contains(obs)
    assert (np.ptp(np.array(samples), axis=0) > 1e-3).all()
    data = env.unwrapped.data
    assert not np.shares_memory(obs, data.qpos) and not np.shares_memory(obs, data.qvel)
    before = obs.copy()
    obs[:] = 99.0  # writing into the returned array changes nothing the env keeps:
    data.qvel[0] = 2e6  # the next step diverges and returns the env's last healthy observation again
    again = env.step(np.zeros(3))[0]
    assert np.array_equal(again, before) and not np.shares_memory(again, obs)


def test_observation_matches_its_definition():
    env = make()
    obs, info = env.reset(seed=5)
    for _ in range(10):
        obs, _, _, _, info = env.step(env.action_space.sample())
    e = info["target_in_camera"]
    np.testing.assert_allclose(obs[:3], e / np.linalg.norm(e), atol=1e-6)
    qpos, qvel = env.unwrapped.data.qpos, env.unwrapped.data.qvel
    np.testing.assert_allclose(obs[6:9], np.sin(qpos[7:]), atol=1e-6)
    np.testing.assert_allclose(obs[9:12], np.cos(qpos[7:]), atol=1e-6)
    np.testing.assert_allclose(obs[12:15], qvel[6:], rtol=1e-6)
    np.testing.assert_allclose(obs[15:18], qvel[3:6], rtol=1e-6, atol=1e-7)
    gyro = env.unwrapped.data.sensor("base_gyro").data
    mujoco.mj_forward(env.unwrapped.model, env.unwrapped.data)
    np.testing.assert_allclose(obs[15:18], gyro, rtol=1e-5, atol=1e-7)


def test_line_of_sight_rate_matches_finite_differences():
    env = make(target_motion="circular", target_angular_speed=0.3)
    env.reset(seed=11)
    rng = np.random.default_rng(0)
    for _ in range(5):
        env.step(rng.uniform(-1, 1, 3))
    unwrapped = env.unwrapped
    # Hold the action for one more step and difference the line of sight with the predicted rate.
    action = np.array([0.5, -0.5, 0.2])
    obs0, *_ = env.step(action)
    obs1, *_ = env.step(action)
    obs2, *_ = env.step(action)
    fd = (obs2[:3] - obs0[:3]) / (2 * unwrapped.dt)
    np.testing.assert_allclose(obs1[3:6], fd, atol=2e-3 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("name, error1, error2", [
    ("seed-example-1", 0.33324, -0.44469),
    ("seed-example-2", 0.60617, -0.80890),
])
def test_seed_examples_give_the_worked_errors_constant_over_5_s(name, error1, error2):
    env = make()
    _, info = env.reset(options={"scenario": name})
    assert info["error1"] == pytest.approx(error1, abs=1e-4)
    assert info["error2"] == pytest.approx(error2, abs=1e-4)
    for _ in range(250):
        _, _, _, _, info = env.step(np.zeros(3))
    assert info["time"] == pytest.approx(5.0)
    assert info["error1"] == pytest.approx(error1, abs=1e-4)
    assert info["error2"] == pytest.approx(error2, abs=1e-4)


def test_one_episode_of_random_control_raises_no_mujoco_warning():
    env = make()
    env.reset(seed=1)
    env.action_space.seed(1)
    truncated = False
    while not truncated:
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert not terminated and not info["diverged"] and math.isfinite(reward)
    assert not env.unwrapped.data.warning.number.any()


def test_reset_options():
    env = make()
    target = np.array([1.0, 2.0, 3.0])
    state = np.zeros(18)
    state[6:9] = [0.1, 0.2, 0.3]
    _, info = env.reset(seed=0, options={"initial_state": state, "target": target})
    np.testing.assert_array_equal(info["target_position"], target)
    np.testing.assert_allclose(env.unwrapped.data.qpos[7:], [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="valid options"):
        env.reset(options={"targt": target})
    with pytest.raises(ValueError, match="valid scenarios"):
        env.reset(options={"scenario": "nope"})
    with pytest.raises(ValueError, match=r"target must have shape \(3,\)"):
        env.reset(options={"target": [1.0, 2.0]})


def test_default_start_distribution_follows_its_keywords():
    env = make(max_initial_pointing_error_deg=10.0, target_distance_range=(5.0, 6.0),
               base_angular_velocity_std=0.0, joint_angle_range=0.5)
    for seed in range(30):
        _, info = env.reset(seed=seed)
        assert info["pointing_angle"] <= math.radians(10.0) + 1e-9
        assert 5.0 - 1e-9 <= np.linalg.norm(info["target_in_camera"]) <= 6.0 + 1e-9
        assert np.array_equal(info["base_angular_velocity"], np.zeros(3))
        assert np.abs(env.unwrapped.data.qpos[7:]).max() <= 0.5
    angles = [make().reset(seed=s)[1]["pointing_angle"] for s in range(200)]
    assert max(angles) > math.radians(150)  # by default targets lie behind the camera too


@pytest.mark.parametrize("bad, message", [
    ({"sim_dt": 0.0}, r"sim_dt must be in \(0.0, 1.0\]"),
    ({"ctrl_dt": 0.013}, "ctrl_dt must be a whole multiple of sim_dt"),
    ({"pointing_weight": -1.0}, r"pointing_weight must be in \[0.0, inf\]"),
    ({"sight_rate_cost_weight": -0.1}, r"sight_rate_cost_weight must be in \[0.0, 1000000.0\]"),
    ({"sight_rate_cost_weight": float("inf")}, "sight_rate_cost_weight must be finite"),
    ({"target_motion": "spiral"}, "target_motion must be one of"),
    ({"target_distance_range": (5.0, 1.0)}, "low <= high"),
    ({"max_initial_pointing_error_deg": 200.0}, r"max_initial_pointing_error_deg must be in \[0.0, 180.0\]"),
    ({"camera_name": "top"}, "camera_name must be"),
    ({"render_mode": "ascii"}, "render_mode must be"),
    ({"params": {"base_mass": -3.0}}, "base_mass must be in"),
    ({"params": 5}, "params must be an f3r_env.Params"),
])
def test_bad_keywords_raise_clear_errors(bad, message):
    with pytest.raises(ValueError, match=message):
        Floating3REnv(**bad)


def test_unknown_params_key_is_a_type_error():
    with pytest.raises(TypeError):
        make(params={"base_mas": 20.0})


def test_params_keyword_reaches_the_model():
    env = make(params=Params(base_mass=7.0, torque_limits=(2.0, 2.0, 0.2)))
    model = env.unwrapped.model
    assert model.body("base").mass[0] == 7.0
    np.testing.assert_array_equal(model.actuator_gear[:, 0], [2.0, 2.0, 0.2])


def test_actions_out_of_range_are_clipped_and_nan_is_refused_untouched():
    a, b = make(), make()
    a.reset(seed=0)
    b.reset(seed=0)
    obs_a, reward_a, *_ = a.step(np.array([5.0, -1e300, 1e30]))
    obs_b, reward_b, *_ = b.step(np.array([1.0, -1.0, 1.0], dtype=np.float32))
    np.testing.assert_array_equal(obs_a, obs_b)
    assert reward_a == reward_b
    state = full_state(a)
    for bad in (np.array([np.nan, 0.0, 0.0]), np.array([np.inf, 0.0, 0.0]), np.zeros(4), np.zeros((3, 1)), "up", [0.1, None, 0.3]):
        with pytest.raises(ValueError, match="action"):
            a.step(bad)
    np.testing.assert_array_equal(full_state(a), state)
    obs_list, *_ = a.step([0.1, 0.2, 0.3])  # a list is accepted
    obs_int, *_ = b.step(np.array([0, 0, 0], dtype=np.int64))
    assert obs_list.dtype == obs_int.dtype == np.float32


def test_reward_is_bounded_everywhere_and_agrees_with_the_seed_errors_near_the_target():
    env = make(ctrl_cost_weight=0.0).unwrapped
    env.reset(seed=0, options={"scenario": "seed-example-1"})
    site = env.camera_site_id
    p, r = env.data.site_xpos[site].copy(), env.data.site_xmat[site].reshape(3, 3).copy()
    for e, bound in [((0.0, 0.0, -5.0), -4.0), ((5.0, 0.0, 0.0), -2.0), ((0.0, 5.0, 1e-14), -2.0)]:
        env.reset(options={"scenario": "seed-example-1", "target": p + r @ np.array(e)})
        _, reward, _, _, info = env.step(np.zeros(3))
        assert math.isfinite(reward) and -4.0 <= reward <= 0.0
        assert reward == pytest.approx(bound, abs=1e-3)
        assert all(math.isfinite(info[k]) for k in ("error1", "error2", "pointing_angle"))
    for angle in (1e-3, 1e-2):
        env.reset(options={"scenario": "seed-example-1", "target": p + r @ np.array([math.tan(angle), 0, 1.0]) * 100})
        _, reward, _, _, info = env.step(np.zeros(3))
        seed_cost = info["error1"] ** 2 + info["error2"] ** 2
        assert -reward == pytest.approx(seed_cost, rel=angle ** 2)


def test_info_errors_follow_the_seed_definition():
    env = make()
    env.reset(seed=9)
    _, _, _, _, info = env.step(env.action_space.sample())
    e = info["target_in_camera"]
    assert info["error1"] == pytest.approx(e[0] / e[2], rel=1e-12)
    assert info["error2"] == pytest.approx(e[1] / e[2], rel=1e-12)
    assert info["pointing_angle"] == pytest.approx(math.acos(e[2] / np.linalg.norm(e)), abs=1e-9)
    site = env.unwrapped.camera_site_id
    data = env.unwrapped.data
    expected = data.site_xmat[site].reshape(3, 3).T @ (env.unwrapped.target_position - data.site_xpos[site])
    np.testing.assert_allclose(e, expected, rtol=1e-12)


def test_linear_target_moves_at_the_specified_constant_velocity():
    env = make(target_motion="linear", target_angular_speed=0.2)
    _, info = env.reset(seed=4)
    start = info["target_position"]
    camera = env.unwrapped.data.site_xpos[env.unwrapped.camera_site_id].copy()
    distance = np.linalg.norm(start - camera)
    positions = []
    for _ in range(100):
        *_, info = env.step(np.zeros(3))
        positions.append(env.unwrapped.target_position)
    velocity = (positions[-1] - positions[0]) / (99 * 0.02)
    np.testing.assert_allclose(positions[-1], start + velocity * 2.0, rtol=1e-9, atol=1e-9)
    assert np.linalg.norm(velocity) == pytest.approx(0.2 * distance, rel=1e-9)
    assert abs(velocity @ (start - camera)) < 1e-9 * distance ** 2  # across the line of sight
    np.testing.assert_allclose(env.unwrapped.target_velocity(), velocity, rtol=1e-9)


def test_circular_target_moves_on_its_circle():
    speed = 0.2 * math.pi  # with an angle of 0.2, the period is exactly 2 s = 100 steps
    env = make(target_motion="circular", target_angular_speed=speed, target_circle_angle=0.2)
    _, info = env.reset(seed=6)
    start = info["target_position"]
    camera = env.unwrapped.data.site_xpos[env.unwrapped.camera_site_id].copy()
    distance = np.linalg.norm(start - camera)
    radius, period = 0.2 * distance, 2 * math.pi * 0.2 / speed
    positions = [start]
    for _ in range(int(round(period / 0.02))):
        *_, info = env.step(np.zeros(3))
        positions.append(env.unwrapped.target_position)
    positions = np.array(positions)
    centre = positions[:-1].mean(axis=0)  # one full period, each point once
    np.testing.assert_allclose(np.linalg.norm(positions - centre, axis=1), radius, rtol=1e-3)
    np.testing.assert_allclose(positions[-1], start, atol=1e-6 * distance)  # one full period
    normal = (start - camera) / distance
    assert np.abs((positions - start) @ normal).max() < 1e-9 * distance  # in the plane across the sight line
    speeds = np.linalg.norm(np.diff(positions, axis=0), axis=1) / 0.02
    np.testing.assert_allclose(speeds, speed * distance, rtol=1e-3)


def test_target_velocity_option_overrides_the_motion():
    env = make()
    _, info = env.reset(seed=0, options={"target_velocity": [1.0, 0.0, 0.0]})
    start = info["target_position"]
    for _ in range(50):
        *_, info = env.step(np.zeros(3))
    np.testing.assert_allclose(env.unwrapped.target_position, start + [1.0, 0.0, 0.0], atol=1e-12)


def test_divergence_ends_the_episode_with_a_flag_and_reset_recovers():
    params = Params(torque_limits=(1e9, 1e9, 1e9), link_inertias=((1e-9,) * 3,) * 3, link_masses=(1e-6,) * 3)
    env = make(params=params, precision_weight=0.5)
    unwrapped = env.unwrapped
    assert unwrapped.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_AUTORESET  # never replaced silently
    env.reset(seed=0)
    times = []
    for _ in range(500):
        obs, reward, terminated, truncated, info = env.step(np.ones(3))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        times.append(unwrapped.data.time)
        if terminated:
            break
    assert terminated and info["diverged"] and info["divergence"]
    assert reward == -4.0 * 1.0 - 3.0 * 0.01 - 0.5  # the worst reward, precision term included
    assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")))
    assert all(later > earlier for earlier, later in zip(times, times[1:]))  # time never fell back
    obs2, reward2, terminated2, *_ = env.step(np.ones(3))
    assert terminated2 and np.array_equal(obs, obs2)
    obs, info = env.reset(seed=1)
    assert np.isfinite(obs).all() and not info["diverged"]


def _table(doc, heading):
    section = re.split(r"\n\s*## ", doc.split(f"## {heading}", 1)[1], maxsplit=1)[0]
    rows = [line.strip() for line in section.splitlines() if line.strip().startswith("|")]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows[2:]]


def test_docstring_argument_table_matches_the_signature():
    rows = {row[0]: row for row in _table(Floating3REnv.__doc__, "Arguments")}
    parameters = inspect.signature(Floating3REnv.__init__).parameters
    documented = set(rows)
    assert documented == set(parameters) - {"self"}
    for name, parameter in parameters.items():
        if name != "self":
            assert eval(rows[name][2]) == parameter.default, name


def test_docstring_observation_and_action_tables_match_the_spaces():
    env = make()
    rows = _table(Floating3REnv.__doc__, "Observation Space")
    assert [int(r[0]) for r in rows] == list(range(env.observation_space.shape[0])) == list(range(len(OBSERVATION_NAMES)))
    assert [float(r[2]) for r in rows] == env.observation_space.low.tolist()
    assert [float(r[3]) for r in rows] == env.observation_space.high.tolist()
    actions = _table(Floating3REnv.__doc__, "Action Space")
    assert [float(r[2]) for r in actions] == env.action_space.low.tolist()
    assert [float(r[3]) for r in actions] == env.action_space.high.tolist()
    assert [r[4] for r in actions] == [env.unwrapped.model.actuator(i).name for i in range(3)]
    assert f"{f3r_env.MAX_EPISODE_STEPS} steps of {env.unwrapped.dt:g} s" in Floating3REnv.__doc__


def test_geometry_is_finite_at_the_degenerate_points():
    for e in [(0, 0, 0), (1, 0, 0), (0, 0, -1), (1e-300, 0, 0), (1e6, -1e6, 1e-9)]:
        e = np.array(e, dtype=float)
        assert all(math.isfinite(x) for x in geometry.pointing_errors(e))
        assert 0.0 <= geometry.pointing_angle(e) <= math.pi
        assert np.isfinite(geometry.line_of_sight(e)).all()
    assert geometry.pointing_errors(np.array([0.0, 0.0, -2.0])) == (0.0, 0.0)  # behind: seed formula
    assert geometry.pointing_angle(np.array([0.0, 0.0, -2.0])) == pytest.approx(math.pi)


# -- the step's measurement (f3r_env.observation) at its edges ----------------------------------

EDGE_TARGETS = {  # name: (e in the camera frame at the reset [m], the pointing angle it has [rad])
    "centred": ((0.0, 0.0, 3.0), 0.0),
    "at the optical centre": ((0.0, 0.0, 0.0), 0.0),
    "in the focal plane": ((2.0, 0.0, 0.0), math.pi / 2),
    "straight behind": ((0.0, 0.0, -4.0), math.pi),
    "1 mm away": ((1e-3, 0.0, 0.0), math.pi / 2),
    "1e6 m away": ((1e6 * math.sin(0.5), 0.0, 1e6 * math.cos(0.5)), 0.5),
    "1e200 m away": ((1e200, -1e200, 1e200), math.atan2(math.sqrt(2.0), 1.0)),
}


@pytest.mark.parametrize("name", list(EDGE_TARGETS))
def test_edge_case_targets_give_their_defined_values_and_finite_steps(name):
    e, angle = EDGE_TARGETS[name]
    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    camera = env.data.site_xpos[env.camera_site_id].copy()
    rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3).copy()
    obs, info = env.reset(seed=0, options={"initial_state": np.zeros(18), "target": camera + rotation @ np.array(e)})
    assert info["pointing_angle"] == pytest.approx(angle, abs=1e-9)
    expected_sight = geometry.line_of_sight(np.array(e))
    np.testing.assert_allclose(obs[:3], expected_sight, atol=1e-6)
    error1, error2 = geometry.pointing_errors(np.array(e))
    assert info["error1"] == pytest.approx(error1, rel=1e-6) and info["error2"] == pytest.approx(error2, rel=1e-6)
    if name == "at the optical centre":
        assert obs[:3].tolist() == [0.0, 0.0, 1.0] and obs[3:6].tolist() == [0.0, 0.0, 0.0]
    for _ in range(5):
        obs, reward, terminated, _, info = env.step(np.array([0.3, -0.2, 0.1]))
        assert np.isfinite(obs).all() and math.isfinite(reward) and not terminated
        assert all(math.isfinite(info[k]) for k in ("error1", "error2", "pointing_angle"))
        assert np.isfinite(info["target_in_camera"]).all()


@pytest.mark.parametrize("state", ["huge joint rate", "NaN joint angle"])
def test_an_unhealthy_state_keeps_the_last_healthy_observation(state):
    """The Observer (f3r_env.observation) says an unhealthy state is one (None) and leaves its
    observation buffer as it was, observe_any returns what it saw, and the env's step from that
    state ends the episode returning the last healthy observation."""
    env = Floating3REnv()
    env.reset(seed=1)
    kept = env.step(np.zeros(3))[0]
    buffer = kept.copy()
    observer = Observer(env.model, env.data, env.camera_site_id, np.array([*env.target_position, 0.0, 0.0, 0.0]),
                        buffer)
    if state == "huge joint rate":
        env.data.qvel[6] = 1e7
    else:
        env.data.qpos[8] = np.nan
    assert observer.observe() is None
    np.testing.assert_array_equal(buffer, kept)
    healthy, seen, quantities = observer.observe_any()
    assert not healthy and len(quantities) == 10
    np.testing.assert_array_equal(buffer, kept)
    if state == "huge joint rate":
        assert seen[12] == np.float32(1e7) and np.isfinite(seen).all()
    else:
        assert np.isnan(seen[7]) and np.isnan(seen[10]) and not math.isfinite(quantities.e1)
    observation, _, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["diverged"]
    np.testing.assert_array_equal(observation, kept)


def test_a_deep_copy_has_its_own_buffers_and_outlives_the_original():
    import copy
    import gc

    env = make()
    env.reset(seed=3)
    action = np.array([0.2, 0.1, -0.4], dtype=np.float32)
    for _ in range(5):
        env.step(action)
    twin = copy.deepcopy(env)
    for name in ("_observation", "_target_state"):
        assert not np.shares_memory(getattr(twin.unwrapped, name), getattr(env.unwrapped, name))
    first, second = env.step(action), twin.step(action)
    np.testing.assert_array_equal(first[0], second[0])
    assert first[1] == second[1]
    del env, first
    gc.collect()
    reference = make()  # the copy goes on exactly as an env that took the same steps
    reference.reset(seed=3)
    for _ in range(6):
        reference.step(action)
    for _ in range(5):
        result, expected = twin.step(action), reference.step(action)
        np.testing.assert_array_equal(result[0], expected[0])
        assert result[1] == expected[1]


def test_envs_stepped_in_threads_match_sequential_runs():
    from concurrent.futures import ThreadPoolExecutor

    def episode(seed):
        env = make()
        obs, _ = env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        observations = [obs]
        for _ in range(200):
            observations.append(env.step(rng.uniform(-1, 1, 3).astype(np.float32))[0])
        return np.array(observations)

    seeds = list(range(40, 44))
    sequential = [episode(seed) for seed in seeds]
    with ThreadPoolExecutor(max_workers=4) as pool:
        threaded = list(pool.map(episode, seeds))
    for a, b in zip(sequential, threaded):
        np.testing.assert_array_equal(a, b)


# -- misuse: a clear answer at the call that is wrong (issue 17) --------------------------------

@pytest.mark.parametrize("keyword, value", [("width", -5), ("height", 0), ("width", "big"), ("height", 48.5),
                                            ("width", True), ("height", None)])
def test_image_sizes_are_checked_at_construction(keyword, value):
    with pytest.raises(ValueError, match=rf"^{keyword} must be a whole number of pixels"):
        make(**{keyword: value})


def test_image_sizes_given_as_whole_numbers_render_at_that_size():
    env = make(render_mode="rgb_array", width=np.int64(40), height=32.0)
    env.reset(seed=0)
    assert env.render().shape == (32, 40, 3)


NUMERIC_KEYWORDS = [name for name, parameter in inspect.signature(Floating3REnv.__init__).parameters.items()
                    if isinstance(parameter.default, (int, float, tuple)) and not isinstance(parameter.default, bool)]


def test_every_numeric_keyword_is_listed():
    assert {"sim_dt", "ctrl_dt", "ctrl_cost_weight", "precision_scale_deg", "target_distance_range", "width",
            "height", "marker_distance"} <= set(NUMERIC_KEYWORDS)
    assert len(NUMERIC_KEYWORDS) == 19


@pytest.mark.parametrize("keyword", NUMERIC_KEYWORDS)
def test_numbers_given_as_strings_are_refused_naming_the_keyword(keyword):
    default = inspect.signature(Floating3REnv.__init__).parameters[keyword].default
    as_string = str(default) if not isinstance(default, tuple) else [str(x) for x in default]
    with pytest.raises(ValueError, match=rf"^{keyword}(\[0\])? must be"):
        Floating3REnv(**{keyword: as_string})
    with pytest.raises(ValueError, match=rf"^{keyword}(\[0\])? must be"):
        Floating3REnv(**{keyword: "not a number"})


@pytest.mark.parametrize("option", ["target", "target_velocity"])
def test_reset_vectors_given_as_strings_are_refused_naming_the_option(option):
    env = make()
    for value in (["1.0", "2.0", "3.0"], np.array(["1", "2", "3"]), "1 2 3"):
        with pytest.raises(ValueError, match=rf"^{option} must be 3 real numbers"):
            env.reset(seed=0, options={option: value})


@pytest.mark.parametrize("options", ["seed-example-1", ["scenario"], 3])
def test_reset_options_that_are_not_a_mapping_are_refused(options):
    env = make()
    with pytest.raises(ValueError, match=r"options must be a mapping \(None or a dict"):
        env.reset(seed=0, options=options)
    obs, info = env.reset(seed=0, options={"scenario": "seed-example-1"})  # and the env works on
    assert info["error1"] == pytest.approx(0.33324, abs=1e-4)


def test_stepping_the_unwrapped_env_before_reset_raises_reset_needed():
    env = Floating3REnv()
    state = full_state(env)
    with pytest.raises(gymnasium.error.ResetNeeded, match=r"step\(\) before reset\(\)"):
        env.step(np.zeros(3))
    np.testing.assert_array_equal(full_state(env), state)  # nothing ran
    env.reset(seed=0)
    assert not env.step(np.zeros(3))[2]


def test_render_without_a_render_mode_names_render_mode_and_its_values():
    env = Floating3REnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"render_mode.*'human', 'rgb_array', 'depth_array'"):
        env.render()


# -- every reward term pinned against its formula, with the control cost on -------------------

REWARD_WEIGHTS = dict(pointing_weight=2.0, ctrl_cost_weight=0.1, precision_weight=0.5, precision_scale_deg=5.0)
REWARD_CASES = [  # (pointing angle of the target at the reset [deg], azimuth [deg], action)
    (0.5, 0.0, (0.3, -0.7, 0.2)),
    (3.0, 40.0, (1.0, 0.5, -0.25)),
    (5.0, 100.0, (-0.9, 0.1, 0.6)),
    (8.0, -60.0, (0.2, 0.2, -1.0)),
    (40.0, 170.0, (1.5, -2.0, 0.3)),  # clipped to (1, -1, 0.3): the cost uses the clipped action
    (120.0, -120.0, (0.0, -0.4, 0.8)),
]


@pytest.mark.parametrize("angle_deg, azimuth_deg, action", REWARD_CASES)
def test_each_reward_term_equals_its_formula(angle_deg, azimuth_deg, action):
    env = Floating3REnv(**REWARD_WEIGHTS)
    zero = {"initial_state": np.zeros(18)}
    env.reset(seed=0, options=zero)
    camera = env.data.site_xpos[env.camera_site_id].copy()
    rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3).copy()
    angle, azimuth = math.radians(angle_deg), math.radians(azimuth_deg)
    direction = [math.sin(angle) * math.cos(azimuth), math.sin(angle) * math.sin(azimuth), math.cos(angle)]
    env.reset(seed=0, options={**zero, "target": camera + rotation @ (10.0 * np.array(direction))})
    _, reward, _, _, info = env.step(np.array(action))
    # Independent of the env's code: e from MuJoCo's camera pose after the step, numpy formulas.
    site = env.camera_site_id
    e = env.data.site_xmat[site].reshape(3, 3).T @ (env.target_position - env.data.site_xpos[site])
    angle_now = math.acos(e[2] / np.linalg.norm(e))
    clipped = np.clip(np.array(action, dtype=float), -1.0, 1.0)
    expected = {
        "reward_pointing": -2.0 * 2.0 * (1.0 - math.cos(angle_now)),
        "reward_ctrl": -0.1 * float(np.sum(clipped ** 2)),
        "reward_precision": 0.5 * (math.exp(-(angle_now / math.radians(5.0)) ** 2) - 1.0),
    }
    for term, value in expected.items():
        assert info[term] == pytest.approx(value, rel=1e-9, abs=1e-15), term
    assert info["reward_ctrl"] < 0.0 and info["reward_pointing"] <= 0.0 and info["reward_precision"] <= 0.0
    assert reward == pytest.approx(sum(expected.values()), rel=1e-12)
    assert info["pointing_angle"] == pytest.approx(angle_now, rel=1e-9)



def test_a_reset_that_fails_part_way_needs_a_reset_and_one_refused_at_once_changes_nothing():
    env = Floating3REnv()
    env.reset(seed=0)
    env.step(np.zeros(3))
    state = full_state(env)
    with pytest.raises(ValueError, match="options must be a mapping"):
        env.reset(seed=1, options="seed-example-1")
    np.testing.assert_array_equal(full_state(env), state)  # refused before anything changed
    assert not env.step(np.zeros(3))[2]  # the episode goes on
    with pytest.raises(ValueError, match="valid scenarios"):
        env.reset(seed=1, options={"scenario": "nope"})
    with pytest.raises(gymnasium.error.ResetNeeded):
        env.step(np.zeros(3))
    env.reset(seed=1)
    assert not env.step(np.zeros(3))[2]


# ---------------------------------------------------------------------------------------------
# env: the action's accepted forms, the divergence and reset messages, reset_model, the target in
# the camera frame, deep copies, human rendering on step, the image-centre cross


def _env(**kwargs):
    import gymnasium

    import f3r_env  # noqa: F401

    return gymnasium.make("Floating3R-v0", **kwargs).unwrapped


def test_actions_as_object_arrays_of_numbers_are_taken_and_booleans_refused():
    env = _env()
    env.reset(seed=0)
    as_objects = np.array([0.5, 0, np.float32(-0.25)], dtype=object)
    env.step(as_objects)
    np.testing.assert_array_equal(env.data.ctrl, [0.5, 0.0, -0.25])
    for refused in (np.array([True, 0.0, 0.0], dtype=object), np.array([True, False, True])):
        with pytest.raises(ValueError, match=r"action must be 3 real numbers .*in \[-1, 1\]"):
            env.step(refused)
    with pytest.raises(ValueError, match=r"action must be 3 real numbers .*in \[-1, 1\]"):
        env.step([[1, 2], 3])  # ragged: numpy cannot make an array of it



def test_a_step_before_reset_says_what_reset_sets():
    from gymnasium.error import ResetNeeded

    with pytest.raises(ResetNeeded) as error:
        _env().step(np.zeros(3))
    assert "call reset() first" in str(error.value)


@pytest.mark.parametrize("sensing", [None, "camera"])
def test_reset_model_gives_the_observation_of_the_envs_kind(sensing):
    env = _env(sensing=sensing)
    env.reset(seed=0)
    observation = env.reset_model()
    assert observation.shape == env.observation_space.shape == ((18,) if sensing is None else (17,))
    assert np.all(np.isfinite(observation)) and env.observation_space.contains(observation)
    env.data.qvel[0] = 2e6  # the next step diverges and returns the last healthy observation: reset_model's
    np.testing.assert_array_equal(env.step(np.zeros(3))[0], observation)


def test_target_in_camera_is_the_target_seen_from_the_camera_site():
    import mujoco

    from f3r_env.model import CAMERA_SITE

    env = _env()
    env.reset(seed=4)
    env.step(np.array([0.3, -0.2, 0.1]))
    site = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
    rotation = env.data.site_xmat[site].reshape(3, 3)
    expected = rotation.T @ (env.target_position - env.data.site_xpos[site])
    np.testing.assert_allclose(env.target_in_camera(), expected, rtol=0, atol=1e-12)
    assert np.linalg.norm(expected) > 0.1


def test_a_deep_copy_keeps_the_keywords_shared_objects_and_the_sensed_observation():
    import copy

    env = _env(precision_weight=0.5, target_motion="linear", sensing="camera")
    env.reset(seed=2)
    env.step(np.array([0.2, 0.1, 0.0]))
    twin, generator = copy.deepcopy([env, env.np_random])
    assert twin.precision_weight == 0.5 and twin.target_motion == "linear"
    assert twin.np_random is generator and generator is not env.np_random  # one copy of a shared object
    for _ in range(3):
        a, b = env.step(np.array([0.1, 0.0, -0.1])), twin.step(np.array([0.1, 0.0, -0.1]))
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]



def test_a_reset_draws_angles_rates_and_base_rate_as_documented_and_reports_no_sight_rate_cost():
    from gymnasium.utils import seeding

    env = _env(joint_rate_std=0.1, base_angular_velocity_std=0.05)
    _, info = env.reset(seed=11)
    rng, _ = seeding.np_random(11)
    angles = rng.uniform(-env.joint_angle_range, env.joint_angle_range, size=3)
    rates = rng.normal(0.0, 0.1, size=3)
    omega = rng.normal(0.0, 0.05, size=3)
    np.testing.assert_allclose(env.data.qpos[7:10], angles, rtol=0, atol=1e-15)
    np.testing.assert_allclose(env.data.qvel[6:9], rates, rtol=0, atol=1e-15)
    np.testing.assert_allclose(env.data.qvel[3:6], omega, rtol=0, atol=1e-15)  # the level base: body = earth frame
    assert info["reward_sight_rate"] == 0.0 and info["reward_pointing"] == 0.0


def test_the_marker_is_drawn_on_the_line_of_sight_to_the_target():
    import mujoco

    from f3r_env.model import CAMERA_SITE, TARGET_MARKER

    env = _env()
    env.reset(seed=0, options={"target": (1.0, 2.0, 3.0)})
    site = mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
    camera = env.data.site_xpos[site]
    marker = env.model.body_mocapid[mujoco.mj_name2id(env.model, mujoco.mjtObj.mjOBJ_BODY, TARGET_MARKER)]
    sight = np.array([1.0, 2.0, 3.0]) - camera
    expected = camera + env.marker_distance * sight / np.linalg.norm(sight)
    np.testing.assert_allclose(env.data.mocap_pos[marker], expected, rtol=0, atol=1e-12)


def test_a_target_at_the_camera_stays_put_and_its_marker_is_on_the_optical_axis():
    env = _env(target_motion="linear")
    env.reset(seed=0)
    camera = env.data.site_xpos[env.camera_site_id].copy()  # the same start again: the same seed
    observation, _ = env.reset(seed=0, options={"target": tuple(camera)})
    assert np.all(np.isfinite(observation)) and np.all(env.target_velocity() == 0.0)
    axis = env.data.site_xmat[env.camera_site_id].reshape(3, 3)[:, 2]
    marker = env.model.body_mocapid[env.model.body("target_marker").id]
    np.testing.assert_allclose(env.data.mocap_pos[marker], camera + env.marker_distance * axis, rtol=0, atol=1e-12)
    env.step(np.zeros(3))
    assert np.all(np.isfinite(env.target_position))


@pytest.mark.parametrize("direction", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.6, 0.0, 0.8)])
def test_a_linear_target_moves_across_the_line_of_sight_at_the_stated_rate_also_along_the_x_axis(direction):
    env = _env(target_motion="linear")
    env.reset(seed=0)
    camera = env.data.site_xpos[env.camera_site_id].copy()
    env.reset(seed=0, options={"target": tuple(camera + 2.0 * np.array(direction))})
    velocity = env.target_velocity()
    assert np.all(np.isfinite(velocity))
    assert abs(velocity @ direction) < 1e-12  # across the line of sight
    assert np.linalg.norm(velocity) == pytest.approx(env.target_angular_speed * 2.0, rel=1e-12)


def test_the_documented_keyword_defaults_are_the_constructors():
    """The env docstring's table (Parameter | Type | Default | Description) against the signature."""
    import ast
    import inspect

    from f3r_env.env import Floating3REnv

    signature = inspect.signature(Floating3REnv.__init__).parameters
    lines = [line.strip() for line in Floating3REnv.__doc__.splitlines()]
    start = lines.index("| Parameter | Type | Default | Description |") + 2  # after the header and its rule
    documented = {}
    for row in lines[start:]:
        if not row.startswith("| "):
            break
        name, _, default = (cell.strip() for cell in row.strip("|").split("|")[:3])
        documented[name] = ast.literal_eval(default)
    assert len(documented) >= 20 and set(documented) <= set(signature)
    made = Floating3REnv()  # the defaults as the constructor applies them
    for name, default in documented.items():
        assert signature[name].default == default, name
        if name != "params":  # None: the seed's values, Params()
            assert getattr(made, name) == default, name


def test_image_sizes_of_one_pixel_are_whole_numbers():
    from f3r_env.env import _pixels

    assert _pixels("width", 1) == 1 and _pixels("height", 2.0) == 2
    with pytest.raises(ValueError, match=r"width must be a whole number of pixels >= 1"):
        _pixels("width", 0)


def test_reset_options_message_and_a_scenario_given_as_an_object():
    from f3r_env.params import scenario

    env = _env()
    with pytest.raises(ValueError) as error:
        env.reset(options="seed-example-1")
    message = str(error.value)  # what is wrong, and the way to say what was meant
    assert message.startswith("options must be a mapping") and "e.g. options={'scenario': 'seed-example-1'}" in message
    by_name, _ = env.reset(seed=0, options={"scenario": "seed-example-1"})
    as_object, _ = env.reset(seed=0, options={"scenario": scenario("seed-example-1")})
    np.testing.assert_array_equal(by_name, as_object)


def test_a_reset_state_beyond_float32_is_refused_with_the_way_out():
    state = np.zeros(18)
    state[15] = 1e39  # a joint rate beyond float32's range: the observation would be infinite
    with pytest.raises(ValueError) as error:
        _env().reset(seed=0, options={"initial_state": state})
    message = str(error.value)  # what is wrong, and which options to change
    assert "non-finite observation" in message and "initial_state velocities must be finite" in message
    assert "target / target_velocity" in message


def test_copies_and_pickles_keep_every_keyword():
    import copy
    import pickle

    from f3r_env import Params

    keywords = dict(params=Params(base_mass=10.0), sim_dt=0.0025, ctrl_dt=0.01, pointing_weight=0.9,
                    ctrl_cost_weight=0.02, precision_weight=0.3, precision_scale_deg=2.0, sight_rate_cost_weight=0.1,
                    target_motion="circular", target_angular_speed=0.2, target_circle_angle=0.05,
                    target_distance_range=(3.0, 30.0), max_initial_pointing_error_deg=90.0, joint_angle_range=1.0,
                    joint_rate_std=0.1, base_angular_velocity_std=0.01, marker_distance=2.0, render_mode="rgb_array",
                    width=64, height=48, camera_name="external", sensing="camera", actuation="realistic")
    env = _env(**keywords)
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        for name in keywords:
            assert getattr(twin, name) == getattr(env, name), name


def test_env_ranges_and_messages_of_the_timesteps_and_params():
    _env(ctrl_dt=10.0)  # the longest control period
    for bad in (10.5, 0.001):  # above 10 s, below sim_dt
        with pytest.raises(ValueError, match=r"ctrl_dt must be in \[0\.005, 10\.0\]"):
            _env(ctrl_dt=bad)
    with pytest.raises(ValueError, match=r"params must be an f3r_env\.Params, a dict or None"):
        _env(params=5)


_ENV_RANGES = [  # keyword, values accepted at the ends of its range, refused values, the range as the message gives it
    ("pointing_weight", [0.0], [-0.1], r"\[0\.0, inf\]"),
    ("ctrl_cost_weight", [0.0], [-0.1], r"\[0\.0, inf\]"),
    ("precision_weight", [0.0], [-0.1], r"\[0\.0, inf\]"),
    ("precision_scale_deg", [1e-6, 180.0], [0.0, 181.0], r"\(0\.0, 180\.0\]"),
    ("sight_rate_cost_weight", [0.0, 1e6], [-1.0, 2e6], r"\[0\.0, 1000000\.0\]"),
    ("target_angular_speed", [0.0, 100.0], [-0.1, 100.5], r"\[0\.0, 100\.0\]"),
    ("target_circle_angle", [1e-6, 1.0], [0.0, 1.5], r"\(0\.0, 1\.0\]"),
    ("max_initial_pointing_error_deg", [0.0, 180.0], [-1.0, 181.0], r"\[0\.0, 180\.0\]"),
    ("joint_angle_range", [0.0, math.pi], [-0.1, 3.2], r"\[0\.0, 3\.14159\d*\]"),
    ("joint_rate_std", [0.0, 100.0], [-1.0, 100.5], r"\[0\.0, 100\.0\]"),
    ("base_angular_velocity_std", [0.0, 100.0], [-1.0, 100.5], r"\[0\.0, 100\.0\]"),
    ("marker_distance", [1e-6], [0.0], r"\(0\.0, inf\]"),
]


@pytest.mark.parametrize(("name", "accepted", "refused", "accepted_range"), _ENV_RANGES, ids=[r[0] for r in _ENV_RANGES])
def test_env_keyword_ranges_at_both_ends(name, accepted, refused, accepted_range):
    for value in accepted:
        assert getattr(_env(**{name: value}), name) == value
    for value in refused:
        with pytest.raises(ValueError, match=rf"{name} must be in {accepted_range}"):
            _env(**{name: value})


def test_timesteps_and_the_distance_range_at_their_ends():
    assert _env(sim_dt=1.0, ctrl_dt=1.0).sim_dt == 1.0
    for bad in (0.0, 1.5):
        with pytest.raises(ValueError, match=r"sim_dt must be in \(0\.0, 1\.0\]"):
            _env(sim_dt=bad, ctrl_dt=2.0)
    with pytest.raises(ValueError, match=r"ctrl_dt must be a whole multiple of sim_dt = 0\.005"):
        _env(ctrl_dt=0.020000001)  # 5e-8 of a step off: beyond the 1e-9 relative tolerance
    assert _env(target_distance_range=(1.0, 1.0)).target_distance_range == (1.0, 1.0)
    with pytest.raises(ValueError, match=r"target_distance_range\[0\] must be in \(0\.0, inf\]"):
        _env(target_distance_range=(0.0, 1.0))
    with pytest.raises(ValueError, match=r"target_distance_range must be \(low, high\) with low <= high"):
        _env(target_distance_range=(2.0, 1.0))


def test_the_spaces_are_float32():
    for env in (_env(), _env(sensing="camera")):
        assert env.observation_space.dtype == np.float32 and env.action_space.dtype == np.float32



def test_a_model_with_its_joints_elsewhere_is_refused(monkeypatch):
    from f3r_env import env as env_module

    monkeypatch.setattr(env_module, "JOINTS", ("theta2", "theta1", "theta3"))
    with pytest.raises(RuntimeError) as error:
        _env()
    assert "expected the joints at qpos 7..9" in str(error.value)


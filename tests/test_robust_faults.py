"""Numerical faults on purpose: huge gear, tiny inertia, large timesteps, stiff springs and
dampers, a huge initial velocity, a target that flies off to infinity. Every step's observation and
reward are checked: the episode ends with ``info["diverged"]``, the worst reward, the last finite
observation, and the next ``reset`` starts a clean episode."""

from __future__ import annotations

import math
import warnings

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401
from f3r_env import Params
from f3r_env.env import VELOCITY_LIMIT, Floating3REnv
from f3r_env.observation import Observer

TINY_LINKS = dict(link_inertias=((1e-9,) * 3,) * 3, link_masses=(1e-6,) * 3)

RECIPES = {
    "huge gear": dict(params=Params(torque_limits=(1e6, 1e6, 1e6))),
    "huge gear, tiny links": dict(params=Params(torque_limits=(1e3, 1e3, 1e3), **TINY_LINKS)),
    "tiny link inertia and mass": dict(params=Params(**TINY_LINKS)),
    "sim_dt 0.5 s": dict(sim_dt=0.5, ctrl_dt=0.5),
    "sim_dt 0.1 s, ctrl_dt 0.2 s": dict(sim_dt=0.1, ctrl_dt=0.2),
    "moving target, circular, huge timestep": dict(sim_dt=0.5, ctrl_dt=0.5, target_motion="circular"),
}
HUGE_START = {"initial_state": np.r_[np.zeros(12), 1e12, 0.0, 0.0, 0.0, 0.0, 0.0]}


def drive(env, steps: int = 500, seed: int = 0, action=None, options=None):
    """Reset, then step under random (or the given) actions until the episode ends; every
    observation and reward is checked finite. Returns (steps taken, last step's result)."""
    obs, info = env.reset(seed=seed, options=options)
    assert np.isfinite(obs).all() and not info["diverged"]
    env.action_space.seed(seed)
    last_finite = obs
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # check what reaches the caller, not numpy's warnings
        for k in range(steps):
            result = env.step(env.action_space.sample() if action is None else action)
            obs, reward, terminated, truncated, info = result
            assert np.isfinite(obs).all(), f"step {k}: non-finite observation {obs}"
            assert math.isfinite(reward), f"step {k}: non-finite reward {reward}"
            for key, value in info.items():
                if isinstance(value, (float, np.ndarray)):
                    assert np.isfinite(value).all(), f"step {k}: info[{key!r}] = {value}"
            if terminated or truncated:
                return k + 1, result, last_finite
            last_finite = obs
    return steps, result, last_finite


def assert_diverged(env, result, last_finite) -> None:
    obs, reward, terminated, truncated, info = result
    u = env.unwrapped
    assert terminated and not truncated
    assert info["diverged"] is True and isinstance(info["divergence"], str) and info["divergence"]
    assert reward == -4.0 * u.pointing_weight - 3.0 * u.ctrl_cost_weight - u.precision_weight
    np.testing.assert_array_equal(obs, last_finite)  # the last finite observation, returned again
    again = env.step(np.zeros(3))  # stepping on keeps returning the flagged result, finite
    assert again[2] and again[4]["diverged"] and np.array_equal(again[0], obs)


def assert_reset_recovers(env) -> None:
    obs, info = env.reset(seed=123)
    u = env.unwrapped
    assert np.isfinite(obs).all() and not info["diverged"] and info["time"] == 0.0
    assert not u.data.warning.number.any()
    obs, reward, terminated, truncated, info = env.step(np.zeros(3))  # a fresh step, not the stale flag
    assert np.isfinite(obs).all() and math.isfinite(reward)
    if not terminated:
        assert info["time"] == pytest.approx(u.dt)


@pytest.mark.parametrize("name", list(RECIPES))
def test_forced_divergence_is_flagged_finite_and_reset_recovers(name):
    env = gymnasium.make("Floating3R-v0", **RECIPES[name])
    steps, result, last_finite = drive(env)
    if name == "tiny link inertia and mass":
        assert steps <= 5  # diverges at once: a point-mass arm makes A(q) singular
    assert_diverged(env, result, last_finite)
    assert_reset_recovers(env)
    if name.startswith(("huge gear", "tiny")):
        steps_again, result_again, _ = drive(env, seed=5)  # and it diverges again, just as cleanly
        assert result_again[4]["diverged"]


def test_a_fault_injected_mid_episode_is_flagged_on_the_next_step():
    """A joint rate of 1e12 rad/s written into MjData mid-episode (a corrupted state): MuJoCo
    rejects it and resets, the env flags the divergence on that very step."""
    env = gymnasium.make("Floating3R-v0")
    steps, result, last_finite = drive(env, steps=10)
    env.unwrapped.data.qvel[6] = 1e12
    result = env.step(np.zeros(3))
    assert_diverged(env, result, last_finite)  # the observation from before the fault
    assert_reset_recovers(env)


def test_an_initial_state_mujoco_rejects_is_flagged_on_the_first_step():
    env = gymnasium.make("Floating3R-v0")
    steps, result, last_finite = drive(env, options=HUGE_START)
    assert steps == 1
    assert_diverged(env, result, last_finite)


def test_divergence_is_independent_across_envs():
    """One env diverging leaves another in the same process untouched."""
    bad = gymnasium.make("Floating3R-v0", **RECIPES["huge gear"])
    good, twin = gymnasium.make("Floating3R-v0"), gymnasium.make("Floating3R-v0")
    good.reset(seed=2)
    twin.reset(seed=2)
    bad.reset(seed=2)
    goods, twins = [], []
    for _ in range(20):
        last_bad = bad.step(np.ones(3))
        goods.append(good.step(np.full(3, 0.5)))
    for _ in range(20):
        twins.append(twin.step(np.full(3, 0.5)))
    assert last_bad[4]["diverged"]
    for a, b in zip(goods, twins):
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1] and not a[4]["diverged"]


# -- issue 8 findings fixed in 2cc8d58: a float64-finite state beyond float32 used to reach the
#    observation as inf; MuJoCo's auto-reset on the first step went unnoticed; no 1e6 bound ----------



def test_an_in_range_timestep_of_one_second_never_returns_inf():
    env = gymnasium.make("Floating3R-v0", sim_dt=1.0, ctrl_dt=1.0)  # in range: sim_dt in (0, 1]
    _, result, last_finite = drive(env, steps=50)
    assert_diverged(env, result, last_finite)


@pytest.mark.parametrize("params", [Params(joint_stiffness=(1e4, 1e4, 1e4)), Params(joint_damping=(100.0, 100.0, 100.0)),
                                    Params(base_mass=1.0, link_lengths=(1.0, 1.0, 1.0), base_inertia=1.0,
                                           joint_damping=(0.0, 0.0, 3.0), torque_limits=(1.0, 1.0, 1.0),
                                           link_inertias=((0.5, 1.0, 0.5), (0.0407, 0.0484, 0.00775),
                                                          (0.005, 0.01, 0.005)))])
def test_springs_and_dampers_beyond_rk4_stability_are_refused_before_they_can_diverge(params):
    """The last one reached 3.8e38 rad/s in one step before the refusal existed."""
    with pytest.raises(ValueError, match="too stiff for RK4"):
        Floating3REnv(params=params)


def test_reset_to_a_finite_but_huge_state_never_returns_inf():
    env = gymnasium.make("Floating3R-v0")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            obs, info = env.reset(seed=0, options={"initial_state": np.r_[np.zeros(12), 1e39, 0.0, 0.0, 0.0, 0.0, 0.0]})
        except ValueError as error:  # refusing the initial state is fine too
            assert "initial_state" in str(error)
            return
    assert np.isfinite(obs).all()


def test_a_state_beyond_1e6_ends_the_episode_as_documented():
    """A base drift of 2e6 m/s: MuJoCo itself warns of nothing, the env's own bound ends the
    episode on the first step; 5e5 m/s runs on."""
    env = gymnasium.make("Floating3R-v0")
    beyond, within = np.zeros(18), np.zeros(18)
    beyond[9], within[9] = 2e6, 5e5  # x-velocity of the base [m/s]
    steps, result, last_finite = drive(env, action=np.zeros(3), options={"initial_state": beyond})
    assert steps == 1 and not env.unwrapped.data.warning.number.any()
    assert_diverged(env, result, last_finite)
    assert f"{VELOCITY_LIMIT:g}" in result[4]["divergence"]
    steps, result, _ = drive(env, steps=20, action=np.zeros(3), options={"initial_state": within})
    assert steps == 20 and not result[2]


def test_a_target_flying_off_to_infinity_ends_as_a_non_finite_state():
    """The env's own non-finite branch: a target 1e300 m away receding at 1e308 m/s overflows to
    inf after about a second. The same speed 1 m away is refused at reset: its line-of-sight rate,
    1e308 1/s, is finite in float64 and inf in the float32 observation."""
    env = gymnasium.make("Floating3R-v0")
    env.reset(seed=0)  # past Gymnasium's passive checker, which inspects the first reset's result
    with pytest.raises(ValueError, match="target_velocity"):
        env.reset(seed=0, options={"target": [1.0, 0.0, 0.0], "target_velocity": [1e308, 0.0, 0.0]})
    steps, result, last_finite = drive(env, action=np.zeros(3),
                                       options={"target": [1e300, 0.0, 0.0], "target_velocity": [1e308, 0.0, 0.0]})
    assert 40 <= steps <= 100
    assert_diverged(env, result, last_finite)
    assert "non-finite" in result[4]["divergence"]


@pytest.mark.parametrize("index", [9, 10, 11])  # the base's x, y, z velocity [m/s] in the seed's initial state
def test_a_large_negative_velocity_ends_the_episode_as_diverged(index):
    """The bound is on |velocity|: -2e6 m/s ends the episode on the first step, -5e5 m/s runs on."""
    env = gymnasium.make("Floating3R-v0")
    beyond, within = np.zeros(18), np.zeros(18)
    beyond[index], within[index] = -2e6, -5e5
    steps, result, last_finite = drive(env, action=np.zeros(3), options={"initial_state": beyond})
    assert steps == 1 and not env.unwrapped.data.warning.number.any()  # the env's own bound, not MuJoCo's
    assert_diverged(env, result, last_finite)
    assert f"{VELOCITY_LIMIT:g}" in result[4]["divergence"]
    steps, result, _ = drive(env, steps=20, action=np.zeros(3), options={"initial_state": within})
    assert steps == 20 and not result[2]


def _healthy(env, target=None) -> bool:
    """Whether :class:`f3r_env.observation.Observer` finds ``env``'s MuJoCo state (``env.data``)
    healthy, with the target's position [m] and velocity [m/s] (earth frame) ``target``; default
    the env's target, at rest."""
    if target is None:
        target = (*env.target_position, 0.0, 0.0, 0.0)
    observer = Observer(env.model, env.data, env.camera_site_id, np.array(target, dtype=float), np.zeros(18, np.float32))
    return observer.observe() is not None


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("dof", range(9))
def test_the_health_check_bounds_every_velocity_in_both_directions(dof, sign):
    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    env.data.qvel[dof] = sign * 2.0 * VELOCITY_LIMIT
    assert not _healthy(env)
    env.data.qvel[dof] = sign * 0.5 * VELOCITY_LIMIT
    assert _healthy(env)


@pytest.mark.parametrize("sign", [1.0, -1.0])
@pytest.mark.parametrize("across", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.6, -0.8, 0.0)])  # in the camera frame
def test_the_health_check_bounds_the_line_of_sight_rate_in_both_directions(across, sign):
    """A target 1 m ahead moving across the line of sight at v m/s: a rate of v 1/s along ``across``."""
    from f3r_env.observation import RATE_LIMIT

    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    camera = env.data.site_xpos[env.camera_site_id].copy()
    rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3).copy()
    for speed, healthy in ((2.0 * RATE_LIMIT, False), (0.5 * RATE_LIMIT, True)):  # |r1| + |r2| = 1.4 v at most
        target = (*(camera + rotation[:, 2]), *(rotation @ (sign * speed * np.array(across))))
        assert _healthy(env, target) == healthy, (speed, sign)



def _env(**kwargs):
    """The unwrapped ``Floating3REnv`` that ``gymnasium.make("Floating3R-v0", **kwargs)`` builds."""
    return gymnasium.make("Floating3R-v0", **kwargs).unwrapped

# ---------------------------------------------------------------------------------------------
# observation: the health bound on the line-of-sight rate counts its third component too


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_the_health_check_bounds_a_line_of_sight_rate_along_the_optical_axis(sign):
    """A target 1 m to the camera's right (x4) moving along the optical axis z4 at v m/s: the rate
    is v 1/s along z4, its third component (the across-the-axis cases are above)."""
    from f3r_env.observation import RATE_LIMIT

    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    camera = env.data.site_xpos[env.camera_site_id].copy()
    rotation = env.data.site_xmat[env.camera_site_id].reshape(3, 3).copy()
    for speed, healthy in ((2.0 * RATE_LIMIT, False), (0.5 * RATE_LIMIT, True)):
        target = (*(camera + rotation[:, 0]), *(sign * speed * rotation[:, 2]))
        assert _healthy(env, target) == healthy, (speed, sign)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_a_velocity_of_exactly_the_limit_is_healthy(sign):
    env = Floating3REnv()
    env.reset(seed=0, options={"initial_state": np.zeros(18)})
    env.data.qvel[6] = sign * VELOCITY_LIMIT  # "beyond this" is unhealthy: the limit itself is not
    assert _healthy(env)
    env.data.qvel[6] = sign * np.nextafter(VELOCITY_LIMIT, math.inf)
    assert not _healthy(env)

def test_divergence_names_mujocos_warnings_or_the_health_limits():
    """``info["divergence"]`` of the diverging step: the health limits, or MuJoCo's warnings by
    name when it raised any (here set by hand before the step that diverges)."""
    import mujoco

    from f3r_env.env import RATE_LIMIT

    flying = np.zeros(18)
    flying[9] = 2e6  # the base drifting at 2e6 m/s, beyond VELOCITY_LIMIT: no force, so no MuJoCo warning
    drifting = {"initial_state": flying}
    env = _env()
    env.reset(seed=0, options=drifting)
    *_, info = env.step(np.zeros(3))
    assert info["diverged"] and not env.data.warning.number.any()
    assert info["divergence"] == (f"a velocity beyond {VELOCITY_LIMIT:g}, a line-of-sight rate of {RATE_LIMIT:g} or "
                                  "more (|r1| + |r2| + |r3|), or a non-finite state")
    env.reset(seed=0, options=drifting)
    env.data.warning.number[int(mujoco.mjtWarning.mjWARN_BADQACC)] = 1
    env.data.warning.number[int(mujoco.mjtWarning.mjWARN_BADCTRL)] = 2
    *_, info = env.step(np.zeros(3))
    assert info["diverged"] and info["divergence"] == "MuJoCo warning: mjWARN_BADQACC, mjWARN_BADCTRL"


def test_a_diverged_step_earns_the_worst_reward_of_the_weights():
    state = np.zeros(18)
    state[15] = 2e6  # a joint rate above VELOCITY_LIMIT: the first step diverges
    env = _env(pointing_weight=2.0, ctrl_cost_weight=0.01, precision_weight=0.5)
    env.reset(seed=0, options={"initial_state": state})
    _, reward, terminated, _, info = env.step(np.ones(3))
    assert terminated and info["diverged"]
    assert reward == pytest.approx(-4.0 * 2.0 - 3.0 * 0.01 - 0.5, abs=1e-12)

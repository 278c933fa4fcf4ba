"""Property-based tests of Params and of the env's keywords: every value in a sane physical range
builds a model that steps one second under random control without a MuJoCo warning; every value
out of range raises a clear ValueError before MuJoCo sees it."""

from __future__ import annotations

import math
from unittest import mock

import mujoco
import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import f3r_env  # noqa: F401
from f3r_env import Params
from f3r_env.env import Floating3REnv

SETTINGS = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FAST = settings(max_examples=100, deadline=None)


def _floats(low, high):
    return st.floats(low, high, allow_nan=False, allow_infinity=False)


def _log_floats(low, high):
    """Log-uniform-ish floats in [low, high] (so both ends of a decade-spanning range get tried)."""
    return _floats(math.log10(low), math.log10(high)).map(lambda x: min(max(10.0 ** x, low), high))


def _triple(strategy):
    return st.tuples(strategy, strategy, strategy)


@st.composite
def principal_moments(draw, low=1e-3, high=1.0):
    """Three principal moments of a rigid body: I = (a + b, b + c, a + c) with a, b, c >= 0 (the
    second moments of the mass distribution), which is exactly the triangle inequality."""
    total = draw(_log_floats(low, high))
    weights = draw(_triple(_floats(0.0, 1.0)))
    assume(sum(weights) > 0.05)
    a, b, c = (total * w / sum(weights) for w in weights)
    moments = (a + b, b + c, a + c)
    assume(min(moments) >= low / 10)
    return moments


# The documented sane physical ranges of the property test (Params validation itself accepts any
# positive value; these are the ranges we claim work at the default sim_dt = 0.005 s, RK4).
MASS = _log_floats(0.1, 100.0)
LENGTH = _floats(0.05, 2.0)
SPRING = _floats(0.0, 10.0)
GRAVITY = _floats(0.0, 20.0)
BASE_INERTIA = _log_floats(0.01, 100.0)
TORQUE = _log_floats(0.01, 10.0)


def _params_strategy(link_inertia_low=1e-3, damping=SPRING, stiffness=SPRING):
    return st.builds(
        Params, base_mass=MASS, link_masses=_triple(MASS), link_lengths=_triple(LENGTH),
        joint_stiffness=_triple(stiffness), joint_damping=_triple(damping), gravity=GRAVITY,
        base_inertia=BASE_INERTIA, link_inertias=_triple(principal_moments(link_inertia_low)),
        torque_limits=_triple(TORQUE))


def _rk4_gain(z: complex) -> float:
    """|R(z)| of the classical RK4 step for y' = lambda y, z = lambda dt (stable where <= 1)."""
    return abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24)


def rk4_spring_damper_gain(params: Params, sim_dt: float = 0.005, configurations: int = 6, margin: float = 1.25) -> float:
    """The largest RK4 amplification factor of the joints' linear spring-damper dynamics,
    ``d/dt (q, v) = [[0, I], [-M(q)^-1 K, -M(q)^-1 C]] (q, v)``, with the timestep inflated by
    ``margin``, over a few joint configurations (M depends on q). > 1 means MuJoCo's explicit
    RK4 integration of the joint springs/dampers is unstable at this sim_dt."""
    from f3r_env.model import build_spec

    model = build_spec(params, sim_dt=sim_dt).compile()  # not build_model: it refuses what is measured here
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    stiffness = np.diag([0.0] * 6 + list(params.joint_stiffness))
    damping = np.diag([0.0] * 6 + list(params.joint_damping))
    worst = 0.0
    for k in range(configurations):
        data.qpos[:] = model.qpos0
        data.qpos[7:] = rng.uniform(-math.pi, math.pi, 3) if k else 0.0
        mujoco.mj_forward(model, data)
        mass = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, mass)
        inverse = np.linalg.inv(mass)
        system = np.block([[np.zeros((9, 9)), np.eye(9)], [-inverse @ stiffness, -inverse @ damping]])
        worst = max(worst, max(_rk4_gain(z * sim_dt * margin) for z in np.linalg.eigvals(system)))
    return worst


def _step_one_second(env: Floating3REnv, seed: int) -> None:
    env.reset(seed=seed)
    env.action_space.seed(seed)
    steps = round(1.0 / env.dt)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        assert np.isfinite(obs).all() and math.isfinite(reward)
        assert not terminated, info.get("divergence")
        assert not info["diverged"]
    assert not env.data.warning.number.any(), env.data.warning.number
    assert env.data.time == pytest.approx(steps * env.dt)


@SETTINGS
@given(params=_params_strategy(), seed=st.integers(0, 2**31 - 1))
def test_every_sane_params_value_steps_one_second_without_a_warning(params, seed):
    """Sane ranges: masses 0.1-100 kg, lengths 0.05-2 m, link inertias 1e-3-1 kg m^2 (triangle
    inequality), base inertia 0.01-100 kg m^2, stiffness/damping 0-10, gravity 0-20, torque limits
    0.01-10 N m; and the joint springs/dampers within RK4's stability region at sim_dt (with a 25 %
    margin): beyond it the env diverges (see test_damping_beyond_the_rk4_bound_diverges...)."""
    assume(rk4_spring_damper_gain(params) <= 1.0)
    _step_one_second(Floating3REnv(params=params), seed)


@st.composite
def params_and_sim_dt(draw):
    sim_dt = draw(_log_floats(5e-4, 0.01))
    frame_skip = draw(st.integers(1, 10))
    return sim_dt, sim_dt * frame_skip


@SETTINGS
@given(dts=params_and_sim_dt(), seed=st.integers(0, 2**31 - 1),
       pointing_weight=_floats(0.0, 10.0), ctrl_cost_weight=_floats(0.0, 10.0),
       precision_weight=_floats(0.0, 10.0), precision_scale_deg=_floats(0.01, 180.0),
       target_motion=st.sampled_from(["static", "linear", "circular"]),
       target_angular_speed=_floats(0.0, 100.0), target_circle_angle=_floats(1e-3, 1.0),
       distance=st.tuples(_log_floats(1e-3, 1e6), _log_floats(1e-3, 1e6)),
       max_error=_floats(0.0, 180.0), joint_angle_range=_floats(0.0, math.pi),
       joint_rate_std=_floats(0.0, 2.0), base_angular_velocity_std=_floats(0.0, 1.0),
       marker_distance=_log_floats(1e-3, 1e3))
def test_every_sane_env_keyword_value_steps_one_second_without_a_warning(
        dts, seed, pointing_weight, ctrl_cost_weight, precision_weight, precision_scale_deg, target_motion,
        target_angular_speed, target_circle_angle, distance, max_error, joint_angle_range, joint_rate_std,
        base_angular_velocity_std, marker_distance):
    sim_dt, ctrl_dt = dts
    env = Floating3REnv(
        sim_dt=sim_dt, ctrl_dt=ctrl_dt, pointing_weight=pointing_weight, ctrl_cost_weight=ctrl_cost_weight,
        precision_weight=precision_weight, precision_scale_deg=precision_scale_deg, target_motion=target_motion,
        target_angular_speed=target_angular_speed, target_circle_angle=target_circle_angle,
        target_distance_range=tuple(sorted(distance)), max_initial_pointing_error_deg=max_error,
        joint_angle_range=joint_angle_range, joint_rate_std=joint_rate_std,
        base_angular_velocity_std=base_angular_velocity_std, marker_distance=marker_distance)
    assert env.model.opt.timestep == pytest.approx(sim_dt)
    assert env.frame_skip == round(ctrl_dt / sim_dt)
    _step_one_second(env, seed)


# -- out of range -------------------------------------------------------------------------------

BAD_REALS = st.sampled_from([math.nan, math.inf, -math.inf])
POSITIVE_FIELDS = ("base_mass", "base_inertia")
POSITIVE_VECTORS = ("link_masses", "link_lengths", "torque_limits")
NONNEGATIVE_VECTORS = ("joint_stiffness", "joint_damping")


def _no_mujoco():
    """Patch every way into MuJoCo the model builder has, so that reaching it fails the test."""
    def refuse(*args, **kwargs):
        raise AssertionError("MuJoCo was reached with an invalid value")

    return mock.patch.multiple(mujoco.MjSpec, from_file=refuse, from_string=refuse)


@st.composite
def bad_params(draw):
    """(keyword changes, field name expected in the message) with exactly one value out of range."""
    kind = draw(st.sampled_from(["positive", "positive_vector", "nonnegative_vector", "gravity", "inertia",
                                 "triangle", "shape", "type"]))
    if kind == "positive":
        field = draw(st.sampled_from(POSITIVE_FIELDS))
        return {field: draw(st.one_of(_floats(-1e9, 0.0), BAD_REALS))}, field
    if kind in ("positive_vector", "nonnegative_vector"):
        field = draw(st.sampled_from(POSITIVE_VECTORS if kind == "positive_vector" else NONNEGATIVE_VECTORS))
        bad = _floats(-1e9, 0.0) if kind == "positive_vector" else _floats(-1e9, -1e-300)
        i = draw(st.integers(0, 2))
        value = [1.0, 1.0, 1.0]
        value[i] = draw(st.one_of(bad, BAD_REALS))
        return {field: value}, rf"{field}\[{i}\]"
    if kind == "gravity":
        return {"gravity": draw(st.one_of(_floats(-1e9, -1e-300), BAD_REALS))}, "gravity"
    if kind == "inertia":
        i, j = draw(st.integers(0, 2)), draw(st.integers(0, 2))
        rows = [[0.01, 0.01, 0.01] for _ in range(3)]
        rows[i][j] = draw(st.one_of(_floats(-1e9, 0.0), BAD_REALS))
        return {"link_inertias": rows}, rf"link_inertias\[{i}\]\[{j}\]"
    if kind == "triangle":
        i = draw(st.integers(0, 2))
        a, b = draw(_log_floats(1e-4, 1.0)), draw(_log_floats(1e-4, 1.0))
        c = (a + b) * draw(_floats(1.001, 1e6))
        rows = [[0.01, 0.01, 0.01] for _ in range(3)]
        rows[i] = list(draw(st.permutations([a, b, c])))
        return {"link_inertias": rows}, "triangle inequality"
    if kind == "shape":
        field = draw(st.sampled_from(POSITIVE_VECTORS + NONNEGATIVE_VECTORS))
        n = draw(st.sampled_from([0, 1, 2, 4]))
        return {field: [1.0] * n}, rf"{field} must have shape \(3,\)"
    field = draw(st.sampled_from(POSITIVE_FIELDS + ("gravity",)))
    return {field: draw(st.sampled_from([True, "heavy", None, [1.0, 2.0], {"a": 1}]))}, field


@FAST
@given(bad=bad_params())
def test_every_out_of_range_params_value_raises_a_clear_value_error_before_mujoco(bad):
    changes, field = bad
    with _no_mujoco():
        with pytest.raises(ValueError, match=field):
            Params(**changes)
        with pytest.raises(ValueError, match=field):
            Params().replace(**changes)
        with pytest.raises(ValueError, match=field):  # a config-file dict through the env keyword
            Floating3REnv(params=changes)


@st.composite
def bad_env_keywords(draw):
    """(keywords, message pattern) with exactly one env keyword out of range."""
    bad_real = st.one_of(BAD_REALS, st.sampled_from([True, "fast", None]))
    name, value = draw(st.sampled_from([
        ("sim_dt", st.one_of(_floats(-1e3, 0.0), _floats(1.0 + 1e-9, 1e9), bad_real)),
        ("ctrl_dt", st.one_of(_floats(-1e3, 0.005 * (1 - 1e-9)), _floats(10.0 + 1e-9, 1e9), bad_real)),
        ("pointing_weight", st.one_of(_floats(-1e9, -1e-300), bad_real)),
        ("ctrl_cost_weight", st.one_of(_floats(-1e9, -1e-300), bad_real)),
        ("precision_weight", st.one_of(_floats(-1e9, -1e-300), bad_real)),
        ("precision_scale_deg", st.one_of(_floats(-1e9, 0.0), _floats(180.0 + 1e-9, 1e9), bad_real)),
        ("target_angular_speed", st.one_of(_floats(-1e9, -1e-300), _floats(100.0 + 1e-9, 1e9), bad_real)),
        ("target_circle_angle", st.one_of(_floats(-1e9, 0.0), _floats(1.0 + 1e-9, 1e9), bad_real)),
        ("max_initial_pointing_error_deg", st.one_of(_floats(-1e9, -1e-300), _floats(180.0 + 1e-9, 1e9), bad_real)),
        ("joint_angle_range", st.one_of(_floats(-1e9, -1e-300), _floats(math.pi + 1e-9, 1e9), bad_real)),
        ("joint_rate_std", st.one_of(_floats(-1e9, -1e-300), _floats(100.0 + 1e-9, 1e9), bad_real)),
        ("base_angular_velocity_std", st.one_of(_floats(-1e9, -1e-300), _floats(100.0 + 1e-9, 1e9), bad_real)),
        ("marker_distance", st.one_of(_floats(-1e9, 0.0), bad_real)),
        ("target_distance_range", st.one_of(
            st.tuples(_floats(-1e9, 0.0), _floats(1.0, 10.0)),
            st.tuples(_floats(1.0, 10.0), BAD_REALS),
            st.tuples(_floats(10.0 + 1e-6, 1e6), _floats(1e-3, 10.0)),
            st.lists(_floats(1.0, 10.0), min_size=0, max_size=4).filter(lambda v: len(v) != 2))),
        ("target_motion", st.sampled_from(["Static", "spiral", "", None, 3])),
        ("camera_name", st.sampled_from(["top", "", None, 0])),
        ("render_mode", st.sampled_from(["ascii", "RGB_ARRAY", 1])),
    ]))
    return {name: draw(value)}, name


@FAST
@given(bad=bad_env_keywords())
def test_every_out_of_range_env_keyword_raises_a_clear_value_error_before_mujoco(bad):
    keywords, name = bad
    with _no_mujoco():
        with pytest.raises(ValueError, match=name):
            Floating3REnv(**keywords)


def test_the_no_mujoco_guard_itself_catches_a_model_build():
    """The guard the out-of-range tests rely on does trip when a model is built."""
    with _no_mujoco(), pytest.raises(AssertionError, match="MuJoCo was reached"):
        Floating3REnv(params=Params(base_mass=3.0987654321))


# -- joint dampers/springs beyond RK4's stability region (issue 8 finding, fixed in 2cc8d58) ------

# In range for Params (every value positive and physical) and for the property test's ranges, but
# joint 3's damper is too stiff for explicit RK4 at sim_dt = 0.005 s: dt * eig(M^-1 C) = 3.0 > 2.785.
UNSTABLE = Params(base_mass=1.0, link_lengths=(1.0, 1.0, 1.0), base_inertia=1.0, joint_damping=(0.0, 0.0, 3.0),
                  link_inertias=((0.5, 1.0, 0.5), (0.5, 1.0, 0.5), (0.005, 0.01, 0.005)))


@pytest.mark.parametrize("damping, diverges", [(2.7, False), (2.9, True)])
def test_damping_beyond_the_rk4_bound_diverges_and_is_flagged(damping, diverges):
    """The bound is sharp: dt * eig(M^-1 C) = 2.71 steps 4 s quietly, 2.81 diverges (RK4's
    real-axis limit is 2.785); the env flags the divergence, no NaN or inf reaches the caller."""
    from f3r_env.model import build_spec

    params = UNSTABLE.replace(joint_damping=(0.0, 0.0, damping))
    assert (rk4_spring_damper_gain(params, margin=1.0) > 1.0) == diverges
    if diverges:
        # MuJoCo itself, on the model the env would have built, blows up within 4 s ...
        model = build_spec(params, sim_dt=0.005).compile()
        data = mujoco.MjData(model)
        data.qvel[8] = 1.0
        with np.errstate(all="ignore"):
            for _ in range(800):
                mujoco.mj_step(model, data)
        assert not (np.isfinite(data.qvel).all() and np.abs(data.qvel).max() < 1e6)
        # ... and the env refuses the parameters up front instead
        with pytest.raises(ValueError, match="joint_damping"):
            Floating3REnv(params=params)
        return
    env = Floating3REnv(params=params)
    env.reset(seed=0, options={"initial_state": np.r_[np.zeros(15), 0.0, 0.0, 1.0]})
    terminated = False
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(np.zeros(3))
        assert np.isfinite(obs).all() and math.isfinite(reward)
        if terminated:
            assert info["diverged"] and info["divergence"]
            break
    assert terminated == diverges


def test_params_beyond_the_rk4_stability_bound_are_refused_at_construction():
    """Issue 8 finding, fixed in 2cc8d58 (f3r_env.model.check_joint_stability): this used to diverge."""
    with pytest.raises(ValueError, match="joint_damping"):
        Floating3REnv(params=UNSTABLE)

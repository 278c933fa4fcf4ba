"""The env's keywords come from one table, ``f3r_env.env.EnvConfig``: the signature, the pickled
arguments, the checks and the docstring's ``## Arguments`` table are made from its fields, and
users see what they saw before (names, order, defaults, errors naming the keyword and its range)."""

import dataclasses
import inspect
import math
import pickle

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the ids)
from f3r_env import Params
from f3r_env.env import EnvConfig, Floating3REnv

V0_KEYWORDS = ("params", "sim_dt", "ctrl_dt", "pointing_weight", "ctrl_cost_weight", "precision_weight",
               "precision_scale_deg", "target_motion", "target_angular_speed", "target_circle_angle",
               "target_distance_range", "max_initial_pointing_error_deg", "joint_angle_range", "joint_rate_std",
               "base_angular_velocity_std", "marker_distance", "render_mode", "width", "height", "camera_name",
               "sensing", "actuation", "sight_rate_cost_weight", "fine_sight_scale", "sight_rate_limit")
"""The constructor's keywords before the table, in their positional order: kept, new ones after them."""


def _argument_rows():
    section = Floating3REnv.__doc__.split("## Arguments", 1)[1].split("\n    ## ", 1)[0]
    rows = [line.strip() for line in section.splitlines() if line.strip().startswith("|")][2:]
    return [[cell.strip() for cell in row.strip("|").split("|")] for row in rows]


def test_the_signature_the_docstring_and_the_config_are_one_list():
    fields = [f.name for f in dataclasses.fields(EnvConfig)]
    assert tuple(fields[:len(V0_KEYWORDS)]) == V0_KEYWORDS
    parameters = inspect.signature(Floating3REnv.__init__).parameters
    assert list(parameters) == ["self", *fields]
    rows = _argument_rows()
    assert [row[0] for row in rows] == fields
    for row, field in zip(rows, dataclasses.fields(EnvConfig)):
        assert eval(row[2], {"math": math}) == parameters[field.name].default == field.default
        assert row[3] and "{range}" not in row[3]


def test_the_documented_ranges_are_the_enforced_ones():
    rows = {row[0]: row[3] for row in _argument_rows()}
    assert rows["sim_dt"].endswith("in (0, 1]") and rows["joint_angle_range"].endswith("in [0, pi]")
    assert rows["sight_rate_cost_weight"].endswith("in [0, 1e6]") and rows["marker_distance"].endswith("> 0")
    assert "in (0, 1e6]; None: unbounded" in rows["sight_rate_limit"]
    for name, bad in [("sim_dt", 1.0 + 1e-9), ("joint_angle_range", math.pi * (1 + 1e-12)),
                      ("sight_rate_cost_weight", 1e6 * (1 + 1e-12)), ("marker_distance", 0.0),
                      ("sight_rate_limit", 0.0), ("pointing_weight", -1e-300)]:
        with pytest.raises(ValueError, match=name):
            Floating3REnv(**{name: bad})


@pytest.mark.parametrize(("keywords", "accepted"), [
    (dict(sim_dt=0), "(0.0, 1.0]"),
    (dict(ctrl_dt=0.012), "multiple of sim_dt"),
    (dict(target_motion="spiral"), "('static', 'linear', 'circular')"),
    (dict(render_mode="ascii"), "['human', 'rgb_array', 'depth_array']"),
    (dict(camera_name="top"), "'external'"),
    (dict(target_distance_range=(5.0, 2.0)), "low <= high"),
    (dict(params=3), "Params, a dict or None"),
    (dict(width=0), ">= 1"),
    (dict(mismatch_range=0.6), "[0.0, 0.5]"),
])
def test_a_wrong_keyword_is_refused_naming_it_and_what_it_accepts(keywords, accepted):
    (name,) = keywords
    for make in (Floating3REnv, lambda **kw: gymnasium.make("Floating3R-v0", **kw)):  # the same check
        with pytest.raises(ValueError) as refused:
            make(**keywords)
        assert name in str(refused.value) and accepted in str(refused.value)


def test_an_unknown_or_repeated_keyword_is_a_type_error_naming_it():
    with pytest.raises(TypeError, match="sim_step"):
        Floating3REnv(sim_step=0.01)
    with pytest.raises(TypeError, match="sim_dt"):
        Floating3REnv(None, 0.005, sim_dt=0.005)


def test_the_env_keeps_the_checked_values_and_the_config():
    env = Floating3REnv({"base_mass": 30.0}, 0.004, 0.02, width=np.int64(40), height=32.0, sight_rate_limit=5)
    assert env.sim_dt == 0.004 and env.ctrl_dt == 0.02 and env.frame_skip == 5  # positional, as before
    assert env.params == Params(base_mass=30.0) and env.width == 40 and env.height == 32
    assert env.sight_rate_limit == 5.0 and type(env.sight_rate_limit) is float
    assert isinstance(env.config, EnvConfig) and env.config.params == env.params
    for field in dataclasses.fields(EnvConfig):
        assert getattr(env, field.name) == getattr(env.config, field.name), field.name
    with pytest.raises(dataclasses.FrozenInstanceError):
        env.config.sim_dt = 0.01
    assert Floating3REnv().config == EnvConfig()


def test_a_pickled_env_is_rebuilt_from_the_same_keywords():
    env = gymnasium.make("Floating3RCamera-v0", target_motion="circular", precision_weight=0.5).unwrapped
    copy = pickle.loads(pickle.dumps(env))
    assert copy.config == env.config and copy.sensing == env.sensing
    first, _ = env.reset(seed=4)
    again, _ = copy.reset(seed=4)
    assert np.array_equal(first, again)


def test_config_checks_on_its_own_as_the_env_does():
    assert EnvConfig(params=None).params == Params()
    with pytest.raises(ValueError, match="fine_sight_scale"):
        EnvConfig(fine_sight_scale=2.0)
    assert dataclasses.replace(EnvConfig(), ctrl_dt=0.04).ctrl_dt == 0.04

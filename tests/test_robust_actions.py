"""Bad actions: each is handled as the env documents (finite values clipped to [-1, 1], a NaN or
+-inf, a wrong shape or a non-numeric action refused with ValueError), and a refused action leaves
the simulator exactly as it was: full MuJoCo physics state, episode state and the time limit."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
import pytest
from _state import full_state  # tests/_state.py: pytest puts tests/ on sys.path
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import f3r_env  # noqa: F401


def episode_state(env) -> tuple:
    u = env.unwrapped
    return (full_state(env).tobytes(), u._target_state.tobytes(), u._observation.tobytes(), u._diverged,
            repr(u.np_random.bit_generator.state), env._elapsed_steps)


def pair(seed: int = 0):
    """Two envs in the same state, after a few steps so that the state is not the reset's."""
    envs = [gymnasium.make("Floating3R-v0"), gymnasium.make("Floating3R-v0")]
    for env in envs:
        env.reset(seed=seed)
        for k in range(3):
            env.step(np.array([0.3, -0.2, 0.5 * k], dtype=np.float32))
    assert np.array_equal(full_state(envs[0]), full_state(envs[1]))
    return envs


def assert_same_step(a, b, action_a, action_b) -> None:
    obs_a, reward_a, term_a, trunc_a, info_a = a.step(action_a)
    obs_b, reward_b, term_b, trunc_b, info_b = b.step(action_b)
    assert obs_a.dtype == np.float32 and obs_a.shape == (18,)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert (reward_a, term_a, trunc_a) == (reward_b, term_b, trunc_b)
    assert info_a["reward_ctrl"] == info_b["reward_ctrl"]
    np.testing.assert_array_equal(full_state(a), full_state(b))


# -- accepted: clipped as documented ------------------------------------------------------------

ACCEPTED = {
    "float64 in range": (np.array([0.1, -0.2, 0.3]), [0.1, -0.2, 0.3]),
    "float32 in range": (np.array([0.1, -0.2, 0.3], dtype=np.float32), np.array([0.1, -0.2, 0.3], np.float32)),
    "float16": (np.array([0.5, -0.25, 1.0], dtype=np.float16), [0.5, -0.25, 1.0]),
    "huge": (np.array([1e308, -1e308, 3.4e38]), [1.0, -1.0, 1.0]),
    "huge float32": (np.array([np.finfo(np.float32).max, -np.finfo(np.float32).max, 2.0], np.float32),
                     [1.0, -1.0, 1.0]),
    "just outside": (np.array([np.nextafter(1.0, 2.0), np.nextafter(-1.0, -2.0), 0.0]), [1.0, -1.0, 0.0]),
    "tiny": (np.array([5e-324, -5e-324, 0.0]), [5e-324, -5e-324, 0.0]),
    "negative zero": (np.array([-0.0, 0.0, -0.0]), [0.0, 0.0, 0.0]),
    "int64": (np.array([1, -1, 0]), [1.0, -1.0, 0.0]),
    "int8 out of range": (np.array([100, -100, 0], dtype=np.int8), [1.0, -1.0, 0.0]),
    "uint8": (np.array([255, 0, 1], dtype=np.uint8), [1.0, 0.0, 1.0]),
    "list": ([0.1, -0.2, 0.3], [0.1, -0.2, 0.3]),
    "list of ints": ([3, -2, 0], [1.0, -1.0, 0.0]),
    "tuple": ((0.1, -0.2, 5.0), [0.1, -0.2, 1.0]),
    "list of numpy scalars": ([np.float32(0.25), np.int16(-4), np.float64(3.0)], [0.25, -1.0, 1.0]),
    "object array of floats": (np.array([0.1, -0.2, 0.3], dtype=object), [0.1, -0.2, 0.3]),
    "non-contiguous view": (np.arange(6, dtype=np.float64)[::2] / 10.0, [0.0, 0.2, 0.4]),
    "read-only": (np.array([0.1, 0.2, 0.3]).view(), [0.1, 0.2, 0.3]),
}
ACCEPTED["read-only"][0].flags.writeable = False


@pytest.mark.parametrize("name", list(ACCEPTED))
def test_accepted_actions_act_exactly_as_their_clipped_float_value(name):
    action, expected = ACCEPTED[name]
    a, b = pair()
    before = np.array(action, dtype=object, copy=True) if isinstance(action, np.ndarray) else None
    assert_same_step(a, b, action, np.asarray(expected, dtype=np.float64))
    if before is not None:  # the caller's array is not modified
        assert np.array_equal(np.asarray(action, dtype=object), before)


@settings(max_examples=100, deadline=None)
@given(action=hnp.arrays(np.float64, 3, elements=st.floats(allow_nan=True, allow_infinity=True)),
       seed=st.integers(0, 1000))
def test_any_float_triple_is_clipped_or_refused_only_for_nan_or_inf(action, seed):
    a, b = pair(seed)
    if not np.isfinite(action).all():
        before = episode_state(a)
        with pytest.raises(ValueError, match="NaN or inf"):
            a.step(action)
        assert episode_state(a) == before
        return
    assert_same_step(a, b, action, np.clip(action, -1.0, 1.0))


# -- refused: ValueError, nothing touched --------------------------------------------------------

REFUSED = {
    "NaN": np.array([np.nan, 0.0, 0.0]),
    "NaN and inf": np.array([np.inf, np.nan, -np.inf]),
    "+-inf": np.array([np.inf, -np.inf, 0.0]),
    "inf float32": np.array([0.0, np.inf, 0.0], dtype=np.float32),
    "list with inf": [0.25, -4, math.inf],
    "NaN float32": np.array([0.0, 0.0, np.nan], dtype=np.float32),
    "list with NaN": [0.0, math.nan, 0.0],
    "list with None": [0.1, None, 0.3],
    "too short": np.zeros(2),
    "too long": np.zeros(4),
    "empty": np.zeros(0),
    "0-d array": np.array(0.5),
    "numpy scalar": np.float64(0.5),
    "python float": 0.5,
    "(1, 3)": np.zeros((1, 3)),
    "(3, 1)": np.zeros((3, 1)),
    "(3, 3)": np.zeros((3, 3)),
    "nested list": [[0.1, 0.2, 0.3]],
    "ragged list": [0.1, [0.2, 0.3], 0.4],
    "string": "up",
    "numeric string": "0.1 0.2 0.3",
    "list of words": ["up", "down", "left"],
    "dict": {"tau1": 0.1},
    "set": {0.1, 0.2, 0.3},
    "None": None,
    "object array with None": np.array([0.1, None, 0.3], dtype=object),
    "object array with a string": np.array([0.1, "x", 0.3], dtype=object),
}


# Values that are not real numbers (bool, complex, strings, bytes, datetime, an int beyond float
# range) are refused too.
NON_REAL = {
    "bool array": np.array([True, False, True]),
    "list of bools": [True, False, True],
    "complex with an imaginary part": np.array([0.5 + 2.0j, 0.0, 0.0]),
    "array of numeric strings": np.array(["0.5", "0", "0"]),
    "list of numeric strings": ["0.5", "0", "0"],
    "bytes array": np.array([b"0.5", b"0", b"0"]),
    "datetime64": np.array(["2020-01-01"] * 3, dtype="datetime64[D]"),
    "python int beyond float range": [10 ** 400, 0, 0],
}
REFUSED.update(NON_REAL)


@pytest.mark.parametrize("name", list(REFUSED))
def test_refused_actions_raise_value_error_and_touch_nothing(name):
    a, b = pair()
    before = episode_state(a)
    with pytest.raises(ValueError, match="action"):
        a.step(REFUSED[name])
    assert episode_state(a) == before  # MuJoCo state, target, last observation, rng, time-limit count
    assert_same_step(a, b, np.array([0.4, -0.1, 0.2]), np.array([0.4, -0.1, 0.2]))  # and it goes on as before


def test_refused_actions_do_not_count_toward_the_time_limit():
    env = gymnasium.make("Floating3R-v0")
    env.reset(seed=0)
    for k in range(499):
        env.step(np.zeros(3))
        if k % 50 == 0:
            with pytest.raises(ValueError):
                env.step(np.full(3, np.nan))
    *_, truncated, _ = env.step(np.zeros(3))
    assert truncated and env.unwrapped.data.time == pytest.approx(500 * 0.02)


def test_a_refused_action_after_divergence_still_raises_or_returns_the_flag():
    """After a divergence every step returns the flagged result; a bad action is still refused
    or answered with the flag, and never resurrects the episode."""
    from f3r_env import Params

    env = gymnasium.make("Floating3R-v0", params=Params(torque_limits=(1e9, 1e9, 1e9),
                                                        link_inertias=((1e-9,) * 3,) * 3, link_masses=(1e-6,) * 3))
    env.reset(seed=0)
    for _ in range(500):
        *_, terminated, _, info = env.step(np.ones(3))
        if terminated:
            break
    assert info["diverged"]
    try:
        obs, reward, terminated, _, info = env.step(np.full(3, np.nan))
    except ValueError:
        obs, reward, terminated, _, info = env.step(np.zeros(3))
    assert terminated and info["diverged"] and np.isfinite(obs).all() and math.isfinite(reward)


@pytest.mark.parametrize("env_id, size", [("Floating3R-v0", 3), ("Floating3RJointRate-v0", 3),
                                          ("Floating3RCameraRate-v0", 2), ("Floating3R-v1", 3),
                                          ("Floating3RJointRate-v1", 3), ("Floating3RCameraRate-v1", 2),
                                          ("Floating3RCamera-v0", 3)])
@pytest.mark.parametrize("bad", [np.inf, -np.inf])
def test_an_infinite_action_is_refused_on_every_interface_and_touches_nothing(env_id, size, bad):
    env = gymnasium.make(env_id)
    env.reset(seed=4)
    env.step(np.full(size, 0.2, np.float32))
    before = full_state(env)
    action = np.zeros(size)
    action[-1] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(action)
    np.testing.assert_array_equal(full_state(env), before)
    env.step(np.zeros(size, np.float32))  # the episode goes on

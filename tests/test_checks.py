"""f3r_env.checks: values are converted, and a wrong one is refused naming the argument and its range."""

import math

import numpy as np
import pytest

from f3r_env import checks


def test_scalar_converts_and_keeps_the_value():
    assert checks.scalar("x", np.float32(0.5), low=0.0) == 0.5
    assert type(checks.scalar("x", 3, low=0.0)) is float


@pytest.mark.parametrize("value", ["0.5", b"1", True, np.bool_(False), None, [1.0, 2.0], math.nan, math.inf])
def test_scalar_refuses_non_numbers_naming_the_argument(value):
    with pytest.raises(ValueError, match="sim_dt"):
        checks.scalar("sim_dt", value, low=0.0, low_inclusive=False)


def test_bounds_are_inclusive_or_exclusive_as_asked():
    assert checks.scalar("x", 0.0, low=0.0) == 0.0
    with pytest.raises(ValueError, match=r"x must be in \(0.0, 1.0\]"):
        checks.scalar("x", 0.0, low=0.0, low_inclusive=False, high=1.0)
    assert checks.scalar("x", 1.0, low=0.0, low_inclusive=False, high=1.0) == 1.0
    with pytest.raises(ValueError, match=r"x must be in \[0.0, 1.0\], got 1.5"):
        checks.scalar("x", 1.5, low=0.0, high=1.0)


def test_vector_names_the_offending_index_and_the_shape():
    assert checks.vector("v", [1, 2, 3], 3) == (1.0, 2.0, 3.0)
    with pytest.raises(ValueError, match=r"v\[1\] must be in \[0.0, inf\], got -2.0"):
        checks.vector("v", [1, -2, 3], 3, low=0.0)
    with pytest.raises(ValueError, match=r"v must have shape \(3,\), got shape \(2,\)"):
        checks.vector("v", [1, 2], 3)
    with pytest.raises(ValueError, match="v must be 3 real numbers"):
        checks.vector("v", ["a", "b", "c"], 3)


@pytest.mark.parametrize("value", [["1", "2", "3"], ("1.0", 2.0, 3.0), np.array(["1", "2", "3"])])
def test_vector_refuses_numbers_given_as_strings(value):
    with pytest.raises(ValueError, match="v must be 3 real numbers, got strings"):
        checks.vector("v", value, 3)


def test_strings_in_params_and_initial_state_are_refused():
    from f3r_env import InitialState, Params

    with pytest.raises(ValueError, match="link_masses"):
        Params(link_masses=("1", "1", "1"))
    with pytest.raises(ValueError, match="link_inertias"):
        Params(link_inertias=(("0.002",) * 3,) * 3)
    with pytest.raises(ValueError):
        InitialState.from_array(["0"] * 18)


def test_count_takes_whole_numbers_in_range_and_names_the_argument():
    assert checks.count("n", 3) == 3 and checks.count("n", 2.0) == 2 and type(checks.count("n", np.int64(4))) is int
    for bad in (True, 2.5, "3", math.nan, math.inf, None):
        with pytest.raises(ValueError, match=r"n must be an integer in \[0, inf\]"):
            checks.count("n", bad)
    with pytest.raises(ValueError, match=r"n must be an integer in \[1, 5\], got 6"):
        checks.count("n", 6, 1, 5)
    with pytest.raises(ValueError, match=r"n must be an integer in \[1, 5\], got 0"):
        checks.count("n", 0, 1, 5)
    assert checks.count("n", 5, 1, 5) == 5 and checks.count("n", 1, 1, 5) == 1


# ---------------------------------------------------------------------------------------------
# checks: the messages name what was expected and what was given


def test_vector_messages_for_strings_say_how_many_numbers_were_expected():
    from f3r_env.checks import vector

    with pytest.raises(ValueError, match=r"^x must be a real number, got the string '0.5'$"):
        vector("x", "0.5", 1)
    with pytest.raises(ValueError, match=r"^x must be 2 real numbers, got the string '0.5'$"):
        vector("x", "0.5", 2)


def test_vector_takes_an_object_array_of_numbers():
    """Only strings among the values are refused as strings: an object array of numbers (e.g.
    ``Fraction``s) is numbers (the ``and`` of the dtype and element tests)."""
    from fractions import Fraction

    from f3r_env.checks import vector

    assert vector("x", np.array([Fraction(1, 2), 2], dtype=object), 2) == (0.5, 2.0)
    with pytest.raises(ValueError, match=r"^x must be 2 real numbers, got strings in"):
        vector("x", np.array([1, "2"], dtype=object), 2)


def test_config_message_names_the_type_given():
    from f3r_env.checks import config

    with pytest.raises(ValueError, match=r"^sensing must be None, one of \['a'\], a dict or a dict, got int$"):
        config("sensing", 3, dict, {"a": 1})

"""The benchmark's pointing metrics take degrees and say so at every call (issue 25): the env's
``info["pointing_angle"]`` is in radians, and a radian trace passed where degrees are meant would
"succeed" 57 times too easily. The angle is the keyword ``angle_deg`` and the threshold
``threshold_deg``; a positional angle, or the old ``threshold=``, is refused."""

import numpy as np
import pytest

from f3r_eval import metrics

T = np.arange(501) * 0.02
ANGLE_RAD = np.full(T.shape, np.radians(2.0))  # 2 deg off axis throughout: not a success


@pytest.mark.parametrize("function", [metrics.success, metrics.settling_time, metrics.pointing_metrics])
def test_an_angle_without_its_unit_is_refused(function):
    with pytest.raises(TypeError):
        function(T, ANGLE_RAD)  # would read 0.035 "deg" as below 0.5 deg


def test_the_threshold_keyword_names_its_unit():
    with pytest.raises(TypeError):
        metrics.success(T, angle_deg=np.degrees(ANGLE_RAD), threshold=0.5)
    assert metrics.success(T, angle_deg=np.degrees(ANGLE_RAD), threshold_deg=2.5)
    assert metrics.settling_time(T, angle_deg=np.degrees(ANGLE_RAD), threshold_deg=2.5) == 0.0


def test_the_env_angle_converted_to_degrees_is_judged_right():
    angle_deg = np.degrees(ANGLE_RAD)
    assert not metrics.success(T, angle_deg=angle_deg)
    assert metrics.settling_time(T, angle_deg=angle_deg) == np.inf
    final, held, settle, rms = metrics.pointing_metrics(T, angle_deg=angle_deg)
    assert (final, held, settle) == (pytest.approx(2.0), False, np.inf) and rms == pytest.approx(2.0)

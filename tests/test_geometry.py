"""f3r_env.geometry: the line-of-sight rate, the X-Y-Z angles of a quaternion and back (also at
gimbal lock), the pointing errors' floor on e3."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from f3r_env import geometry

# ---------------------------------------------------------------------------------------------
# geometry: the line-of-sight rate and the X-Y-Z angles of a quaternion


def test_line_of_sight_rate_is_the_derivative_of_the_line_of_sight():
    e0, e_dot = np.array([0.3, -0.2, 1.7]), np.array([0.5, 0.8, -0.4])
    h = 1e-6
    numeric = (geometry.line_of_sight(e0 + h * e_dot) - geometry.line_of_sight(e0 - h * e_dot)) / (2 * h)
    assert np.allclose(geometry.line_of_sight_rate(e0, e_dot), numeric, atol=1e-8)
    # at |e| = 1 exactly, moving sideways: the rate is the sideways speed
    assert geometry.line_of_sight_rate([0.0, 0.0, 1.0], [1.0, 0.0, 0.0]).tolist() == [1.0, 0.0, 0.0]
    # no direction at e = 0: zero rate
    assert geometry.line_of_sight_rate([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]).tolist() == [0.0, 0.0, 0.0]
    # closer than RATE_DISTANCE_FLOOR: computed as if at that distance
    tiny = geometry.line_of_sight_rate([0.0, 0.0, 1e-9], [1.0, 0.0, 0.0])
    assert tiny.tolist() == [1.0 / geometry.RATE_DISTANCE_FLOOR, 0.0, 0.0]


def _rotation_of(quat):
    rotation = np.empty(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quat, dtype=float) / np.linalg.norm(quat))
    return rotation.reshape(3, 3)


@pytest.mark.parametrize("angles", [(0.3, math.pi / 3, 0.5), (-2.0, -math.pi / 3, 2.5), (0.3, math.pi / 2 - 1e-8, 0.5)])
def test_xyz_angles_of_a_quaternion_round_trip(angles):
    result = geometry.quat_to_xyz_angles(geometry.xyz_angles_to_quat(angles))
    assert np.allclose(result, angles, atol=1e-6)


@pytest.mark.parametrize("beta", [math.pi / 2, -math.pi / 2])
def test_xyz_angles_at_gimbal_lock_put_the_rotation_in_gamma(beta):
    quat = geometry.xyz_angles_to_quat((0.3, beta, 0.5))
    result = geometry.quat_to_xyz_angles(quat)
    assert result[0] == 0.0 and result[1] == pytest.approx(beta, abs=1e-12)
    assert np.allclose(geometry.xyz_angles_to_matrix(result), _rotation_of(quat), atol=1e-12)


def test_xyz_angles_of_a_quaternion_ignore_its_scale():
    quat = geometry.xyz_angles_to_quat((0.7, -0.4, 1.1))
    assert np.allclose(geometry.quat_to_xyz_angles(3.0 * quat), (0.7, -0.4, 1.1), atol=1e-12)


def test_pointing_errors_floor_e3_by_the_whole_distance():
    # |e| = 1 carried by e2: e3 = 1e-13 is inside the focal-plane floor 1e-12 |e|
    assert geometry.pointing_errors((0.0, 1.0, 1e-13)) == (0.0, 1.0 / geometry.E3_FLOOR)
    assert geometry.pointing_errors((0.0, 1.0, -1e-13)) == (-0.0, -1.0 / geometry.E3_FLOOR)


def test_xyz_angles_to_quat_takes_whole_numbers():
    assert geometry.xyz_angles_to_quat((0, 1, 0)).tolist() == geometry.xyz_angles_to_quat((0.0, 1.0, 0.0)).tolist()

"""The torque-limit check shared by the action-interface tests (test_interfaces, test_camera_rate_env)."""

from __future__ import annotations

import numpy as np


def drive_at_extremes(env, size: int, steps: int = 150) -> np.ndarray:
    """Steps ``env`` (reset at seed 10_050) with commands of ``size`` values at +-1 and far out of
    range (clipped), asserting at every step that the normalized control stays in [-1, 1] and the
    applied joint torques within the limits; returns, per joint, whether its limit was reached."""
    env.reset(seed=10_050)
    data = env.unwrapped.data
    torque_limits = np.asarray(env.unwrapped.params.torque_limits)
    rng = np.random.default_rng(0)
    saturated = np.zeros(3, bool)
    for k in range(steps):
        command = rng.choice([-1.0, 1.0], size) if k % 30 < 15 else rng.uniform(-5, 5, size)  # out of range: clipped
        env.step(command.astype(np.float32))
        assert np.all(np.abs(data.ctrl) <= 1.0)
        applied = np.abs(data.qfrc_actuator[6:9])
        assert np.all(applied <= torque_limits * (1 + 1e-9)), (applied, torque_limits)
        saturated |= applied >= torque_limits * (1 - 1e-6)
    return saturated

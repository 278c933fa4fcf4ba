"""Test helper: the full MuJoCo physics state of an env, for exact before/after comparisons."""

import mujoco
import numpy as np

FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def full_state(env) -> np.ndarray:
    """``mj_getState`` with ``mjSTATE_FULLPHYSICS`` of ``env.unwrapped`` (a fresh array)."""
    model, data = env.unwrapped.model, env.unwrapped.data
    state = np.empty(mujoco.mj_stateSize(model, FULL))
    mujoco.mj_getState(model, data, state, FULL)
    return state

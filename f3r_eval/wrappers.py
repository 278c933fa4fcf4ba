"""Gymnasium wrappers for Floating3R used by the benchmark's scenarios."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np

from f3r_env.model import BASE_BODY

__all__ = ["BaseImpulse", "NominalModelView"]


class BaseImpulse(gymnasium.Wrapper):
    """An angular impulse on the base during one control step: a disturbance (a docking bump,
    a thruster misfire) that the arm must recover from.

    During the control step that starts at ``time`` (the first step whose start time is
    ``>= time``), a constant external torque ``impulse / ctrl_dt`` acts on the base body
    (``MjData.xfrc_applied``, earth frame), so the base receives exactly the angular impulse
    ``impulse`` [N m s] through the dynamics (the arm feels its reaction as MuJoCo computes it).
    The torque is removed before the next step.

    Args:
        env: a Floating3R env (wrapped or not).
        time: when the impulse starts [s of episode time].
        impulse: (3,) angular impulse in the earth frame [N m s], or None to draw one per
            episode: ``magnitude`` in a direction uniform on the sphere, from the env's
            ``np_random`` after reset (so it follows the episode's seed).
        magnitude: the drawn impulse's magnitude [N m s] when ``impulse`` is None.

    ``info["impulse"]`` (N m s, earth frame) is set on the step that applied it.
    """

    def __init__(self, env: gymnasium.Env, time: float = 4.0, impulse=None, magnitude: float = 0.3):
        super().__init__(env)
        if not np.isfinite(time) or time < 0:
            raise ValueError(f"time must be finite and >= 0, got {time}")
        if not np.isfinite(magnitude) or magnitude < 0:
            raise ValueError(f"magnitude must be finite and >= 0, got {magnitude}")
        self.time = float(time)
        self.magnitude = float(magnitude)
        if impulse is not None:
            impulse = np.asarray(impulse, dtype=float)
            if impulse.shape != (3,) or not np.isfinite(impulse).all():
                raise ValueError(f"impulse must be 3 finite numbers [N m s] or None, got {impulse!r}")
        self.fixed_impulse = impulse
        self._base = self.env.unwrapped.model.body(BASE_BODY).id
        self.impulse = np.zeros(3)
        self._applied = False

    def reset(self, **kwargs: Any):
        observation, info = self.env.reset(**kwargs)
        if self.fixed_impulse is not None:
            self.impulse = self.fixed_impulse.copy()
        else:
            direction = self.env.unwrapped.np_random.normal(size=3)
            self.impulse = self.magnitude * direction / np.linalg.norm(direction)
        self._applied = False
        return observation, info

    def step(self, action):
        base = self.env.unwrapped
        data = base.data
        apply = not self._applied and data.time >= self.time - 1e-9
        if apply:
            data.xfrc_applied[self._base, 3:6] = self.impulse / base.ctrl_dt
            self._applied = True
        try:
            observation, reward, terminated, truncated, info = self.env.step(action)
        finally:
            if apply:
                data.xfrc_applied[self._base, 3:6] = 0.0
        if apply:
            info = dict(info, impulse=self.impulse.copy())
        return observation, reward, terminated, truncated, info


class NominalModelView:
    """What an agent is shown of an env whose physics differ from the nominal model: the true
    state and target, but the nominal ``model`` and ``params``.

    The benchmark's model-mismatch scenario simulates perturbed masses, inertias and lengths,
    while the agents must act with what they were tuned or trained on. An agent that reads the
    simulator (a privileged one) gets this view in ``agent.reset(view)``: ``view.unwrapped`` is
    the view itself, ``model`` is the nominal ``MjModel`` (``build_model(params)``) and
    ``params`` the nominal ``Params``; every other attribute (``data``, ``target_position``,
    ``target_velocity()``, ``camera_site_id``, ...) is the real env's. The true ``data`` belongs
    to the perturbed model; both models have the same structure (sizes and ids), so an agent that
    copies the state into its own ``MjData`` of ``model`` computes with the nominal dynamics.
    """

    def __init__(self, env: gymnasium.Env, params=None, model=None):
        from f3r_env.model import build_model
        from f3r_env.params import Params

        self._base = env.unwrapped
        self.params = Params() if params is None else params
        self.model = model if model is not None else build_model(self.params, sim_dt=self._base.sim_dt)

    @property
    def unwrapped(self) -> NominalModelView:
        return self

    def __getattr__(self, name: str):
        if name == "_base":  # not set yet (copy, pickle): no endless recursion through __getattr__
            raise AttributeError(name)
        return getattr(self._base, name)

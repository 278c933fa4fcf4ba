"""Validation of the MuJoCo simulation against the seed's Lagrangian model and conservation laws.

Run ``python -m f3r_validate [--out DIR | --reference]`` (``python -m f3r_env.validate`` and
``floating3r-validate`` are the same command): it prints a table of every check with
its measured figure and writes ``validation.json`` and the PNG figures to the output folder
(default ``runs/validation/``; ``--reference``: the committed ``results/validation/``).

The checks (each also a test in ``tests/test_reference.py``):

* **mass matrix**: MuJoCo's joint-space inertia M mapped to the seed's coordinates,
  ``T^T M T`` (T: seed rates -> MuJoCo qvel), equals the reference's A(q) at random states;
  deliberately wrong models (a wrong link inertia, the seed's literal base-velocity frame) do not.
* **accelerations**: MuJoCo's forward dynamics and the reference's ``-A^-1 B`` at random states
  with springs, damping, gravity and torques.
* **trajectories**: the env (RK4) and the reference (DOP853, tight tolerances) over 5 s, for
  zero/constant/sinusoidal torques with K, C, g zero and non-zero; the tolerance is derived from
  the integrator (Richardson estimate of RK4's global error), and the convergence order is
  measured as the timestep halves.
* **conservation** (g = K = C = 0): total linear and angular momentum (``mj_subtreeVel``) over
  10 s of aggressive motion; energy with tau = 0; the centre of mass of a zero-momentum system.
* **the seed's examples 1 and 2**, open loop: error1 and error2 against time.
* **integrator x timestep**: momentum drift and wall cost, for choosing the integrator.

Frames: {E} earth (MuJoCo's world), {0} base, {4} camera. Seed coordinates
``q = (x, y, z, alpha, beta, gamma, theta1..3)``; MuJoCo's free joint qvel is (linear velocity in
{E}, angular velocity in {0}). Units SI.
"""

from __future__ import annotations

import json
import math
import os
import platform
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from f3r_env import geometry
from f3r_env.env import Floating3REnv
from f3r_env.model import BASE_BODY, CAMERA_SITE, build_model
from f3r_env.params import InitialState, Params, scenario
from f3r_eval.cli import ArgumentParser, fail, float_in, int_in
from f3r_eval.files import atomic_write_text
from f3r_eval.machine import machine_info
from f3r_validate import reference as ref
from f3r_validate import report as validation_report

__all__ = [
    "DEFAULT_OUT", "CASES", "TrajectoryCase", "velocity_map", "mujoco_state",
    "check_mass_matrix", "check_accelerations", "run_env", "run_reference", "trajectory_errors",
    "check_trajectory", "check_convergence", "check_conservation", "check_energy",
    "check_zero_momentum_com", "check_example", "integrator_table", "main",
]

DEFAULT_OUT = Path("runs") / "validation"
"""Where ``python -m f3r_validate`` writes unless told otherwise (git-ignored); ``--reference``
writes the committed ``results/validation/`` of the source checkout instead."""
CTRL_DT = 0.02
SIM_DT = 0.005
REF_TOL = 1e-11
"""DOP853 rtol = atol of the reference trajectories (its own error is far below RK4's)."""
REF_FLOOR = 1e-8
"""Allowance for the reference's own error and rounding in the trajectory tolerance [m or rad]."""

# A state that exercises every term: base displaced, rotated and moving (the base-velocity
# frame erratum shows only when the base has rotated), arm away from its singularity, all rates.
STATE = InitialState(position=(0.1, -0.2, 0.3), angles=(0.3, -0.2, 0.4), joint_angles=(0.5, 1.0, -0.7),
                     velocity=(0.2, -0.1, 0.3), angle_rates=(0.1, -0.05, 0.15), joint_rates=(1.0, -1.5, 2.0))
# (The base rates are small enough that beta stays below 60 deg in every case over 5 s: the
# seed's X-Y-Z angles lock at beta = +-90 deg, where E and A(q) are singular.)
LOADED = dict(joint_stiffness=(2.0, 1.0, 0.5), joint_damping=(0.05, 0.05, 0.01), gravity=9.81)
TARGET = (300.0, 400.0, -900.0)


# -- coordinates ------------------------------------------------------------------------------


def velocity_map(angles) -> np.ndarray:
    """T (9x9): MuJoCo ``qvel = T dq`` for the seed's rates ``dq`` at the base angles."""
    angles = np.asarray(angles)
    t = np.eye(9, dtype=np.result_type(angles, float))
    t[3:6, 3:6] = ref.angle_rate_matrix(angles)
    return t


def mujoco_state(state18) -> tuple[np.ndarray, np.ndarray]:
    """MuJoCo (qpos, qvel) of the seed's 18-value state."""
    state = InitialState.from_array(state18)
    return state.qpos, state.qvel


def _random_q(rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(-1.0, 1.0, 9) * np.array([2, 2, 2, math.pi, 1.4, math.pi, math.pi, math.pi, math.pi])


def _random_params(rng: np.random.Generator) -> Params:
    moments = rng.uniform(0.5, 1.0, (3, 3)) * rng.uniform(1e-3, 2e-2, (3, 1))
    return Params(base_mass=rng.uniform(5, 40), link_masses=rng.uniform(0.2, 3, 3),
                  link_lengths=rng.uniform(0.1, 0.6, 3), base_inertia=rng.uniform(0.3, 4),
                  link_inertias=moments, joint_stiffness=rng.uniform(0, 3, 3),
                  joint_damping=rng.uniform(0, 0.3, 3), gravity=rng.uniform(0, 10),
                  torque_limits=(1.0, 1.0, 0.1))


def _set(model, data, q, dq=None) -> None:
    data.qpos[:], data.qvel[:] = mujoco_state(np.concatenate([q, np.zeros(9) if dq is None else dq]))
    mujoco.mj_forward(model, data)


def _mujoco_mass_matrix(model, data, q) -> np.ndarray:
    """``T^T M T``: MuJoCo's mass matrix in the seed's coordinates at q."""
    _set(model, data, q)
    m = np.zeros((9, 9))
    mujoco.mj_fullM(model, data, m)
    t = velocity_map(q[3:6])
    return t.T @ m @ t


# -- mass matrix and accelerations --------------------------------------------------------------


def check_mass_matrix(n_states: int = 100, seed: int = 0) -> dict[str, Any]:
    """A(q) against ``T^T M T`` at ``n_states`` random states: the seed's parameters for the
    first half, random parameter sets (10 states each) for the rest. Also the same figure for
    two deliberately wrong reference models, and A's conditioning with point masses."""
    rng = np.random.default_rng(seed)
    errors, wrong_inertia, literal = [], [], []
    n_default = n_states - n_states // 2
    params_list = [Params()] * n_default + [p for p in (_random_params(rng) for _ in range(math.ceil((n_states - n_default) / 10))) for _ in range(10)]
    params_list = params_list[:n_states]
    cache: dict[Params, tuple] = {}
    for params in params_list:
        if params not in cache:
            model = build_model(params)
            cache[params] = (model, mujoco.MjData(model), ref.ReferenceParams.from_params(params))
        model, data, rparams = cache[params]
        q = _random_q(rng)
        mj = _mujoco_mass_matrix(model, data, q)
        scale = np.linalg.norm(mj)
        errors.append(np.linalg.norm(ref.mass_matrix(q, rparams) - mj) / scale)
        bad = rparams.replace(link_inertias=np.array(rparams.link_inertias) * np.array([[1.0, 1.0, 1.1], [1, 1, 1], [1, 1, 1]]))
        wrong_inertia.append(np.linalg.norm(ref.mass_matrix(q, bad) - mj) / scale)
        literal.append(np.linalg.norm(ref.mass_matrix(q, rparams.replace(literal_base_velocity=True)) - mj) / scale)
    # The seed's point masses: A(q) is singular (nothing resists theta3 on its own).
    point = ref.ReferenceParams(link_inertias=((0.0, 0.0, 0.0),) * 3)
    sv_point = [np.linalg.svd(ref.mass_matrix(_random_q(rng), point), compute_uv=False) for _ in range(10)]
    sv_model = [np.linalg.svd(ref.mass_matrix(_random_q(rng), ref.ReferenceParams()), compute_uv=False) for _ in range(10)]
    return {
        "n_states": n_states,
        "max_rel_error": float(max(errors)),
        "rel_errors": [float(e) for e in errors],
        "wrong_link_inertia_min_rel_error": float(min(wrong_inertia)),
        "wrong_link_inertia_rel_errors": [float(e) for e in wrong_inertia],
        "literal_base_velocity_max_rel_error": float(max(literal)),
        "literal_base_velocity_rel_errors": [float(e) for e in literal],
        "point_masses_max_smallest_singular_value_over_largest": float(max(s[-1] / s[0] for s in sv_point)),
        "model_min_smallest_singular_value_over_largest": float(min(s[-1] / s[0] for s in sv_model)),
    }


def check_accelerations(n_states: int = 100, seed: int = 1) -> dict[str, Any]:
    """MuJoCo's forward dynamics against the reference's ``ddq = -A^-1 B`` at random states,
    parameters, velocities and torques (springs, damping and gravity on). MuJoCo's qacc is mapped
    to the seed's coordinates: ``ddq = T^-1 (qacc - dT/dt dq)``."""
    rng = np.random.default_rng(seed)
    errors = []
    for k in range(n_states):
        if k % 10 == 0:
            params = _random_params(rng)
            model = build_model(params)
            data = mujoco.MjData(model)
            rparams = ref.ReferenceParams.from_params(params)
        q, dq = _random_q(rng), rng.normal(0.0, 1.0, 9)
        action = rng.uniform(-1, 1, 3)
        _set(model, data, q, dq)
        data.ctrl[:] = action
        mujoco.mj_forward(model, data)
        h = ref.COMPLEX_STEP
        t_dot = velocity_map(q[3:6] + 1j * h * dq[3:6]).imag / h  # complex step: dT/dt exactly
        mj = np.linalg.solve(velocity_map(q[3:6]), data.qacc - t_dot @ dq)
        mine = ref.accelerations(q, dq, action * np.array(params.torque_limits), rparams)
        errors.append(np.linalg.norm(mine - mj) / max(np.linalg.norm(mj), 1e-300))
    return {"n_states": n_states, "max_rel_error": float(max(errors)), "rel_errors": [float(e) for e in errors]}


# -- trajectories -------------------------------------------------------------------------------


@dataclass(frozen=True)
class TrajectoryCase:
    """One trajectory comparison: a torque profile and a parameter set.

    Attributes:
        name: label.
        torque: "zero", "constant" or "sinusoidal" (the env's normalized actions).
        loaded: False: K = C = g = 0; True: springs, damping and gravity (``LOADED``).
    """

    name: str
    torque: str
    loaded: bool

    @property
    def params(self) -> Params:
        return Params(**LOADED) if self.loaded else Params()

    def actions(self, duration: float) -> np.ndarray:
        """(n, 3) normalized actions, one per ctrl_dt step (held for the step, as the env does)."""
        t = np.arange(round(duration / CTRL_DT)) * CTRL_DT
        if self.torque == "zero":
            return np.zeros((t.size, 3))
        if self.torque == "constant":
            return np.tile([0.3, -0.2, 0.5], (t.size, 1))
        return np.column_stack([np.sin(2 * np.pi * 0.5 * t), 0.8 * np.cos(2 * np.pi * 0.3 * t),
                                np.sin(2 * np.pi * 0.7 * t + 1.0)])


CASES = tuple(TrajectoryCase(f"{torque}, {'K C g on' if loaded else 'K = C = g = 0'}", torque, loaded)
              for loaded in (False, True) for torque in ("zero", "constant", "sinusoidal"))


def run_env(params: Params, state: InitialState, actions: np.ndarray, sim_dt: float = SIM_DT) -> dict[str, np.ndarray]:
    """Step ``Floating3REnv`` with ``actions``; qpos, qvel and the camera pose after every step
    (index 0 = the initial state)."""
    env = Floating3REnv(params=params, sim_dt=sim_dt, ctrl_dt=CTRL_DT)
    try:
        env.reset(seed=0, options={"initial_state": state, "target": TARGET})
        data, site = env.data, env.camera_site_id
        out: dict[str, list] = {"qpos": [], "qvel": [], "camera_pos": [], "camera_rot": [], "errors": []}

        def record(info_errors):
            out["qpos"].append(data.qpos.copy())
            out["qvel"].append(data.qvel.copy())
            out["camera_pos"].append(data.site_xpos[site].copy())
            out["camera_rot"].append(data.site_xmat[site].reshape(3, 3).copy())
            out["errors"].append(info_errors)

        record(geometry.pointing_errors(env.target_in_camera()))
        for action in actions:
            _, _, terminated, _, info = env.step(action)
            if terminated:
                raise RuntimeError(f"env diverged: {info.get('divergence')}")
            record((info["error1"], info["error2"]))
    finally:
        env.close()
    return {key: np.array(value) for key, value in out.items()}


def run_reference(params: Params, state: InitialState, actions: np.ndarray, tol: float = REF_TOL) -> dict[str, np.ndarray]:
    """The reference with the same piecewise-constant torques; the same readouts as :func:`run_env`."""
    rparams = ref.ReferenceParams.from_params(params)
    torques = np.asarray(actions) * np.array(params.torque_limits)
    _, states = ref.simulate(rparams, state.to_array(), torques, CTRL_DT, rtol=tol, atol=tol)
    qpos, qvel, cam_pos, cam_rot, errors = [], [], [], [], []
    for s in states:
        q = s[:9]
        p, r = ref.camera_pose(q, rparams)
        state_qpos, state_qvel = mujoco_state(s)
        qpos.append(state_qpos)
        qvel.append(state_qvel)
        cam_pos.append(p)
        cam_rot.append(r)
        errors.append(ref.pointing_errors(q, TARGET, rparams))
    return {"qpos": np.array(qpos), "qvel": np.array(qvel), "camera_pos": np.array(cam_pos),
            "camera_rot": np.array(cam_rot), "errors": np.array(errors)}


def _rotation_angle(r_a: np.ndarray, r_b: np.ndarray) -> np.ndarray:
    """Angle [rad] of ``r_a^T r_b`` for stacks of rotations (accurate for small angles)."""
    skew = np.einsum("...ji,...jk->...ik", r_a, r_b)
    axis = np.stack([skew[..., 2, 1] - skew[..., 1, 2], skew[..., 0, 2] - skew[..., 2, 0],
                     skew[..., 1, 0] - skew[..., 0, 1]], axis=-1)
    trace = np.trace(skew, axis1=-2, axis2=-1)
    return np.arctan2(0.5 * np.linalg.norm(axis, axis=-1), 0.5 * (trace - 1.0))


def _base_rotations(qpos: np.ndarray) -> np.ndarray:
    out = np.empty((len(qpos), 9))
    for i, quat in enumerate(qpos[:, 3:7]):
        mujoco.mju_quat2Mat(out[i], quat / np.linalg.norm(quat))
    return out.reshape(-1, 3, 3)


def trajectory_errors(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per-sample errors between two runs: ``state`` = max of base position [m], base
    orientation [rad] and joint angles [rad]; ``velocity`` = max abs qvel difference [m/s, rad/s];
    ``camera`` = max of the camera position [m] and orientation [rad]."""
    base = np.linalg.norm(a["qpos"][:, :3] - b["qpos"][:, :3], axis=1)
    orientation = _rotation_angle(_base_rotations(a["qpos"]), _base_rotations(b["qpos"]))
    joints = np.abs(a["qpos"][:, 7:] - b["qpos"][:, 7:]).max(axis=1)
    camera = np.maximum(np.linalg.norm(a["camera_pos"] - b["camera_pos"], axis=1),
                        _rotation_angle(a["camera_rot"], b["camera_rot"]))
    return {"state": np.maximum.reduce([base, orientation, joints]),
            "velocity": np.abs(a["qvel"] - b["qvel"]).max(axis=1),
            "camera": camera}


def check_trajectory(case: TrajectoryCase, duration: float = 5.0, sim_dt: float = SIM_DT,
                     reference_run: dict | None = None) -> dict[str, Any]:
    """The env at ``sim_dt`` and at ``sim_dt / 2`` against the reference over ``duration``.

    The tolerance is derived from the integrator: RK4's global error is ``c dt^4``, so
    ``|x(dt) - x(dt/2)| * 16/15`` estimates the error at ``dt`` (Richardson). The check passes
    when the measured error is within twice that estimate plus ``REF_FLOOR`` (the reference's
    own error and rounding), at every sample, for the state, velocity and camera alike.
    """
    params = case.params
    actions = case.actions(duration)
    reference_run = reference_run or run_reference(params, STATE, actions)
    coarse = run_env(params, STATE, actions, sim_dt)
    fine = run_env(params, STATE, actions, sim_dt / 2)
    measured = trajectory_errors(coarse, reference_run)
    estimate = {k: v * 16.0 / 15.0 for k, v in trajectory_errors(coarse, fine).items()}
    result: dict[str, Any] = {"case": case.name, "duration": duration, "sim_dt": sim_dt, "passed": True}
    angles = np.array([geometry.quat_to_xyz_angles(quat) for quat in reference_run["qpos"][:, 3:7]])
    result["max_abs_beta_deg"] = float(np.degrees(np.abs(angles[:, 1]).max()))
    for key in ("state", "velocity", "camera"):
        tolerance = 2.0 * estimate[key] + REF_FLOOR
        result[f"max_{key}_error"] = float(measured[key].max())
        result[f"max_{key}_tolerance"] = float(tolerance.max())
        result[f"{key}_error_over_tolerance"] = float((measured[key] / tolerance).max())
        result["passed"] &= bool((measured[key] <= tolerance).all())
    result["series"] = {"time": (np.arange(len(actions) + 1) * CTRL_DT).tolist(),
                        "state_error": measured["state"].tolist(), "state_tolerance": (2.0 * estimate["state"] + REF_FLOOR).tolist(),
                        "camera_error": measured["camera"].tolist()}
    return result


def check_convergence(case: TrajectoryCase, dts=(0.01, 0.005, 0.0025, 0.00125), duration: float = 5.0,
                      reference_run: dict | None = None) -> dict[str, Any]:
    """Max state/camera error against the reference at each timestep, and the observed order
    ``log2(e(dt) / e(dt/2))`` (RK4: 4)."""
    params = case.params
    actions = case.actions(duration)
    reference_run = reference_run or run_reference(params, STATE, actions)
    rows = []
    for dt in dts:
        err = trajectory_errors(run_env(params, STATE, actions, dt), reference_run)
        rows.append({"sim_dt": dt, "state_error": float(err["state"].max()), "velocity_error": float(err["velocity"].max()),
                     "camera_error": float(err["camera"].max())})
    for prev, row in zip(rows, rows[1:]):
        for key in ("state", "velocity", "camera"):
            row[f"{key}_order"] = math.log(prev[f"{key}_error"] / row[f"{key}_error"]) / math.log(prev["sim_dt"] / row["sim_dt"])
    return {"case": case.name, "duration": duration, "rows": rows}


# -- conservation -------------------------------------------------------------------------------

FREE = Params()
"""The seed's parameters (g = K = C = 0) and the env's torque limits: with the full-range actions
of :func:`_aggressive_ctrl` the joints reach about 13 rad/s, the fastest motion the env allows."""
STRESS = Params(torque_limits=(3.0, 3.0, 0.3))
"""Three times the env's torque limits (joints to about 35 rad/s): a stress figure, reported."""


def _aggressive_ctrl(time_s: float) -> np.ndarray:
    """Full-range actions at three incommensurate frequencies (0.7, 1.1, 1.9 Hz)."""
    return np.array([math.sin(2 * math.pi * 0.7 * time_s), math.sin(2 * math.pi * 1.1 * time_s + 1.0),
                     math.sin(2 * math.pi * 1.9 * time_s + 2.0)])


def _momenta(model, data, base: int) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Total linear momentum, angular momentum about the system's centre of mass (both {E}) and
    their scales: sum of |m_i v_i| and of |m_i (c_i - c) x v_i + I_i w_i| over the bodies."""
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    linear = model.body_subtreemass[base] * data.subtree_linvel[base]
    angular = data.subtree_angmom[base].copy()
    com = data.subtree_com[base]
    velocity = np.zeros(6)
    scale_linear = scale_angular = 0.0
    for body in np.flatnonzero(model.body_rootid == base):
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)
        mass = model.body_mass[body]
        rot = data.ximat[body].reshape(3, 3)
        spin = rot @ (model.body_inertia[body] * (rot.T @ velocity[:3]))
        scale_linear += mass * np.linalg.norm(velocity[3:])
        scale_angular += np.linalg.norm(mass * np.cross(data.xipos[body] - com, velocity[3:]) + spin)
    return linear, angular, scale_linear, scale_angular


def _free_model(integrator: str = "RK4", sim_dt: float = SIM_DT, params: Params = FREE):
    model = build_model(params, sim_dt=sim_dt)
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    return model, mujoco.MjData(model)


def check_conservation(duration: float = 10.0, integrator: str = "RK4", sim_dt: float = SIM_DT,
                       sample_every: int = 1, params: Params = FREE) -> dict[str, Any]:
    """Momentum drift with g = K = C = 0 over ``duration`` of aggressive motion (actions held
    for ctrl_dt, as the env does), relative to each momentum's scale (its maximum over the run)."""
    model, data = _free_model(integrator, sim_dt, params)
    base = model.body(BASE_BODY).id
    data.qpos[:], data.qvel[:] = STATE.qpos, STATE.qvel
    linear0, angular0, _, _ = _momenta(model, data, base)
    skip = round(CTRL_DT / sim_dt)
    n = round(duration / sim_dt)
    times, d_lin, d_ang = [0.0], [0.0], [0.0]
    scale_lin = scale_ang = 0.0
    max_rate = 0.0
    for k in range(n):
        if k % skip == 0:
            data.ctrl[:] = _aggressive_ctrl(k * sim_dt)
        mujoco.mj_step(model, data)
        if (k + 1) % sample_every == 0 or k == n - 1:
            linear, angular, s_lin, s_ang = _momenta(model, data, base)
            scale_lin, scale_ang = max(scale_lin, s_lin), max(scale_ang, s_ang)
            max_rate = max(max_rate, float(np.abs(data.qvel[6:9]).max()))
            times.append(data.time)
            d_lin.append(float(np.linalg.norm(linear - linear0)))
            d_ang.append(float(np.linalg.norm(angular - angular0)))
    return {"integrator": integrator, "sim_dt": sim_dt, "duration": duration,
            "linear_drift_rel": max(d_lin) / scale_lin, "angular_drift_rel": max(d_ang) / scale_ang,
            "linear_scale": scale_lin, "angular_scale": scale_ang, "max_joint_rate": max_rate,
            "series": {"time": times, "linear_rel": (np.array(d_lin) / scale_lin).tolist(),
                       "angular_rel": (np.array(d_ang) / scale_ang).tolist()}}


def check_energy(duration: float = 10.0, params: Params = FREE, sim_dt: float = SIM_DT) -> dict[str, Any]:
    """Total energy (MuJoCo's kinetic + potential: gravity and springs) with tau = 0 and C = 0:
    its largest change over ``duration``, from a fast-moving initial state, relative to the
    largest kinetic energy of the run; and the reference's energy of the initial state."""
    model, data = _free_model("RK4", sim_dt, params)
    model.opt.enableflags |= mujoco.mjtEnableBit.mjENBL_ENERGY
    fast = InitialState(angles=STATE.angles, joint_angles=STATE.joint_angles, velocity=STATE.velocity,
                        angle_rates=STATE.angle_rates, joint_rates=(4.0, -5.0, 6.0))
    data.qpos[:], data.qvel[:] = fast.qpos, fast.qvel
    mujoco.mj_forward(model, data)
    kinetic = data.energy[1]
    energy0 = data.energy.sum()
    times, drift = [0.0], [0.0]
    for _ in range(round(duration / sim_dt)):
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        times.append(data.time)
        drift.append(float(data.energy.sum() - energy0))
        kinetic = max(kinetic, data.energy[1])
    # The reference's energy at the same state (a cross-check of MuJoCo's energy readout).
    rparams = ref.ReferenceParams.from_params(params)
    ref_energy = ref.total_energy(fast.to_array()[:9], fast.to_array()[9:], rparams)
    return {"duration": duration, "sim_dt": sim_dt, "max_kinetic_energy": float(kinetic), "energy": float(energy0),
            "reference_energy": float(ref_energy), "reference_energy_rel_difference": abs(ref_energy - energy0) / kinetic,
            "energy_rel_drift": max(abs(d) for d in drift) / kinetic,
            "series": {"time": times, "rel_drift": (np.array(drift) / kinetic).tolist()}}


def check_zero_momentum_com(duration: float = 10.0, sim_dt: float = SIM_DT, zero_momentum: bool = True) -> dict[str, Any]:
    """SPART-style: set the base's 6 velocities so that the total linear and angular momentum
    are zero for the given joint rates, drive the joints aggressively, and measure how far the
    system's centre of mass moves, relative to how far the camera moves. ``zero_momentum=False``
    leaves the base at rest instead (a control: then the centre of mass does move)."""
    model, data = _free_model("RK4", sim_dt)
    base = model.body(BASE_BODY).id
    data.qpos[:] = STATE.qpos
    # The 6 x 9 momentum map, column by column (momentum is linear in qvel at a fixed qpos).
    columns = []
    for j in range(9):
        data.qvel[:] = np.eye(9)[j]
        linear, angular, _, _ = _momenta(model, data, base)
        columns.append(np.concatenate([linear, angular]))
    momentum_map = np.array(columns).T
    joint_rates = np.array(STATE.joint_rates)
    data.qvel[6:9] = joint_rates
    data.qvel[0:6] = np.linalg.solve(momentum_map[:, :6], -momentum_map[:, 6:] @ joint_rates) if zero_momentum else 0.0
    linear, angular, s_lin, s_ang = _momenta(model, data, base)
    com0 = data.subtree_com[base].copy()
    camera = model.site(CAMERA_SITE).id
    cam0 = data.site_xpos[camera].copy()
    skip = round(CTRL_DT / sim_dt)
    com_shift, cam_shift, times = [0.0], [0.0], [0.0]
    for k in range(round(duration / sim_dt)):
        if k % skip == 0:
            data.ctrl[:] = _aggressive_ctrl(k * sim_dt)
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)
        mujoco.mj_subtreeVel(model, data)
        times.append(data.time)
        com_shift.append(float(np.linalg.norm(data.subtree_com[base] - com0)))
        cam_shift.append(float(np.linalg.norm(data.site_xpos[camera] - cam0)))
    return {"duration": duration, "initial_linear_momentum": float(np.linalg.norm(linear)),
            "initial_angular_momentum": float(np.linalg.norm(angular)),
            "max_com_displacement": max(com_shift), "max_camera_displacement": max(cam_shift),
            "com_displacement_rel": max(com_shift) / max(cam_shift),
            "series": {"time": times, "com_shift": com_shift, "camera_shift": cam_shift}}


# -- the seed's examples ------------------------------------------------------------------------

WORKED = {"seed-example-1": (0.33324, -0.44469), "seed-example-2": (0.60617, -0.80890)}


def check_example(name: str, duration: float = 10.0) -> dict[str, Any]:
    """The seed's example open loop (tau = 0): error1/error2 from the env and from the
    reference, against time; the worked values; how much each moves."""
    env = Floating3REnv()
    try:
        _, info = env.reset(seed=0, options={"scenario": name})
        mj = [(info["error1"], info["error2"])]
        steps = round(duration / CTRL_DT)
        for _ in range(steps):
            _, _, _, _, info = env.step(np.zeros(3))
            mj.append((info["error1"], info["error2"]))
    finally:
        env.close()
    chosen = scenario(name)
    rparams = ref.ReferenceParams.from_params(chosen.params)
    times = np.arange(steps + 1) * CTRL_DT
    solution = ref.solve(rparams, chosen.initial_state.to_array(), np.zeros(3), duration, t_eval=times)
    reference_errors = [ref.pointing_errors(s[:9], chosen.target, rparams) for s in solution.y.T]
    mj, reference_errors = np.array(mj), np.array(reference_errors)
    worked = np.array(WORKED[name])
    return {"scenario": name, "duration": duration, "worked": worked.tolist(),
            "mujoco_initial": mj[0].tolist(), "reference_initial": reference_errors[0].tolist(),
            "max_deviation_from_worked": float(max(np.abs(mj - worked).max(), np.abs(reference_errors - worked).max())),
            "max_change_over_time": float(max(np.abs(mj - mj[0]).max(), np.abs(reference_errors - reference_errors[0]).max())),
            "max_mujoco_reference_difference": float(np.abs(mj - reference_errors).max()),
            "series": {"time": times.tolist(), "mujoco": mj.tolist(), "reference": reference_errors.tolist()}}


# -- integrator x timestep --------------------------------------------------------------------


def integrator_table(integrators=("Euler", "implicitfast", "implicit", "RK4"), dts=(0.01, 0.005, 0.002, 0.001),
                     duration: float = 10.0, timing_s: float = 1.0, repeats: int = 3) -> list[dict[str, Any]]:
    """Momentum drift (as :func:`check_conservation`, sampled every 10 ms) and the wall time of
    ``mj_step`` alone per simulated second (the best of ``repeats`` runs of ``timing_s``
    simulated seconds; the machine is shared, so the best run is the least disturbed one)."""
    rows = []
    for integrator in integrators:
        for dt in dts:
            row = check_conservation(duration, integrator, dt, sample_every=max(1, round(0.01 / dt)))
            row.pop("series")
            model, data = _free_model(integrator, dt)
            steps = round(timing_s / dt)
            ctrl = np.array([_aggressive_ctrl(k * dt) for k in range(steps)])
            best = math.inf
            for _ in range(repeats):
                data.qpos[:], data.qvel[:] = STATE.qpos, STATE.qvel
                start = time.perf_counter()
                for k in range(steps):
                    data.ctrl[:] = ctrl[k]
                    mujoco.mj_step(model, data)
                best = min(best, time.perf_counter() - start)
            row["wall_ms_per_sim_s"] = 1e3 * best / (steps * dt)
            rows.append(row)
    return rows


def run_all(*, n_states: int = 100, duration: float = 5.0, conservation_duration: float = 10.0,
            log=print) -> dict[str, Any]:
    """Every check, with the default sizes of the command."""
    results: dict[str, Any] = {"timings_s": {}}

    def timed(name, fn, *args, **kwargs):
        start = time.perf_counter()
        value = fn(*args, **kwargs)
        results["timings_s"][name] = round(time.perf_counter() - start, 2)
        log(f"  {name}: {results['timings_s'][name]:.1f} s")
        return value

    results["mass_matrix"] = timed("mass_matrix", check_mass_matrix, n_states)
    results["accelerations"] = timed("accelerations", check_accelerations, n_states)
    references = {}

    def trajectory(case):
        references[case] = run_reference(case.params, STATE, case.actions(duration))
        return check_trajectory(case, duration, reference_run=references[case])

    results["trajectories"] = [timed(f"trajectory {case.name}", trajectory, case) for case in CASES]
    worst = CASES[-1]  # sinusoidal with K, C, g on
    results["convergence"] = timed("convergence", check_convergence, worst, duration=duration,
                                   reference_run=references[worst])
    results["conservation"] = timed("conservation", check_conservation, conservation_duration)
    results["conservation_stress"] = timed("conservation_stress", check_conservation, conservation_duration,
                                           params=STRESS)
    results["energy"] = timed("energy", check_energy, conservation_duration)
    results["energy_loaded"] = timed("energy_loaded", check_energy, conservation_duration,
                                     Params(torque_limits=FREE.torque_limits, joint_stiffness=LOADED["joint_stiffness"],
                                            gravity=LOADED["gravity"]))
    results["zero_momentum_com"] = timed("zero_momentum_com", check_zero_momentum_com, conservation_duration)
    results["examples"] = [timed(name, check_example, name, 10.0) for name in WORKED]
    results["integrators"] = timed("integrators", integrator_table, duration=conservation_duration)
    return results


def _reference_folder() -> Path:
    """``results/validation`` of the source checkout this module lives in; RuntimeError outside one."""
    root = Path(__file__).resolve().parent.parent
    if not ((root / "pyproject.toml").is_file() and (root / "results").is_dir()):
        raise RuntimeError(f"--reference writes the results/ folder of a source checkout; {root} is not one "
                           "(give --out instead)")
    return root / "results" / "validation"


def main(argv: list[str] | None = None, prog: str = "python -m f3r_validate") -> int:
    """The validation command; ``prog``: its name in the help and the error messages."""
    parser = ArgumentParser(prog=prog, description=__doc__.split("\n\n")[0])
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default: %(default)s)")
    where.add_argument("--reference", action="store_true",
                       help="write the committed reference run, results/validation/ of the source checkout")
    parser.add_argument("--states", type=int_in(1, 100_000), default=100,
                        help="random states for the mass-matrix and acceleration checks, in [1, 100000]")
    parser.add_argument("--duration", type=float_in(0.1, 100.0), default=5.0, help="trajectory horizon [s], in [0.1, 100]")
    parser.add_argument("--conservation-duration", type=float_in(0.1, 1000.0), default=10.0,
                        help="conservation horizon [s], in [0.1, 1000]")
    parser.add_argument("--no-plots", action="store_true", help="write the JSON only")
    args = parser.parse_args(argv)
    try:
        out = _reference_folder() if args.reference else args.out
        out.mkdir(parents=True, exist_ok=True)
        if not os.access(out, os.W_OK):
            raise PermissionError(f"cannot write into {out}")
    except (RuntimeError, OSError) as error:
        return fail(prog, str(error))
    args.out = out
    start = time.perf_counter()
    print(f"Validating Floating3R (MuJoCo {mujoco.__version__}) ...")
    results = run_all(n_states=args.states, duration=args.duration, conservation_duration=args.conservation_duration)
    rows = validation_report.summary(results)
    results["summary"] = [{"check": c.strip(), "measured": m, "required": r, "passed": bool(p)} for c, m, r, p in rows]
    results["all_passed"] = all(p for *_, p in rows)
    results["machine"] = {**machine_info(), "python": platform.python_version(), "mujoco": mujoco.__version__,
                          "numpy": np.__version__}
    if not args.no_plots:
        results["figures"] = validation_report.plots(args.out, results, SIM_DT)
    results["wall_s"] = round(time.perf_counter() - start, 1)
    atomic_write_text(args.out / "validation.json", json.dumps(results, indent=1))
    print()
    print(validation_report.markdown(rows))
    print()
    print(validation_report.integrator_markdown(results["integrators"]))
    print()
    print(f"{'all checks passed' if results['all_passed'] else 'SOME CHECKS FAILED'}; "
          f"wrote {args.out / 'validation.json'} and {len(results.get('figures', []))} figures in {results['wall_s']} s")
    return 0 if results["all_passed"] else 1


if __name__ == "__main__":
    sys.exit(main())

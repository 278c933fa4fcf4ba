"""The MuJoCo model: ``assets/floating3r.xml`` with a :class:`~f3r_env.params.Params` applied.

The XML is the one description of the robot; :func:`build_model` edits it through
``mujoco.MjSpec`` (masses, inertias, lengths, springs, damping, gravity, torque limits, timestep)
and compiles it. Names of bodies, joints, sites, cameras and actuators are constants here so the
rest of the package never spells them twice.
"""

from __future__ import annotations

import functools
from pathlib import Path

import mujoco
import numpy as np

from f3r_env.checks import scalar
from f3r_env.params import Params

__all__ = ["XML_PATH", "BASE_BODY", "CAMERA_SITE", "EYE_CAMERA", "EXTERNAL_CAMERA", "TARGET_MARKER", "JOINTS",
           "LINK_BODIES", "ACTUATORS", "build_spec", "build_model", "check_joint_stability", "find_xml"]

JOINTS = ("theta1", "theta2", "theta3")
LINK_BODIES = ("link1", "link2", "link3")
ACTUATORS = ("tau1", "tau2", "tau3")
CAMERA_SITE = "camera_frame"
EYE_CAMERA = "eye"
EXTERNAL_CAMERA = "external"
TARGET_MARKER = "target_marker"
BASE_BODY = "base"

# The camera housing is drawn this far behind the optical centre (m), so it never fills the view.
_CAMERA_BODY_SETBACK = 0.03


def find_xml() -> Path:
    """Path of ``floating3r.xml``: inside the installed package (a wheel maps ``assets/`` to
    ``f3r_env/assets``) or, on a clone or an editable install, in the repository's ``assets/``."""
    package = Path(__file__).resolve().parent
    for candidate in (package / "assets" / "floating3r.xml", package.parent / "assets" / "floating3r.xml"):
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"floating3r.xml not found in {package / 'assets'} or {package.parent / 'assets'}")


XML_PATH = find_xml()


def build_spec(params: Params | None = None, *, sim_dt: float | None = None) -> mujoco.MjSpec:
    """The model's ``MjSpec`` with ``params`` applied (defaults: the seed's values).

    Args:
        params: physical parameters; ``None`` for ``Params()``.
        sim_dt: MuJoCo timestep [s] in (0, 1]; ``None`` keeps the XML's (0.005 s, RK4).
    """
    params = Params() if params is None else params
    if not isinstance(params, Params):
        raise ValueError(f"params must be an f3r_env.Params, got {type(params).__name__}")
    spec = mujoco.MjSpec.from_file(str(XML_PATH))
    if sim_dt is not None:
        spec.option.timestep = scalar("sim_dt", sim_dt, low=0.0, low_inclusive=False, high=1.0)
    spec.option.gravity = [0.0, 0.0, -params.gravity]

    base = spec.body(BASE_BODY)
    base.mass = params.base_mass
    base.inertia = [params.base_inertia] * 3

    l1, l2, l3 = params.link_lengths
    for name, mass, inertia in zip(LINK_BODIES, params.link_masses, params.link_inertias):
        body = spec.body(name)
        body.mass = mass
        body.inertia = list(inertia)
        body.ipos = [0.0, 0.0, 0.0]
    spec.body("link2").pos = [l1, 0.0, 0.0]
    spec.body("link3").pos = [0.0, -l2, 0.0]
    spec.site(CAMERA_SITE).pos = [0.0, 0.0, l3]
    spec.camera(EYE_CAMERA).pos = [0.0, 0.0, l3]
    spec.geom("link1").fromto = [0.0, 0.0, 0.0, l1, 0.0, 0.0]
    spec.geom("link2").fromto = [0.0, 0.0, 0.0, 0.0, -l2, 0.0]
    housing_z = max(l3 - _CAMERA_BODY_SETBACK, 0.5 * l3)
    spec.geom("link3").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, housing_z]
    spec.geom("camera_body").pos = [0.0, 0.0, housing_z]

    for joint, stiffness, damping in zip(JOINTS, params.joint_stiffness, params.joint_damping):
        spec.joint(joint).stiffness[0] = stiffness
        spec.joint(joint).damping[0] = damping
    for actuator, limit in zip(ACTUATORS, params.torque_limits):
        gear = np.zeros(6)
        gear[0] = limit
        spec.actuator(actuator).gear = gear
    return spec


@functools.lru_cache(maxsize=32)
def _compiled(params: Params, sim_dt: float | None) -> mujoco.MjModel:
    model = build_spec(params, sim_dt=sim_dt).compile()
    check_joint_stability(model, params)
    return model


def _rk4_amplification(z: complex) -> float:
    """|R(z)| of classical RK4 for the test equation x' = lambda x, with z = lambda dt."""
    return abs(1.0 + z + z * z / 2.0 + z ** 3 / 6.0 + z ** 4 / 24.0)


def check_joint_stability(model: mujoco.MjModel, params: Params, configurations: int = 8) -> None:
    """Refuse joint springs/dampers that explicit RK4 cannot integrate at the model's timestep.

    The joints' linear spring-damper dynamics ``d/dt (q, v) = [[0, I], [-M^-1 K, -M^-1 C]] (q, v)``
    (M the full mass matrix, base reaction included) must lie in RK4's stability region,
    ``|R(lambda dt)| <= 1``, at every configuration tried (M depends on the joint angles): theta = 0,
    then ``configurations - 1`` joint angles drawn by ``np.random.default_rng(0).uniform(-pi, pi, 3)``,
    the same on every call. A sampled check: for joint-1 damping, where the configuration matters
    most, 300 more random configurations find a boundary slightly below these 8's, at most 0.5 %
    lower (a slow test in ``tests/test_model.py`` checks and prints it; docs/reports/mutation.md).
    Raises ``ValueError`` naming ``joint_stiffness``/``joint_damping`` and ``sim_dt`` otherwise.
    Free of cost when K = C = 0.
    """
    if not any(params.joint_stiffness) and not any(params.joint_damping):
        return
    nv = model.nv
    stiffness = np.diag([0.0] * (nv - 3) + list(params.joint_stiffness))
    damping = np.diag([0.0] * (nv - 3) + list(params.joint_damping))
    data = mujoco.MjData(model)
    mass = np.zeros((nv, nv))
    rng = np.random.default_rng(0)
    dt = model.opt.timestep
    worst, worst_z = 0.0, 0.0
    for k in range(configurations):
        data.qpos[:] = model.qpos0
        data.qpos[7:10] = rng.uniform(-np.pi, np.pi, 3) if k else 0.0  # the joints, after the free joint
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, mass)
        inverse = np.linalg.inv(mass)
        system = np.block([[np.zeros((nv, nv)), np.eye(nv)], [-inverse @ stiffness, -inverse @ damping]])
        for z in np.linalg.eigvals(system) * dt:
            gain = _rk4_amplification(z)
            if gain > worst:
                worst, worst_z = gain, z
    if worst > 1.0 + 1e-9:
        raise ValueError(
            f"joint_stiffness = {params.joint_stiffness} and joint_damping = {params.joint_damping} are too "
            f"stiff for RK4 at sim_dt = {dt:g} s: a joint mode has lambda * sim_dt = {worst_z:.3g}, outside "
            "RK4's stability region (|lambda * sim_dt| must stay below about 2.78 on the real axis); "
            "lower joint_stiffness/joint_damping, raise the link inertias, or lower sim_dt")


def build_model(params: Params | None = None, *, sim_dt: float | None = None) -> mujoco.MjModel:
    """A fresh ``MjModel`` of the robot with ``params`` applied (see :func:`build_spec`), checked
    by :func:`check_joint_stability`.

    Compiled models are cached per (params, sim_dt); each call returns an independent copy.
    """
    params = Params() if params is None else params
    if not isinstance(params, Params):
        raise ValueError(f"params must be an f3r_env.Params, got {type(params).__name__}")
    return _compiled(params, None if sim_dt is None else float(sim_dt)).__copy__()

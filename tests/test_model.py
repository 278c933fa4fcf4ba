"""The MJCF model: sizes, the seed's kinematics, parameters applied, momentum conservation."""

import math
import re

import mujoco
import numpy as np
import pytest

from f3r_env import InitialState, Params
from f3r_env.geometry import seed_link_transform, seed_T04, seed_TE0
from f3r_env.model import CAMERA_SITE, EYE_CAMERA, JOINTS, XML_PATH, build_model


def test_model_sizes_are_pinned():
    model = build_model()
    assert (model.nq, model.nv, model.nu, model.nbody, model.nsensor, model.nsensordata) == (10, 9, 3, 6, 2, 7)
    assert model.nmocap == 1 and model.nkey == 1 and model.ncam == 2
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.timestep == 0.005
    assert np.array_equal(model.actuator_ctrlrange, [[-1, 1]] * 3)


def test_the_xml_loads_on_its_own_headless():
    model = mujoco.MjModel.from_xml_path(str(XML_PATH))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_step(model, data, 10)
    assert not data.warning.number.any()


def _camera_pose(model, data):
    site = model.site(CAMERA_SITE).id
    return data.site_xpos[site].copy(), data.site_xmat[site].reshape(3, 3).copy()


def test_camera_pose_equals_the_seed_closed_form_at_random_configurations():
    rng = np.random.default_rng(0)
    for _ in range(10):
        lengths = rng.uniform(0.05, 1.0, 3)
        model = build_model(Params(link_lengths=lengths))
        data = mujoco.MjData(model)
        for _ in range(10):
            position = rng.uniform(-100, 100, 3)
            angles = rng.uniform(-math.pi, math.pi, 3) * [1, 0.5, 1]
            theta = rng.uniform(-math.pi, math.pi, 3)
            data.qpos[:] = InitialState(position=position, angles=angles, joint_angles=theta).qpos
            mujoco.mj_kinematics(model, data)
            p, r = _camera_pose(model, data)
            expected = seed_TE0(position, angles) @ seed_T04(theta, lengths)
            np.testing.assert_allclose(r, expected[:3, :3], atol=1e-12)
            np.testing.assert_allclose(p, expected[:3, 3], atol=1e-12 * (1 + np.abs(position).max()))


def test_closed_form_T04_is_the_product_of_the_dh_link_transforms():
    rng = np.random.default_rng(1)
    for _ in range(20):
        theta, lengths = rng.uniform(-3, 3, 3), rng.uniform(0.1, 1, 3)
        l1, l2, l3 = lengths
        product = (seed_link_transform(0, 0, 0, theta[0]) @ seed_link_transform(math.pi / 2, l1, 0, theta[1])
                   @ seed_link_transform(math.pi / 2, 0, l2, theta[2]) @ seed_link_transform(0, 0, l3, 0))
        np.testing.assert_allclose(product, seed_T04(theta, lengths), atol=1e-14)


def test_seed_worked_camera_pose_at_rest():
    model = build_model()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    p, r = _camera_pose(model, data)
    np.testing.assert_allclose(p, [0.25, 0, -0.5], atol=1e-15)
    np.testing.assert_allclose(r, np.diag([1.0, -1.0, -1.0]), atol=1e-15)


def test_eye_camera_looks_along_plus_z4_with_image_down_along_y4():
    model = build_model()
    data = mujoco.MjData(model)
    data.qpos[7:10] = [0.3, 1.0, -0.7]
    mujoco.mj_forward(model, data)  # cameras are placed by mj_camlight, after mj_kinematics
    _, r4 = _camera_pose(model, data)
    camera = data.cam_xmat[model.camera(EYE_CAMERA).id].reshape(3, 3)
    np.testing.assert_allclose(-camera[:, 2], r4[:, 2], atol=1e-12)  # MuJoCo looks along its -z
    np.testing.assert_allclose(camera[:, 0], r4[:, 0], atol=1e-12)   # image right = x4
    np.testing.assert_allclose(-camera[:, 1], r4[:, 1], atol=1e-12)  # image down = y4


def test_parameters_are_applied_to_the_compiled_model():
    params = Params(base_mass=12.0, link_masses=(0.5, 0.7, 0.9), link_lengths=(0.3, 0.2, 0.1),
                    joint_stiffness=(1.0, 2.0, 3.0), joint_damping=(0.1, 0.2, 0.3), gravity=9.81,
                    base_inertia=1.5, link_inertias=((1e-3, 2e-3, 2.5e-3),) * 3, torque_limits=(2.0, 3.0, 0.5))
    model = build_model(params)
    assert model.body("base").mass[0] == 12.0
    np.testing.assert_array_equal(model.body("base").inertia, [1.5] * 3)
    np.testing.assert_array_equal([model.body(f"link{i}").mass[0] for i in (1, 2, 3)], [0.5, 0.7, 0.9])
    np.testing.assert_allclose(model.body("link2").inertia, [1e-3, 2e-3, 2.5e-3])
    np.testing.assert_array_equal([model.joint(j).stiffness[0] for j in JOINTS], [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(model.dof_damping[6:], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(model.actuator_gear[:, 0], [2.0, 3.0, 0.5])
    np.testing.assert_array_equal(model.opt.gravity, [0, 0, -9.81])
    np.testing.assert_allclose(model.body("link2").pos, [0.3, 0, 0])
    np.testing.assert_allclose(model.body("link3").pos, [0, -0.2, 0])
    np.testing.assert_allclose(model.site(CAMERA_SITE).pos, [0, 0, 0.1])
    # Masses sit at the origin of each frame {i}, with the inertia axes of {i}.
    for name in ("base", "link1", "link2", "link3"):
        np.testing.assert_array_equal(model.body(name).ipos, np.zeros(3))
        np.testing.assert_allclose(model.body(name).iquat, [1, 0, 0, 0])


def test_build_model_returns_independent_copies():
    a, b = build_model(), build_model()
    base = a.body("base").id
    a.body_mass[base] = 99.0
    assert b.body_mass[base] == 20.0
    assert build_model().body_mass[base] == 20.0


def test_bad_timestep_and_params_type():
    with pytest.raises(ValueError, match=r"sim_dt must be in \(0.0, 1.0\]"):
        build_model(sim_dt=-0.1)
    with pytest.raises(ValueError, match="params must be an f3r_env.Params"):
        build_model({"base_mass": 3})


def _momentum(model, data):
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    return model.body_subtreemass[0] * data.subtree_linvel[0].copy(), data.subtree_angmom[0].copy()


def test_momentum_is_conserved_over_10_s_of_aggressive_motion():
    """Issue 2, item 6: with g = 0, RK4 at 5 ms keeps both momenta within 1e-6 of their scale."""
    model = build_model()
    data = mujoco.MjData(model)
    data.qvel[:] = [0.1, -0.05, 0.02, 0.3, -0.2, 0.1, 0, 0, 0]
    p0, l0 = _momentum(model, data)
    frame_skip = 4
    worst_p = worst_l = 0.0
    for _ in range(int(10.0 / (model.opt.timestep * frame_skip))):
        t = data.time
        data.ctrl[:] = np.sign(np.sin([2 * np.pi * 0.7 * t, 2 * np.pi * 1.1 * t + 1, 2 * np.pi * 1.7 * t + 2]))
        mujoco.mj_step(model, data, frame_skip)
        linear, angular = _momentum(model, data)
        worst_p, worst_l = max(worst_p, np.abs(linear - p0).max()), max(worst_l, np.abs(angular - l0).max())
    assert np.abs(data.qvel[6:]).max() > 1.0  # the arm really moved
    assert worst_p <= 1e-6 * np.linalg.norm(p0)
    assert worst_l <= 1e-6 * np.linalg.norm(l0)


# The fields a user looking at assets/floating3r.xml in a viewer would read off it.
VIEWER_FIELDS = ("body_mass", "body_inertia", "body_pos", "body_quat", "body_ipos", "body_iquat", "jnt_axis",
                 "jnt_stiffness", "dof_damping", "actuator_gear", "actuator_ctrlrange", "site_pos", "cam_pos",
                 "geom_pos", "geom_size")


def _model_fields(model):
    """Every numeric field of an MjModel (arrays and sizes) and of its options, by name."""
    fields = {}
    for owner, prefix in ((model, ""), (model.opt, "opt.")):
        for name in dir(owner):
            if name.startswith("_"):
                continue
            try:
                value = getattr(owner, name)
            except Exception:  # noqa: BLE001 - some attributes are not readable plain values
                continue
            if isinstance(value, np.ndarray) or (isinstance(value, (int, float)) and not callable(value)):
                fields[prefix + name] = np.array(value)
    return fields


def test_the_xml_a_viewer_opens_is_the_model_that_runs_with_default_params():
    """build_model overwrites masses, inertias, lengths, gear and the rest from Params: with the
    default Params the XML file itself must already say the same, field for field."""
    opened = _model_fields(mujoco.MjModel.from_xml_path(str(XML_PATH)))
    built = _model_fields(build_model(Params()))
    assert set(VIEWER_FIELDS) | {"opt.timestep", "opt.integrator", "opt.gravity", "nbody", "njnt"} <= set(opened)
    assert opened.keys() == built.keys()
    differing = sorted(name for name in opened
                       if opened[name].shape != built[name].shape or not np.array_equal(opened[name], built[name]))
    assert differing == [], {name: (opened[name], built[name]) for name in differing}
    assert opened["body_mass"].tolist() == [0.0, 0.0, 20.0, 1.0, 1.0, 1.0]  # world, marker, base, 3 links
    assert opened["actuator_gear"][:, 0].tolist() == list(Params().torque_limits)


def test_the_xml_comparison_sees_a_changed_parameter():
    built = _model_fields(build_model(Params(link_lengths=(0.25, 0.3, 0.25), base_mass=21.0)))
    opened = _model_fields(mujoco.MjModel.from_xml_path(str(XML_PATH)))
    differing = {name for name in opened if not np.array_equal(opened[name], built[name])}
    assert {"body_mass", "body_pos"} <= differing


# ---------------------------------------------------------------------------------------------
# model: where the XML is found, the drawn robot is the simulated one, the RK4 stability check's
# boundary against an independent computation


def test_find_xml_prefers_the_packaged_copy_then_the_repository_and_names_both(tmp_path, monkeypatch):
    from f3r_env import model

    assert model.find_xml() == model.XML_PATH and model.XML_PATH.is_file()
    package = tmp_path / "site" / "f3r_env"
    (package / "assets").mkdir(parents=True)
    (tmp_path / "site" / "assets").mkdir()
    (tmp_path / "site" / "assets" / "floating3r.xml").write_text("<mujoco/>")
    monkeypatch.setattr(model, "__file__", str(package / "model.py"))
    assert model.find_xml() == (tmp_path / "site" / "assets" / "floating3r.xml").resolve()  # a clone's layout
    (package / "assets" / "floating3r.xml").write_text("<mujoco/>")
    assert model.find_xml() == (package / "assets" / "floating3r.xml").resolve()  # a wheel's copy first
    (package / "assets" / "floating3r.xml").unlink()
    (package / "assets" / "floating3r.xml").mkdir()  # not a file
    (tmp_path / "site" / "assets" / "floating3r.xml").unlink()
    with pytest.raises(FileNotFoundError) as error:
        model.find_xml()
    assert str(error.value) == (f"floating3r.xml not found in {(package / 'assets').resolve()} "
                                f"or {(tmp_path / 'site' / 'assets').resolve()}")


@pytest.mark.parametrize("build", ["build_spec", "build_model"])
def test_model_builders_default_to_the_seeds_params_and_name_a_wrong_type(build):
    import mujoco

    from f3r_env import Params, model

    make = getattr(model, build)
    built = make()
    built = built.compile() if isinstance(built, mujoco.MjSpec) else built
    reference = model.build_spec(Params()).compile()
    np.testing.assert_array_equal(built.body_mass, reference.body_mass)
    with pytest.raises(ValueError, match=r"params must be an f3r_env\.Params"):
        make("seed")


def _segment(model, geom: str) -> tuple[np.ndarray, np.ndarray]:
    """A capsule's two end points in its body's frame (MuJoCo keeps a ``fromto`` geom as a centre,
    an orientation whose z axis runs along it and a half length)."""
    import mujoco

    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, geom)
    axis = np.zeros(9)
    mujoco.mju_quat2Mat(axis, model.geom_quat[g])
    half = model.geom_size[g, 1] * axis.reshape(3, 3)[:, 2]
    return model.geom_pos[g] - half, model.geom_pos[g] + half


@pytest.mark.parametrize("lengths", [(0.25, 0.25, 0.25), (0.4, 0.3, 0.2), (0.3, 0.2, 0.04)])
def test_the_drawn_links_and_camera_are_where_the_joints_and_the_camera_frame_are(lengths):
    """Each link's capsule runs from its joint to the next one; the camera housing ends 3 cm behind
    the optical centre (at half the last link when that is shorter) and the eye camera sits at the
    camera frame: what a viewer shows is the robot that runs."""
    import mujoco

    from f3r_env import Params
    from f3r_env.model import CAMERA_SITE, EYE_CAMERA, build_model

    l1, l2, l3 = lengths
    model = build_model(Params(link_lengths=lengths))
    housing = max(l3 - 0.03, 0.5 * l3)
    for geom, end in (("link1", (l1, 0, 0)), ("link2", (0, -l2, 0)), ("link3", (0, 0, housing))):
        ends = sorted(_segment(model, geom), key=np.linalg.norm)
        np.testing.assert_allclose(ends[0], 0.0, atol=1e-12, err_msg=geom)
        np.testing.assert_allclose(ends[1], end, atol=1e-12, err_msg=geom)
    camera_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "camera_body")
    np.testing.assert_allclose(model.geom_pos[camera_body], (0, 0, housing), atol=1e-12)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, CAMERA_SITE)
    eye = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, EYE_CAMERA)
    assert model.cam_bodyid[eye] == model.site_bodyid[site]
    np.testing.assert_allclose(model.cam_pos[eye], model.site_pos[site], atol=1e-12)
    np.testing.assert_allclose(model.site_pos[site], (0, 0, l3), atol=1e-12)


def test_rk4_amplification_is_the_fourth_order_taylor_polynomial_of_exp():
    from f3r_env.model import _rk4_amplification

    for z in (0.3, -2.0, 1.5j, -1.0 + 2.0j, -2.5 - 0.7j, 3.0 + 1.0j):
        assert _rk4_amplification(z) == pytest.approx(abs(sum(z ** k / math.factorial(k) for k in range(5))), rel=1e-14)
    # the stability region's known edges: about -2.785 on the real axis, 2 sqrt(2) on the imaginary one
    assert _rk4_amplification(-2.78) < 1.0 < _rk4_amplification(-2.79)
    assert _rk4_amplification(2.82j) < 1.0 < _rk4_amplification(2.84j)


def _documented_configurations() -> list[np.ndarray]:
    """The joint angles the check documents: theta = 0, then 7 draws of ``default_rng(0).uniform(-pi, pi, 3)``."""
    rng = np.random.default_rng(0)
    return [np.zeros(3)] + [rng.uniform(-np.pi, np.pi, 3) for _ in range(7)]


def _stability_oracle(params, configurations=None) -> float:
    """The largest RK4 amplification of the joints' spring-damper modes over ``configurations``
    (joint angles; default the documented ones), computed independently: the quadratic eigenproblem
    ``(M lambda^2 + C lambda + K) v = 0`` as a generalized eigenproblem (no mass-matrix inverse),
    RK4's R(z) as a Taylor sum."""
    import mujoco
    import scipy.linalg

    from f3r_env.model import build_spec

    model = build_spec(params).compile()  # unchecked
    data = mujoco.MjData(model)
    nv = model.nv
    stiffness = np.diag(np.r_[np.zeros(nv - 3), params.joint_stiffness])
    damping = np.diag(np.r_[np.zeros(nv - 3), params.joint_damping])
    worst = 0.0
    for angles in _documented_configurations() if configurations is None else configurations:
        data.qpos[:] = model.qpos0
        data.qpos[7:10] = angles
        mujoco.mj_forward(model, data)
        mass = np.zeros((nv, nv))
        mujoco.mj_fullM(model, data, mass)
        a = np.block([[np.zeros((nv, nv)), np.eye(nv)], [-stiffness, -damping]])
        b = np.block([[np.eye(nv), np.zeros((nv, nv))], [np.zeros((nv, nv)), mass]])
        eigenvalues = scipy.linalg.eig(a, b, right=False)
        for z in eigenvalues[np.isfinite(eigenvalues)] * model.opt.timestep:
            worst = max(worst, abs(sum(z ** j / math.factorial(j) for j in range(5))))
    return worst


def _joint1_damping_boundary(configurations=None, steps: int = 40) -> float:
    """The largest joint-1 damping [N m s/rad] that RK4 integrates at 5 ms over ``configurations``
    (by bisection on :func:`_stability_oracle`)."""
    from f3r_env import Params

    low, high = 0.0, 100.0
    for _ in range(steps):
        mid = 0.5 * (low + high)
        unstable = _stability_oracle(Params(joint_damping=(mid, 0.0, 0.0)), configurations) > 1.0 + 1e-9
        low, high = (low, mid) if unstable else (mid, high)
    return low


@pytest.mark.slow
def test_the_stability_checks_sample_of_configurations_is_within_half_a_percent():
    """The figures of ``check_joint_stability``'s docstring: for joint-1
    damping the documented 8 configurations give 35.44 N m s/rad (theta = 0 alone would allow 61);
    300 further random configurations find a boundary at most 0.5 % lower (0.4 % measured)."""
    pytest.importorskip("scipy")
    sampled = _joint1_damping_boundary()
    assert 35.4 < sampled < 35.5
    assert 60.0 < _joint1_damping_boundary([np.zeros(3)]) < 62.0
    rng = np.random.default_rng(123)
    dense = _joint1_damping_boundary(_documented_configurations() + [rng.uniform(-np.pi, np.pi, 3) for _ in range(300)],
                                     steps=30)
    assert 0.995 * sampled < dense < sampled
    print(f"joint-1 damping boundary: 8 configurations {sampled:.4f}, 308 configurations {dense:.4f} "
          f"({100 * (1 - dense / sampled):.2f} % lower)")


def test_the_stability_check_refuses_exactly_beyond_the_independent_boundary():
    """Joint-1 damping (its effective inertia varies most with the configuration: the boundary is
    set by one of the random configurations, 35.44 N m s/rad, where theta = 0 alone would allow
    61): the check accepts 0.2 % below the independently computed boundary and refuses 0.2 % above,
    with a message naming the parameters, the timestep and the way out."""
    pytest.importorskip("scipy")
    from f3r_env import Params
    from f3r_env.model import build_model

    low = _joint1_damping_boundary()
    assert 35.0 < low < 36.0
    build_model(Params(joint_damping=(0.998 * low, 0.0, 0.0)))  # accepted
    with pytest.raises(ValueError) as error:
        build_model(Params(joint_damping=(1.002 * low, 0.0, 0.0)))
    message = str(error.value)  # the parameters, the timestep and the way out
    assert re.search(r"joint_damping = \(35\.5\d*, 0\.0, 0\.0\) are too stiff for RK4 at sim_dt = 0\.005 s", message)
    assert "lower joint_stiffness/joint_damping, raise the link inertias, or lower sim_dt" in message


def test_the_stability_check_damps_and_springs_the_joints_only_not_the_free_base():
    """A feather-light base (1 mg, 1e-6 kg m^2) with a barely damped joint is accepted: a spring or a
    damper of 1 on the base's own coordinates would have modes far outside RK4's region."""
    from f3r_env import Params
    from f3r_env.model import build_model

    build_model(Params(base_mass=1e-6, base_inertia=1e-6, joint_damping=(1e-6, 0.0, 0.0)))
    build_model(Params(base_mass=1e-6, base_inertia=1e-6, joint_stiffness=(1e-6, 0.0, 0.0)))


def test_the_stability_check_tries_theta_zero_then_seven_seeded_draws(monkeypatch):
    """The configurations the check evaluates, recorded where it takes each mass matrix: the
    documented theta = 0 and 7 draws of ``default_rng(0).uniform(-pi, pi, 3)``, the same on every
    call (a check that depends on luck would accept a model on one run and refuse it on the next)."""
    import mujoco

    from f3r_env import Params
    from f3r_env.model import build_spec, check_joint_stability

    params = Params(joint_damping=(0.1, 0.0, 0.0))
    model = build_spec(params).compile()
    seen = []
    full_mass = mujoco.mj_fullM

    def spy(m, data, mass):
        seen.append(np.array(data.qpos[7:10]))
        return full_mass(m, data, mass)

    monkeypatch.setattr(mujoco, "mj_fullM", spy)
    check_joint_stability(model, params)
    expected = _documented_configurations()
    assert len(seen) == 8
    for got, want in zip(seen, expected):
        np.testing.assert_array_equal(got, want)
    check_joint_stability(model, params)
    np.testing.assert_array_equal(np.array(seen[8:]), np.array(seen[:8]))

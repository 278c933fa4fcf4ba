"""The seed's Lagrangian model (f3r_validate.reference) against MuJoCo, and the conservation laws.

Each check of ``python -m f3r_validate`` at a smaller size (fewer states, shorter horizons),
and for each a deliberately wrong model or integrator that the same check must reject.
"""

import ast
import json
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
from _timing import HANG_GUARD  # tests/ is on sys.path

from f3r_env import geometry
from f3r_env.model import CAMERA_SITE, build_model
from f3r_env.params import Params
from f3r_validate import reference as ref
from f3r_validate import run as val

REFERENCE_PATH = Path(ref.__file__)


# -- independence from MuJoCo -------------------------------------------------------------------


def test_reference_imports_neither_mujoco_nor_the_rest_of_the_package():
    tree = ast.parse(REFERENCE_PATH.read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add((node.module or "").split(".")[0])
    assert imported <= {"__future__", "dataclasses", "collections", "typing", "numpy", "scipy"}, imported


def test_reference_runs_with_mujoco_unavailable():
    # Load the file on its own with "import mujoco" made to fail: nothing in it may need MuJoCo.
    code = (
        "import sys, importlib.util; sys.modules['mujoco'] = None\n"
        f"spec = importlib.util.spec_from_file_location('standalone_reference', {str(REFERENCE_PATH)!r})\n"
        "module = importlib.util.module_from_spec(spec); sys.modules[spec.name] = module\n"
        "spec.loader.exec_module(module)\n"
        "import numpy as np\n"
        "p = module.ReferenceParams()\n"
        "a = module.accelerations(np.full(9, 0.3), np.full(9, 0.2), [0.1, 0.2, 0.3], p)\n"
        "assert np.isfinite(a).all() and 'mujoco' not in [m for m in sys.modules if sys.modules[m] is not None]\n"
        "print('ok')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=HANG_GUARD)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "ok"


# -- kinematics: two independent implementations agree ------------------------------------------


def test_rotations_and_angle_rates_match_geometry():
    rng = np.random.default_rng(3)
    for _ in range(20):
        angles = rng.uniform(-3, 3, 3)
        np.testing.assert_allclose(ref.rotation_xyz(angles), geometry.xyz_angles_to_matrix(angles), atol=1e-15)
        np.testing.assert_allclose(ref.angle_rate_matrix(angles), geometry._angle_rate_matrix(angles), atol=1e-15)
        theta = rng.uniform(-3, 3, 3)
        lengths = rng.uniform(0.1, 1, 3)
        rparams = ref.ReferenceParams(link_lengths=tuple(lengths))
        q = np.concatenate([np.zeros(6), theta])
        position, rotation = ref.camera_pose(q, rparams)
        t04 = geometry.seed_T04(theta, lengths)
        np.testing.assert_allclose(position, t04[:3, 3], atol=1e-14)
        np.testing.assert_allclose(rotation, t04[:3, :3], atol=1e-14)


def test_camera_pose_matches_mujoco_site():
    params = Params(link_lengths=(0.3, 0.2, 0.4))
    model = build_model(params)
    data = mujoco.MjData(model)
    site = model.site(CAMERA_SITE).id
    rparams = ref.ReferenceParams.from_params(params)
    rng = np.random.default_rng(4)
    for _ in range(20):
        q = val._random_q(rng)
        val._set(model, data, q)
        position, rotation = ref.camera_pose(q, rparams)
        np.testing.assert_allclose(position, data.site_xpos[site], atol=1e-14)
        np.testing.assert_allclose(rotation, data.site_xmat[site].reshape(3, 3), atol=1e-14)


# -- mass matrix ----------------------------------------------------------------------------------


def test_mass_matrix_matches_mujoco_and_wrong_models_do_not():
    result = val.check_mass_matrix(n_states=20, seed=5)
    assert result["max_rel_error"] <= 1e-9
    # A link-1 Izz 10 % off, and the seed's base velocity read literally, must both be caught.
    assert result["wrong_link_inertia_min_rel_error"] > 1e-6
    assert result["literal_base_velocity_max_rel_error"] > 1e-3


def test_mass_matrix_is_symmetric_positive_definite_and_singular_for_point_masses():
    rng = np.random.default_rng(6)
    point_masses = ref.ReferenceParams(link_inertias=((0.0, 0.0, 0.0),) * 3)
    for _ in range(10):
        q = val._random_q(rng)
        a = ref.mass_matrix(q, ref.ReferenceParams())
        np.testing.assert_allclose(a, a.T, atol=1e-15)
        assert np.linalg.eigvalsh(a).min() > 1e-6
        singular = np.linalg.svd(ref.mass_matrix(q, point_masses), compute_uv=False)
        assert singular[-1] < 1e-12 * singular[0]
        dq = rng.normal(size=9)
        assert ref.kinetic_energy(q, dq, ref.ReferenceParams()) > 0


def test_reference_momentum_matches_mujoco_subtree_velocities():
    model = build_model(Params())
    data = mujoco.MjData(model)
    base = model.body("base").id
    rng = np.random.default_rng(10)
    for _ in range(10):
        q, dq = val._random_q(rng), rng.normal(size=9)
        val._set(model, data, q, dq)
        linear, angular, _, _ = val._momenta(model, data, base)
        r_linear, r_angular, r_com = ref.momentum(q, dq, ref.ReferenceParams())
        np.testing.assert_allclose(r_linear, linear, atol=1e-12)
        np.testing.assert_allclose(r_angular, angular, atol=1e-12)
        np.testing.assert_allclose(r_com, data.subtree_com[base], atol=1e-12)


def test_literal_base_velocity_agrees_only_while_the_base_is_unrotated():
    rng = np.random.default_rng(7)
    literal = ref.ReferenceParams(literal_base_velocity=True)
    q = np.concatenate([rng.normal(size=3), np.zeros(3), rng.normal(size=3)])
    np.testing.assert_allclose(ref.mass_matrix(q, literal), ref.mass_matrix(q, ref.ReferenceParams()), atol=1e-15)
    q[3:6] = (0.4, -0.3, 0.2)
    assert np.abs(ref.mass_matrix(q, literal) - ref.mass_matrix(q, ref.ReferenceParams())).max() > 1e-3


# -- B and the accelerations --------------------------------------------------------------------


def test_bias_equals_finite_differences_of_the_lagrangian():
    """B by complex-step Christoffel symbols against an independent derivation: central finite
    differences of L = k - u, B = d/dt(dL/d(dq)) - dL/dq - Q at zero acceleration."""
    rparams = ref.ReferenceParams(joint_stiffness=(1.0, 2.0, 0.5), joint_damping=(0.1, 0.2, 0.05), gravity=9.81)
    rng = np.random.default_rng(8)

    def lagrangian(q, dq):
        return ref.kinetic_energy(q, dq, rparams) - float(ref.potential_energy(q, rparams))

    eps = 1e-6
    for _ in range(5):
        q, dq, tau = val._random_q(rng), rng.normal(size=9), rng.normal(size=3)
        d_l = np.array([(lagrangian(q + eps * e, dq) - lagrangian(q - eps * e, dq)) / (2 * eps) for e in np.eye(9)])
        a_dot = (ref.mass_matrix(q + eps * dq, rparams) - ref.mass_matrix(q - eps * dq, rparams)) / (2 * eps)
        expected = a_dot @ dq - d_l - ref.generalized_forces(dq, tau, rparams)
        np.testing.assert_allclose(ref.bias(q, dq, tau, rparams), expected, rtol=0, atol=1e-7 * np.abs(expected).max())


def test_accelerations_match_mujoco():
    result = val.check_accelerations(n_states=20, seed=9)
    assert result["max_rel_error"] <= 1e-9


def test_accelerations_with_wrong_damping_do_not_match():
    params = Params(joint_damping=(0.2, 0.1, 0.05))
    model = build_model(params)
    data = mujoco.MjData(model)
    q, dq = np.full(9, 0.3), np.full(9, 0.5)
    val._set(model, data, q, dq)
    t = val.velocity_map(q[3:6])
    wrong = ref.ReferenceParams.from_params(params, joint_damping=(0.0, 0.0, 0.0))
    right = ref.ReferenceParams.from_params(params)
    t_dot = val.velocity_map(q[3:6] + 1e-30j * dq[3:6]).imag / 1e-30
    mj = np.linalg.solve(t, data.qacc - t_dot @ dq)
    np.testing.assert_allclose(ref.accelerations(q, dq, np.zeros(3), right), mj, atol=1e-12)
    assert np.abs(ref.accelerations(q, dq, np.zeros(3), wrong) - mj).max() > 1e-3


# -- trajectories ---------------------------------------------------------------------------------

HORIZON = 1.0
CASE = val.CASES[-1]  # sinusoidal torques, K, C and g on


@pytest.fixture(scope="module")
def reference_run():
    return val.run_reference(CASE.params, val.STATE, CASE.actions(HORIZON))


@pytest.mark.parametrize("case", [val.CASES[1], val.CASES[3]], ids=lambda c: c.name)
def test_trajectory_within_integrator_tolerance(case):
    result = val.check_trajectory(case, duration=0.5)
    assert result["passed"], result
    assert result["max_state_error"] > 0


def test_sinusoidal_trajectory_within_integrator_tolerance(reference_run):
    result = val.check_trajectory(CASE, duration=HORIZON, reference_run=reference_run)
    assert result["passed"], {k: v for k, v in result.items() if k != "series"}
    # The tolerance is the integrator's error, not a loose bound: it is below 1e-5 here.
    assert result["max_state_tolerance"] < 1e-5


def test_trajectory_check_rejects_a_wrong_reference():
    wrong = CASE.params.replace(joint_damping=(0.0, 0.0, 0.0))
    reference_run = val.run_reference(wrong, val.STATE, CASE.actions(0.5))
    result = val.check_trajectory(CASE, duration=0.5, reference_run=reference_run)
    assert not result["passed"]
    assert result["state_error_over_tolerance"] > 10


def test_convergence_order_is_four(reference_run):
    result = val.check_convergence(CASE, dts=(0.01, 0.005, 0.0025), duration=HORIZON, reference_run=reference_run)
    for row in result["rows"][1:]:
        for key in ("state", "velocity", "camera"):
            assert 3.5 <= row[f"{key}_order"] <= 5.0, row


# -- conservation -----------------------------------------------------------------------------------


def test_momentum_is_conserved_with_rk4():
    result = val.check_conservation(duration=3.0)
    assert result["linear_drift_rel"] <= 1e-6
    assert result["angular_drift_rel"] <= 1e-6
    assert result["max_joint_rate"] > 5.0  # the motion is aggressive


def test_momentum_drift_is_detected_with_euler():
    result = val.check_conservation(duration=3.0, integrator="Euler")
    assert result["angular_drift_rel"] > 1e-4


def test_energy_is_constant_without_torque():
    free = val.check_energy(duration=3.0)
    loaded = val.check_energy(duration=3.0, params=Params(joint_stiffness=(2.0, 1.0, 0.5), gravity=9.81))
    assert free["energy_rel_drift"] <= 1e-6
    assert loaded["energy_rel_drift"] <= 1e-6
    # MuJoCo's and the reference's energy of the same state agree (their zero is the same).
    assert free["reference_energy_rel_difference"] <= 1e-12
    assert loaded["reference_energy_rel_difference"] <= 1e-12


def test_energy_check_detects_damping():
    result = val.check_energy(duration=3.0, params=Params(joint_damping=(0.05, 0.05, 0.01)))
    assert result["energy_rel_drift"] > 1e-3


def test_zero_momentum_centre_of_mass_stays_put():
    result = val.check_zero_momentum_com(duration=3.0)
    assert result["initial_linear_momentum"] < 1e-12
    assert result["initial_angular_momentum"] < 1e-12
    assert result["com_displacement_rel"] <= 1e-6
    assert result["max_camera_displacement"] > 0.1
    control = val.check_zero_momentum_com(duration=3.0, zero_momentum=False)
    assert control["com_displacement_rel"] > 1e-2


# -- the seed's examples ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(val.WORKED))
def test_seed_example_open_loop(name):
    result = val.check_example(name, duration=2.0)
    assert result["max_deviation_from_worked"] <= 5e-6
    assert result["max_change_over_time"] <= 1e-9
    assert result["max_mujoco_reference_difference"] <= 1e-9


# -- integrator table and the command ------------------------------------------------------------------


def test_integrator_table_separates_rk4_from_euler():
    rows = val.integrator_table(("Euler", "RK4"), (0.005,), duration=2.0, timing_s=0.1, repeats=1)
    drift = {row["integrator"]: max(row["linear_drift_rel"], row["angular_drift_rel"]) for row in rows}
    assert drift["RK4"] <= 1e-6 < 1e-3 < drift["Euler"]
    assert all(row["wall_ms_per_sim_s"] > 0 for row in rows)


def test_validate_command_writes_table_json_and_figures(tmp_path):
    command = [sys.executable, "-m", "f3r_env.validate", "--out", str(tmp_path), "--states", "4",
               "--duration", "0.2", "--conservation-duration", "0.2"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=HANG_GUARD, cwd=Path(__file__).parent.parent)
    assert result.returncode in (0, 1), result.stderr
    assert "| Check | Measured | Required | Pass |" in result.stdout
    data = json.loads((tmp_path / "validation.json").read_text())
    assert data["mass_matrix"]["n_states"] == 4
    assert len(data["trajectories"]) == len(val.CASES)
    for name in data["figures"]:
        assert (tmp_path / name).stat().st_size > 1000
    assert {"mass_matrix.png", "trajectories.png", "convergence.png", "conservation.png", "example1.png",
            "example2.png", "integrators.png"} <= set(data["figures"])


@pytest.mark.parametrize("module", ["f3r_validate", "f3r_env.validate"])
def test_both_names_of_the_validate_command_run_it(module):
    """``python -m f3r_validate`` and its old name ``python -m f3r_env.validate`` are one command;
    each names itself in its one-line refusal."""
    result = subprocess.run([sys.executable, "-m", module, "--states", "0"], capture_output=True, text=True,
                            timeout=HANG_GUARD, cwd=Path(__file__).parent.parent)
    assert result.returncode == 2, result.stderr
    assert result.stderr.startswith(f"python -m {module}: error:") and "--states" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_reference_defaults_are_the_packages_defaults():
    """The reference restates the seed's values so it can stand alone; they must not drift."""
    from f3r_env import Params

    assert ref.ReferenceParams() == ref.ReferenceParams.from_params(Params())


@pytest.mark.parametrize("args, named", [(["--states", "0"], "--states"), (["--duration", "nan"], "--duration"),
                                         (["--conservation-duration", "-1"], "--conservation-duration"),
                                         (["--out", "x", "--reference"], "--reference")])
def test_validate_command_refuses_bad_options_in_one_line(args, named, capsys):
    with pytest.raises(SystemExit) as exit_info:
        val.main(args)
    assert exit_info.value.code == 2
    message = capsys.readouterr().err.strip()
    assert named in message and len(message.splitlines()) == 1


def test_validate_command_refuses_an_output_path_that_is_a_file(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert val.main(["--out", str(blocker / "sub")]) == 2
    assert "error" in capsys.readouterr().err
    assert val.DEFAULT_OUT == Path("runs") / "validation"

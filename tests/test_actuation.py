"""The actuator models (f3r_env.actuation): command delay, torque saturation and scale (the torque
MuJoCo applies, from qfrc_actuator), viscous and Coulomb friction (MuJoCo's damping and
frictionloss), configs and randomisation."""

import math

import mujoco
import numpy as np
import pytest
from _randomised import draws_cover_ranges  # tests/_randomised.py: pytest puts tests/ on sys.path

from f3r_env import Params
from f3r_env.actuation import ACTUATION_PRESETS, REALISTIC_RANDOMISATION, ActuationConfig, Actuator, actuation_config
from f3r_env.model import JOINTS, build_model

LIMITS = np.array(Params().torque_limits)


def model_and_data(params=None):
    model = build_model(params)
    return model, mujoco.MjData(model)


def joint_dofs(model):
    return [int(model.joint(name).dofadr[0]) for name in JOINTS]


def applied_torque(model, data, ctrl):
    """The joint torques MuJoCo applies for ``ctrl`` (qfrc_actuator at the joints)."""
    data.ctrl[:] = ctrl
    mujoco.mj_forward(model, data)
    return data.qfrc_actuator[joint_dofs(model)].copy()


# -- delay ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("delay", [0, 1, 3])
def test_command_delay_is_a_fifo_of_whole_control_steps(delay):
    actuator = Actuator(ActuationConfig.ideal(delay_steps=delay))
    actuator.reset(np.random.default_rng(0))
    commands = [(0.1 * k, -0.05 * k, 0.02 * k) for k in range(1, 11)]
    delivered = [actuator.command(*c) for c in commands]
    assert delivered[:delay] == [(0.0, 0.0, 0.0)] * delay  # nothing arrives before the first command
    assert delivered[delay:] == commands[:len(commands) - delay]


def test_reset_empties_the_delay_line():
    actuator = Actuator(ActuationConfig.ideal(delay_steps=2))
    rng = np.random.default_rng(0)
    actuator.reset(rng)
    for _ in range(3):
        actuator.command(1.0, 1.0, 1.0)
    actuator.reset(rng)
    assert actuator.command(0.5, 0.5, 0.5) == (0.0, 0.0, 0.0)


def test_a_delayed_step_change_reaches_mujoco_exactly_n_steps_later():
    model, data = model_and_data()
    actuator = Actuator(ActuationConfig.ideal(delay_steps=2))
    actuator.reset(np.random.default_rng(0))
    torques = [applied_torque(model, data, actuator.command(*(0.5, 0.0, 0.0) if k >= 3 else (0.0, 0.0, 0.0)))
               for k in range(8)]
    assert [t[0] for t in torques] == [0.0] * 5 + [0.5 * LIMITS[0]] * 3


# -- saturation and scale ----------------------------------------------------------------------------

def test_saturation_and_scale_as_mujoco_applies_them():
    model, data = model_and_data()
    config = ActuationConfig.ideal(torque_saturation=(0.5, 0.8, 1.0), torque_scale=(1.2, 0.9, 1.5))
    actuator = Actuator(config)
    actuator.reset(np.random.default_rng(0))
    for command in [(0.1, 0.2, 0.3), (0.3, -0.5, -0.4), (1.0, -1.0, 1.0), (-0.45, 0.95, -0.7)]:
        expected = np.clip(np.array(config.torque_scale) * command, -np.array(config.torque_saturation),
                           config.torque_saturation) * LIMITS
        torque = applied_torque(model, data, actuator.command(*command))
        assert torque == pytest.approx(expected, rel=1e-12, abs=1e-15)
        assert np.all(np.abs(torque) <= np.array(config.torque_saturation) * LIMITS + 1e-15)


def test_a_full_command_saturates_below_the_nominal_limit():
    model, data = model_and_data()
    actuator = Actuator(ActuationConfig.ideal(torque_saturation=(0.6, 0.6, 0.6)))
    actuator.reset(np.random.default_rng(0))
    assert applied_torque(model, data, actuator.command(1.0, -1.0, 1.0)) == pytest.approx(
        [0.6 * LIMITS[0], -0.6 * LIMITS[1], 0.6 * LIMITS[2]])
    # below the saturation a command passes unchanged
    assert applied_torque(model, data, actuator.command(0.3, -0.2, 0.1)) == pytest.approx(
        [0.3 * LIMITS[0], -0.2 * LIMITS[1], 0.1 * LIMITS[2]])


def test_the_ideal_actuator_passes_the_command_exactly():
    actuator = Actuator(ActuationConfig.ideal())
    actuator.reset(np.random.default_rng(0))
    for command in [(0.123456789, -1.0, 1.0), (0.0, 1e-300, -0.7)]:
        assert actuator.command(*command) == command


# -- friction ------------------------------------------------------------------------------------------

def test_viscous_friction_adds_to_the_joint_damping_as_a_passive_force():
    params = Params(joint_damping=(0.003, 0.0, 0.001))
    model, data = model_and_data(params)
    actuator = Actuator(ActuationConfig.ideal(viscous_friction=(0.01, 0.02, 0.004)))
    actuator.reset(np.random.default_rng(0))
    dofs = joint_dofs(model)
    actuator.apply_friction(model, dofs, params.joint_damping)
    assert model.dof_damping[dofs] == pytest.approx([0.013, 0.02, 0.005])
    data.qvel[dofs] = (0.5, -1.0, 2.0)
    mujoco.mj_forward(model, data)
    expected = -np.array([0.013, 0.02, 0.005]) * (0.5, -1.0, 2.0)
    assert data.qfrc_damper[dofs] == pytest.approx(expected, rel=1e-12)
    assert data.qfrc_passive[dofs] == pytest.approx(expected, rel=1e-12)  # no springs here
    assert np.all(data.qfrc_damper[:6] == 0.0)  # the base has none


def _frictionloss_forces(model, data):
    """Per joint dof: the frictionloss constraint force MuJoCo computed (0 where it has no row)."""
    forces = dict.fromkeys(joint_dofs(model), 0.0)
    for row in range(data.nefc):
        if data.efc_type[row] == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF:
            forces[int(data.efc_id[row])] = float(data.efc_force[row])
    return np.array(list(forces.values()))


def test_coulomb_friction_opposes_a_sliding_joint_with_its_full_value():
    model, data = model_and_data()
    coulomb = (0.02, 0.03, 0.002)
    actuator = Actuator(ActuationConfig.ideal(coulomb_friction=coulomb))
    actuator.reset(np.random.default_rng(0))
    dofs = joint_dofs(model)
    actuator.apply_friction(model, dofs, Params().joint_damping)
    assert model.dof_frictionloss[dofs] == pytest.approx(coulomb)
    data.qvel[dofs] = (2.0, -3.0, 5.0)  # fast enough to slide on every joint
    mujoco.mj_forward(model, data)
    forces = _frictionloss_forces(model, data)
    assert forces == pytest.approx(-np.array(coulomb) * np.sign([2.0, -3.0, 5.0]), rel=1e-6)
    assert data.qfrc_constraint[dofs] == pytest.approx(forces, rel=1e-9)


def _displacement_after(torque_fraction, coulomb, seconds=1.0):
    model, data = model_and_data()
    actuator = Actuator(ActuationConfig.ideal(coulomb_friction=(coulomb, 0.0, 0.0)))
    actuator.reset(np.random.default_rng(0))
    actuator.apply_friction(model, joint_dofs(model), Params().joint_damping)
    data.ctrl[:] = actuator.command(torque_fraction, 0.0, 0.0)
    mujoco.mj_step(model, data, round(seconds / model.opt.timestep))
    return abs(float(data.qpos[7]))


def test_coulomb_friction_holds_a_joint_below_the_friction_torque_and_slips_above():
    coulomb = 0.05  # N m, on joint 1 (limit 1 N m)
    free = _displacement_after(0.02, 0.0)
    held = _displacement_after(0.02, coulomb)  # 0.02 N m < 0.05 N m: stiction
    slipping = _displacement_after(0.10, coulomb)  # 0.10 N m: slides with 0.05 N m net
    assert held < 5e-3 * free  # MuJoCo's soft constraint creeps, by about 2e-3 of the free motion
    assert slipping == pytest.approx(_displacement_after(0.05, 0.0), rel=0.05)  # moves as under the net torque


# -- presets, randomisation, validation --------------------------------------------------------------

def test_realistic_defaults():
    config = ACTUATION_PRESETS["realistic"]
    assert config == ActuationConfig()
    assert config.delay_steps == 1 and config.torque_saturation == (0.9, 0.9, 0.9)
    assert np.array(config.coulomb_friction) == pytest.approx(0.02 * LIMITS)


def test_keyword_forms():
    assert actuation_config(None) is None
    assert actuation_config("realistic") == ActuationConfig()
    assert actuation_config({"delay_steps": 2}).delay_steps == 2
    with pytest.raises(ValueError, match="actuation must be None, one of"):
        actuation_config("perfect")


def test_randomisation_draws_every_range_reproducibly():
    config = ACTUATION_PRESETS["realistic-randomised"]
    draws = draws_cover_ranges(config, repeat_seed=11)
    assert {draw.delay_steps for draw in draws} == {0, 1, 2}
    per_joint = np.array([draw.torque_scale for draw in draws])
    assert abs(np.corrcoef(per_joint.T)[0, 1]) < 0.25  # each joint drawn on its own
    assert config.highest_viscous_friction() == pytest.approx(REALISTIC_RANDOMISATION["viscous_friction"][1])


def test_actuator_reset_draws_its_episode_from_the_generator():
    actuator = Actuator(ACTUATION_PRESETS["realistic-randomised"])
    episodes = [actuator.reset(np.random.default_rng(seed)) for seed in (3, 4, 3)]
    assert episodes[0] == episodes[2] != episodes[1]
    assert actuator.episode == episodes[2]


def test_state_round_trip_continues_identically():
    actuator = Actuator(ActuationConfig(delay_steps=3))
    actuator.reset(np.random.default_rng(0))
    for k in range(4):
        actuator.command(0.1 * k, 0.0, -0.1 * k)
    other = Actuator(ActuationConfig(delay_steps=3))
    other.set_state(actuator.get_state())
    commands = [(0.2, 0.3, -0.4), (0.5, -0.6, 0.7)] * 3
    assert [other.command(*c) for c in commands] == [actuator.command(*c) for c in commands]


@pytest.mark.parametrize("changes, message", [
    ({"torque_saturation": (1.1, 1.0, 1.0)}, r"torque_saturation\[0\] must be in \(0.0, 1.0\]"),
    ({"torque_saturation": (0.5, 0.0, 0.5)}, r"torque_saturation\[1\] must be in \(0.0, 1.0\]"),
    ({"torque_scale": (1.0, 1.0, -0.1)}, r"torque_scale\[2\] must be in \(0.0, 2.0\]"),
    ({"delay_steps": -1}, r"delay_steps must be an integer in \[0, 100\]"),
    ({"delay_steps": 0.5}, r"delay_steps must be an integer in \[0, 100\]"),
    ({"viscous_friction": (-0.01, 0.0, 0.0)}, r"viscous_friction\[0\] must be in \[0.0, 10.0\]"),
    ({"coulomb_friction": (0.0, math.nan, 0.0)}, r"coulomb_friction\[1\] must be finite"),
    ({"coulomb_friction": (0.0, 0.0)}, r"coulomb_friction must have shape \(3,\)"),
    ({"randomise": {"torque_saturation": (0.5, 1.2)}}, r"torque_saturation.*must be in \(0.0, 1.0\]"),
    ({"randomise": {"delay_steps": (2, 1)}}, r"low <= high"),
    ({"randomise": {"torque_limits": (0.5, 1.0)}}, r"cannot randomise ActuationConfig.torque_limits"),
])
def test_bad_values_raise_naming_the_keyword_and_its_range(changes, message):
    with pytest.raises(ValueError, match=message):
        ActuationConfig(**changes)


# ---------------------------------------------------------------------------------------------
# actuation: the config stores its checked values, the ranges and the messages name their owner


def test_actuation_config_stores_each_checked_value():
    """Every field is stored as its check returns it (floats in tuples, a plain int), not as given."""
    from f3r_env.actuation import ActuationConfig

    config = ActuationConfig.ideal(delay_steps=np.int64(2), torque_saturation=[0.5, 0.6, 0.7],
                                   torque_scale=np.array([1.1, 0.9, 1.0]), viscous_friction=[0, 1, 2],
                                   coulomb_friction=[3, 0, 1])
    assert type(config.delay_steps) is int and config.delay_steps == 2
    for name, value in (("torque_saturation", (0.5, 0.6, 0.7)), ("torque_scale", (1.1, 0.9, 1.0)),
                        ("viscous_friction", (0.0, 1.0, 2.0)), ("coulomb_friction", (3.0, 0.0, 1.0))):
        stored = getattr(config, name)
        assert type(stored) is tuple and stored == value and all(type(x) is float for x in stored), name
    ranged = ActuationConfig.ideal(randomise={"delay_steps": [0, 2]})
    assert ranged.randomise == (("delay_steps", 0, 2),)  # checked and stored as (name, low, high)


def test_actuation_config_coulomb_friction_range_and_owner_in_messages():
    from f3r_env.actuation import ActuationConfig

    assert ActuationConfig.ideal(coulomb_friction=(100.0, 0.0, 0.0)).coulomb_friction[0] == 100.0
    for bad in (-0.1, 100.5):
        with pytest.raises(ValueError, match=r"coulomb_friction\[0\] must be in \[0.0, 100.0\]"):
            ActuationConfig.ideal(coulomb_friction=(bad, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"ActuationConfig\.randomise must be a mapping"):
        ActuationConfig.ideal(randomise=5)


def test_ideal_actuation_has_no_friction_and_an_actuator_starts_without_ranges():
    from f3r_env.actuation import ActuationConfig, Actuator

    ideal = ActuationConfig.ideal()
    assert ideal.viscous_friction == ideal.coulomb_friction == (0.0, 0.0, 0.0)
    actuator = Actuator(ActuationConfig.ideal(randomise={"delay_steps": (0, 2)}))
    assert actuator.episode.randomise == ()  # before reset: the config's own values, no ranges

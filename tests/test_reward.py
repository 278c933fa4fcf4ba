"""The reward's one definition (``Floating3REnv._get_rew``: the reward and its named terms) and the
Observer's named quantities (``f3r_env.observation.Quantities``)."""

import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the ids)
from f3r_env import Params
from f3r_env.env import REWARD_TERMS
from f3r_env.observation import QUANTITIES, Observer, Quantities

ALL_TERMS_ON = dict(precision_weight=0.7, precision_scale_deg=2.0, sight_rate_cost_weight=0.05, sight_rate_limit=10.0,
                    pointing_weight=1.3, ctrl_cost_weight=0.02)


@pytest.mark.parametrize("env_id", ["Floating3R-v0", "Floating3R-v1", "Floating3RCamera-v0"])
def test_the_reward_is_its_named_terms_summed_in_order(env_id):
    env = gymnasium.make(env_id, **ALL_TERMS_ON)
    _, info = env.reset(seed=3)
    assert [info[name] for name in REWARD_TERMS] == [0.0] * 4
    rng = np.random.default_rng(3)
    for _ in range(20):
        action = rng.uniform(-1.5, 1.5, 3)
        _, reward, _, _, info = env.step(action)
        pointing, ctrl, precision, sight_rate = (info[name] for name in REWARD_TERMS)
        assert reward == ((pointing + ctrl) + precision) + sight_rate  # bit for bit, in REWARD_TERMS' order
        clipped = np.clip(action, -1, 1)
        assert ctrl == pytest.approx(-0.02 * float(clipped @ clipped), rel=1e-12)
        angle = info["pointing_angle"]
        assert pointing == pytest.approx(-1.3 * 2 * (1 - math.cos(angle)), rel=1e-9, abs=1e-15)
        assert precision == pytest.approx(0.7 * (math.exp(-(angle / math.radians(2.0)) ** 2) - 1), abs=1e-12)
        assert -0.05 * 10.0 ** 2 <= sight_rate <= 0.0


def test_the_reward_function_gives_the_terms_of_its_arguments():
    env = gymnasium.make("Floating3R-v0", precision_weight=0.5, precision_scale_deg=1.0).unwrapped
    env.reset(seed=0)
    angle = math.radians(1.0)
    reward, terms = env._get_rew(2 * (1 - math.cos(angle)), angle, 2.0)
    assert tuple(terms) == REWARD_TERMS
    assert terms["reward_precision"] == pytest.approx(0.5 * (math.exp(-1.0) - 1.0), rel=1e-12)
    assert terms["reward_ctrl"] == -0.01 * 2.0
    assert terms["reward_sight_rate"] == 0.0  # off in v0
    assert reward == sum(terms.values())


def test_a_diverged_step_earns_the_worst_of_each_term_and_the_sight_rate_of_the_last_observation():
    params = Params(torque_limits=(1e9, 1e9, 1e9), link_inertias=((1e-9,) * 3,) * 3, link_masses=(1e-6,) * 3)
    env = gymnasium.make("Floating3R-v0", params=params, precision_weight=0.5, pointing_weight=2.0,
                         ctrl_cost_weight=0.1, sight_rate_cost_weight=0.01, sight_rate_limit=3.0)
    obs, _ = env.reset(seed=0)
    for _ in range(500):
        previous = obs
        obs, reward, terminated, _, info = env.step(np.ones(3))
        if terminated:
            break
    assert terminated and info["diverged"]
    assert np.array_equal(obs, previous)  # the last healthy observation, returned again
    assert info["reward_pointing"] == -4.0 * 2.0 and info["reward_ctrl"] == -3.0 * 0.1
    assert info["reward_precision"] == -0.5
    rate = previous[3:6].astype(np.float64)
    assert info["reward_sight_rate"] == -0.01 * min(float(rate @ rate), 9.0)
    assert reward == sum(info[name] for name in REWARD_TERMS)
    _, again, terminated, _, info_again = env.step(np.zeros(3))  # until reset: the same result
    assert terminated and again == reward and info_again["reward_sight_rate"] == info["reward_sight_rate"]


def test_the_observer_returns_named_quantities_that_agree_with_info():
    env = gymnasium.make("Floating3R-v0").unwrapped
    _, info = env.reset(seed=5)
    observer = Observer(env.model, env.data, env.camera_site_id, np.concatenate([env.target_position, np.zeros(3)]),
                        np.zeros(18, dtype=np.float32))
    quantities = observer.observe()
    assert isinstance(quantities, Quantities) and Quantities._fields == QUANTITIES
    assert (quantities.e1, quantities.e2, quantities.e3) == tuple(info["target_in_camera"])
    assert (quantities.error1, quantities.error2) == (info["error1"], info["error2"])
    assert quantities.pointing_angle == info["pointing_angle"]
    assert quantities.u3 == pytest.approx(math.cos(quantities.pointing_angle), abs=1e-12)
    assert quantities.pointing_cost == pytest.approx(2 * (1 - quantities.u3), abs=1e-12)
    assert math.hypot(quantities.u1, quantities.u2, quantities.u3) == pytest.approx(1.0, abs=1e-12)

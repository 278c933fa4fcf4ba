"""The predictive pointing law (agents.predictive): its Kalman filter, its latency compensation on
a synthetic image point, its memory, its refusals, and closed-loop episodes on the camera arm.
Seeds come from f3r_env.seeds.TUNING (10_000+), never the held-out or the benchmark's."""

import math

import gymnasium
import numpy as np
import pytest

import f3r_env  # noqa: F401  (registers the envs)
from agents.predictive import PredictivePointing, TargetFilter, frame_steps
from f3r_eval.seeds import TUNING

RATE = np.array([0.05, -0.03])  # the synthetic image point's constant rate [1/s]
START = np.array([0.02, 0.01])


def _schedule(frame_rate=30.0, latency=1, ctrl_dt=0.02, steps=150):
    """(step, exposure step) of each delivery of the camera's frame schedule (f3r_env.sensing)."""
    spf = frame_steps(frame_rate, ctrl_dt)
    exposure = [math.ceil(j * spf - 1e-9) for j in range(steps + latency + 1)]
    return [(exposure[j + latency], exposure[j]) for j in range(steps) if exposure[j + latency] < steps]


def test_the_filter_recovers_position_and_rate_of_a_constant_velocity_point_from_late_noisy_frames():
    """Frames of a point moving at a constant rate, exposed at 30 frames/s and fused at their exposure
    times: the estimate at the exposure of the last and its extrapolation to the delivery time (one
    frame later) match the true point and rate."""
    rng = np.random.default_rng(0)
    sigma = 1e-3
    kalman = TargetFilter(sigma, q=1e-3)
    dt = 0.02
    schedule = _schedule(steps=150)
    for _, exposed in schedule:
        t = exposed * dt
        kalman.update(t, START + RATE * t + sigma * rng.standard_normal(2))
    now = schedule[-1][0] * dt  # the last frame's delivery
    assert now > kalman.t
    x = kalman.predicted(now)
    np.testing.assert_allclose(x[1], RATE, atol=0.01)
    np.testing.assert_allclose(x[0], START + RATE * now, atol=1.5e-3)
    late = START + RATE * kalman.t  # what the delivered frame shows: the exposure's point
    assert np.linalg.norm(x[0] - (START + RATE * now)) < np.linalg.norm(late - (START + RATE * now))
    assert kalman.P[0, 0] < sigma ** 2  # fused: better than one frame


def _rate_error(kalman, motion, frames=200, sigma=1e-3):
    """RMS error of the filter's rate over frames 60.. of a point following ``motion(t) -> (point,
    rate)`` at 30 frames/s with noise ``sigma``, and the mean probability of the IMM's
    constant-velocity model (None for a single model)."""
    rng = np.random.default_rng(1)
    errors, still = [], []
    for j in range(frames):
        t = math.ceil(j * frame_steps(30.0, 0.02) - 1e-9) * 0.02
        point, rate = motion(t)
        kalman.update(t, point + sigma * rng.standard_normal(2))
        if j >= 60:
            errors.append(np.linalg.norm(kalman.x[1] - rate))
            still.append(getattr(kalman, "probabilities", [np.nan])[0])
    return math.sqrt(np.mean(np.square(errors))), float(np.mean(still))


def test_the_imm_follows_a_turning_point_as_the_acceleration_model_and_a_steady_one_as_the_velocity_model():
    from agents.predictive import ManoeuvreFilter

    def circle(t, w=3.0, a=0.1):  # the circular target's apparent path at 0.3 rad/s
        return a * np.array([math.cos(w * t), math.sin(w * t)]), a * w * np.array([-math.sin(w * t), math.cos(w * t)])

    def line(t):
        return START + RATE * t, RATE

    cv = _rate_error(TargetFilter(1e-3, 1e-3), circle)[0]
    ca = _rate_error(TargetFilter(1e-3, 1.0, order=3), circle)[0]
    imm, still = _rate_error(ManoeuvreFilter(1e-3, 1e-3, 1.0), circle)
    assert imm < 0.5 * cv and imm < 1.5 * ca and still < 0.5  # turning: the acceleration model
    cv = _rate_error(TargetFilter(1e-3, 1e-3), line)[0]
    ca = _rate_error(TargetFilter(1e-3, 1.0, order=3), line)[0]
    imm, still = _rate_error(ManoeuvreFilter(1e-3, 1e-3, 1.0), line)
    assert imm < 1.5 * cv and imm < ca and still > 0.5  # steady: the velocity model


def test_the_filter_refuses_bad_settings_and_going_back_in_time():
    with pytest.raises(ValueError, match="order"):
        TargetFilter(1e-3, 1.0, order=4)
    with pytest.raises(ValueError, match="measurement_std"):
        TargetFilter(0.0, 1.0)
    with pytest.raises(ValueError, match="q"):
        TargetFilter(1e-3, -1.0)
    kalman = TargetFilter(1e-3, 1.0)
    with pytest.raises(RuntimeError):
        kalman.predicted(0.0)
    kalman.update(1.0, (0.0, 0.0))
    with pytest.raises(ValueError, match="back"):
        kalman.propagate(0.5)


def test_the_filter_restarts_at_a_measurement_far_outside_its_gate():
    kalman = TargetFilter(1e-3, 1e-3)
    for j in range(10):
        assert kalman.update(j / 30, (0.0, 0.0), gate_sigma=10.0, gate=0.05) is (j > 0)
    assert not kalman.update(10 / 30, (0.3, 0.0), gate_sigma=10.0, gate=0.05)  # restarted there
    np.testing.assert_allclose(kalman.x[0], (0.3, 0.0))
    np.testing.assert_allclose(kalman.x[1], 0.0)


def _synthetic(agent, frame_rate=30.0, latency=1, steps=150, rate=RATE):
    """Feed ``agent`` sensed observations of a still camera (fixed encoder angles, gyro 0) whose
    camera delivers a point moving at ``rate`` on the frame schedule, one frame late, held between
    frames; returns the memory after the last step and that step's true image point."""
    ctrl_dt = agent.ctrl_dt
    deliveries = dict(_schedule(frame_rate, latency, ctrl_dt, steps))
    angles = np.array([0.3, 1.2, -0.4])
    obs = np.zeros(17)
    obs[5:8], obs[8:11] = np.sin(angles), np.cos(angles)
    state = None
    for n in range(steps):
        if n in deliveries:
            t = deliveries[n] * ctrl_dt
            point = START + rate * t
            obs[0], obs[1:3], obs[3:5] = 1.0, point, rate
        action, state = agent.predict(obs.copy(), state, n == 0)
        assert action.shape == (3,) and action.dtype == np.float32
        assert np.isfinite(action).all() and np.abs(action).max() <= 1.0
    return state, START + rate * (steps - 1) * ctrl_dt


@pytest.mark.parametrize("frame_rate, latency", [(30.0, 1), (10.0, 1), (30.0, 3)])
def test_the_agent_predicts_the_current_image_point_through_the_latency(frame_rate, latency):
    """The agent's filtered line of sight at the current step is the point now, not the late one the
    camera holds (up to 100 ms old here): it compensates the latency and the frame timing."""
    agent = PredictivePointing()
    agent._configure(agent.camera.replace(frame_rate=frame_rate, latency_frames=latency, centroid_noise_px=0.0,
                                          quantisation_px=0.0), agent.encoders, 1, 0.02)
    state, truth = _synthetic(agent, frame_rate, latency)
    sight = state.prediction["now"]
    point = sight[:2] / sight[2]
    held = START + RATE * state.seen_step * agent.ctrl_dt  # the last delivered frame's point
    lag = np.linalg.norm(held - truth)
    assert lag > 0.002  # the latency is visible
    assert np.linalg.norm(point - truth) < 0.1 * lag
    np.testing.assert_allclose(state.prediction["rate"], RATE, atol=0.005)


def test_the_agent_holds_until_the_first_frame_can_arrive_then_tracks():
    agent = PredictivePointing()
    obs = np.zeros(17)
    obs[8:11] = 1.0  # cos of zero angles
    _, state = agent.predict(obs, None, True)
    assert state.search is None and not state.filter.initialised  # frame 0 not delivered yet: hold
    obs[0], obs[1:3] = 1.0, (0.01, 0.0)
    for _ in range(3):
        _, state = agent.predict(obs, state, False)
    assert state.filter.initialised and state.search is None


def test_memory_is_dropped_at_an_episode_start_and_the_callers_state_is_not_written():
    env = gymnasium.make("Floating3RCamera-v0", max_initial_pointing_error_deg=25.0)
    agent = PredictivePointing()
    observation, _ = env.reset(seed=TUNING[700])
    agent.reset(env)
    state = None
    for step in range(12):
        action, state = agent.predict(observation, state, step == 0)
        observation, *_ = env.step(action)
    env.close()
    assert state.filter.initialised and state.step == 12
    fresh = PredictivePointing()
    fresh.reset(env)
    started, new = agent.predict(observation, state, True)
    np.testing.assert_array_equal(started, fresh.predict(observation, None, True)[0])
    assert new.step == 1 and state.step == 12  # a new memory; the one passed in is untouched
    np.testing.assert_array_equal(agent.predict(observation, state, np.array([True]))[0], started)  # SB3's flags
    carried = agent.predict(observation, state, False)[0]
    assert not np.array_equal(carried, started)  # the memory matters
    np.testing.assert_array_equal(agent.predict(observation, state, False)[0], carried)  # deterministic
    assert state.step == 12


@pytest.mark.parametrize("shape", [(16,), (19,), (2, 17), (1, 17), ()])
def test_wrong_observation_sizes_are_refused(shape):
    agent = PredictivePointing()
    with pytest.raises(ValueError, match=r"observation must have 18 \(ideal\) or 17 \(sensed\) values"):
        agent.predict(np.zeros(shape))


def test_a_non_finite_observation_and_bad_gains_are_refused():
    agent = PredictivePointing()
    obs = np.zeros(17)
    obs[3] = np.nan
    with pytest.raises(ValueError, match="finite"):
        agent.predict(obs)
    for name in ("k", "k_i", "q"):
        with pytest.raises(ValueError, match=name):
            PredictivePointing(**{name: -1.0})
    for name in ("q_turn", "switch"):
        with pytest.raises(ValueError, match=name):
            PredictivePointing(**{name: -1.0})
    with pytest.raises(ValueError, match="model"):
        PredictivePointing(model="kalman")


def test_on_the_ideal_observation_it_is_the_proportional_law():
    from agents.proportional import ProportionalPointing

    env = gymnasium.make("Floating3R-v0")
    observation, _ = env.reset(seed=TUNING[700])
    agent, proportional = PredictivePointing(), ProportionalPointing()
    agent.reset(env)
    proportional.reset(env)
    a, state = agent.predict(observation, None, True)
    b, reference = proportional.predict(observation, None, True)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(state, reference)
    env.close()


def test_the_benchmark_offers_it_by_name_outside_the_default_and_all_sets():
    from f3r_bench.config import AGENT_SETS, KNOWN_AGENTS, parse_agents

    assert parse_agents(["predictive"]) == [("predictive", "agents.predictive:searching_predictive")]
    assert "predictive" in KNOWN_AGENTS
    assert "predictive" not in AGENT_SETS["default"] and "predictive" not in AGENT_SETS["all"]
    agent = __import__("agents").load_agent(KNOWN_AGENTS["predictive"])
    assert agent.name == "predictive" and agent.privileged is False


def _episodes(seeds, **env_kwargs):
    from agents.evaluation import record_episode

    env = gymnasium.make("Floating3RCamera-v0", max_initial_pointing_error_deg=25.0, **env_kwargs)
    agent = PredictivePointing()
    try:
        return [record_episode(agent, env, seed) for seed in seeds]
    finally:
        env.close()


def test_closed_loop_in_view_episodes_converge_deterministically():
    """Three in-view episodes on the realistic arm succeed (below 0.5 deg over the last second),
    and an episode run again is the same to the bit (about 2 s)."""
    seeds = TUNING[700:703]
    episodes = _episodes(seeds)
    for episode in episodes:
        final, success, _, _ = episode.pointing_metrics()
        assert episode.completed and success, (episode.seed, final)
        assert final < 0.5
        assert np.all(np.isfinite(episode.angle_deg))
    again = _episodes(seeds[:1])[0]
    np.testing.assert_array_equal(again.angle_deg, episodes[0].angle_deg)


def test_closed_loop_episodes_converge_with_a_slow_camera():
    """At 10 frames/s, one frame late (100 ms), where the proportional law mostly fails (about 1 s)."""
    for episode in _episodes(TUNING[700:703], sensing={"camera": {"frame_rate": 10.0}}):
        final, success, _, _ = episode.pointing_metrics()
        assert success, (episode.seed, final)


def test_the_default_settings_are_the_committed_tuning_choice():
    """agents.predictive.TUNED (the agent's defaults) is what scripts/tune_predictive.py chose in the
    committed results/classical/predictive_tuning.json, on tuning seeds, and the comparison there ran
    on held-out seeds."""
    import json
    from pathlib import Path

    from f3r_bench.compare import mcnemar_p
    from f3r_eval.seeds import HELD_OUT

    data = json.loads((Path(__file__).resolve().parent.parent / "results" / "classical" /
                       "predictive_tuning.json").read_text())
    chosen = data["tuning"]["predictive"]["chosen"]
    agent = PredictivePointing()
    assert {name: getattr(agent, name) for name in chosen} == chosen
    first, last = data["tuning"]["seeds"]
    assert first in TUNING and last in TUNING
    first, last = data["comparison"]["seeds"]
    assert first in HELD_OUT and last in HELD_OUT
    for condition in data["comparison"]["conditions"].values():
        pair = condition["comparisons"]["predictive vs proportional"]
        assert pair["mcnemar_p"] == mcnemar_p(pair["a_only"], pair["b_only"])

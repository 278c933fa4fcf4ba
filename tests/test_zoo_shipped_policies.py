"""The shipped zoo-trained policies (agents/policies/zoo_ppo_torque, zoo_ppo_joint_rate of the v0 ids;
zoo_ppo_camera_rate_v1 and the other v1 ones) as agents:
they load and act; ZooAgent's FineSight is the env wrapper's, value for value; its realisation of a
joint-rate run's command is the env servo's law (the same float32 torque where the observation's
joint rates are the simulator's; otherwise apart by the gain times the rates' rounding plus a float32
ulp: the ideal observation rounds them to float32); the policies succeed on held-out seeds at the order of their records; the
batched predict is the single one per row; the search wrappers run them on the camera sensor. A
camera-rate run's commands become torques through the env's own CameraRateServo, agent-side: the
agent on the torque env and the policy inside Floating3RCameraRate-v1 give the same trajectory, bit
for bit; each v1 policy's record holds its held-out row of results/outside_clients.json and its
per-seed outcomes, which a re-evaluation of a few held-out seeds reproduces. The earlier default
PPO (the earlier f3r_train's ppo_floating3r.zip), converted to the zoo's layout (agents/policies/ppo_v0:
FineSight then KeepObservation), acts through ZooAgent as the removed agents.ppo.PPOAgent did (its
recorded actions, tests/ppo_v0_reference.npz), bit for bit, plain and through the search on the camera."""

from __future__ import annotations

import hashlib
import json
import shutil
import zipfile
from pathlib import Path

import gymnasium
import numpy as np
import pytest
import yaml

import f3r_env  # noqa: F401  (registers the envs)
from agents.search import Searching, _merge_state, outside_view_target, searching_zoo_joint_rate, searching_zoo_torque
from agents.zoo import (
    CAMERA_RATE_MODEL,
    DEFAULT_CAMERA_RATE_V1_POLICY,
    DEFAULT_JOINT_RATE_POLICY,
    DEFAULT_JOINT_RATE_V1_POLICY,
    DEFAULT_PPO_V0_POLICY,
    DEFAULT_TORQUE_POLICY,
    DEFAULT_TORQUE_V1_POLICY,
    MODEL_FREE,
    ZooAgent,
    camera_rate_agent,
    joint_rate_agent,
    joint_rate_v1_agent,
    ppo_v0_agent,
    searching_ppo_v0,
    searching_zoo_camera_rate,
    servo_torque,
    torque_agent,
    torque_v1_agent,
)
from f3r_env.interfaces import (
    JOINT_RATE_ID,
    MAX_CAMERA_RATE,
    MAX_JOINT_RATE,
    SERVO_GAIN,
    CameraRateServo,
    FineSight,
    JointRateServo,
    KeepObservation,
)
from f3r_eval import seeds

pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed")

POLICIES = Path(__file__).resolve().parents[1] / "agents" / "policies"
HELD_OUT = list(seeds.HELD_OUT)


@pytest.fixture(scope="module")
def torque():
    return torque_agent()


@pytest.fixture(scope="module")
def joint_rate():
    return joint_rate_agent()


@pytest.fixture(scope="module")
def camera_rate():
    return camera_rate_agent()


def _servo(env) -> JointRateServo:
    while not isinstance(env, JointRateServo):
        env = env.env
    return env


def _zoo_pipeline(agent: ZooAgent, env_id: str):
    """The zoo's own way: the env (``env_id``) with the run's FineSight wrapper, the run's
    VecNormalize statistics, the model's deterministic action given to that env."""
    env = FineSight(gymnasium.make(env_id), **_fine_sight_kwargs(agent))

    def act(observation):
        seen = agent.normalizer.normalize_obs(observation[None])
        action, _ = agent.model.predict(seen.astype(np.float32), deterministic=True)
        return action[0]

    return env, act


def _fine_sight_kwargs(agent: ZooAgent) -> dict:
    config = yaml.load((agent.run_dir / "config.yml").read_text(), Loader=yaml.UnsafeLoader)  # noqa: S506 (our file)
    wrappers = dict(config)["env_wrapper"]
    (kwargs,) = [item["f3r_env.interfaces.FineSight"] for item in wrappers
                 if isinstance(item, dict) and "f3r_env.interfaces.FineSight" in item]
    return kwargs


@pytest.mark.parametrize("factory, path, env_id, name", [
    (torque_agent, DEFAULT_TORQUE_POLICY, "Floating3R-v0", "zoo-ppo-torque"),
    (joint_rate_agent, DEFAULT_JOINT_RATE_POLICY, JOINT_RATE_ID, "zoo-ppo-joint-rate")])
def test_the_shipped_policies_load_and_act(factory, path, env_id, name):
    agent = factory()
    assert agent.path == path and agent.name == name and agent.env_id == env_id
    assert agent.batched and not agent.privileged and agent.uses_model == MODEL_FREE == "none (model-free)"
    assert agent.observation_size == 18 and agent.fine_sight is not None and agent.normalizer is not None
    assert "observation only" in agent.reads and "18-value" in agent.reads
    if env_id == JOINT_RATE_ID:
        np.testing.assert_array_equal(agent.servo["servo_gain"], SERVO_GAIN)
        np.testing.assert_array_equal(agent.servo["max_joint_rate"], MAX_JOINT_RATE)
        assert "joint rate" in agent.interface
    else:
        assert agent.servo is None and agent.interface == "the env's action"
    env = gymnasium.make("Floating3R-v0")
    observation, _ = env.reset(seed=HELD_OUT[0])
    agent.reset(env)
    state = None
    for step in range(30):
        action, state = agent.predict(observation, state, step == 0)
        assert action.shape == (3,) and action.dtype == np.float32
        assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)
        observation, *_ = env.step(action)
    record = json.loads((POLICIES / f"{path.parent.name}.json").read_text())
    assert record["policy"] == str(path.relative_to(POLICIES.parents[1]))
    assert record["training_seed"] == 1 and record["privileged"] is False


def test_fine_sight_is_the_env_wrappers_value_for_value(torque):
    """What the policy sees is the zoo's FineSight then VecNormalize of the same observation, bit for bit."""
    env, _ = _zoo_pipeline(torque, "Floating3R-v0")
    wrapped, _ = env.reset(seed=HELD_OUT[1])
    observation = wrapped[:18].copy()
    rng = np.random.default_rng(0)
    for _ in range(40):
        seen, _ = torque.policy_observation(observation[None], None, np.array([True]))
        expected = torque.normalizer.normalize_obs(wrapped[None]).astype(np.float32)
        np.testing.assert_array_equal(seen, expected)
        wrapped, *_ = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
        observation = wrapped[:18].copy()
    assert torque.fine_sight.scale == pytest.approx(0.01)


def test_the_torque_policy_acts_as_in_the_zoos_wrappers(torque):
    """A whole episode: ZooAgent on the plain env and the zoo's pipeline (env-side FineSight) on its
    own env give the same actions and observations, bit for bit."""
    env, act = _zoo_pipeline(torque, "Floating3R-v0")
    mine = gymnasium.make("Floating3R-v0")
    theirs, _ = env.reset(seed=HELD_OUT[2])
    observation, _ = mine.reset(seed=HELD_OUT[2])
    torque.reset(mine)
    for step in range(500):
        np.testing.assert_array_equal(observation, theirs[:18])
        action, _ = torque.predict(observation, None, step == 0)
        np.testing.assert_array_equal(action, act(theirs))
        observation, _, terminated, truncated, _ = mine.step(action)
        theirs, _, done, cut, _ = env.step(act(theirs))
        if terminated or truncated:
            assert done or cut
            break


def test_the_joint_rate_realisation_is_the_env_servo_bit_for_bit(joint_rate):
    """ZooAgent on Floating3R-v0 against the zoo's pipeline on gymnasium.make("Floating3RJointRate-v0")
    for a whole episode, with the simulator's joint rates rounded to float32 after every step in
    both envs (so that the observation's rates are the simulator's exactly): the same torque as
    the env's JointRateServo applies, and the same trajectory, bit for bit."""
    env, act = _zoo_pipeline(joint_rate, JOINT_RATE_ID)
    servo = _servo(env)
    mine = gymnasium.make("Floating3R-v0")
    theirs, _ = env.reset(seed=HELD_OUT[3])
    observation, _ = mine.reset(seed=HELD_OUT[3])
    joint_rate.reset(mine)
    for data in (mine.unwrapped.data, env.unwrapped.data):
        data.qvel[6:9] = data.qvel[6:9].astype(np.float32)
    np.testing.assert_array_equal(mine.unwrapped.data.qvel, env.unwrapped.data.qvel)
    steps = 0
    for step in range(500):
        command = act(theirs)
        torque_action, _ = joint_rate.predict(observation, None, step == 0)
        np.testing.assert_array_equal(torque_action, servo.action(command))
        observation, _, terminated, truncated, _ = mine.step(torque_action)
        theirs, _, done, cut, _ = env.step(command)
        for data in (mine.unwrapped.data, env.unwrapped.data):
            data.qvel[6:9] = data.qvel[6:9].astype(np.float32)
        np.testing.assert_array_equal(observation, theirs[:18])
        np.testing.assert_array_equal(mine.unwrapped.data.qpos, env.unwrapped.data.qpos)
        steps += 1
        if terminated or truncated:
            break
    assert steps == 500


def test_the_joint_rate_realisation_without_rounding_differs_by_the_rates_float32_rounding(joint_rate):
    """On the env as it is, the observation's joint rates are the simulator's rounded to float32:
    the agent-side torque differs from the env servo's of the same command by at most the gain
    times that rounding plus one float32 ulp of the torque (measured: about a third of the steps
    differ in the last bits, by at most ~1e-7)."""
    env = gymnasium.make(JOINT_RATE_ID)
    servo = _servo(env)
    observation, _ = env.reset(seed=HELD_OUT[4])
    rng = np.random.default_rng(1)
    worst, differing = 0.0, 0
    for _ in range(200):
        command = rng.uniform(-1.2, 1.2, 3).astype(np.float32)
        rates = env.unwrapped.data.qvel[6:9].copy()
        mine = servo_torque(command, observation, **joint_rate.servo)
        theirs = servo.action(command)
        gap = np.abs(mine.astype(np.float64) - theirs)
        rounding = np.abs(rates - observation[12:15].astype(np.float64))
        bound = np.asarray(SERVO_GAIN) * rounding + np.spacing(np.maximum(np.abs(mine), np.abs(theirs)))
        assert np.all(gap <= bound * (1 + 1e-9) + 1e-15), (gap, bound)
        worst, differing = max(worst, float(gap.max())), differing + int(gap.max() > 0)
        observation, *_ = env.step(command)
    assert worst < 2.5e-7 and 0 < differing < 200


@pytest.mark.parametrize("factory", [torque_agent, joint_rate_agent])
def test_refuses_an_unknown_env_wrapper_and_a_second_fine_sight(factory, tmp_path):
    shipped = factory()
    run = tmp_path / "run"
    shutil.copytree(shipped.path.parent, run)
    model = run / shipped.path.name
    config_path = run / shipped.path.stem / "config.yml"
    config = dict(yaml.load(config_path.read_text(), Loader=yaml.UnsafeLoader))  # noqa: S506 (our file)
    wrappers = list(config["env_wrapper"])
    config_path.write_text(yaml.safe_dump({**config, "env_wrapper": [*wrappers, "f3r_env.wrappers.Unknown"]}))
    with pytest.raises(ValueError, match="cannot reproduce"):
        ZooAgent(model)
    fine = [item for item in wrappers if isinstance(item, dict) and "f3r_env.interfaces.FineSight" in item]
    config_path.write_text(yaml.safe_dump({**config, "env_wrapper": [*wrappers, *fine]}))
    with pytest.raises(ValueError, match="FineSight 2 times"):
        ZooAgent(model)
    config_path.write_text(yaml.safe_dump({**config, "env_wrapper": wrappers}))
    assert ZooAgent(model).fine_sight is not None  # the plain copy still loads


def test_a_joint_rate_run_with_the_encoder_servo_too_is_refused(joint_rate, tmp_path):
    run = tmp_path / "run"
    shutil.copytree(joint_rate.path.parent, run)
    config_path = run / joint_rate.path.stem / "config.yml"
    config = dict(yaml.load(config_path.read_text(), Loader=yaml.UnsafeLoader))  # noqa: S506 (our file)
    config_path.write_text(yaml.safe_dump({**config, "env_wrapper": [*config["env_wrapper"],
                                                                      "agents.zoo.EncoderJointRateServo"]}))
    with pytest.raises(ValueError, match="two servos"):
        ZooAgent(run / joint_rate.path.name)


@pytest.mark.parametrize("which", ["torque", "joint_rate", "camera_rate"])
def test_batched_predict_is_the_single_predict_per_row(which, request):
    agent = request.getfixturevalue(which)
    envs = [gymnasium.make("Floating3R-v0") for _ in range(8)]
    batch = np.stack([env.reset(seed=seed)[0] for env, seed in zip(envs, HELD_OUT[:8])])
    rng = np.random.default_rng(2)
    for _ in range(25):  # a few steps into the episodes (random torques)
        batch = np.stack([env.step(rng.uniform(-1, 1, 3).astype(np.float32))[0] for env in envs])
    actions, _ = agent.predict(batch, None, np.ones(8, dtype=bool))
    single = np.stack([agent.predict(row, None, True)[0] for row in batch])
    # the same torch forward pass on 8 rows or 1 may differ in the last bits (BLAS blocking):
    np.testing.assert_allclose(actions, single, rtol=0, atol=1e-6)


# Held-out success: the first 5 of seeds.HELD_OUT (measured: 5 of 5 for each). The records' rates on
# the first 100 held-out seeds are 96 % (torque) and 97 % (joint rate) on the default task; at a rate
# p >= 0.95 the chance of 3 or fewer successes of 5 is below 2.3 % (p = 0.96: 1.5 %), so the bound of
# 4 of 5 fails only if the policy (or its FineSight, normalization or servo) broke.
@pytest.mark.parametrize("which", ["torque", "joint_rate"])
def test_the_shipped_policies_succeed_on_held_out_seeds(which, request):
    from agents.evaluation import evaluate_agent

    agent = request.getfixturevalue(which)
    summary = evaluate_agent(agent, HELD_OUT[:5], "Floating3R-v0")
    assert int(summary.held.sum()) >= 4, summary.final_error_deg


def test_merge_state_keeps_a_zoo_agents_rows():
    old = {"stack": np.zeros((3, 4)), "lstm": (np.zeros((1, 3, 2)), np.zeros((1, 3, 2)))}
    new = {"stack": np.ones((3, 4)), "lstm": (np.ones((1, 3, 2)), np.full((1, 3, 2), 2.0))}
    rows = np.array([True, False, True])
    merged = _merge_state(old, new, rows)
    np.testing.assert_array_equal(merged["stack"][:, 0], [1.0, 0.0, 1.0])
    np.testing.assert_array_equal(merged["lstm"][1][0, :, 0], [2.0, 0.0, 2.0])


def _in_view_target(env, seed: int) -> tuple[float, ...]:
    """A target [m, earth frame] 3 degrees off the optical axis at the start of ``reset(seed=seed)``."""
    env.reset(seed=seed)
    base = env.unwrapped
    rotation = base.data.site_xmat[base.camera_site_id].reshape(3, 3)
    direction = np.array([0.05, 0.0, 1.0]) / np.hypot(0.05, 1.0)
    distance = float(np.sqrt(np.prod(base.target_distance_range)))
    return tuple(float(x) for x in base.data.site_xpos[base.camera_site_id] + distance * (rotation @ direction))


@pytest.mark.parametrize("factory, plain", [(searching_zoo_torque, torque_agent),
                                            (searching_zoo_joint_rate, joint_rate_agent)])
def test_the_searching_factories(factory, plain):
    """On the ideal observation the plain agent; on the camera sensor, a batch with one target in
    view and one outside runs (the search for one row, the policy for the other, its state merged)."""
    agent = factory()
    assert isinstance(agent, Searching) and agent.batched and agent.converts and not agent.fixed_sight
    assert agent.uses_model.startswith("none (model-free policy") and "nominal model" in agent.uses_model
    assert "observation only" in agent.reads and agent.name == plain().name
    ideal = gymnasium.make("Floating3R-v0")
    observation, _ = ideal.reset(seed=HELD_OUT[5])
    np.testing.assert_array_equal(agent.predict(observation, None, True)[0], plain().predict(observation, None, True)[0])
    envs = [gymnasium.make("Floating3RCamera-v0") for _ in range(2)]
    first = envs[0].reset(seed=HELD_OUT[6], options={"target": _in_view_target(envs[0], HELD_OUT[6])})[0]
    hidden_target = outside_view_target(envs[1], HELD_OUT[7])
    second = envs[1].reset(seed=HELD_OUT[7], options={"target": hidden_target})[0]
    batch = np.stack([first, second])
    state, start, merged = None, np.ones(2, dtype=bool), 0
    for _ in range(30):  # the camera reports the target from its second frame on (its latency)
        merged += int(state is not None and state[0] is not None and batch[0, 0] == 1.0 and batch[1, 0] == 0.0)
        actions, state = agent.predict(batch, state, start)
        start = np.zeros(2, dtype=bool)
        assert actions.shape == (2, 3) and np.all(np.isfinite(actions)) and np.all(np.abs(actions) <= 1.0)
        batch = np.stack([env.step(action)[0] for env, action in zip(envs, actions)])
    assert merged >= 10  # calls with one row tracking (its state carried) and the other searching
    assert isinstance(state[0], dict) and state[0]["stack"].shape == (2, 20)
    fixed = factory(fixed_sight=True)
    assert fixed.fixed_sight and "fixed_sight" in fixed.uses_model and "fixed target" in fixed.reads


def test_the_shipped_zoo_policies_load_and_act_without_rl_zoo3():
    """The benchmark extra has no rl-zoo3: the zoo pickles its learning-rate schedule
    (``rl_zoo3.utils.linear_schedule``) into the model, and ZooAgent loads the policies without it
    (acting needs no schedule)."""
    import subprocess
    import sys

    code = (
        "import sys; sys.modules['rl_zoo3'] = None  # any import of rl_zoo3 now raises ImportError\n"
        "import numpy as np\n"
        "from agents.zoo import joint_rate_agent, ppo_v0_agent, realistic_agent, torque_agent\n"
        "for factory, size in ((torque_agent, 18), (joint_rate_agent, 18), (realistic_agent, 17), (ppo_v0_agent, 18)):\n"
        "    agent = factory(); agent.reset()\n"
        "    action, _ = agent.predict(np.zeros(size, dtype=np.float32))\n"
        "    assert action.shape == (3,) and np.all(np.isfinite(action)), action\n"
        "print('ok')\n")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=Path(__file__).resolve().parents[1])
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr[-2000:]


@pytest.mark.slow
def test_the_shipped_realistic_policy_loads_and_acts():
    from agents.zoo import DEFAULT_REALISTIC_POLICY, realistic_agent

    agent = realistic_agent()
    assert agent.path == DEFAULT_REALISTIC_POLICY and agent.name == "realistic-ppo"
    assert (agent.frame_stack, agent.observation_size) == (4, 17) and agent.normalizer is not None
    np.testing.assert_allclose(agent.servo["max_joint_rate"], [0.5, 0.5, 0.5])
    env = gymnasium.make("Floating3RCamera-v0", sensing="camera-randomised", actuation="realistic-randomised",
                         max_initial_pointing_error_deg=25.0)
    observation, _ = env.reset(seed=1)
    agent.reset(env)
    action, state = agent.predict(observation)
    assert action.shape == (3,) and np.all(np.abs(action) <= 1.0) and state["stack"].shape == (1, 68)


# ---------------------------------------------------------------------------------------------
# the v1 policies

ROOT = POLICIES.parents[1]
V1_SHIPPED = [(camera_rate_agent, DEFAULT_CAMERA_RATE_V1_POLICY, "Floating3RCameraRate-v1", 2),
              (joint_rate_v1_agent, DEFAULT_JOINT_RATE_V1_POLICY, "Floating3RJointRate-v1", 1),
              (torque_v1_agent, DEFAULT_TORQUE_V1_POLICY, "Floating3R-v1", 2)]
"""(factory, model, env id, training seed) of each shipped v1 policy."""


def _record(path: Path) -> dict:
    return json.loads((POLICIES / f"{path.parent.name}.json").read_text())


@pytest.mark.parametrize("factory, path, env_id, seed", V1_SHIPPED)
def test_the_v1_policies_load_and_their_records_hold_their_held_out_rows(factory, path, env_id, seed):
    agent = factory()
    assert agent.path == path and agent.env_id == env_id and agent.learned and not agent.privileged
    assert agent.observation_size == 18 and agent.fine_sight is not None and agent.fine_sight.scale == 0.01
    record = _record(path)
    assert record["policy"] == str(path.relative_to(ROOT)) and record["training_seed"] == seed
    assert record["training_seed_chosen_by"] == ("the first run of the recipe kept for shipping, chosen before it "
                                                 "was evaluated")
    held_out = record["held_out"]  # the run's row of results/outside_clients.json, copied
    assert f"env_id {env_id}, seed {seed}" in held_out["source"] and held_out["episodes"] == 100
    assert held_out["success_ci95"][0] <= held_out["success_rate"] <= held_out["success_ci95"][1]
    assert (record["steps"], record["wall_time_s"]) == (held_out["steps_run"], held_out["train_wall_s"])
    evaluation = record["evaluation"]  # this agent's own evaluation of the same 100 seeds
    assert len(evaluation["failed_seeds"]) == round(100 * (1 - evaluation["success_rate"]))
    assert set(evaluation["failed_seeds"]) <= set(HELD_OUT[:100])


@pytest.mark.parametrize("factory, path, env_id, seed", V1_SHIPPED)
def test_the_v1_policies_reproduce_their_records_per_seed(factory, path, env_id, seed):
    """The record's first four clear successes (final error below 0.25 deg, half the threshold) and
    clear failures (above 1 deg), through the agent on the torque env: each episode succeeds or
    fails as the record's evaluation says (a batched forward pass or another machine's last bits
    move an episode's final hold, so only outcomes far from the threshold are compared)."""
    from agents.evaluation import evaluate_agent

    evaluation = _record(path)["evaluation"]
    final = dict(zip(HELD_OUT[:100], evaluation["final_error_deg"]))
    failed = set(evaluation["failed_seeds"])
    clear_successes = [seed for seed in HELD_OUT[:100] if seed not in failed and final[seed] < 0.25][:4]
    clear_failures = [seed for seed in evaluation["failed_seeds"] if final[seed] > 1.0]
    seeds_ = clear_successes + clear_failures
    assert len(clear_successes) == 4
    summary = evaluate_agent(factory(), seeds_, "Floating3R-v0")
    assert [bool(held) for held in summary.held] == [seed not in failed for seed in seeds_]


def _camera_servo(env) -> CameraRateServo:
    while not isinstance(env, CameraRateServo):
        env = env.env
    return env


def test_the_camera_rate_policy_acts_as_inside_the_env_bit_for_bit(camera_rate):
    """ZooAgent on the torque env Floating3R-v1 against the policy's commands given to
    gymnasium.make("Floating3RCameraRate-v1") (its own observation through the run's VecNormalize),
    a whole episode: the same observations and the same simulator state after every step, so the
    agent-side servo applied the env servo's torques."""
    agent = camera_rate
    assert agent.camera_rate_env and agent.servo is None and agent.uses_model == CAMERA_RATE_MODEL
    assert agent.camera_rate_servo.max_camera_rate == MAX_CAMERA_RATE and agent.camera_rate_servo.sight_feedforward
    assert "camera rate" in agent.interface
    mine, theirs = gymnasium.make("Floating3R-v1"), gymnasium.make("Floating3RCameraRate-v1")
    observation, _ = mine.reset(seed=HELD_OUT[8])
    seen, _ = theirs.reset(seed=HELD_OUT[8])
    agent.reset(mine)
    state, steps = None, 0
    for step in range(500):
        np.testing.assert_array_equal(observation, seen)
        torque, state = agent.predict(observation, state, step == 0)
        command, _ = agent.model.predict(agent.normalizer.normalize_obs(seen[None]).astype(np.float32),
                                         deterministic=True)
        observation, _, terminated, truncated, _ = mine.step(torque)
        seen, _, done, cut, info = theirs.step(command[0])
        np.testing.assert_array_equal(mine.unwrapped.data.qpos, theirs.unwrapped.data.qpos)
        np.testing.assert_array_equal(mine.unwrapped.data.qvel, theirs.unwrapped.data.qvel)
        steps += 1
        if terminated or truncated:
            break
    assert steps == 500 and state["camera_rate"].shape == (1, 3) and np.isfinite(state["camera_rate"]).all()


def test_the_camera_rate_memory_is_per_row_and_restarts_with_the_episode(camera_rate):
    """The acceleration feed-forward's memory is the servo's, one per row: the torque of a row at an
    episode's start is the env servo's first torque (no memory), a carried row's is its servo's next."""
    env = gymnasium.make("Floating3RCameraRate-v1")
    servo = _camera_servo(env)
    observation, _ = env.reset(seed=HELD_OUT[9])
    rng = np.random.default_rng(3)
    for _ in range(3):
        observation, *_ = env.step(rng.uniform(-1, 1, 2).astype(np.float32))
    batch = np.stack([observation, observation])
    first, state = camera_rate.predict(batch, None, np.array([True, True]))
    command, _ = camera_rate.model.predict(camera_rate.normalizer.normalize_obs(batch).astype(np.float32),
                                           deterministic=True)  # the same batch of two: the same forward pass
    servo._last_joint_rate_command = None
    np.testing.assert_array_equal(first[0], servo.action(command[0]))
    again, _ = camera_rate.predict(batch, state, np.array([False, True]))
    np.testing.assert_array_equal(again[1], first[1])  # restarted: no memory
    np.testing.assert_array_equal(again[0], servo.action(command[0]))  # carried: the servo's second step


def test_the_searching_camera_rate_factory():
    agent = searching_zoo_camera_rate()
    assert isinstance(agent, Searching) and agent.batched and agent.converts and agent.fixed_sight
    assert agent.learned and not agent.privileged and agent.uses_model.startswith(CAMERA_RATE_MODEL)
    assert "observation only" in agent.reads and "fixed target" in agent.reads
    env = gymnasium.make("Floating3RCamera-v0")
    observation, _ = env.reset(seed=HELD_OUT[6], options={"target": _in_view_target(env, HELD_OUT[6])})
    state = None
    for step in range(20):
        action, state = agent.predict(observation, state, step == 0)
        assert action.shape == (3,) and np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1.0)
        observation, *_ = env.step(action)
    assert not searching_zoo_camera_rate(fixed_sight=False).fixed_sight


# ---------------------------------------------------------------------------------------------
# the earlier default PPO (f3r_train's ppo_floating3r.zip) in the zoo's layout: agents/policies/ppo_v0

V0_INPUTS = [0, 1, 2, 6, 7, 8, 9, 10, 11, 18, 19]
"""What the converted run's KeepObservation keeps of FineSight(scale=0.1) of the v0 observation:
the line of sight and the joint angles' sin and cos, then the two fine-sight entries."""


@pytest.fixture(scope="module")
def ppo_v0():
    return ppo_v0_agent()


def test_the_converted_ppo_v0_loads_as_a_zoo_run(ppo_v0):
    agent = ppo_v0
    assert agent.path == DEFAULT_PPO_V0_POLICY and agent.name == "PPO" and agent.env_id == "Floating3RCameraRate-v0"
    assert agent.camera_rate_env and agent.camera_rate_servo.sight_feedforward and not agent.round_servo_input
    assert agent.camera_rate_servo.max_camera_rate == 1.0 and agent.uses_model == CAMERA_RATE_MODEL
    assert agent.normalizer is None and agent.frame_stack == 1 and agent.observation_size == 18
    assert agent.fine_sight.scale == 0.1 and list(agent.keep.indices) == V0_INPUTS
    assert agent.observation_wrappers == (agent.fine_sight, agent.keep)  # the run's order
    assert agent.model.observation_space.shape == (11,) and type(agent.model.policy).__name__ == "CentredMlpPolicy"
    assert not (agent.run_dir / "vecnormalize.pkl").exists()  # the run normalized its reward only
    assert "f3r_interface" not in json.loads(zipfile.ZipFile(agent.path).read("data"))


def test_the_converted_ppo_v0_record_says_how_it_was_made():
    """The record's hashes are the committed files' (the conversion from the earlier
    ``ppo_floating3r.zip``, by a script of commit 2750817, is described in it)."""
    record = _record(DEFAULT_PPO_V0_POLICY)
    assert record["policy"] == str(DEFAULT_PPO_V0_POLICY.relative_to(ROOT)) and record["privileged"] is False
    assert record["training_seed"] == record["training"]["seed"] == 1 and record["agent"] == "agents.zoo:ppo_v0_agent"
    made = record["converted_from"]
    for name, digest in made["sha256_written"].items():
        assert hashlib.sha256((ROOT / name).read_bytes()).hexdigest() == digest, name


def _v0_observation(observation: np.ndarray) -> np.ndarray:
    """What the v0 policy saw (the earlier agents.ppo.policy_observation of its camera-rate
    interface): the line of sight and the joint angles' sin and cos, then tanh(los_xy / 0.1)."""
    observation = np.asarray(observation, dtype=np.float32)
    fine = np.tanh(observation[..., 0:2].astype(np.float64) / 0.1).astype(np.float32)
    return np.concatenate([observation[..., V0_INPUTS[:9]], fine], axis=-1)


def test_the_converted_run_builds_the_v0_observation_the_zoos_way(ppo_v0):
    """rl-zoo3's own reading of the run's env_wrapper (rl_zoo3.utils.get_wrapper_class) on
    gymnasium.make("Floating3RCameraRate-v0", **env_kwargs) gives, step by step, the observation the
    v0 policy saw, bit for bit."""
    utils = pytest.importorskip("rl_zoo3.utils", reason="rl-zoo3 is not installed")
    config = dict(yaml.load((ppo_v0.run_dir / "config.yml").read_text(), Loader=yaml.UnsafeLoader))  # noqa: S506
    env = utils.get_wrapper_class(config)(gymnasium.make("Floating3RCameraRate-v0", **config["env_kwargs"]))
    assert env.observation_space.shape == (11,) and isinstance(env, KeepObservation)
    seen, _ = env.reset(seed=HELD_OUT[10])
    plain = gymnasium.make("Floating3RCameraRate-v0", **config["env_kwargs"])
    observation, _ = plain.reset(seed=HELD_OUT[10])
    rng = np.random.default_rng(4)
    for _ in range(60):
        np.testing.assert_array_equal(seen, _v0_observation(observation))
        action = rng.uniform(-1, 1, 2).astype(np.float32)
        seen, *_ = env.step(action)
        observation, *_ = plain.step(action)


V0_REFERENCE = Path(__file__).resolve().parent / "ppo_v0_reference.npz"
"""The actions of the earlier agents.ppo.PPOAgent (ppo_floating3r.zip) and agents.ppo.searching_ppo,
recorded at commit 2750817 before they were removed: three 500-step Floating3R-v0 episodes, single
predicts and the same three in lockstep (batched predicts, which differ from single ones in the
last bits of a matrix product), and three 300-step Floating3RCamera-v0 episodes in lockstep."""


def test_the_converted_ppo_v0_acts_as_the_ppo_agent_did_bit_for_bit(ppo_v0):
    """ZooAgent of agents/policies/ppo_v0 on Floating3R-v0: the recorded PPOAgent's actions at every
    step, np.array_equal, one episode at a time and the same three in lockstep (batched)."""
    reference = np.load(V0_REFERENCE)
    for seed, expected in zip(reference["ideal_seeds"], reference["ideal_actions"]):
        env = gymnasium.make("Floating3R-v0")
        observation, _ = env.reset(seed=int(seed))
        state = None
        for step in range(500):
            action, state = ppo_v0.predict(observation, state, step == 0)
            np.testing.assert_array_equal(action, expected[step], err_msg=f"seed {seed}, step {step}")
            observation, _, terminated, truncated, _ = env.step(action)
        assert truncated and not terminated
    envs = [gymnasium.make("Floating3R-v0") for _ in reference["ideal_seeds"]]
    batch = np.stack([env.reset(seed=int(seed))[0] for env, seed in zip(envs, reference["ideal_seeds"])])
    state, start = None, np.ones(len(envs), dtype=bool)
    for step in range(500):
        actions, state = ppo_v0.predict(batch, state, start)
        np.testing.assert_array_equal(actions, reference["ideal_batched_actions"][step], err_msg=f"step {step}")
        start = np.zeros(len(envs), dtype=bool)
        batch = np.stack([env.step(action)[0] for env, action in zip(envs, actions)])


def test_the_searching_ppo_v0_acts_as_searching_ppo_did_bit_for_bit_on_the_camera():
    """agents.zoo:searching_ppo_v0 (the registry's ppo-v0) on Floating3RCamera-v0, three episodes in
    lockstep (two targets starting in view, one outside it: the search, then the policy): the
    recorded searching_ppo's actions at every step."""
    reference = np.load(V0_REFERENCE)
    agent = searching_ppo_v0()
    assert (agent.converts, agent.batched, agent.fixed_sight) == (True,) * 3
    envs = [gymnasium.make("Floating3RCamera-v0") for _ in reference["camera_seeds"]]
    batch = np.stack([env.reset(seed=int(seed), options={"target": tuple(target)})[0]
                      for env, seed, target in zip(envs, reference["camera_seeds"], reference["camera_targets"])])
    agent.reset(envs[0])
    state, start, seen = None, np.ones(len(envs), dtype=bool), 0
    for step in range(300):
        seen += int((batch[:, 0] > 0.5).sum())
        actions, state = agent.predict(batch, state, start)
        np.testing.assert_array_equal(actions, reference["camera_actions"][step], err_msg=f"step {step}")
        start = np.zeros(len(envs), dtype=bool)
        batch = np.stack([env.step(action)[0] for env, action in zip(envs, actions)])
    assert seen >= 400  # the policy acted (at least two rows tracking for most of the episode)


def test_the_servo_reads_the_converted_camera_observation_unrounded():
    """Why ppo_v0_agent sets round_servo_input=False: on the camera the search wrapper hands the
    agent a float64 observation (sensed_as_ideal, the fixed target's sight rate), which PPOAgent's
    layer read unrounded; rounded to float32 first (ZooAgent's default, the env servo's reading of
    the env's own float32 observation), the torques move in the last bits (~1e-7)."""
    rounding = searching_ppo_v0()
    rounding.agent.round_servo_input = True
    env = gymnasium.make("Floating3RCamera-v0")
    observation, _ = env.reset(seed=HELD_OUT[14], options={"target": _in_view_target(env, HELD_OUT[14])})
    exact, state, other = searching_ppo_v0(), None, None
    gaps = []
    for step in range(60):
        action, state = exact.predict(observation, state, step == 0)
        moved, other = rounding.predict(observation, other, step == 0)
        gaps.append(float(np.abs(action - moved).max()))
        observation, *_ = env.step(action)
    assert 0 < max(gaps) < 1e-5
    with pytest.raises(ValueError, match="round_servo_input must be True or False"):
        ppo_v0_agent(round_servo_input=1)


def test_keep_observation_keeps_the_entries_and_refuses_bad_indices():
    env = gymnasium.make("Floating3R-v0")
    kept = KeepObservation(env, indices=[2, 0, 17])
    observation, _ = kept.reset(seed=HELD_OUT[0])
    assert kept.observation_space.shape == (3,) and kept.observation_space.dtype == np.float32
    assert kept.indices == (2, 0, 17) and observation.dtype == np.float32
    plain = gymnasium.make("Floating3R-v0")
    raw, _ = plain.reset(seed=HELD_OUT[0])
    np.testing.assert_array_equal(observation, raw[[2, 0, 17]])
    np.testing.assert_array_equal(kept.observation_space.low, plain.observation_space.low[[2, 0, 17]])
    for bad, match in (([], r"indices must be a non-empty sequence"), ([18], r"indices must be distinct integers "
                       r"in \[0, 18\) \(the observation's length\), got 18"), ([-1], "got -1"),
                       ([1, 1], "indices must be distinct, got"), ([0.0], "got 0.0"), ([True], "got True"),
                       ("012", "indices must be a non-empty sequence"), (3, "indices must be a non-empty sequence"),
                       ({0: 1}, "indices must be a non-empty sequence")):
        with pytest.raises(ValueError, match=match):
            KeepObservation(gymnasium.make("Floating3R-v0"), indices=bad)
    with pytest.raises(ValueError, match="one-dimensional Box observation"):
        KeepObservation(_Discrete(), indices=[0])


class _Discrete(gymnasium.Env):
    """An env whose observation is not a Box (never reset or stepped)."""

    observation_space = gymnasium.spaces.Discrete(3)
    action_space = gymnasium.spaces.Discrete(2)


def _v0_copy(tmp_path) -> tuple[Path, Path, dict]:
    run = tmp_path / "ppo_v0"
    shutil.copytree(DEFAULT_PPO_V0_POLICY.parent, run)
    config_path = run / DEFAULT_PPO_V0_POLICY.stem / "config.yml"
    return run / DEFAULT_PPO_V0_POLICY.name, config_path, dict(
        yaml.load(config_path.read_text(), Loader=yaml.UnsafeLoader))  # noqa: S506 (our file)


def test_zoo_agent_refuses_a_keep_observation_it_cannot_apply(tmp_path):
    model, config_path, config = _v0_copy(tmp_path)
    fine, keep = config["env_wrapper"]
    for wrappers, match in (([fine, keep, keep], "KeepObservation 2 times"),
                            ([fine, {"f3r_env.interfaces.KeepObservation": {"indices": [0, 20]}}],
                             r"KeepObservation .*indices must be distinct integers in \[0, 20\)"),
                            ([fine, {"f3r_env.interfaces.KeepObservation": {"indices": [0, 1]}}],
                             "the policy observes 11 values per step; the run's observation wrappers"),
                            ([keep], r"indices must be distinct integers in \[0, 18\)")):
        config_path.write_text(yaml.safe_dump({**config, "env_wrapper": wrappers}))
        with pytest.raises(ValueError, match=match):
            ZooAgent(model)
    config_path.write_text(yaml.safe_dump({**config, "normalize": "{'norm_obs': False"}))
    with pytest.raises(ValueError, match="neither a boolean nor a dict literal"):
        ZooAgent(model)
    config_path.write_text(yaml.safe_dump({**config, "normalize": "{'norm_obs': True}"}))
    with pytest.raises(FileNotFoundError, match="statistics are missing"):
        ZooAgent(model)
    config_path.write_text(yaml.safe_dump(config))
    assert ZooAgent(model).keep.indices == tuple(V0_INPUTS)  # the plain copy still loads


def test_a_zoo_agent_acts_on_its_own_env_id_with_the_policys_action_and_refuses_another_interface():
    """Given the env it was trained on (reset(env)), a joint-rate run's agent gives the policy's own
    joint-rate command, which that env's servo realises; given a torque env, the torques of the same
    servo law, agent-side; given an env with another interface, a one-line refusal naming both."""
    from agents.evaluation import run_lockstep, summarize_episodes

    joint_rate = joint_rate_agent()  # its own: reset(env) sets how it acts

    own = gymnasium.make("Floating3RJointRate-v0")
    observation, _ = own.reset(seed=HELD_OUT[3])
    joint_rate.reset(own)
    assert joint_rate.acts_raw
    action, _ = joint_rate.predict(observation)
    seen, _ = joint_rate.policy_observation(observation[None].astype(np.float32), None, np.ones(1, bool))
    expected, _ = joint_rate.model.predict(seen, deterministic=True)
    np.testing.assert_array_equal(action, np.clip(expected[0], -1, 1))
    torque_env = gymnasium.make("Floating3R-v0")
    joint_rate.reset(torque_env)
    assert not joint_rate.acts_raw
    torque_env.reset(seed=HELD_OUT[3])
    np.testing.assert_array_equal(joint_rate.predict(observation)[0],
                                  servo_torque(np.clip(expected[0], -1, 1), observation[None], **joint_rate.servo)[0])
    with pytest.raises(ValueError, match=r"a Floating3RJointRate-v0 run acts on Floating3RJointRate-v0 .* not on "
                                         r"Floating3RCameraRate-v0 \(an env whose action is CameraRateServo's\)"):
        joint_rate.reset(gymnasium.make("Floating3RCameraRate-v0"))
    # the episodes on its own env succeed as on the torque env (the same servo law, env-side)
    envs = [gymnasium.make("Floating3RJointRate-v0") for _ in range(3)]
    on_own = summarize_episodes(run_lockstep(joint_rate, envs, HELD_OUT[20:23], batch=True))
    assert on_own.success_rate == 1.0 and joint_rate.acts_raw

"""The PPO agent: a policy trained by ``train.py`` acting through :class:`agents.base.Agent`.

Torch and Stable-Baselines3 are imported only when a :class:`PPOAgent` is created (``import agents``
stays light). The evaluation helpers here (:func:`rollout`, :func:`evaluate_agent`,
:func:`summarize`) need neither, and are what ``train.py``'s periodic evaluation, the tests and
``python -m agents.ppo --evaluate`` all use. Each episode is recorded as its sample times
(``info["time"]``, t = 0 at the reset) and pointing angles, and its metrics are those of
:mod:`f3r_env.metrics` with its constants -- the one definition, shared with the benchmark and
the classical agents' evaluation and tuning (:mod:`agents.evaluation`):

- **final error**: the pointing angle after the last step of the 500-step episode [deg]
  (:func:`f3r_env.metrics.final_value`);
- **success**: the pointing angle stays below ``metrics.SUCCESS_THRESHOLD_DEG`` = 0.5 deg at every
  sample of the final ``metrics.HOLD_S`` = 1 s, ``t > t_end - 1 s`` (50 samples;
  :func:`f3r_env.metrics.success`, "reached and held");
- **settling time**: the time from which the angle stays below 0.5 deg to the episode's end
  (inf if it is not below at the end; :func:`f3r_env.metrics.settling_time`);
- **steady error** (moving targets): the RMS pointing angle over the final
  ``metrics.TRACKING_WINDOW_S`` = 5 s, ``t > t_end - 5 s`` (250 samples;
  :func:`f3r_env.metrics.rms_over_window`), the first 5 s being left for acquisition.

Seeds: training draws start from seeds below 500_000, the periodic evaluation in training uses
``EVAL_SEED_START`` = 500_000 onward, the held-out evaluation here ``HELD_OUT_SEED_START`` =
900_000 onward; the classical controller is tuned on 10_000-10_999
(:data:`agents.pointing.TUNING_SEEDS`) and the benchmark uses 1_000_000 onward, so all four
ranges are disjoint.

Usage::

    python -m agents.ppo --evaluate                      # 100 held-out episodes, default task
    python -m agents.ppo --evaluate --target-motion linear
    python -m agents.ppo --evaluate --compare agents.pointing:PointingController
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import pickle
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent
from agents.evaluation import make_env as _make_env
from agents.evaluation import run_episodes
from f3r_env import metrics

__all__ = ["PPOAgent", "DEFAULT_POLICY", "rollout", "evaluate_agent", "summarize", "EvalSummary",
           "EVAL_SEED_START", "HELD_OUT_SEED_START", "camera_rate_mode",
           "rate_mode", "CAMERA_RATE_INPUTS"]

POLICY_DIR = Path(__file__).resolve().parent / "policies"
DEFAULT_POLICY = POLICY_DIR / "ppo_floating3r.zip"
"""The shipped policy; its normalization statistics are ``ppo_floating3r_vecnormalize.pkl``."""

EVAL_SEED_START = 500_000
HELD_OUT_SEED_START = 900_000


TORQUE_MODE = {"mode": "torque"}
"""The policy's action is the env's normalized torque."""


def rate_mode(rate_max=(2.5, 2.5, 2.5), rate_gain=(0.64, 0.64, 0.2), fine_scale: float = 0.01) -> dict[str, Any]:
    """The policy's interface to the env (saved in the model zip as ``f3r_interface``).

    Action: the policy's ``u`` in [-1, 1]^3 is a joint-rate command ``u * rate_max`` [rad/s],
    realised by a fixed proportional rate loop on the observed joint rates (obs[12:15]):
    ``action (torque / tau_max) = clip(rate_gain * (u * rate_max - rate), -1, 1)``. The gains give a ~0.1 s time
    constant (full torque accelerates joints 1-2 at ~16 rad/s^2 and joint 3 at ~50 rad/s^2).

    Observation: the env's 18 values plus ``tanh(los_x / fine_scale), tanh(los_y / fine_scale)``
    (``fine_scale`` = 0.01 ~ 0.57 deg), which magnify the last degree of pointing error that
    the raw line of sight (~0.009 at 0.5 deg) shows the network only faintly. Nothing beyond
    the env's observation is read."""
    return {"mode": "rate", "rate_max": [float(x) for x in rate_max], "rate_gain": [float(x) for x in rate_gain],
            "fine_scale": float(fine_scale)}


CAMERA_RATE_INPUTS = (0, 1, 2, 6, 7, 8, 9, 10, 11)
"""The env observation entries a ``camera_rate`` policy sees: the line of sight (los_x, los_y,
los_z) and the joint angles' sin and cos (f3r_env.OBSERVATION_NAMES)."""


def camera_rate_mode(rate_max: float = 1.0, fine_scale: float = 0.1) -> dict[str, Any]:
    """The policy's interface to the env through the camera's angular velocity (saved in the model
    zip as ``f3r_interface``).

    Action: the policy's ``u`` in [-1, 1]^2 is the camera's angular velocity about its x and y axes
    ({4}), ``u * rate_max`` [rad/s], on top of the line of sight's own rate; a fixed model-based
    layer, :class:`agents.pointing.CameraRateLayer`, realises it from the observation alone (the
    classical controller's generalized Jacobian and computed torque, on a state rebuilt from the 18
    observed values and the nominal model). Its acceleration feed-forward makes it stateful: the
    last joint-rate command is carried as the agent's recurrent ``state``.

    The layer is the nominal robot's (``Params()``) at the env's default control period (0.02 s),
    one per thread. The defaults are the shipped policy's (agents/ppo_hyperparams.py).

    Observation: the line of sight and the joint angles' sin and cos (:data:`CAMERA_RATE_INPUTS`),
    plus ``tanh(los_x / fine_scale), tanh(los_y / fine_scale)`` as in :func:`rate_mode`; not
    normalized (every value is in [-1, 1]). The rates are left to the layer: the command sets the
    camera's rate directly, and a policy that also fed back the line-of-sight rate learned a
    period-2 chatter (README, "PPO agent"). The policy, :class:`agents.ppo_policy.CentredMlpPolicy`,
    centres its mean action at the values of a centred target: ``centre`` = line of sight
    (0, 0, 1), fine features 0 (indices into this observation)."""
    fine_scale = float(fine_scale)
    inputs = list(CAMERA_RATE_INPUTS)
    centre = {0: 0.0, 1: 0.0, 2: 1.0}
    if fine_scale:
        centre.update({len(inputs): 0.0, len(inputs) + 1: 0.0})
    return {"mode": "camera_rate", "rate_max": float(rate_max), "fine_scale": fine_scale, "inputs": inputs,
            "centre": {str(i): v for i, v in centre.items()}}


def policy_observation(observation: np.ndarray, interface: dict[str, Any] | None) -> np.ndarray:
    """What the policy sees (before normalization): the env's observation plus the interface's
    extra features (batched or not)."""
    observation = np.asarray(observation, dtype=np.float32)
    interface = interface or {}
    scale = interface.get("fine_scale")
    inputs = interface.get("inputs")
    seen = observation if inputs is None else observation[..., inputs]
    if not scale:
        return seen
    fine = np.tanh(observation[..., 0:2].astype(np.float64) / scale).astype(np.float32)
    return np.concatenate([seen, fine], axis=-1)


_THREAD = threading.local()


def _camera_layer():
    """This thread's :class:`agents.pointing.CameraRateLayer` (it keeps a private ``MjData``, so
    threads do not share one; it holds no episode state: that is the caller's ``state``)."""
    layer = getattr(_THREAD, "camera_layer", None)
    if layer is None:
        from agents.pointing import CameraRateLayer

        layer = _THREAD.camera_layer = CameraRateLayer()
    return layer


def to_env_action(command: np.ndarray, observation: np.ndarray, action_mode: dict[str, Any] | None,
                  state: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """The env's action for the policy's output ``command`` given the raw observation (batched or
    not), and the interface's next ``state``: None for the stateless torque and rate modes; for
    ``camera_rate`` the last joint-rate commands [rad/s] ((3,) or (n, 3); NaN rows: an episode's
    start), which ``state`` passes back in."""
    command = np.asarray(command, dtype=np.float64)
    mode = (action_mode or {}).get("mode", "torque")
    if mode == "torque":
        return np.clip(command, -1.0, 1.0).astype(np.float32), None
    observation = np.asarray(observation, dtype=np.float64)
    if mode == "rate":
        desired = np.clip(command, -1.0, 1.0) * np.asarray(action_mode["rate_max"])
        action = np.asarray(action_mode["rate_gain"]) * (desired - observation[..., 12:15])
        return np.clip(action, -1.0, 1.0).astype(np.float32), None
    layer = _camera_layer()
    rates = np.clip(command, -1.0, 1.0) * float(action_mode["rate_max"])
    batched = observation.ndim == 2
    observations, rates = np.atleast_2d(observation), np.atleast_2d(rates)
    last = np.full((len(observations), 3), np.nan) if state is None else np.atleast_2d(np.asarray(state, float))
    actions, commands = np.empty((len(observations), 3), np.float32), np.empty((len(observations), 3))
    for i, (obs, rate, previous) in enumerate(zip(observations, rates, last)):
        actions[i], commands[i] = layer.action(obs, rate, None if np.isnan(previous).any() else previous)
    return (actions, commands) if batched else (actions[0], commands[0])


def normalized_observation(observation: np.ndarray, normalizer, interface: dict[str, Any] | None) -> np.ndarray:
    """What the policy sees: the interface's extended observation through the VecNormalize
    statistics ``normalizer`` (None: no normalization), as float32."""
    observation = policy_observation(observation, interface)
    if normalizer is None or not normalizer.norm_obs:
        return observation
    return normalizer.normalize_obs(observation).astype(np.float32)


def policy_action(policy, normalizer, interface: dict[str, Any] | None, observation: np.ndarray,
                  state: np.ndarray | None = None, episode_start=None,
                  deterministic: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """The env action of the SB3 ``policy`` for the raw env ``observation`` (batched or not) and
    the interface's next state (:func:`to_env_action`; rows whose ``episode_start`` is True start
    afresh); what :class:`PPOAgent` and ``train.py``'s periodic evaluation both act with."""
    if state is not None and episode_start is not None:
        state = np.array(state, dtype=float)
        state[np.asarray(episode_start, dtype=bool)] = np.nan
    command, _ = policy.predict(normalized_observation(observation, normalizer, interface), deterministic=deterministic)
    return to_env_action(command, observation, interface, state)


def make_action_wrapper(action_mode: dict[str, Any] | None):
    """A ``gymnasium.Wrapper`` class applying :func:`to_env_action` (None for torque mode)."""
    if not action_mode or action_mode.get("mode", "torque") == "torque":
        return None
    import gymnasium

    class PolicyInterface(gymnasium.Wrapper):
        """The policy's interface as a wrapper: its commands in, extended observations out."""

        def __init__(self, env):
            super().__init__(env)
            extra = 2 if action_mode.get("fine_scale") else 0
            inputs = action_mode.get("inputs")
            low = env.observation_space.low if inputs is None else env.observation_space.low[inputs]
            low = np.concatenate([low, -np.ones(extra, np.float32)])
            self.observation_space = gymnasium.spaces.Box(low, -low, dtype=np.float32)
            if action_mode["mode"] == "camera_rate":
                self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (2,), np.float32)

        def reset(self, **kwargs):
            observation, info = self.env.reset(**kwargs)
            self._observation, self._state = observation, None
            return policy_observation(observation, action_mode), info

        def step(self, action):
            env_action, self._state = to_env_action(action, self._observation, action_mode, self._state)
            observation, *rest = self.env.step(env_action)
            self._observation = observation
            return (policy_observation(observation, action_mode), *rest)

    return PolicyInterface


def vecnormalize_path(model_path: str | Path) -> Path:
    """Where the VecNormalize statistics of the model saved at ``model_path`` live."""
    model_path = Path(model_path)
    stem = model_path.name[:-4] if model_path.name.endswith(".zip") else model_path.name
    return model_path.with_name(stem + "_vecnormalize.pkl")


class PPOAgent(Agent):
    """A trained SB3 PPO policy, its normalization statistics and its interface to the env.

    The interface is the model zip's ``f3r_interface`` (:func:`camera_rate_mode` for the shipped
    policy, :func:`rate_mode`, or torques). Through ``camera_rate`` the agent is stateful: the
    recurrent ``state`` of :meth:`predict` is the last joint-rate command. Unprivileged: it reads
    only the observation (the camera-rate layer computes with the nominal model).

    Args:
        path: the model's ``.zip`` (default: the shipped policy). Its VecNormalize statistics
            are read from ``<stem>_vecnormalize.pkl`` beside it when present.
        device: torch device for the policy ("cpu").
    """

    name = "PPO"
    privileged = False

    def __init__(self, path: str | Path = DEFAULT_POLICY, device: str = "cpu"):
        from stable_baselines3 import PPO  # torch comes in here, not at ``import agents``

        self.path = Path(path)
        self.model = PPO.load(self.path, device=device)
        self.interface = getattr(self.model, "f3r_interface", None) or TORQUE_MODE
        norm_path = vecnormalize_path(self.path)
        self.obs_normalizer = None
        if norm_path.exists():
            with open(norm_path, "rb") as f:
                self.obs_normalizer = pickle.load(f)  # a VecNormalize without its venv: stats only
            self.obs_normalizer.training = False

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """The observation as the policy saw it in training (extended, normalized and clipped)."""
        return normalized_observation(observation, self.obs_normalizer, self.interface)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Action(s) for one observation (18,) or a batch (n, 18), and the next recurrent state:
        None for the torque and rate interfaces, the last joint-rate command(s) for ``camera_rate``
        (pass it back; ``episode_start`` True, or ``state`` None, starts an episode afresh)."""
        return policy_action(self.model.policy, self.obs_normalizer, self.interface, observation, state,
                             episode_start, deterministic)


# -- evaluation (torch-free) ----------------------------------------------------------------------


@dataclasses.dataclass
class EvalSummary:
    """Per-episode results of an evaluation and their summary statistics (angles in degrees)."""

    seeds: list[int]
    final_error_deg: np.ndarray
    held: np.ndarray
    steady_error_deg: np.ndarray
    returns: np.ndarray
    diverged: np.ndarray
    settle_time_s: np.ndarray  # metrics.settling_time: from which the angle stays below 0.5 deg (inf if never)

    @property
    def success_rate(self) -> float:
        return float(np.mean(self.held))

    @property
    def median_final_error_deg(self) -> float:
        return float(np.median(self.final_error_deg))

    @property
    def median_steady_error_deg(self) -> float:
        return float(np.median(self.steady_error_deg))

    @property
    def mean_return(self) -> float:
        return float(np.mean(self.returns))

    def as_dict(self) -> dict[str, Any]:
        return {
            "episodes": len(self.seeds), "seed_first": int(self.seeds[0]), "seed_last": int(self.seeds[-1]),
            "success_rate": self.success_rate,
            "median_final_error_deg": self.median_final_error_deg,
            "p90_final_error_deg": float(np.percentile(self.final_error_deg, 90)),
            "mean_final_error_deg": float(np.mean(self.final_error_deg)),
            "median_steady_error_deg": self.median_steady_error_deg,
            "mean_return": self.mean_return,
            "median_settle_time_s": float(np.median(self.settle_time_s)),
            "p90_settle_time_s": _percentile_with_inf(self.settle_time_s, 90),
            "diverged": int(np.sum(self.diverged)),
        }


def _percentile_with_inf(values: np.ndarray, q: float) -> float:
    """``np.percentile`` where values may be inf (never settled): inf, not NaN, when it lands there."""
    with np.errstate(invalid="ignore"):
        value = float(np.percentile(values, q))
    return math.inf if math.isnan(value) else value


def summarize(seeds: Sequence[int], angles: Sequence[Sequence[float]], returns: Sequence[float],
              diverged: Sequence[bool], times: Sequence[Sequence[float]]) -> EvalSummary:
    """Metrics (:mod:`f3r_env.metrics`, see the module docstring) from each episode's pointing
    angles [rad] at its sample times ``times`` [s] (t = 0 at the reset). A diverged or empty
    episode counts as a failure at 180 deg."""
    final, held, steady, settle = [], [], [], []
    for trace, t, bad in zip(angles, times, diverged):
        trace = np.degrees(np.asarray(trace, dtype=float))
        if bad or len(trace) == 0:
            final.append(180.0), held.append(False), steady.append(180.0), settle.append(math.inf)
            continue
        final_deg, success, settling_time, rms_deg = metrics.pointing_metrics(t, trace)
        final.append(final_deg), held.append(success), settle.append(settling_time), steady.append(rms_deg)
    return EvalSummary(list(seeds), np.array(final), np.array(held, dtype=bool), np.array(steady),
                       np.array(returns, dtype=float), np.array(diverged, dtype=bool), np.array(settle))


def rollout(policy: Callable[..., tuple[np.ndarray, Any]], seeds: Sequence[int], env_id: str = "Floating3R-v0",
            env_kwargs: dict[str, Any] | None = None, envs: list | None = None) -> EvalSummary:
    """Run one episode per seed, all in lockstep, with ``policy(observations, state,
    episode_start) -> (actions, state)`` shaped like SB3's ``predict`` (e.g. ``PPOAgent.predict``):
    a batch of observations (n, 18), the running episodes' recurrent state (None, or an array with
    a row per episode) and a bool per episode, to a batch of actions (n, 3) and the next state (one
    policy call per step for all running episodes). ``envs`` may pass ready-made envs to reuse (one
    per seed, left open); envs made here are closed at the end."""
    seeds = [int(s) for s in seeds]
    own = envs is None
    envs = [_make_env(env_id, env_kwargs) for _ in seeds] if own else envs
    try:
        n = len(seeds)
        angles: list[list[float]] = [[] for _ in range(n)]
        times: list[list[float]] = [[] for _ in range(n)]
        first = []
        for i, (env, s) in enumerate(zip(envs, seeds)):
            obs, info = env.reset(seed=s)
            first.append(obs)
            times[i].append(float(info["time"]))
            angles[i].append(float(info["pointing_angle"]))
        observations = np.stack(first)
        returns = np.zeros(n)
        diverged = np.zeros(n, dtype=bool)
        active = np.ones(n, dtype=bool)
        state, start = None, True
        while active.any():
            running = np.flatnonzero(active)
            actions, new_state = policy(observations[running], None if state is None else state[running],
                                        np.full(len(running), start))
            start = False
            if new_state is not None:
                state = np.zeros((n, *np.shape(new_state)[1:])) if state is None else state
                state[running] = new_state
            actions = np.asarray(actions)
            for k, i in enumerate(running):
                obs, reward, terminated, truncated, info = envs[i].step(actions[k])
                observations[i] = obs
                returns[i] += reward
                if info.get("diverged"):
                    diverged[i] = True
                else:
                    times[i].append(float(info["time"]))
                    angles[i].append(float(info["pointing_angle"]))
                if terminated or truncated:
                    active[i] = False
    finally:
        if own:
            for env in envs:
                env.close()
    return summarize(seeds, angles, returns, diverged, times)


def evaluate_agent(agent: Agent, seeds: Sequence[int], env_id: str = "Floating3R-v0",
                   env_kwargs: dict[str, Any] | None = None) -> EvalSummary:
    """One episode per seed through the common Agent interface (any agent, privileged ones too):
    the episode loop of :func:`agents.evaluation.run_episodes`."""
    episodes = run_episodes(agent, seeds, env_id, env_kwargs)
    return summarize([e.seed for e in episodes], [e.angle for e in episodes],
                     [e.total_return for e in episodes], [e.diverged for e in episodes],
                     [e.time for e in episodes])


def _report(label: str, summary: EvalSummary) -> str:
    d = summary.as_dict()
    return (f"{label:>16}: success {100 * d['success_rate']:5.1f} %  median final {d['median_final_error_deg']:.3g} deg"
            f"  p90 final {d['p90_final_error_deg']:.3g} deg  median steady {d['median_steady_error_deg']:.3g} deg"
            f"  median settle {d['median_settle_time_s']:.2f} s  mean return {d['mean_return']:.2f}"
            f"  diverged {d['diverged']}")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m agents.ppo", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--evaluate", action="store_true", help="evaluate the policy on held-out seeds")
    parser.add_argument("--policy", default=str(DEFAULT_POLICY), help="model .zip to evaluate")
    parser.add_argument("--episodes", type=int, default=100, help="number of episodes")
    parser.add_argument("--seed-start", type=int, default=HELD_OUT_SEED_START, help="first episode seed")
    parser.add_argument("--target-motion", default="static", choices=("static", "linear", "circular"),
                        help="env target_motion (the default task is static)")
    parser.add_argument("--compare", default=None,
                        help="also evaluate this agent ('module:Class', e.g. agents.pointing:PointingController)")
    parser.add_argument("--json", default=None, help="write the summaries to this JSON file")
    parser.add_argument("--document", action="store_true",
                        help="the full documented evaluation: 100 held-out static episodes, the same seeds with "
                             "target_motion='linear', and agents.pointing:PointingController beside it; the results "
                             "are written into the policy's JSON (<policy>.json: 'held_out', 'check')")
    args = parser.parse_args(argv)
    if args.document:
        return _document(args)
    if not args.evaluate:
        parser.print_help()
        return 0
    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    env_kwargs = {} if args.target_motion == "static" else {"target_motion": args.target_motion}
    results = {"seeds": [seeds[0], seeds[-1]], "env_kwargs": env_kwargs}
    agent = PPOAgent(args.policy)
    start = time.perf_counter()
    summary = rollout(agent.predict, seeds, env_kwargs=env_kwargs)
    print(_report("PPO", summary) + f"  ({time.perf_counter() - start:.1f} s)")
    results["ppo"] = summary.as_dict()
    if args.compare:
        from agents.base import load_agent

        other = load_agent(args.compare)
        start = time.perf_counter()
        other_summary = evaluate_agent(other, seeds, env_kwargs=env_kwargs)
        label = getattr(other, "name", args.compare)
        print(_report(label[:16], other_summary) + f"  ({time.perf_counter() - start:.1f} s)")
        results["compare"] = {"agent": args.compare, **other_summary.as_dict()}
        ratio = summary.median_final_error_deg / max(other_summary.median_final_error_deg, 1e-12)
        print(f"median final error PPO / {label}: {ratio:.2f}")
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=2) + "\n")
    return 0


def _document(args) -> int:
    from agents.pointing import PointingController

    seeds = list(range(args.seed_start, args.seed_start + args.episodes))
    agent = PPOAgent(args.policy)
    results: dict[str, Any] = {
        "seeds": [seeds[0], seeds[-1]],
        "success": f"< {metrics.SUCCESS_THRESHOLD_DEG} deg at every sample with t > t_end - {metrics.HOLD_S:g} s "
                   "(f3r_env.metrics.success)",
        "steady": f"RMS angle over t > t_end - {metrics.TRACKING_WINDOW_S:g} s (f3r_env.metrics.rms_over_window)"}
    per_episode = None
    for motion in ("static", "linear"):
        env_kwargs = {} if motion == "static" else {"target_motion": motion}
        summary = rollout(agent.predict, seeds, env_kwargs=env_kwargs)
        print(_report(f"PPO {motion}", summary))
        results[f"ppo_{motion}"] = summary.as_dict()
        if motion == "static":
            per_episode = summary
        other = evaluate_agent(PointingController(), seeds, env_kwargs=env_kwargs)
        print(_report(f"classical {motion}", other))
        results[f"classical_{motion}"] = other.as_dict()
    check_n = 10
    meta_path = Path(args.policy).with_suffix(".json")
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    meta["held_out"] = results
    meta["check"] = {"seed_start": seeds[0], "episodes": check_n,
                     "success_rate": float(np.mean(per_episode.held[:check_n])),
                     "median_final_error_deg": float(np.median(per_episode.final_error_deg[:check_n]))}
    meta_path.write_text(json.dumps(meta, indent=2) + "\n")
    print(f"wrote {meta_path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""The PPO agent: a policy trained by ``train.py`` acting through :class:`agents.base.Agent`.

Torch and Stable-Baselines3 are imported only when a :class:`PPOAgent` is created (``import agents``
stays light). The policy's interface to the env (its ``f3r_interface``: :func:`camera_rate_mode`,
:func:`rate_mode` or torques) and the functions that apply it (:func:`policy_action`,
:func:`to_env_action`) need neither. ``train.py`` trains on the env variant that realises the
interface's action (:func:`make_training_env`: ``Floating3RJointRate-v0``, ``Floating3RCameraRate-v0``);
the agent, which acts on the torque env, applies the same law from the observation.

Evaluation: ``python -m agents.ppo --evaluate`` runs the policy through
:func:`agents.evaluation.rollout` (the one episode recorder, every episode in lockstep), with
:mod:`f3r_eval.metrics`' definitions, the benchmark's and the classical evaluation's:

- **final error**: the pointing angle after the last step of the 500-step episode [deg]
  (:func:`f3r_eval.metrics.final_value`);
- **success**: the pointing angle stays below ``metrics.SUCCESS_THRESHOLD_DEG`` = 0.5 deg at every
  sample of the final ``metrics.HOLD_S`` = 1 s, ``t > t_end - 1 s`` (50 samples;
  :func:`f3r_eval.metrics.success`, "reached and held");
- **settling time**: the time from which the angle stays below 0.5 deg to the episode's end
  (inf if it is not below at the end; :func:`f3r_eval.metrics.settling_time`);
- **steady error** (moving targets): the RMS pointing angle over the final
  ``metrics.TRACKING_WINDOW_S`` = 5 s, ``t > t_end - 5 s`` (250 samples;
  :func:`f3r_eval.metrics.rms_over_window`), the first 5 s being left for acquisition.

Seeds (:mod:`f3r_eval.seeds`): training draws its starts from ``TRAINING``, its periodic evaluation
uses ``EVALUATION`` (from :data:`EVAL_SEED_START` = 500_000), the held-out evaluation here
``HELD_OUT`` (from :data:`HELD_OUT_SEED_START` = 900_000); the classical controller is tuned on
``TUNING`` and the benchmark uses ``BENCHMARK_START`` onward: disjoint ranges.

Usage::

    python -m agents.ppo --evaluate                      # 100 held-out episodes, default task
    python -m agents.ppo --evaluate --target-motion linear
    python -m agents.ppo --evaluate --compare agents.pointing:PointingController
"""

from __future__ import annotations

import argparse
import json
import pickle
import threading
import time
import zipfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

from agents.base import Agent, load_agent
from agents.evaluation import EvaluationSummary, evaluate_agent, rollout
from agents.pointing import PointingController
from agents.search import Searching
from f3r_env.camera_rate import CameraRateLayer
from f3r_env.checks import scalar, vector
from f3r_env.interfaces import BASE_ID, CAMERA_RATE_ID, JOINT_RATE_ID, joint_servo_torque
from f3r_eval import metrics, seeds
from f3r_eval.cli import ArgumentParser, check_output_file, fail, int_in
from f3r_eval.files import atomic_write_text

__all__ = ["PPOAgent", "DEFAULT_POLICY", "EVAL_SEED_START", "HELD_OUT_SEED_START", "TORQUE_MODE", "INTERFACE_MODES",
           "camera_rate_mode", "rate_mode", "CAMERA_RATE_INPUTS", "check_interface", "policy_observation",
           "to_env_action", "normalized_observation", "policy_action", "training_env_id", "make_training_env",
           "PolicyObservation", "vecnormalize_path", "searching_ppo",
           "rollout", "main"]

POLICY_DIR = Path(__file__).resolve().parent / "policies"
DEFAULT_POLICY = POLICY_DIR / "ppo_floating3r.zip"
"""The shipped policy (its record: ``ppo_floating3r.json`` beside it)."""

EVAL_SEED_START = seeds.EVALUATION.start
"""First seed of training's periodic evaluation (:data:`f3r_eval.seeds.EVALUATION`)."""
HELD_OUT_SEED_START = seeds.HELD_OUT.start
"""First seed of the held-out evaluation (:data:`f3r_eval.seeds.HELD_OUT`)."""


TORQUE_MODE = {"mode": "torque"}
"""The policy's action is the env's normalized torque."""

INTERFACE_MODES = ("torque", "rate", "camera_rate")
"""The interfaces a policy can have (its ``f3r_interface["mode"]``)."""


def rate_mode(rate_max=(2.5, 2.5, 2.5), rate_gain=(0.64, 0.64, 0.2), fine_scale: float = 0.01) -> dict[str, Any]:
    """The policy's interface to the env (saved in the model zip as ``f3r_interface``).

    Action: the policy's ``u`` in [-1, 1]^3 is a joint-rate command ``u * rate_max`` [rad/s],
    realised by the proportional joint servo ``action (torque / tau_max) = clip(rate_gain * (u *
    rate_max - rate), -1, 1)`` (:func:`f3r_env.interfaces.joint_servo_torque`). Training runs it in
    the env (``Floating3RJointRate-v0`` at these gains, on the simulator's joint rates); the agent
    closes it on the observed joint rates (obs[12:15]: the same rates rounded to float32). The gains
    give a ~0.1 s time constant (full torque accelerates joints 1-2 at ~16 rad/s^2 and joint 3 at
    ~50 rad/s^2).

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
    layer, :class:`f3r_env.camera_rate.CameraRateLayer`, realises it from the observation alone (the
    classical controller's generalized Jacobian and computed torque, on a state rebuilt from the 18
    observed values and the nominal model). Its acceleration feed-forward makes it stateful: the
    last joint-rate command is carried as the agent's recurrent ``state``.

    The layer is the nominal robot's (``Params()``) at the env's default control period (0.02 s),
    one per thread. The defaults are the shipped policy's (agents/ppo_hyperparams.py), and
    ``Floating3RCameraRate-v0``'s (``max_camera_rate`` = ``rate_max`` = 1 rad/s, the sight
    feed-forward on): through it the policy's commands give the same torques.

    Observation: the line of sight and the joint angles' sin and cos (:data:`CAMERA_RATE_INPUTS`),
    plus ``tanh(los_x / fine_scale), tanh(los_y / fine_scale)`` as in :func:`rate_mode`; not
    normalized (every value is in [-1, 1]). The rates are left to the layer: the command sets the
    camera's rate directly, and a policy that also fed back the line-of-sight rate learned a
    period-2 chatter (``docs/reports/ppo.md``). The policy, :class:`agents.ppo_policy.CentredMlpPolicy`,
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
    """This thread's :class:`f3r_env.camera_rate.CameraRateLayer` (it keeps a private ``MjData``, so
    threads do not share one; it holds no episode state: that is the caller's ``state``). The same
    layer, at the same defaults, is what ``Floating3RCameraRate-v0`` acts through."""
    layer = getattr(_THREAD, "camera_layer", None)
    if layer is None:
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
    if mode not in INTERFACE_MODES:
        raise ValueError(f"unknown policy interface mode {mode!r}; known: {', '.join(INTERFACE_MODES)}")
    if mode == "torque":
        return np.clip(command, -1.0, 1.0).astype(np.float32), None
    observation = np.asarray(observation, dtype=np.float64)
    if mode == "rate":
        return joint_servo_torque(command, observation[..., 12:15], action_mode["rate_max"],
                                  action_mode["rate_gain"]), None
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
        starts = np.asarray(episode_start, dtype=bool).reshape(-1)
        if state.ndim == 1:  # one episode: episode_start True (or SB3's array of one flag) starts it
            if starts.any():
                state[:] = np.nan
        else:
            state[np.broadcast_to(starts, (len(state),))] = np.nan
    command, _ = policy.predict(normalized_observation(observation, normalizer, interface), deterministic=deterministic)
    return to_env_action(command, observation, interface, state)


def training_env_id(interface: dict[str, Any] | None, env_id: str = BASE_ID) -> tuple[str, dict[str, Any]]:
    """The registered env that realises the interface's action inside the env, and the keywords
    that set it to the interface: ``(env id, keywords)``. What ``train.py`` trains on
    (``gymnasium.make(id, **keywords, **env_kwargs)``, then :class:`PolicyObservation`):

    - ``torque``: ``env_id`` itself;
    - ``rate``: ``Floating3RJointRate-v0`` (:class:`f3r_env.interfaces.JointRateServo`) at the
      interface's ``rate_max`` and ``rate_gain``, the law the agent closes on the observation's rates;
    - ``camera_rate``: ``Floating3RCameraRate-v0`` (model-based,
      :class:`f3r_env.interfaces.CameraRateServo`) at the interface's ``rate_max``.

    The variants are of ``Floating3R-v0``: ``ValueError`` naming ``env_id`` for another id with
    ``rate`` or ``camera_rate``."""
    mode = (interface or {}).get("mode", "torque")
    if mode not in INTERFACE_MODES:
        raise ValueError(f"unknown policy interface mode {mode!r}; known: {', '.join(INTERFACE_MODES)}")
    if mode == "torque":
        return env_id, {}
    if env_id != BASE_ID:
        raise ValueError(f"env_id must be {BASE_ID} for the {mode} interface (its variant realises the action), "
                         f"got {env_id!r}")
    if mode == "rate":
        return JOINT_RATE_ID, {"max_joint_rate": list(interface["rate_max"]), "servo_gain": list(interface["rate_gain"])}
    return CAMERA_RATE_ID, {"max_camera_rate": float(interface["rate_max"])}


def make_training_env(interface: dict[str, Any] | None, env_id: str = BASE_ID, **env_kwargs: Any):
    """The env a policy with this interface trains on: the interface's registered env
    (:func:`training_env_id`) made with ``env_kwargs``, seen through :class:`PolicyObservation`
    (none for torque). Its spaces are the policy's; the action is realised by the env."""
    variant, keywords = training_env_id(interface, env_id)
    if (interface or {}).get("mode") == "camera_rate" and env_kwargs.get("sensing") is not None:
        raise ValueError(f"sensing must be None for the PPO agent's camera_rate interface: its policy reads the ideal "
                         f"observation's entries {list(CAMERA_RATE_INPUTS)} (line of sight, sin, cos); the realistic "
                         "arm on camera rates is Floating3RCameraCameraRate-v1, with its own observation")
    env = gymnasium.make(variant, **keywords, **env_kwargs)
    return PolicyObservation(env, interface) if _sees_more_than_the_env(interface) else env


def _sees_more_than_the_env(interface: dict[str, Any] | None) -> bool:
    """Whether the policy sees other values than the env's observation (a selection, fine features)."""
    interface = interface or {}
    return bool(interface.get("fine_scale")) or interface.get("inputs") is not None


class PolicyObservation(gymnasium.ObservationWrapper):
    """What a policy with ``interface`` sees of the env: :func:`policy_observation` (the entries it
    reads, then its fine features). Observation only: the action goes to the env as it is."""

    def __init__(self, env: gymnasium.Env, interface: dict[str, Any]):
        super().__init__(env)
        self.interface = interface
        inputs = interface.get("inputs")
        low = env.observation_space.low if inputs is None else env.observation_space.low[inputs]
        extra = 2 if interface.get("fine_scale") else 0
        low = np.concatenate([low, -np.ones(extra, np.float32)])
        self.observation_space = gymnasium.spaces.Box(low, -low, dtype=np.float32)

    def observation(self, observation):
        return policy_observation(observation, self.interface)


def check_interface(interface: Any, source: str = "f3r_interface") -> dict[str, Any]:
    """A model's ``f3r_interface`` checked (None, a model from before interfaces existed, is the
    torque interface); ValueError naming ``source`` and what is wrong: an unknown mode, or a
    setting missing or out of range."""
    if interface is None:
        return dict(TORQUE_MODE)
    if not isinstance(interface, dict):
        raise ValueError(f"{source} must be a mapping with a 'mode', got {type(interface).__name__}")
    mode = interface.get("mode", "torque")
    if mode not in INTERFACE_MODES:
        raise ValueError(f"{source}: unknown interface mode {mode!r}; known: {', '.join(INTERFACE_MODES)}")
    try:
        if mode == "rate":
            vector(f"{source}['rate_max']", interface["rate_max"], 3, low=0.0, low_inclusive=False)
            vector(f"{source}['rate_gain']", interface["rate_gain"], 3, low=0.0)
        elif mode == "camera_rate":
            scalar(f"{source}['rate_max']", interface["rate_max"], low=0.0, low_inclusive=False)
            inputs = interface.get("inputs")
            if inputs is not None:
                vector(f"{source}['inputs']", inputs, len(inputs), low=0, high=17)
        if mode != "torque":
            scalar(f"{source}['fine_scale']", interface.get("fine_scale", 0.0), low=0.0)
    except KeyError as missing:
        raise ValueError(f"{source}: the {mode} interface needs {missing}") from None
    return interface


def _observation_size(interface: dict[str, Any]) -> int:
    """The length of the observation a policy with ``interface`` sees (:func:`policy_observation`)."""
    inputs = interface.get("inputs")
    return (18 if inputs is None else len(inputs)) + (2 if interface.get("fine_scale") else 0)


def vecnormalize_path(model_path: str | Path) -> Path:
    """Where the VecNormalize statistics of the model saved at ``model_path`` live."""
    model_path = Path(model_path)
    stem = model_path.name[:-4] if model_path.name.endswith(".zip") else model_path.name
    return model_path.with_name(stem + "_vecnormalize.pkl")


def _recorded_normalize_obs(model_path: Path) -> bool | None:
    """Whether the model's record says it normalizes observations: ``hyperparameters.normalize_obs``
    in ``<stem>.json`` beside it (an exported policy's record), else ``resolved.normalize_obs`` in
    the run's ``config.json`` beside it (a train.py run folder); None if neither says."""
    for record, keys in ((model_path.with_suffix(".json"), ("hyperparameters", "normalize_obs")),
                         (model_path.with_name("config.json"), ("resolved", "normalize_obs"))):
        try:
            value = json.loads(record.read_text())
            for key in keys:
                value = value[key]
        except (OSError, ValueError, KeyError, TypeError):
            continue
        if isinstance(value, bool):
            return value
    return None


def _load_normalizer(path: Path):
    """The VecNormalize statistics pickled at ``path`` (a VecNormalize without its venv), for
    inference; ValueError naming the file if it is not that."""
    try:
        with open(path, "rb") as f:
            normalizer = pickle.load(f)
    except OSError:
        raise
    except Exception as error:  # noqa: BLE001  (unpickling a damaged file can raise anything)
        raise ValueError(f"{path}: not readable VecNormalize statistics ({type(error).__name__}: {error})") from None
    if not (callable(getattr(normalizer, "normalize_obs", None)) and hasattr(normalizer, "norm_obs")):
        raise ValueError(f"{path}: not VecNormalize statistics (a pickled {type(normalizer).__name__})")
    normalizer.training = False
    return normalizer


class PPOAgent(Agent):
    """A trained SB3 PPO policy, its interface to the env and, if it normalizes observations,
    its normalization statistics.

    The interface is the model zip's ``f3r_interface`` (:func:`camera_rate_mode` for the shipped
    policy, :func:`rate_mode`, or torques), checked at load (:func:`check_interface`). Through
    ``camera_rate`` the agent is stateful: the recurrent ``state`` of :meth:`predict` is the last
    joint-rate command. Unprivileged: it reads only the observation (the camera-rate layer
    computes with the nominal model).

    The VecNormalize statistics (``<stem>_vecnormalize.pkl`` beside the model) are unpickled only
    when they are needed: not when the model's record (``<stem>.json``, or the run's
    ``config.json``) says the policy normalizes no observation, as the shipped policy's does;
    with no record, they are read if present.

    Args:
        path: the model's ``.zip`` (default: the shipped policy); ``model`` finds ``model.zip``.
        device: torch device for the policy ("cpu").

    Raises:
        FileNotFoundError: ``path`` (as given) does not exist, or the statistics a policy that
            normalizes observations needs are missing.
        ValueError: the file is not a readable SB3 PPO model, its statistics are damaged, its
            ``f3r_interface`` is unknown or incomplete, or its observation size does not match
            the interface's (each naming the file).
    """

    name = "PPO"
    privileged = False
    learned = True
    reads = "observation only: line of sight, joint angles (the policy); rates and gyro (its layer)"
    uses_model = "a learned policy on the nominal model's camera-rate layer"

    def __init__(self, path: str | Path = DEFAULT_POLICY, device: str = "cpu"):
        given = Path(path)
        self.path = given if given.exists() or given.suffix == ".zip" else given.with_name(given.name + ".zip")
        if not self.path.is_file():
            raise FileNotFoundError(2, "PPO policy file not found" if not self.path.is_dir() else
                                    "PPO policy path is a folder, not a model .zip", str(given))
        if not zipfile.is_zipfile(self.path):
            raise ValueError(f"{self.path}: not a PPO model (not a zip archive)")
        from stable_baselines3 import PPO  # torch comes in here, not at ``import agents``

        try:
            self.model = PPO.load(self.path, device=device)
        except Exception as error:  # noqa: BLE001  (a damaged or foreign zip fails anywhere inside SB3)
            raise ValueError(f"{self.path}: not a readable Stable-Baselines3 PPO model "
                             f"({type(error).__name__}: {error})") from None
        self.interface = check_interface(getattr(self.model, "f3r_interface", None), f"{self.path}: f3r_interface")
        shape = getattr(self.model.observation_space, "shape", None)
        if shape != (_observation_size(self.interface),):
            raise ValueError(f"{self.path}: the policy observes shape {shape}, its {self.interface['mode']} "
                             f"interface gives ({_observation_size(self.interface)},)")
        self.obs_normalizer = None
        norm_path = vecnormalize_path(self.path)
        normalizes = _recorded_normalize_obs(self.path)
        if normalizes is True and not norm_path.exists():
            raise FileNotFoundError(2, "the policy normalizes observations but its statistics are missing",
                                    str(norm_path))
        if normalizes is not False and norm_path.exists():
            self.obs_normalizer = _load_normalizer(norm_path)

    def normalize(self, observation: np.ndarray) -> np.ndarray:
        """The observation as the policy saw it in training (extended, normalized and clipped)."""
        return normalized_observation(observation, self.obs_normalizer, self.interface)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Action(s) for one observation (18,) or a batch (n, 18), and the next recurrent state:
        None for the torque and rate interfaces, the last joint-rate command(s) for ``camera_rate``
        (pass it back; ``episode_start`` True, or ``state`` None, starts an episode afresh)."""
        return policy_action(self.model.policy, self.obs_normalizer, self.interface, observation, state,
                             episode_start, deterministic)


def searching_ppo(path=None) -> Searching:
    """The shipped PPO policy (:class:`agents.ppo.PPOAgent`) with the sweep search; on the camera
    sensor it reads the image point as a line of sight (:func:`agents.search.sensed_as_ideal`): it was trained on
    the ideal observation, whose layout the camera's does not have. The line of sight's rate it is
    given is that of a target fixed in space (``fixed_sight``), which turns its camera-rate layer's
    feed-forward off: on the camera the frame-difference rate is late, and fed forward it made the
    policy's pointing worse (measured on tuning seeds 10_600-10_607 of ``Floating3RCamera-v0``, targets
    starting in view; no episode succeeded either way). Batched (its forward passes run
    for every episode of a batch at once)."""
    return Searching(PPOAgent(DEFAULT_POLICY if path is None else path), converts=True, batched=True, fixed_sight=True,
                     reads="observation only (on the camera: the image point as a line of sight, its rate that of a "
                           "fixed target; trained on the ideal observation)",
                     uses_model="a learned policy on the nominal model's camera-rate layer")


# -- the command line ------------------------------------------------------------------------------


def _report(label: str, summary: EvaluationSummary) -> str:
    d = summary.as_dict()
    return (f"{label:>16}: success {100 * d['success_rate']:5.1f} %  median final {d['median_final_error_deg']:.3g} deg"
            f"  p90 final {d['p90_final_error_deg']:.3g} deg  median steady {d['median_steady_error_deg']:.3g} deg"
            f"  median settle {d['median_settle_time_s']:.2f} s  mean return {d['mean_return']:.2f}"
            f"  diverged {d['diverged']}")


PROG = "python -m agents.ppo"
MAX_EPISODES = len(seeds.HELD_OUT)


def build_parser():
    parser = ArgumentParser(prog=PROG, description=__doc__.split("\n\n")[0],
                            formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--evaluate", action="store_true", help="evaluate the policy on held-out seeds")
    parser.add_argument("--policy", default=str(DEFAULT_POLICY), help="model .zip to evaluate")
    parser.add_argument("--episodes", type=int_in(1, MAX_EPISODES), default=100,
                        help=f"number of episodes, in [1, {MAX_EPISODES}]")
    parser.add_argument("--seed-start", type=int_in(0, 2**32 - 1 - MAX_EPISODES), default=HELD_OUT_SEED_START,
                        help="first episode seed")
    parser.add_argument("--target-motion", default="static", choices=("static", "linear", "circular"),
                        help="env target_motion (the default task is static)")
    parser.add_argument("--compare", default=None,
                        help="also evaluate this agent ('module:Class', e.g. agents.pointing:PointingController)")
    parser.add_argument("--json", default=None, help="write the summaries to this JSON file (its folder must exist)")
    parser.add_argument("--document", action="store_true",
                        help="the full documented evaluation: 100 held-out static episodes, the same seeds with "
                             "target_motion='linear', and agents.pointing:PointingController beside it; the results "
                             "are written into the policy's JSON (<policy>.json: 'held_out', 'check')")
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """The command line (module docstring); returns the exit status (2, with one line on stderr,
    for a refused option, policy file, agent or output file: checked before any episode runs)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not (args.evaluate or args.document):
        parser.print_help()
        return 0
    try:
        json_path = check_output_file("--json", args.json) if args.json else None
        other = None
        if args.compare and not args.document:
            try:
                other = load_agent(args.compare)
            except Exception as error:  # noqa: BLE001  (an agent's import or constructor may fail any way)
                return fail(PROG, f"--compare {args.compare}: {type(error).__name__}: {error}")
        agent = PPOAgent(args.policy)
    except (OSError, ValueError) as error:
        return fail(PROG, str(error))
    if args.document:
        meta_path = Path(agent.path).with_suffix(".json")
        try:
            meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
        except (OSError, ValueError) as error:
            return fail(PROG, f"cannot read the policy's record {meta_path}: {error}")
        return _document(args, agent, meta, meta_path)
    seeds_run = list(range(args.seed_start, args.seed_start + args.episodes))
    env_kwargs = {} if args.target_motion == "static" else {"target_motion": args.target_motion}
    results = {"seeds": [seeds_run[0], seeds_run[-1]], "env_kwargs": env_kwargs}
    start = time.perf_counter()
    summary = rollout(agent.predict, seeds_run, env_kwargs=env_kwargs)
    print(_report("PPO", summary) + f"  ({time.perf_counter() - start:.1f} s)")
    results["ppo"] = summary.as_dict()
    if other is not None:
        start = time.perf_counter()
        other_summary = evaluate_agent(other, seeds_run, env_kwargs=env_kwargs)
        label = other.name
        print(_report(label[:16], other_summary) + f"  ({time.perf_counter() - start:.1f} s)")
        results["compare"] = {"agent": args.compare, **other_summary.as_dict()}
        ratio = summary.median_final_error_deg / max(other_summary.median_final_error_deg, 1e-12)
        print(f"median final error PPO / {label}: {ratio:.2f}")
    if json_path is not None:
        return _write_json(json_path, results)
    return 0


def _write_json(path: Path, data: dict[str, Any]) -> int:
    """``data`` to ``path`` atomically; 2 with one line if it cannot be written."""
    try:
        atomic_write_text(path, json.dumps(data, indent=2) + "\n")
    except OSError as error:
        return fail(PROG, f"could not write {path}: {error.strerror or error}")
    print(f"wrote {path}")
    return 0


def _document(args, agent: PPOAgent, meta: dict[str, Any], meta_path: Path) -> int:
    """The documented evaluation (``--document``), written into the policy's record ``meta_path``."""
    seeds_run = list(range(args.seed_start, args.seed_start + args.episodes))
    results: dict[str, Any] = {
        "seeds": [seeds_run[0], seeds_run[-1]],
        "success": f"< {metrics.SUCCESS_THRESHOLD_DEG} deg at every sample with t > t_end - {metrics.HOLD_S:g} s "
                   "(f3r_env.metrics.success)",
        "steady": f"RMS angle over t > t_end - {metrics.TRACKING_WINDOW_S:g} s (f3r_env.metrics.rms_over_window)"}
    per_episode = None
    for motion in ("static", "linear"):
        env_kwargs = {} if motion == "static" else {"target_motion": motion}
        summary = rollout(agent.predict, seeds_run, env_kwargs=env_kwargs)
        print(_report(f"PPO {motion}", summary))
        results[f"ppo_{motion}"] = summary.as_dict()
        if motion == "static":
            per_episode = summary
        other = evaluate_agent(PointingController(), seeds_run, env_kwargs=env_kwargs)
        print(_report(f"classical {motion}", other))
        results[f"classical_{motion}"] = other.as_dict()
    check_n = min(10, len(seeds_run))
    meta["held_out"] = results
    meta["check"] = {"seed_start": seeds_run[0], "episodes": check_n,
                     "success_rate": float(np.mean(per_episode.held[:check_n])),
                     "median_final_error_deg": float(np.median(per_episode.final_error_deg[:check_n]))}
    return _write_json(meta_path, meta)


if __name__ == "__main__":
    raise SystemExit(main())

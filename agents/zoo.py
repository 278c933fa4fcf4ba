"""Policies trained by rl-baselines3-zoo (``python -m rl_zoo3.train``) as Floating3R agents.

:class:`ZooAgent` loads a model the zoo saved (a Stable-Baselines3 or sb3-contrib algorithm) and
rebuilds, from the run's own ``config.yml``, what stood between one env and the policy in training:

- the zoo's ``env_wrapper`` :class:`EncoderJointRateServo` (the joint-rate interface of
  ``hyperparams/realistic.yml``), applied to the policy's action;
- the zoo's ``env_wrapper`` :class:`f3r_env.interfaces.FineSight` (an observation feature of
  ``hyperparams/ppo.yml``: a deterministic function of the observation), applied to the observation
  by FineSight's own ``observation`` method;
- the zoo's ``env_wrapper`` :class:`f3r_env.interfaces.KeepObservation` (the policy sees only some
  of the observation's entries), applied likewise, in the order the run's ``env_wrapper`` lists
  them (the converted earlier PPO, ``agents/policies/ppo_v0``: FineSight, then the 11 entries kept);
- a run of ``Floating3RJointRate-v0`` (the env's joint servo, :class:`f3r_env.interfaces.JointRateServo`):
  the policy's joint-rate command is realised as the torque of that servo's law at its gains
  (the run's ``max_joint_rate`` / ``servo_gain``, by default :data:`f3r_env.interfaces.MAX_JOINT_RATE`
  and :data:`f3r_env.interfaces.SERVO_GAIN`), closed on the observation's joint rates
  (:func:`servo_torque`), so the agent acts on the torque env ``Floating3R-v0`` and its camera variants;
- a run of ``Floating3RCameraRate-v0/-v1`` (the env's :class:`f3r_env.interfaces.CameraRateServo`):
  the policy's 2-value camera-rate command is turned into torques by that same servo, built agent-side
  with the run's settings (``max_camera_rate``, ``sight_feedforward``, ``nominal_params``) and given
  each step's observation and its own acceleration feed-forward memory, so that its torques are the
  env servo's (the same layer, :class:`f3r_env.camera_rate.CameraRateLayer`, on the same float32
  observation: the same trajectory, bit for bit; tests/test_zoo_shipped_policies.py);
- a run of a ``-v1`` id: its observation is the v0 one plus the two fine-sight entries, which the
  agent recomputes (FineSight at the run's ``fine_sight_scale``), so it acts on the v0 or the v1 env;
- the ``VecNormalize`` statistics (``vecnormalize.pkl``, observation normalization and clipping;
  none are read where the run's ``normalize`` leaves the observation alone, ``norm_obs`` False);
- the zoo's ``frame_stack`` (``VecFrameStack``: the last ``k`` normalized observations, oldest
  first, zeros before the episode's first);
- a recurrent policy's LSTM state (sb3-contrib's ``RecurrentPPO``, the zoo's ``ppo_lstm``).

so that ``predict(observation)`` on a single unwrapped env's observation gives the trained policy's
action in the torque env's action space (normalized torques). On the ideal observation the joint
rates are the simulator's rounded to float32, so the agent-side servo's torque is the env servo's
up to that rounding: the same float32 torque where the rates are float32 numbers, otherwise apart by
at most the gain times the rates' rounding plus one float32 ulp of the torque (about a third of the
steps differ, by ~1e-7 at most; tests/test_zoo_shipped_policies.py). The memory (stack, LSTM state) is the
``state`` that :meth:`ZooAgent.predict` returns and takes back; :meth:`ZooAgent.reset` starts it
afresh.

A run of any other env id is refused, naming the ids it acts for (:data:`ACTS_FOR`).

Layout of a zoo run (``logs/<algo>/<env id>_<n>/``): the model ``<env id>.zip`` (or
``best_model.zip``) and a folder ``<env id>/`` holding ``config.yml``, ``args.yml`` and, with
``normalize``, ``vecnormalize.pkl``. The shipped policies keep that layout
(``agents/policies/realistic_ppo``, ``zoo_ppo_torque``, ``zoo_ppo_joint_rate`` of the v0 ids;
``zoo_ppo_camera_rate_v1``, ``zoo_ppo_joint_rate_v1``, ``zoo_ppo_torque_v1`` of the v1 ids;
``ppo_v0``, the earlier default PPO of the earlier ``train.py`` (``ppo_floating3r.zip``) in this
layout, converted by a script of commit 2750817; a record JSON beside each). ``train.py`` writes
every model it keeps in this layout (``runs/<run>/final/<env id>.zip``).

Torch, Stable-Baselines3 and sb3-contrib are imported only when a :class:`ZooAgent` is created.
"""

from __future__ import annotations

import ast
import importlib
import pickle
import zipfile
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np
import yaml

from agents.base import Agent
from agents.search import Searching
from f3r_env.camera_rate import IDEAL_SIZE, SENSED_SIZE
from f3r_env.env import OBSERVATION_NAMES, EnvConfig
from f3r_env.interfaces import (
    BASE_ID,
    CAMERA_RATE_ID,
    JOINT_RATE_ID,
    MAX_CAMERA_RATE,
    MAX_JOINT_RATE,
    SERVO_GAIN,
    V1_DEFAULTS,
    V1_IDS,
    CameraRateServo,
    FineSight,
    JointRateServo,
    KeepObservation,
    joint_servo_torque,
    servo_parameters,
)
from f3r_env.sensing import SENSED_OBSERVATION_NAMES

__all__ = ["EncoderJointRateServo", "servo_torque", "joint_rate_estimates", "ZooAgent", "ALGORITHMS",
           "DEFAULT_REALISTIC_POLICY", "realistic_agent", "DEFAULT_TORQUE_POLICY", "DEFAULT_JOINT_RATE_POLICY",
           "torque_agent", "joint_rate_agent", "MODEL_FREE", "searching_zoo_torque", "searching_zoo_joint_rate",
           "ACTS_FOR", "CAMERA_RATE_MODEL", "DEFAULT_CAMERA_RATE_V1_POLICY", "DEFAULT_JOINT_RATE_V1_POLICY",
           "DEFAULT_TORQUE_V1_POLICY", "camera_rate_agent", "torque_v1_agent", "joint_rate_v1_agent",
           "searching_zoo_camera_rate", "searching_zoo_torque_v1", "searching_zoo_joint_rate_v1",
           "DEFAULT_PPO_V0_POLICY", "ppo_v0_agent", "searching_ppo_v0"]

POLICY_DIR = Path(__file__).resolve().parent / "policies"
DEFAULT_REALISTIC_POLICY = POLICY_DIR / "realistic_ppo" / "Floating3RCamera-v0.zip"
"""The shipped realistic-track policy (its record: ``realistic_ppo.json`` beside its folder)."""
DEFAULT_TORQUE_POLICY = POLICY_DIR / "zoo_ppo_torque" / "Floating3R-v0.zip"
"""The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3R-v0`` entry (torque interface, FineSight;
its record: ``zoo_ppo_torque.json``)."""
DEFAULT_JOINT_RATE_POLICY = POLICY_DIR / "zoo_ppo_joint_rate" / "Floating3RJointRate-v0.zip"
"""The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3RJointRate-v0`` entry (joint-rate interface,
FineSight; its record: ``zoo_ppo_joint_rate.json``)."""
DEFAULT_CAMERA_RATE_V1_POLICY = POLICY_DIR / "zoo_ppo_camera_rate_v1" / "Floating3RCameraRate-v1.zip"
"""The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3RCameraRate-v1`` entry (camera-rate
interface, the v1 observation; its record: ``zoo_ppo_camera_rate_v1.json``)."""
DEFAULT_JOINT_RATE_V1_POLICY = POLICY_DIR / "zoo_ppo_joint_rate_v1" / "Floating3RJointRate-v1.zip"
"""The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3RJointRate-v1`` entry (its record:
``zoo_ppo_joint_rate_v1.json``)."""
DEFAULT_TORQUE_V1_POLICY = POLICY_DIR / "zoo_ppo_torque_v1" / "Floating3R-v1.zip"
"""The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3R-v1`` entry (its record:
``zoo_ppo_torque_v1.json``)."""
DEFAULT_PPO_V0_POLICY = POLICY_DIR / "ppo_v0" / "Floating3RCameraRate-v0.zip"
"""The earlier default PPO (the earlier ``train.py``'s run, ``ppo_floating3r.zip``, the benchmark's
``ppo-v0``) in the zoo's layout (camera-rate interface of ``Floating3RCameraRate-v0``; its record,
``ppo_v0.json``, says how it was converted)."""
MODEL_FREE = "none (model-free)"
"""The ``uses_model`` label of a :class:`ZooAgent` on the torque or joint-rate interface: it uses no
model of the robot."""
CAMERA_RATE_MODEL = "a learned policy on the nominal model's camera-rate layer"
"""The ``uses_model`` label of a :class:`ZooAgent` of a camera-rate run: the policy is model-free,
its commands are realised through the nominal model (:class:`f3r_env.camera_rate.CameraRateLayer`)."""

ALGORITHMS = {
    "ppo": ("stable_baselines3", "PPO"), "a2c": ("stable_baselines3", "A2C"), "sac": ("stable_baselines3", "SAC"),
    "td3": ("stable_baselines3", "TD3"), "ddpg": ("stable_baselines3", "DDPG"),
    "ppo_lstm": ("sb3_contrib", "RecurrentPPO"), "tqc": ("sb3_contrib", "TQC"), "trpo": ("sb3_contrib", "TRPO"),
}
"""The zoo's algorithm names this module loads: name -> (package, class)."""

_RATE_NAMES = ("theta1_rate", "theta2_rate", "theta3_rate")
_DEFAULT_CTRL_DT = EnvConfig.__dataclass_fields__["ctrl_dt"].default
"""[s] The env's default control period (a camera-rate run's layer steps at its env's ``ctrl_dt``)."""
_RATES = {len(names): [names.index(name) for name in _RATE_NAMES]
          for names in (SENSED_OBSERVATION_NAMES, OBSERVATION_NAMES)}
"""Where the joint rates are in an observation of each size, found by name: the sensed layout's
encoder rate estimates (:data:`f3r_env.sensing.SENSED_OBSERVATION_NAMES`, 17 values), the ideal
layout's joint rates (:data:`f3r_env.env.OBSERVATION_NAMES`, 18)."""


ENCODER_SERVO_GAIN = (3.0, 3.0, 0.6)
"""[normalized torque per rad/s] The encoder servo's default gains: those the shipped realistic policy
(``agents/policies/realistic_ppo``) was trained with, kept here so that it acts as trained whatever
:data:`f3r_env.interfaces.SERVO_GAIN` (the env's own servo) becomes."""


def joint_rate_estimates(observation: np.ndarray) -> np.ndarray:
    """The joint rates [rad/s] an observation (17 sensed or 18 ideal values, or a batch) reports."""
    obs = np.asarray(observation, dtype=np.float64)
    where = _RATES.get(obs.shape[-1] if obs.ndim else 0)
    if where is None:
        raise ValueError(f"observation must have 17 (sensed) or 18 (ideal) values, got shape {obs.shape}")
    return obs[..., where]


def servo_torque(command: np.ndarray, observation: np.ndarray, max_joint_rate=MAX_JOINT_RATE,
                 servo_gain=ENCODER_SERVO_GAIN) -> np.ndarray:
    """The normalized torque ``clip(servo_gain * (clip(command, -1, 1) * max_joint_rate - rate), -1, 1)``
    (float32) with ``rate`` the observation's joint rates (:func:`joint_rate_estimates`): the
    proportional joint servo of :class:`f3r_env.interfaces.JointRateServo`, closed on what the
    observation reports instead of the simulator's true rates. Batched or not."""
    return joint_servo_torque(command, joint_rate_estimates(observation), max_joint_rate, servo_gain)


class EncoderJointRateServo(gymnasium.Wrapper):
    """Joint-rate commands realised by a proportional servo on the observation's joint rates.

    Action ``Box(-1, 1, (3,))``: ``u`` commands the joint rates ``u * max_joint_rate`` [rad/s]; each
    step applies :func:`servo_torque` of ``u`` and the last observation (on the camera sensor, the
    encoders' rate estimates: delayed and noisy as the sensor makes them). Unlike
    :class:`f3r_env.interfaces.JointRateServo`, which reads the simulator's true joint rates, this
    servo reads nothing but the observation, so an agent can apply it itself (:class:`ZooAgent`
    does) and stays observation-only. Gains default to :data:`ENCODER_SERVO_GAIN`, rates to the env's
    servo's (:data:`f3r_env.interfaces.MAX_JOINT_RATE`).
    ``info["joint_rate_command"]``: the commanded rate [rad/s]. Observation and reward unchanged.
    """

    def __init__(self, env: gymnasium.Env, max_joint_rate=MAX_JOINT_RATE, servo_gain=ENCODER_SERVO_GAIN):
        super().__init__(env)
        self.max_joint_rate, self.servo_gain = servo_parameters(max_joint_rate, servo_gain)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self._observation: np.ndarray | None = None

    def reset(self, **kwargs):
        observation, info = self.env.reset(**kwargs)
        self._observation = np.array(observation)
        return observation, info

    def step(self, action):
        if self._observation is None:
            raise RuntimeError("reset the env before stepping it")
        command = np.asarray(action, dtype=np.float64)
        if command.shape != (3,):
            raise ValueError(f"action must have shape (3,), got shape {command.shape}")
        torque = servo_torque(command, self._observation, self.max_joint_rate, self.servo_gain)
        observation, reward, terminated, truncated, info = self.env.step(torque)
        self._observation = np.array(observation)
        info["joint_rate_command"] = np.clip(command, -1.0, 1.0) * self.max_joint_rate
        return observation, reward, terminated, truncated, info


# -- loading a zoo run -----------------------------------------------------------------------------

_REWARD_ONLY_WRAPPERS = ("f3r_env.interfaces.SightRateCost",)
"""Training wrappers that change only the reward: nothing to reproduce when acting."""
_SERVO = f"{__name__}.EncoderJointRateServo"
_FINE_SIGHT = "f3r_env.interfaces.FineSight"
_KEEP = "f3r_env.interfaces.KeepObservation"
_OBSERVATION_WRAPPERS = {_FINE_SIGHT: FineSight, _KEEP: KeepObservation}
"""The observation wrappers of a run's ``env_wrapper`` that :class:`ZooAgent` applies itself."""


class _ObservationOnly(gymnasium.Env):
    """An env that is only an observation space: what :class:`FineSight` wraps so that the agent
    calls FineSight's own ``observation`` (no second copy of its formula). Never reset or stepped."""

    def __init__(self, size: int):
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)

    def step(self, action):  # pragma: no cover  (never called)
        raise RuntimeError("an observation-space holder is not stepped")

    def reset(self, *, seed=None, options=None):  # pragma: no cover  (never called)
        raise RuntimeError("an observation-space holder is not reset")


class _RunLoader(yaml.SafeLoader):
    """A safe YAML loader that also reads the zoo's ``!!python/object/apply:collections.OrderedDict``
    (a list of key-value pairs) as a dict, and nothing else beyond safe YAML."""


def _ordered_dict(loader, node):
    """``OrderedDict(pairs)`` as the zoo dumps it: one argument, the list of (key, value) pairs."""
    arguments = loader.construct_sequence(node, deep=True) if isinstance(node, yaml.SequenceNode) else []
    if len(arguments) != 1:
        raise ValueError("an OrderedDict must be given one list of pairs")
    return {key: value for key, value in arguments[0]}


_RunLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", _ordered_dict)


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        with open(path, encoding="utf-8") as handle:
            data = yaml.load(handle, Loader=_RunLoader)  # noqa: S506  (a safe loader plus one tag)
    except (OSError, yaml.YAMLError, ValueError, TypeError) as error:
        raise ValueError(f"{path}: not a readable rl-zoo3 run file ({type(error).__name__}: {error})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not a readable rl-zoo3 run file (expected a mapping, got {type(data).__name__})")
    return data


def _normalizes_observations(normalize: Any, run_dir: Path | None) -> bool:
    """Whether a run's ``normalize`` (its ``config.yml`` entry: a boolean, or the zoo's dict of
    ``VecNormalize`` keywords, as a mapping or a string of a dict literal) normalizes the policy's
    observations: ``norm_obs`` (VecNormalize's default, True) unless it is False; a run that
    normalizes only its reward leaves the observation as it is."""
    if isinstance(normalize, str):
        try:
            normalize = ast.literal_eval(normalize)
        except (ValueError, SyntaxError):
            raise ValueError(f"{run_dir}: config.yml's normalize {normalize!r} is neither a boolean nor a dict "
                             "literal of VecNormalize keywords") from None
    if isinstance(normalize, dict):
        return bool(normalize.get("norm_obs", True))
    return bool(normalize)


def _sensed_run(env_id: str | None, env_kwargs: dict[str, Any] | None) -> bool:
    """Whether a run's env gives the camera sensor's observation: ``sensing`` set by its id's
    registration or its ``env_kwargs`` (a run that records no id is taken as ideal)."""
    registered = gymnasium.registry.get(env_id) if env_id is not None else None
    kwargs = {**(registered.kwargs if registered is not None else {}), **(env_kwargs or {})}
    return kwargs.get("sensing") is not None


def _interface_of(env: Any) -> gymnasium.Wrapper | None:
    """The action interface ``env`` realises itself: the :class:`f3r_env.interfaces.JointRateServo` or
    :class:`~f3r_env.interfaces.CameraRateServo` in its wrapper chain, None for a torque env."""
    while env is not None:
        if isinstance(env, (JointRateServo, CameraRateServo)):
            return env
        env = getattr(env, "env", None)
    return None


def _run_folder(model_path: Path) -> Path | None:
    """The zoo's folder of the run's files (``config.yml``) for a model zip: ``<dir>/<stem>/`` or,
    for ``best_model.zip`` and the like, the one folder beside it that holds a ``config.yml``."""
    own = model_path.with_suffix("")
    if (own / "config.yml").is_file():
        return own
    found = sorted(p.parent for p in model_path.parent.glob("*/config.yml"))
    if len(found) > 1:
        raise ValueError(f"{model_path}: several run folders beside it ({', '.join(str(p) for p in found)}); "
                         "pass run_dir=")
    return found[0] if found else None


def _wrappers(config: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The zoo's ``env_wrapper`` entry as (import path, keywords) pairs."""
    entry = config.get("env_wrapper")
    if entry is None:
        return []
    items = entry if isinstance(entry, list) else [entry]
    pairs = []
    for item in items:
        if isinstance(item, str):
            pairs.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            (name, kwargs), = item.items()
            pairs.append((str(name), dict(kwargs or {})))
        else:
            raise ValueError(f"env_wrapper entry {item!r} is neither a name nor a one-key mapping")
    return pairs


def _algorithm_class(name: str):
    if name not in ALGORITHMS:
        raise ValueError(f"algo must be one of {sorted(ALGORITHMS)}, got {name!r}")
    package, attribute = ALGORITHMS[name]
    return getattr(importlib.import_module(package), attribute)


_ACTING_ONLY = {"learning_rate": 0.0, "lr_schedule": lambda _: 0.0, "clip_range": lambda _: 0.0}
"""What :class:`ZooAgent` loads in place of a model's training schedules (unused when acting)."""


_JOINT_RATE_V1 = "Floating3RJointRate-v1"
_CAMERA_RATE_V1 = "Floating3RCameraRate-v1"
ACTS_FOR = {BASE_ID: "torque", "Floating3R-v1": "torque", "Floating3RCamera-v0": "torque",
            JOINT_RATE_ID: "joint rate", _JOINT_RATE_V1: "joint rate",
            CAMERA_RATE_ID: "camera rate", _CAMERA_RATE_V1: "camera rate"}
"""The env ids whose runs :class:`ZooAgent` acts for -> the policy's action interface: ``torque``
(the env's normalized torques, as they are or through the run's :class:`EncoderJointRateServo`),
``joint rate`` (the env servo's law, agent-side) or ``camera rate`` (the env's
:class:`f3r_env.interfaces.CameraRateServo`, agent-side). A v1 id's run acts on the v0 or the v1
observation. A run that records no env id (no ``args.yml``) is used as it is."""


class _LayerHolder(_ObservationOnly):
    """What the agent-side :class:`f3r_env.interfaces.CameraRateServo` wraps: the observation space
    of the env the policy was trained on, its ``ctrl_dt`` [s] and whether it was sensed (the servo
    then reads the encoders' and gyro's layout). Never reset or stepped."""

    def __init__(self, size: int, ctrl_dt: float, sensed: bool):
        super().__init__(size)
        self.ctrl_dt = ctrl_dt
        self.sensing = "camera" if sensed else None


class ZooAgent(Agent):
    """A policy saved by ``python -m rl_zoo3.train``, acting on one env's observation (module docstring).

    Args:
        path: the model's ``.zip`` (``<env id>.zip`` or ``best_model.zip`` of a zoo run).
        algo: the zoo's algorithm name (:data:`ALGORITHMS`); None reads it from the run's ``args.yml``.
        run_dir: the folder holding ``config.yml`` (and ``vecnormalize.pkl``); None finds it beside
            the model as the zoo lays it out. A model with no such folder is used as it is (no
            wrapper, no normalization, no stack).
        device: torch device ("cpu").
        name: the label in tables.
        round_servo_input: a camera-rate run's agent-side servo reads the observation rounded to
            float32 (True, the default), as the env's servo reads the env's own float32 observation;
            False: at the precision it is given (a float64 observation, such as the camera sensor's
            converted by :func:`agents.search.sensed_as_ideal`, unrounded), as
            the earlier ``PPOAgent``'s layer read it (:func:`ppo_v0_agent` keeps that). On the
            ideal observation, float32 already, the two are the same.

    Attributes: ``frame_stack`` (1 if none), ``recurrent``, ``servo`` (the keywords of
    :func:`servo_torque` that realise the policy's joint-rate command, or None: the policy's action is
    the env's), ``joint_rate_env`` (trained on ``Floating3RJointRate-v0/-v1``), ``camera_rate_env``
    (trained on ``Floating3RCameraRate-v0/-v1``) and ``camera_rate_servo`` (the agent-side
    :class:`f3r_env.interfaces.CameraRateServo`, or None), ``fine_sight`` (the
    :class:`f3r_env.interfaces.FineSight` applied to the observation, or None), ``keep`` (the
    :class:`f3r_env.interfaces.KeepObservation`, or None), ``observation_wrappers`` (those applied, in
    the run's order), ``observation_size``
    (values per observation the agent reads: 18 ideal, 17 sensed), ``env_id`` and ``env_kwargs`` of
    training (None if not recorded), ``interface``, ``reads`` and ``uses_model`` (labels for reports),
    ``acts_raw`` (set by :meth:`reset` given the env: the env realises the interface, the actions are
    the policy's own; otherwise they are the torque env's, the interface realised here).

    Raises:
        FileNotFoundError: ``path`` does not exist, or ``config.yml`` asks for observation
            normalization and ``vecnormalize.pkl`` is missing.
        ValueError: not a readable model of that algorithm, damaged run files, a run of an env id
            not in :data:`ACTS_FOR`, a training wrapper that changes the action or observation in a
            way this agent cannot reproduce.
    """

    name = "zoo"
    privileged = False
    learned = True
    batched = True

    def __init__(self, path: str | Path, algo: str | None = None, run_dir: str | Path | None = None,
                 device: str = "cpu", name: str | None = None, round_servo_input: bool = True):
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(2, "zoo model file not found" if not self.path.is_dir() else
                                    "zoo model path is a folder, not a model .zip", str(self.path))
        if not zipfile.is_zipfile(self.path):
            raise ValueError(f"{self.path}: not a Stable-Baselines3 model (not a zip archive)")
        self.run_dir = Path(run_dir) if run_dir is not None else _run_folder(self.path)
        config = _read_yaml(self.run_dir / "config.yml") if self.run_dir is not None else {}
        args_path = self.run_dir / "args.yml" if self.run_dir is not None else None
        args = _read_yaml(args_path) if args_path is not None and args_path.is_file() else {}
        self.algo = algo if algo is not None else args.get("algo", "ppo")
        self.env_id = args.get("env")
        self.env_kwargs = config.get("env_kwargs")
        self.frame_stack = int(config.get("frame_stack") or 1)
        if not isinstance(round_servo_input, (bool, np.bool_)):
            raise ValueError(f"round_servo_input must be True or False, got {round_servo_input!r}")
        self.round_servo_input = bool(round_servo_input)
        self.servo = None
        chain: list[tuple[str, dict[str, Any]]] = []  # the observation wrappers, in the run's order
        for wrapper, kwargs in _wrappers(config):
            if wrapper == _SERVO:
                rate, gain = servo_parameters(kwargs.get("max_joint_rate", MAX_JOINT_RATE),
                                              kwargs.get("servo_gain", ENCODER_SERVO_GAIN))
                self.servo = {"max_joint_rate": rate, "servo_gain": gain}
            elif wrapper in _OBSERVATION_WRAPPERS:
                chain.append((wrapper, kwargs))
            elif wrapper not in _REWARD_ONLY_WRAPPERS:
                raise ValueError(f"{self.path}: trained with the env wrapper {wrapper}, which ZooAgent cannot "
                                 f"reproduce (it knows {_SERVO}, {_FINE_SIGHT}, {_KEEP} and the reward-only "
                                 f"{', '.join(_REWARD_ONLY_WRAPPERS)})")
        if self.env_id is not None and self.env_id not in ACTS_FOR:
            raise ValueError(f"{self.path}: a {self.env_id} run; ZooAgent acts for the runs of {', '.join(ACTS_FOR)} "
                             "(the torque, joint-rate or camera-rate interface on the Floating3R observation)")
        if self.env_id in V1_IDS:  # the v1 observation: the v0 one and its two fine-sight entries, the env's own
            scale = (self.env_kwargs or {}).get("fine_sight_scale", V1_DEFAULTS["fine_sight_scale"])
            if scale:
                chain.insert(0, (_FINE_SIGHT, {"scale": scale}))
        for wrapper in _OBSERVATION_WRAPPERS:
            times = sum(name == wrapper for name, _ in chain)
            if times > 1:
                raise ValueError(f"{self.path}: trained with {wrapper} {times} times; ZooAgent applies it once")
        self.joint_rate_env = ACTS_FOR.get(self.env_id) == "joint rate"
        self.camera_rate_env = ACTS_FOR.get(self.env_id) == "camera rate"
        if self.camera_rate_env and self.servo is not None:
            raise ValueError(f"{self.path}: a {self.env_id} run with {_SERVO} as well (two servos in series)")
        if self.joint_rate_env:
            if self.servo is not None:
                raise ValueError(f"{self.path}: a {JOINT_RATE_ID} run with {_SERVO} as well (two servos in series)")
            kwargs = self.env_kwargs or {}
            rate, gain = servo_parameters(kwargs.get("max_joint_rate", MAX_JOINT_RATE),
                                          kwargs.get("servo_gain", SERVO_GAIN))
            self.servo = {"max_joint_rate": rate, "servo_gain": gain}
        self.normalizer = None
        if _normalizes_observations(config.get("normalize"), self.run_dir):
            stats = self.run_dir / "vecnormalize.pkl"
            if not stats.is_file():
                raise FileNotFoundError(2, "the run normalizes observations but its statistics are missing", str(stats))
            try:
                with open(stats, "rb") as handle:
                    self.normalizer = pickle.load(handle)  # noqa: S301  (the run's own statistics)
                self.normalizer.training = False
                self.normalizer.normalize_obs(np.zeros((1, 1), dtype=np.float32)[:0])
            except Exception as error:  # noqa: BLE001  (a damaged pickle fails anywhere)
                raise ValueError(f"{stats}: not readable VecNormalize statistics ({type(error).__name__}: {error})") \
                    from None
        cls = _algorithm_class(self.algo)
        try:
            # Acting needs no training schedule: the zoo pickles its own (rl_zoo3.utils.linear_schedule
            # for lin_3e-4), which would make loading import rl_zoo3 (rl_zoo3.enjoy replaces them alike).
            self.model = cls.load(self.path, device=device, custom_objects=_ACTING_ONLY)
        except Exception as error:  # noqa: BLE001  (a damaged or foreign zip fails anywhere inside SB3)
            raise ValueError(f"{self.path}: not a readable {cls.__name__} model ({type(error).__name__}: {error})") \
                from None
        self.recurrent = self.algo == "ppo_lstm"
        shape = self.model.observation_space.shape
        if shape is None or len(shape) != 1 or shape[0] % self.frame_stack:
            raise ValueError(f"{self.path}: the policy observes shape {shape}, not {self.frame_stack} stacked vectors")
        per_step = shape[0] // self.frame_stack
        names = [wrapper for wrapper, _ in chain]
        if _KEEP in names:  # what the agent reads is the env's observation, whatever the policy keeps of it
            self.observation_size = SENSED_SIZE if _sensed_run(self.env_id, self.env_kwargs) else IDEAL_SIZE
        else:
            self.observation_size = per_step - 2 * names.count(_FINE_SIGHT)  # FineSight appends two values
            if _FINE_SIGHT in names and self.observation_size < 2:
                raise ValueError(f"{self.path}: the policy observes shape {shape}, too few values for {_FINE_SIGHT}")
        wrapped: gymnasium.Env = _ObservationOnly(self.observation_size)
        applied = []
        for wrapper, kwargs in chain:
            try:
                wrapped = _OBSERVATION_WRAPPERS[wrapper](wrapped, **kwargs)
            except (TypeError, ValueError) as error:
                raise ValueError(f"{self.path}: its env_wrapper {wrapper} {kwargs}: {error}") from None
            applied.append(wrapped)
        if wrapped.observation_space.shape != (per_step,):
            raise ValueError(f"{self.path}: the policy observes {per_step} values per step; the run's observation "
                             f"wrappers ({', '.join(names)}) make {wrapped.observation_space.shape[0]} of the env's "
                             f"{self.observation_size}")
        self.observation_wrappers = tuple(applied)
        self.fine_sight = next((w for w in applied if isinstance(w, FineSight)), None)
        self.keep = next((w for w in applied if isinstance(w, KeepObservation)), None)
        self.camera_rate_servo = None
        if self.camera_rate_env:
            kwargs = self.env_kwargs or {}
            if self.observation_size not in (IDEAL_SIZE, SENSED_SIZE):
                raise ValueError(f"{self.path}: a {self.env_id} policy observing {self.observation_size} values "
                                 f"per step; the camera-rate servo reads {IDEAL_SIZE} (ideal) or {SENSED_SIZE} (sensed)")
            holder = _LayerHolder(self.observation_size, float(kwargs.get("ctrl_dt", _DEFAULT_CTRL_DT)),
                                  sensed=self.observation_size == SENSED_SIZE)
            self.camera_rate_servo = CameraRateServo(
                holder, max_camera_rate=kwargs.get("max_camera_rate", MAX_CAMERA_RATE),
                sight_feedforward=kwargs.get("sight_feedforward"), nominal_params=kwargs.get("nominal_params"))
        if name is not None:
            self.name = name
        if self.camera_rate_env:
            self.interface = (f"camera rate (the env's CameraRateServo, {self.env_id}'s settings, on the nominal "
                              "model, from the observation)")
        elif self.joint_rate_env:
            self.interface = (f"joint rate (the env servo's law, {JOINT_RATE_ID}'s gains, closed on the observation's "
                              "joint rates)")
        elif self.servo is not None:
            self.interface = "joint rate (servo on the observed encoder rates)"
        else:
            self.interface = "the env's action"
        layout = ("the camera sensor's 17-value observation" if self.observation_size == 17 else
                  f"the env's {self.observation_size}-value observation")
        seen = []
        if self.fine_sight is not None:
            seen.append("plus FineSight of its line of sight")
        if self.keep is not None:
            seen.append(f"the policy sees its entries {list(self.keep.indices)}")
        self.reads = "observation only: " + layout + (f" ({'; '.join(seen)})" if seen else "")
        self.uses_model = CAMERA_RATE_MODEL if self.camera_rate_env else MODEL_FREE
        self._state: dict[str, Any] | None = None
        self.acts_raw = False

    def reset(self, env: Any = None) -> None:
        """Forget the memory (frame stack, LSTM state): the next step starts an episode. Given the
        env, check that the agent can act on it (:meth:`acts_on`) and set :attr:`acts_raw`."""
        self._state = None
        if env is not None:
            self.acts_raw = self.acts_on(env)

    def acts_on(self, env: Any) -> bool:
        """Whether on ``env`` the agent's actions are the policy's own: True for the env id the run
        was trained on where that env realises the interface itself (its joint-rate or camera-rate
        servo), False for a torque env (``Floating3R-v0/-v1``, the camera envs: the agent realises the
        interface, as in the benchmark); ``ValueError`` in one line naming what it needs for an env
        with another interface (acting there would feed it actions of the wrong kind)."""
        own = _interface_of(env)
        if own is None:
            return False
        env_id = getattr(getattr(env, "spec", None), "id", None)
        if self.env_id is not None and env_id == self.env_id:
            return True
        raise ValueError(f"{self.path}: a {self.env_id} run acts on {self.env_id} (its own action) or on a torque "
                         f"env (Floating3R-v0/-v1, Floating3RCamera-v0/-v1: its interface realised agent-side), "
                         f"not on {env_id} (an env whose action is {type(own).__name__}'s)")

    def policy_observation(self, observation: np.ndarray, state: dict[str, Any] | None,
                           episode_start: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """What the policy sees for a batch of raw observations (n, size): normalized, clipped and
        stacked as the zoo's ``VecNormalize`` then ``VecFrameStack`` made them (after the run's
        observation wrappers, :class:`~f3r_env.interfaces.FineSight` and
        :class:`~f3r_env.interfaces.KeepObservation`, row by row, if it had them), and the new stack."""
        if self.observation_wrappers:
            observation = np.stack([self._through_wrappers(row) for row in np.asarray(observation, np.float32)])
        normalized = observation if self.normalizer is None else self.normalizer.normalize_obs(observation)
        normalized = np.asarray(normalized, dtype=np.float32)
        n, size = normalized.shape
        stack = None if state is None else state.get("stack")
        if stack is None or stack.shape != (n, size * self.frame_stack):
            stack = np.zeros((n, size * self.frame_stack), dtype=np.float32)
            episode_start = np.ones(n, dtype=bool)
        stack = np.roll(stack, -size, axis=-1)
        stack[episode_start] = 0.0
        stack[:, -size:] = normalized
        return stack, {"stack": stack}  # not written again: the next step rolls a new stack

    def _through_wrappers(self, row: np.ndarray) -> np.ndarray:
        """One observation through the run's observation wrappers, each by its own ``observation``."""
        for wrapper in self.observation_wrappers:
            row = wrapper.observation(row)
        return row

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Action(s) for one observation (size,) or a batch (n, size) of the training env's
        observation, and the next state (the stack and LSTM state: pass it back; ``episode_start``
        True, or no state and no memory since :meth:`reset`, starts an episode)."""
        given = np.asarray(observation)
        obs = given.astype(np.float32, copy=False)
        single = obs.ndim == 1
        batch = obs[None] if single else obs
        if self.fine_sight is not None and batch.ndim == 2 and batch.shape[1] == self.observation_size + 2:
            batch = batch[:, :self.observation_size]  # a v1 env's observation: its fine entries are recomputed
        if batch.ndim != 2 or batch.shape[1] != self.observation_size:
            hint = (" (the camera sensor's: wrap the agent in agents.search.Searching, as the searching_* factories do)"
                    if batch.ndim == 2 and batch.shape[1] == SENSED_SIZE else "")
            raise ValueError(f"observation must have shape ({self.observation_size},) or (n, {self.observation_size}), "
                             f"got {obs.shape}{hint}")
        if state is None:
            state = self._state
        if episode_start is None:
            starts = np.full(len(batch), state is None)
        else:
            starts = np.broadcast_to(np.asarray(episode_start, dtype=bool).reshape(-1), (len(batch),)).copy()
        seen, new_state = self.policy_observation(batch, state, starts)
        if self.recurrent:
            lstm = None if state is None else state.get("lstm")
            action, lstm = self.model.predict(seen, state=lstm, episode_start=starts, deterministic=deterministic)
            new_state["lstm"] = lstm
        else:
            action, _ = self.model.predict(seen, deterministic=deterministic)
        action = np.asarray(action, dtype=np.float32).reshape(len(batch), -1)
        if self.acts_raw:  # the env realises the interface: the policy's action, as in training
            space = self.model.action_space
            action = np.clip(action, space.low, space.high).astype(np.float32)
        elif self.camera_rate_servo is not None:
            servo_input = batch
            if not self.round_servo_input:  # the observation as given, at its own precision
                servo_input = np.asarray(given, dtype=np.float64).reshape(batch.shape[0], -1)[:, :batch.shape[1]]
            action, new_state["camera_rate"] = self._camera_rate_torques(action, servo_input, state, starts)
        elif self.servo is not None:
            action = servo_torque(action, batch, **self.servo)
        else:
            space = self.model.action_space
            action = np.clip(action, space.low, space.high).astype(np.float32)
        self._state = new_state
        return (action[0] if single else action), new_state


    def _camera_rate_torques(self, command: np.ndarray, batch: np.ndarray, state: dict[str, Any] | None,
                             starts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The torques (n, 3) of the camera-rate commands (n, 2) at the observations ``batch``: row by
        row the env's :class:`f3r_env.interfaces.CameraRateServo` (its clipping, its reading of the
        observation, its :class:`f3r_env.camera_rate.CameraRateLayer`) given that row's observation
        and acceleration feed-forward memory; and the new memories (n, 3) [rad/s] (NaN: none, an
        episode's start), the state's ``camera_rate``."""
        n = len(batch)
        memory = None if state is None else state.get("camera_rate")
        if memory is None or memory.shape != (n, 3):
            memory = np.full((n, 3), np.nan)
        memory = np.array(memory, dtype=np.float64)
        memory[starts] = np.nan
        servo = self.camera_rate_servo
        torques = np.empty((n, 3), dtype=np.float32)
        for i in range(n):
            servo._observation = batch[i]
            servo._last_joint_rate_command = None if np.isnan(memory[i, 0]) else memory[i]
            torques[i] = servo.action(command[i])
            memory[i] = servo._last_joint_rate_command
        return torques, memory


def realistic_agent(path: str | Path = DEFAULT_REALISTIC_POLICY, **kwargs: Any) -> ZooAgent:
    """The shipped realistic-track policy (:data:`DEFAULT_REALISTIC_POLICY`) as a :class:`ZooAgent`
    labelled ``realistic-ppo``: the benchmark's factory (``agents.zoo:realistic_agent``)."""
    kwargs.setdefault("name", "realistic-ppo")
    return ZooAgent(path, **kwargs)


def torque_agent(path: str | Path = DEFAULT_TORQUE_POLICY, **kwargs: Any) -> ZooAgent:
    """The shipped PPO on the torque interface (:data:`DEFAULT_TORQUE_POLICY`, ``hyperparams/ppo.yml``
    ``Floating3R-v0``, training seed 1) as a :class:`ZooAgent` labelled ``zoo-ppo-torque``. Reads the
    ideal 18-value observation; on the camera sensor use :func:`searching_zoo_torque`."""
    kwargs.setdefault("name", "zoo-ppo-torque")
    return ZooAgent(path, **kwargs)


def joint_rate_agent(path: str | Path = DEFAULT_JOINT_RATE_POLICY, **kwargs: Any) -> ZooAgent:
    """The shipped PPO on the joint-rate interface (:data:`DEFAULT_JOINT_RATE_POLICY`,
    ``hyperparams/ppo.yml`` ``Floating3RJointRate-v0``, training seed 1) as a :class:`ZooAgent`
    labelled ``zoo-ppo-joint-rate``: its joint-rate commands are realised agent-side by the env
    servo's law (:func:`servo_torque` at :data:`f3r_env.interfaces.SERVO_GAIN`), so it acts on the
    torque env. Reads the ideal 18-value observation; on the camera sensor use
    :func:`searching_zoo_joint_rate`."""
    kwargs.setdefault("name", "zoo-ppo-joint-rate")
    return ZooAgent(path, **kwargs)


_ZOO_READS = ("observation only (on the camera: the image point as a line of sight and its frame-difference rate, "
              "encoder and gyro readings in the ideal layout; trained on the ideal observation, plus FineSight)")
_ZOO_MODEL = ("none (model-free policy; on the camera the scripted search, while the target is out of view, turns "
              "the camera through the nominal model's camera-rate layer)")
"""The ``uses_model`` label of the searching zoo agents: the policy's (:data:`agents.zoo.MODEL_FREE`) and the search's."""
_ZOO_FIXED_SIGHT_MODEL = ("the nominal model's camera kinematics on the camera (the line of sight's rate of a fixed "
                          "target, fixed_sight) and its camera-rate layer for the search; the policy model-free")


def _searching_zoo(agent, fixed_sight: bool) -> Searching:
    return Searching(agent, converts=True, batched=True, fixed_sight=fixed_sight,
                     reads=_ZOO_READS.replace("its frame-difference rate", "the rate of a fixed target") if fixed_sight
                     else _ZOO_READS, uses_model=_ZOO_FIXED_SIGHT_MODEL if fixed_sight else _ZOO_MODEL)


def searching_zoo_torque(path=None, fixed_sight: bool = False) -> Searching:
    """The shipped zoo PPO on the torque interface (:func:`agents.zoo.torque_agent`) with the sweep
    search; on the camera sensor it reads :func:`agents.search.sensed_as_ideal` (it was trained on the ideal
    observation). Batched.

    ``fixed_sight`` (off by default: the policy then uses no model) gives the policy, on the camera,
    the line of sight's rate of a target fixed in space (``s x w_c``, the camera's rate from the
    nominal model's kinematics) in place of the camera's late frame-difference rate, as
    :func:`searching_ppo_v0` does. Measured on ``Floating3RCamera-v0``, tuning seeds 10_600-10_639,
    targets starting within 25 deg of the optical axis: it changed the final error little, and no
    episode succeeded either way."""
    return _searching_zoo(torque_agent() if path is None else torque_agent(path), fixed_sight)


def searching_zoo_joint_rate(path=None, fixed_sight: bool = False) -> Searching:
    """The shipped zoo PPO on the joint-rate interface (:func:`agents.zoo.joint_rate_agent`: its
    commands realised agent-side by the env servo's law on the observation's joint rates, on the
    camera the encoders' rate estimates) with the sweep search, as :func:`searching_zoo_torque`
    (ideal layout on the camera, batched; ``fixed_sight`` as there: measured the same way, median
    final error 4.2 deg off, 1.9 deg on, no episode succeeded either way)."""
    return _searching_zoo(joint_rate_agent() if path is None else joint_rate_agent(path), fixed_sight)


def camera_rate_agent(path: str | Path = DEFAULT_CAMERA_RATE_V1_POLICY, **kwargs: Any) -> ZooAgent:
    """The shipped PPO on the camera-rate interface (:data:`DEFAULT_CAMERA_RATE_V1_POLICY`,
    ``hyperparams/ppo.yml`` ``Floating3RCameraRate-v1``) as a :class:`ZooAgent` labelled
    ``zoo-ppo-camera-rate-v1``: its 2-value camera-rate commands are turned into torques agent-side by
    the env's own :class:`f3r_env.interfaces.CameraRateServo` (the nominal model's camera-rate layer),
    so it acts on the torque env. Reads the ideal observation (18 values, or the v1 env's 20); on the
    camera sensor use :func:`searching_zoo_camera_rate`."""
    kwargs.setdefault("name", "zoo-ppo-camera-rate-v1")
    return ZooAgent(path, **kwargs)


def torque_v1_agent(path: str | Path = DEFAULT_TORQUE_V1_POLICY, **kwargs: Any) -> ZooAgent:
    """The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3R-v1`` entry
    (:data:`DEFAULT_TORQUE_V1_POLICY`) as a :class:`ZooAgent` labelled ``zoo-ppo-torque-v1``."""
    kwargs.setdefault("name", "zoo-ppo-torque-v1")
    return ZooAgent(path, **kwargs)


def joint_rate_v1_agent(path: str | Path = DEFAULT_JOINT_RATE_V1_POLICY, **kwargs: Any) -> ZooAgent:
    """The shipped PPO of ``hyperparams/ppo.yml``'s ``Floating3RJointRate-v1`` entry
    (:data:`DEFAULT_JOINT_RATE_V1_POLICY`) as a :class:`ZooAgent` labelled ``zoo-ppo-joint-rate-v1``
    (its commands realised agent-side by the env servo's law, as :func:`joint_rate_agent`'s)."""
    kwargs.setdefault("name", "zoo-ppo-joint-rate-v1")
    return ZooAgent(path, **kwargs)


_CAMERA_RATE_READS = ("observation only (on the camera: the image point as a line of sight, its rate that of a "
                      "fixed target, encoder and gyro readings in the ideal layout; trained on the ideal observation)")


def searching_zoo_camera_rate(path=None, fixed_sight: bool = True) -> Searching:
    """The shipped zoo PPO on the camera-rate interface (:func:`camera_rate_agent`) with the sweep
    search: the benchmark's ``ppo`` agent. On the camera sensor it reads
    :func:`agents.search.sensed_as_ideal` (it was trained on the ideal observation), and, as
    :func:`searching_ppo_v0` (the same interface), ``fixed_sight`` gives it the line of
    sight's rate of a target fixed in space: that turns its camera-rate layer's line-of-sight
    feed-forward off, which would otherwise feed the camera's late frame-difference rate back as a
    command. Batched."""
    agent = camera_rate_agent() if path is None else camera_rate_agent(path)
    reads = _CAMERA_RATE_READS if fixed_sight else _CAMERA_RATE_READS.replace(
        "its rate that of a fixed target", "its frame-difference rate")
    return Searching(agent, converts=True, batched=True, fixed_sight=fixed_sight, reads=reads,
                     uses_model=CAMERA_RATE_MODEL + (" (and its camera kinematics for the fixed target's sight rate)"
                                                     if fixed_sight else ""))


def searching_zoo_torque_v1(path=None, fixed_sight: bool = False) -> Searching:
    """The shipped zoo PPO of ``Floating3R-v1`` (:func:`torque_v1_agent`) with the sweep search, as
    :func:`searching_zoo_torque`."""
    return _searching_zoo(torque_v1_agent() if path is None else torque_v1_agent(path), fixed_sight)


def searching_zoo_joint_rate_v1(path=None, fixed_sight: bool = False) -> Searching:
    """The shipped zoo PPO of ``Floating3RJointRate-v1`` (:func:`joint_rate_v1_agent`) with the sweep
    search, as :func:`searching_zoo_joint_rate`."""
    return _searching_zoo(joint_rate_v1_agent() if path is None else joint_rate_v1_agent(path), fixed_sight)


def ppo_v0_agent(path: str | Path = DEFAULT_PPO_V0_POLICY, **kwargs: Any) -> ZooAgent:
    """The earlier default PPO (the earlier ``train.py``'s run, ``ppo_floating3r.zip``, converted
    to the zoo's layout: :data:`DEFAULT_PPO_V0_POLICY`) as a :class:`ZooAgent` labelled ``PPO``, as
    the earlier ``agents.ppo.PPOAgent`` labelled it. Its camera-rate commands are turned into torques
    agent-side by the env's :class:`f3r_env.interfaces.CameraRateServo` (``Floating3RCameraRate-v0``:
    1 rad/s, the sight feed-forward on), reading the observation at the precision it is given
    (``round_servo_input=False``, PPOAgent's rule); the policy sees FineSight (scale 0.1) of the line
    of sight and the kept entries (the line of sight, the joint angles' sin and cos), not normalized:
    the same actions as PPOAgent's, bit for bit (its recorded actions, tests/test_zoo_shipped_policies.py). Reads the ideal
    observation; on the camera sensor use :func:`searching_ppo_v0`."""
    kwargs.setdefault("name", "PPO")
    kwargs.setdefault("round_servo_input", False)
    return ZooAgent(path, **kwargs)


def searching_ppo_v0(path=None) -> Searching:
    """The earlier default PPO (:func:`ppo_v0_agent`) with the sweep search, as
    the earlier ``agents.ppo.searching_ppo`` wrapped ``PPOAgent`` (the benchmark's ``ppo-v0``):
    on the camera sensor it reads the image point as a line of sight (:func:`agents.search.sensed_as_ideal`),
    the line of sight's rate that of a target fixed in space (``fixed_sight``, which turns its
    camera-rate layer's feed-forward of the camera's late frame-difference rate off). Batched."""
    return Searching(ppo_v0_agent() if path is None else ppo_v0_agent(path), converts=True, batched=True,
                     fixed_sight=True,
                     reads="observation only (on the camera: the image point as a line of sight, its rate that of a "
                           "fixed target; trained on the ideal observation)",
                     uses_model=CAMERA_RATE_MODEL)

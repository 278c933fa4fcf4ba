"""The observation-only predictive pointing law on the camera sensor: latency compensation, a
Smith predictor over the command delay, and the target's motion fed forward.

The proportional law (:mod:`agents.proportional`) commands ``k (-los_y, los_x)`` on the image
point the camera delivers, which is one to two frames old and held between frames; its gain is
limited by that latency and it has no model of a moving target. This law keeps the camera-rate
layer (:class:`f3r_env.camera_rate.CameraRateLayer` on the nominal model, line-of-sight
feed-forward off as for the proportional law on the camera) and the scripted search
(:class:`agents.search.SweepSearch`) and puts a predictor in front of them. It reads only the
17-value observation, plus, at :meth:`PredictivePointing.reset`, the nominal configs the env
exposes (``env.unwrapped.sensing``'s camera and encoders, ``env.unwrapped.actuation``'s command
delay, ``ctrl_dt``; their per-episode randomisation is not read), never the simulator's state.

**Camera attitude.** Each control step ``n`` the camera's attitude in a non-rotating frame is
``R_n = B_n C(theta_n)``: ``C`` the camera site's orientation in the base frame by the nominal
model's forward kinematics at the encoder angles, ``B_n = B_{n-1} exp([g dt])`` the base attitude
integrated from the gyro (trapezoidal ``g``, ``B_0 = I``). The last few ``R_n`` are kept, enough
to reach back to the exposure of any frame still in the camera's pipeline.

**Frame timing.** From the nominal camera config (``frame_rate``, ``latency_frames`` = L) the
frame schedule is known exactly (:class:`f3r_env.sensing.CameraSensor`): frame ``j`` is exposed
at control step ``E_j = ceil(j s)`` (``s = max(1, (1/ctrl_dt) / frame_rate)`` steps per frame) and
delivered at step ``D_j = E_{j+L}``. At step ``D_j`` the image point ``(x, y)`` (when the flag is
1) is the target's direction at step ``E_j``: ``d_j = R_{E_j} (x, y, 1) / |(x, y, 1)|`` in the
non-rotating frame. The measurement is put where it belongs in time, and the camera's own
rotation since then (known from the encoders and the gyro) is no longer an error seen late.

**Kalman filter on the target's direction** (:class:`TargetFilter`). The direction is written in
gnomonic coordinates ``(X, Y)``, ``d ~ a0 + X a1 + Y a2`` about the first measured direction
``a0`` (a target crossing the line of sight in a straight line moves at a constant rate in them).
Per axis a continuous white-noise constant-velocity model (``model="cv"``: position and rate,
process noise spectral density ``q``), a constant-acceleration one (``"ca"``: with the
acceleration, ``q_turn``), or both mixed by an interacting multiple model filter (``"imm"``,
:class:`ManoeuvreFilter`: the constant-velocity model for a still or steadily moving target, the
constant-acceleration one while it turns), measured at the exposure times ``E_j dt`` with the
standard deviation of the camera's centroid noise and quantisation over the focal length and of
the encoders' noise and counts (:func:`measurement_std`). A measurement more
than :data:`GATE_SIGMA` standard deviations (and :data:`GATE_RAD`) off the prediction, e.g. after
a search, restarts the filter there.

**Prediction and Smith predictor.** The command sent at step ``n`` acts ``d`` control steps later
(the nominal ``actuation.delay_steps``), so the error is predicted at ``t = (n + d) dt``: the
filter's direction at that time, in the camera frame of step ``n``, turned by the rotation the
``d`` camera-rate commands already sent but not yet acting will make (``phi = sum u_j dt`` about
the camera's x and y axes): ``s = exp([phi])^T R_n^T d(t)``.

**Law.** With ``s`` that predicted line of sight and ``w_t = d x dd/dt`` the filter's line-of-sight
angular velocity (the target's apparent motion), both in the camera frame,

    u = clip(k (-s_y, s_x) + k_i (-I_y, I_x) + (w_t,x, w_t,y), -1, 1)    [rad/s]
    I <- I + (s_x, s_y) dt      (only while u is not clipped; |k_i I| <= I_MAX per axis)

through the camera-rate layer. The layer is built with its joint-acceleration feed-forward off
(``accel_feedforward=False``; ``layer_accel_feedforward`` turns it back on): rebuilt from the
observation, the layer's joint-rate command moves with the measured joint rates (its base momentum
is computed from them with the base's linear velocity taken as zero), and the finite difference of
that command fed forward as an acceleration closes a fast loop on the measured rates, which the
command delay can turn into an oscillation of a few tenths of a degree (seen in exploratory runs
on tuning seeds at 40 ms of delay). The tuning tried the layer both ways, for this law and for
the proportional law (``results/classical/predictive_tuning.json``).

Before the first frame can have arrived (step ``D_0``) the camera is held (``u = 0``). A target
that drops out of the image is tracked on the prediction for :data:`COAST_S` s after its last
visible frame's exposure; after that (or from the start, if the first frames do not see it) the
sweep search of :mod:`agents.search` runs, its first turn toward where the target was last seen.

On the ideal observation (18 values) there is no latency to predict through: the agent is the
proportional law (:class:`agents.proportional.ProportionalPointing` at its tuned ideal gain).

**Settings** (``k``, ``k_i``, the filter, the layer's feed-forward): :data:`TUNED`, chosen on
tuning seeds only by ``scripts/tune_predictive.py`` over the proportional law's tuning tasks and the
stressed conditions (40 ms delay, 10 frames/s, 3 frames of latency, a circular target at
0.5 rad/s): k = 12 /s, k_i = 10 /s^2, the constant-velocity filter with q = 1e-3 rad^2/s^3, the
layer's acceleration feed-forward off. ``results/classical/predictive_tuning.json`` holds the grid
and the held-out comparison with the proportional law. The constant-velocity filter lags a target
that turns fast (the circular target at 0.5 rad/s turns its apparent velocity at 5 rad/s), and
there its feed-forward makes the final error larger than the proportional law's; the IMM
(``model="imm"``) follows such a target more closely but lost one tuning episode more, so the
tuning did not choose it.
"""

from __future__ import annotations

import copy
import math
from collections import deque
from typing import Any

import mujoco
import numpy as np

from agents.base import Agent
from agents.proportional import ProportionalPointing
from agents.search import IDEAL_SIZE, SENSED_SIZE, SweepSearch, sensed_as_ideal
from f3r_env.camera_rate import CameraRateLayer
from f3r_env.checks import count, scalar
from f3r_env.geometry import rotation_vector_to_matrix as _rotation
from f3r_env.model import CAMERA_SITE, EYE_CAMERA, build_model
from f3r_env.sensing import CameraConfig, EncoderConfig

__all__ = ["PredictivePointing", "TargetFilter", "ManoeuvreFilter", "MODELS", "measurement_std", "frame_steps", "TUNED",
           "COAST_S", "GATE_SIGMA", "GATE_RAD", "I_MAX", "searching_predictive"]

TUNED = {"k": 12.0, "k_i": 10.0, "model": "cv", "q": 1e-3, "q_turn": 1.0}
"""The settings chosen by ``scripts/tune_predictive.py`` on tuning seeds 10_700-10_709
(``results/classical/predictive_tuning.json``, ``tuning.predictive.chosen``; the layer's
acceleration feed-forward off): ``k`` [1/s], ``k_i`` [1/s^2], the filter's ``model``
(:data:`MODELS`) and its process noise spectral densities ``q`` [rad^2/s^3] (constant velocity)
and ``q_turn`` [rad^2/s^5] (constant acceleration; used by ``"ca"`` and ``"imm"`` only)."""
MODELS = ("cv", "ca", "imm")
"""The filter's models: constant velocity, constant acceleration, or both (:class:`ManoeuvreFilter`)."""

COAST_S = 0.5
"""How long [s] after its last visible frame's exposure a target out of the image is still
tracked on the prediction, before the search starts."""
GATE_SIGMA = 10.0
GATE_RAD = 0.05
"""A measurement farther than both ``GATE_SIGMA`` innovation standard deviations and ``GATE_RAD``
from the filter's prediction restarts the filter at that measurement."""
I_MAX = 0.2
"""The integral term's largest contribution to the command [rad/s] per axis."""
_STEP_TOLERANCE = 1e-9  # as f3r_env.sensing's frame schedule
_MIN_STD = 1e-5         # the filter's measurement standard deviation is at least this [rad]


# -- the frame schedule and the measurement noise -----------------------------------------------

def frame_steps(frame_rate: float | None, ctrl_dt: float) -> float:
    """Control steps per camera frame (at least 1; 1 for ``frame_rate`` None: a frame each step),
    as :class:`f3r_env.sensing.CameraSensor` schedules them."""
    if frame_rate is None:
        return 1.0
    return max(1.0, (1.0 / ctrl_dt) / float(frame_rate))


def _exposure_step(k: int, steps_per_frame: float) -> int:
    return int(math.ceil(k * steps_per_frame - _STEP_TOLERANCE))


def measurement_std(camera, encoders, focal_px: float) -> float:
    """The standard deviation [rad] of one measured direction, per axis: the camera's centroid
    noise and its quantisation (uniform: step / sqrt(12)) over the focal length [px], and the
    encoders' angle noise and counts on the two joints that aim the camera (the attitude the
    measurement is turned with)."""
    pixels = camera.centroid_noise_px ** 2 + camera.quantisation_px ** 2 / 12.0
    joints = 0.0
    if encoders is not None:
        joints = math.radians(encoders.noise_deg) ** 2
        if encoders.counts_per_revolution is not None:
            joints += (2.0 * math.pi / encoders.counts_per_revolution) ** 2 / 12.0
        joints *= 2.0
    return max(_MIN_STD, math.sqrt(pixels / focal_px ** 2 + joints))


# -- the Kalman filter ---------------------------------------------------------------------------

class TargetFilter:
    """A Kalman filter on a 2-D point moving at a constant rate (``order=2``: position and rate per
    axis) or constant acceleration (``order=3``), in continuous time: the continuous white-noise
    model of the highest derivative with spectral density ``q``, measured in position with
    standard deviation ``measurement_std``. Both axes share one covariance (the same model and
    measurement times). Measurements may come at any increasing times; :meth:`predicted` gives
    the state at any later time without changing the filter.

    Args:
        measurement_std: per-axis standard deviation of a measured position.
        q: process noise spectral density (rate: [unit^2/s^3] for ``order=2``).
        order: 2 (constant velocity) or 3 (constant acceleration).
        initial_std: the standard deviations of the rate (and acceleration) at the first
            measurement (the position's is ``measurement_std``).
    """

    def __init__(self, measurement_std: float, q: float, order: int = 2, initial_std=(0.5, 5.0)):
        self.r = scalar("measurement_std", measurement_std, low=0.0, low_inclusive=False) ** 2
        self.q = scalar("q", q, low=0.0)
        self.order = count("order", order, 2, 3)
        self._initial = [self.r] + [float(s) ** 2 for s in initial_std][: self.order - 1]
        self.x: np.ndarray | None = None  # (order, 2): position, rate (, acceleration) per axis
        self.P: np.ndarray | None = None  # (order, order)
        self.t: float | None = None

    @property
    def initialised(self) -> bool:
        return self.x is not None

    def initialise(self, t: float, z) -> None:
        """Start at the measured position ``z`` (2,) at time ``t``, rate (and acceleration) zero."""
        self.x = np.zeros((self.order, 2))
        self.x[0] = np.asarray(z, dtype=float)
        self.P = np.diag(self._initial)
        self.t = float(t)

    def _model(self, dt: float) -> tuple[np.ndarray, np.ndarray]:
        q = self.q
        if self.order == 2:
            F = np.array([[1.0, dt], [0.0, 1.0]])
            Q = q * np.array([[dt ** 3 / 3.0, dt ** 2 / 2.0], [dt ** 2 / 2.0, dt]])
        else:
            F = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
            Q = q * np.array([[dt ** 5 / 20.0, dt ** 4 / 8.0, dt ** 3 / 6.0],
                              [dt ** 4 / 8.0, dt ** 3 / 3.0, dt ** 2 / 2.0],
                              [dt ** 3 / 6.0, dt ** 2 / 2.0, dt]])
        return F, Q

    def predicted(self, t: float) -> np.ndarray:
        """The state (order, 2) extrapolated to time ``t`` (no change to the filter)."""
        if self.x is None:
            raise RuntimeError("the filter has no measurement yet")
        F, _ = self._model(float(t) - self.t)
        return F @ self.x

    def propagate(self, t: float) -> None:
        """Advance the estimate and its covariance to time ``t`` (not earlier than the last)."""
        dt = float(t) - self.t
        if dt < 0.0:
            raise ValueError(f"the filter is at t = {self.t}, cannot go back to {t}")
        if dt > 0.0:
            F, Q = self._model(dt)
            self.x = F @ self.x
            self.P = F @ self.P @ F.T + Q
            self.t = float(t)

    def update(self, t: float, z, gate_sigma: float | None = None, gate: float = 0.0) -> bool:
        """Propagate to ``t`` and fuse the measured position ``z`` (2,); with ``gate_sigma``, a
        measurement off the prediction by more than that many standard deviations and ``gate``
        (either axis) restarts the filter there instead. Initialises a filter without a
        measurement. Returns True if the measurement was fused (False: it (re)started the filter)."""
        z = np.asarray(z, dtype=float)
        if self.x is None:
            self.initialise(t, z)
            return False
        self.propagate(t)
        innovation = z - self.x[0]
        S = self.P[0, 0] + self.r
        if gate_sigma is not None and np.max(np.abs(innovation)) > max(gate_sigma * math.sqrt(S), gate):
            self.initialise(t, z)
            return False
        K = self.P[:, 0] / S
        self.x = self.x + np.outer(K, innovation)
        self.P = self.P - np.outer(K, self.P[0])
        self.P = 0.5 * (self.P + self.P.T)
        return True


class ManoeuvreFilter:
    """An interacting multiple model (IMM) filter of two :class:`TargetFilter` models of a 2-D
    point: a constant-velocity one (process noise ``q``: a still or steadily moving target) and a
    constant-acceleration one (``q_turn``: a turning target), each model's chance of switching to
    the other per measurement ``switch``. Each measurement mixes the two estimates by the models'
    probabilities (Blom and Bar-Shalom), updates each model, and reweights the models by the
    likelihood of its innovation; the estimate is the probability-weighted mixture. The state is
    (3, 2): position, rate, acceleration per axis (the constant-velocity model's acceleration is
    zero). The interface is :class:`TargetFilter`'s.

    Args:
        measurement_std: per-axis standard deviation of a measured position.
        q: the constant-velocity model's process noise spectral density [unit^2/s^3].
        q_turn: the constant-acceleration model's [unit^2/s^5].
        switch: the probability of a switch between the models per measurement, in (0, 0.5].
        initial_std: the standard deviations of the rate and acceleration at the first measurement.
    """

    def __init__(self, measurement_std: float, q: float, q_turn: float, switch: float = 0.05,
                 initial_std=(0.5, 5.0)):
        self.models = (TargetFilter(measurement_std, q, 2, initial_std), TargetFilter(measurement_std, q_turn, 3,
                                                                                      initial_std))
        self.r = self.models[0].r
        self.switch = scalar("switch", switch, low=0.0, low_inclusive=False, high=0.5)
        self.x: np.ndarray | None = None
        self.t: float | None = None
        self.probabilities = np.array([0.5, 0.5])
        self._states: list[np.ndarray] = []   # each model's (3, 2) state
        self._covariances: list[np.ndarray] = []  # each model's (2, 3, 3): one per axis (mixing spreads them)

    @property
    def initialised(self) -> bool:
        return self.x is not None

    def initialise(self, t: float, z) -> None:
        """Start at the measured position ``z`` (2,) at time ``t``, both models equally likely."""
        self._states, self._covariances = [], []
        for model in self.models:
            model.initialise(t, z)
            P = np.zeros((3, 3))
            P[:model.order, :model.order] = model.P
            self._states.append(np.vstack([model.x, np.zeros((3 - model.order, 2))]))
            self._covariances.append(np.stack([P, P]))
        self.probabilities = np.array([0.5, 0.5])
        self.t = float(t)
        self.x = self._states[0].copy()

    def _model(self, i: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
        F3, Q3 = np.zeros((3, 3)), np.zeros((3, 3))
        F, Q = self.models[i]._model(dt)
        n = len(F)
        F3[:n, :n], Q3[:n, :n] = F, Q
        return F3, Q3

    def predicted(self, t: float) -> np.ndarray:
        """The mixture's state (3, 2) extrapolated to time ``t`` (no change to the filter)."""
        if self.x is None:
            raise RuntimeError("the filter has no measurement yet")
        dt = float(t) - self.t
        return sum(p * (self._model(i, dt)[0] @ x) for i, (p, x) in enumerate(zip(self.probabilities, self._states)))

    def update(self, t: float, z, gate_sigma: float | None = None, gate: float = 0.0) -> bool:
        """As :meth:`TargetFilter.update` (the gate on the mixture's prediction, with the larger
        model's innovation variance)."""
        z = np.asarray(z, dtype=float)
        if self.x is None:
            self.initialise(t, z)
            return False
        dt = float(t) - self.t
        if dt < 0.0:
            raise ValueError(f"the filter is at t = {self.t}, cannot go back to {t}")
        stay = 1.0 - self.switch
        transition = np.array([[stay, self.switch], [self.switch, stay]])
        predicted = transition.T @ self.probabilities
        weights = transition * self.probabilities[:, None] / predicted[None, :]  # P(model i before | j now)
        states, covariances, likelihood = [], [], np.zeros(2)
        for j in range(2):
            x0 = sum(weights[i, j] * self._states[i] for i in range(2))
            P0 = np.zeros((2, 3, 3))
            for i in range(2):
                spread = self._states[i] - x0
                for axis in range(2):
                    P0[axis] += weights[i, j] * (self._covariances[i][axis] + np.outer(spread[:, axis], spread[:, axis]))
            F, Q = self._model(j, dt)
            x = F @ x0
            P = np.stack([F @ P0[axis] @ F.T + Q for axis in range(2)])
            states.append(x)
            covariances.append(P)
        mixture = sum(p * x for p, x in zip(predicted, states))
        spread = max(max(P[axis, 0, 0] for axis in range(2)) for P in covariances) + self.r
        if gate_sigma is not None and np.max(np.abs(z - mixture[0])) > max(gate_sigma * math.sqrt(spread), gate):
            self.initialise(t, z)
            return False
        for j in range(2):
            x, P = states[j], covariances[j]
            innovation = z - x[0]
            S = P[:, 0, 0] + self.r
            likelihood[j] = math.exp(-0.5 * float(np.sum(innovation ** 2 / S))) / (2.0 * math.pi * math.sqrt(S[0] * S[1]))
            for axis in range(2):
                K = P[axis][:, 0] / S[axis]
                x[:, axis] += K * innovation[axis]
                P[axis] = P[axis] - np.outer(K, P[axis][0])
                P[axis] = 0.5 * (P[axis] + P[axis].T)
        weighted = predicted * likelihood
        total = float(weighted.sum())
        self.probabilities = weighted / total if total > 1e-300 else predicted
        self._states, self._covariances = states, covariances
        self.t = float(t)
        self.x = sum(p * x for p, x in zip(self.probabilities, states))
        return True


# -- small rotations -----------------------------------------------------------------------------

def _basis(direction: np.ndarray, across: np.ndarray) -> np.ndarray:
    """Rows (a0, a1, a2): ``a0 = direction``, ``a1`` the unit part of ``across`` orthogonal to it."""
    a1 = across - direction * float(direction @ across)
    norm = math.sqrt(float(a1 @ a1))
    if norm < 1e-6:  # across along the direction: any perpendicular
        a1 = np.cross(direction, [1.0, 0.0, 0.0] if abs(direction[0]) < 0.9 else [0.0, 1.0, 0.0])
        norm = math.sqrt(float(a1 @ a1))
    a1 = a1 / norm
    return np.array([direction, a1, np.cross(direction, a1)])


# -- the agent -----------------------------------------------------------------------------------

class _Memory:
    """One episode's memory (the ``state`` :meth:`PredictivePointing.predict` returns; copied, never
    written, when given back)."""

    def __init__(self, filter_: TargetFilter, history: int, pending: int):
        self.step = 0                    # control step of the observation being handled
        self.next_frame = 0              # index of the next frame the camera will deliver
        self.base = np.eye(3)            # base attitude integrated from the gyro
        self.gyro = None                 # last gyro reading [rad/s]
        self.history: deque = deque(maxlen=history)  # (step, camera attitude R)
        self.filter = filter_
        self.basis: np.ndarray | None = None  # rows a0, a1, a2 of the gnomonic coordinates
        self.seen_step: int | None = None     # exposure step of the last frame that saw the target
        self.seen_point = np.zeros(2)         # its image point
        self.integral = np.zeros(2)
        self.pending: deque = deque([np.zeros(2)] * pending, maxlen=pending) if pending else deque(maxlen=0)
        self.layer_last = None           # the camera-rate layer's last joint-rate command
        self.search = None               # the sweep search's state while it runs
        self.prediction: dict[str, Any] = {}  # the last prediction (for inspection and tests)

    def copy(self) -> _Memory:
        return copy.deepcopy(self)


class PredictivePointing(Agent):
    """Latency-compensating, feed-forward pointing on the camera sensor (module docstring).

    Args:
        k: proportional gain on the predicted error [1/s] (default :data:`TUNED`).
        k_i: integral gain [1/s^2].
        q: the constant-velocity model's process noise spectral density [rad^2/s^3].
        model: the filter (:data:`MODELS`): "cv" (:class:`TargetFilter`, constant velocity, ``q``),
            "ca" (constant acceleration, ``q_turn``) or "imm" (:class:`ManoeuvreFilter`, both).
        q_turn: the constant-acceleration model's process noise spectral density [rad^2/s^5].
        switch: the IMM's probability of a switch between its models per frame.
        feedforward: feed the target's estimated apparent motion forward.
        smith: predict to the time the command acts, turned by the commands sent but not yet
            acting (the command delay).
        layer_accel_feedforward: the camera-rate layer's joint-acceleration feed-forward (module
            docstring: off by default).
        coast_s: see :data:`COAST_S`.
        params: the nominal robot (default ``Params()``) of the camera-rate layer and the kinematics.
        ctrl_dt: the control period [s] used until :meth:`reset` reads the env's.

    Raises:
        ValueError: a gain that is negative or not finite, an unknown model; in
            :meth:`predict`, an observation that is neither 17 nor 18 values.
    """

    name = "predictive"
    privileged = False
    learned = False
    reads = ("observation only (the image point with the camera's nominal frame rate and latency, encoders, gyro; "
             "the nominal configs the env exposes)")
    uses_model = "the nominal model's kinematics and its camera-rate layer"

    def __init__(self, k: float | None = None, k_i: float | None = None, q: float | None = None,
                 model: str | None = None, q_turn: float | None = None, switch: float = 0.05,
                 feedforward: bool = True, smith: bool = True, layer_accel_feedforward: bool = False,
                 coast_s: float = COAST_S, params=None, ctrl_dt: float = 0.02):
        self.k = scalar("k", TUNED["k"] if k is None else k, low=0.0)
        self.k_i = scalar("k_i", TUNED["k_i"] if k_i is None else k_i, low=0.0)
        self.q = scalar("q", TUNED["q"] if q is None else q, low=0.0)
        self.model = TUNED["model"] if model is None else model
        if self.model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {model!r}")
        self.q_turn = scalar("q_turn", TUNED["q_turn"] if q_turn is None else q_turn, low=0.0)
        self.switch = scalar("switch", switch, low=0.0, low_inclusive=False, high=0.5)
        self.feedforward = bool(feedforward)
        self.smith = bool(smith)
        self.coast_s = scalar("coast_s", coast_s, low=0.0)
        self.layer_accel_feedforward = bool(layer_accel_feedforward)
        self.params = params
        self._model = build_model(params)
        self._data = mujoco.MjData(self._model)
        self._data.qpos[3] = 1.0  # the base level at the origin: the site's orientation is in the base frame
        self._site = self._model.site(CAMERA_SITE).id
        self._fovy = float(self._model.cam_fovy[self._model.camera(EYE_CAMERA).id])
        self._layer = None
        self._configure(CameraConfig(), EncoderConfig(), 1, ctrl_dt)

    def _configure(self, camera, encoders, delay_steps: int, ctrl_dt: float) -> None:
        """The nominal camera, encoders, command delay and control period the law predicts with."""
        ctrl_dt = scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False)
        if self._layer is None or ctrl_dt != self.ctrl_dt:
            self._layer = CameraRateLayer(self.params, ctrl_dt, sight_feedforward=False,
                                          accel_feedforward=self.layer_accel_feedforward)
            self._ideal = ProportionalPointing(params=self.params, ctrl_dt=ctrl_dt)
            self._search = SweepSearch(ctrl_dt=ctrl_dt)
        self.ctrl_dt = ctrl_dt
        self.camera, self.encoders = camera, encoders
        self.delay_steps = int(delay_steps)
        self.steps_per_frame = frame_steps(camera.frame_rate, ctrl_dt)
        self.latency_frames = int(camera.latency_frames)
        fovy = camera.fovy_deg if camera.fovy_deg is not None else self._fovy
        self.focal_px = 0.5 * camera.image_height / math.tan(math.radians(fovy) / 2.0)
        self.measurement_std = measurement_std(camera, encoders, self.focal_px)
        self._history = int(math.ceil(self.latency_frames * self.steps_per_frame)) + 3

    def reset(self, env: Any = None) -> None:
        """Read the nominal configs the env exposes (``env.unwrapped``'s ``sensing``, ``actuation``,
        ``ctrl_dt``; their per-episode randomisation is not read); without an env, or for a part it
        does not have, the realistic camera arm's defaults (camera, encoders; one step of delay)."""
        if env is None:
            return
        base = env.unwrapped
        sensing = getattr(base, "sensing", None)
        actuation = getattr(base, "actuation", None)
        camera = sensing.camera if sensing is not None else CameraConfig()
        encoders = sensing.encoders if sensing is not None else EncoderConfig()
        delay = actuation.delay_steps if actuation is not None else 0
        self._configure(camera, encoders, delay, float(getattr(base, "ctrl_dt", self.ctrl_dt)))

    # -- the law --------------------------------------------------------------------------------

    def new_memory(self) -> _Memory:
        """A fresh episode's memory."""
        return _Memory(self.new_filter(), self._history, self.delay_steps if self.smith else 0)

    def new_filter(self) -> TargetFilter | ManoeuvreFilter:
        """A fresh filter of the law's ``model``: "cv" (constant velocity, ``q``), "ca" (constant
        acceleration, ``q_turn``) or "imm" (both, :class:`ManoeuvreFilter`)."""
        if self.model == "imm":
            return ManoeuvreFilter(self.measurement_std, self.q, self.q_turn, self.switch)
        if self.model == "ca":
            return TargetFilter(self.measurement_std, self.q_turn, 3)
        return TargetFilter(self.measurement_std, self.q, 2)

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """The action for one observation (18 ideal values: the proportional law; 17 sensed
        values: module docstring) and the next state (the episode's memory; dropped at
        ``episode_start``)."""
        obs = np.asarray(observation, dtype=np.float64)
        if obs.shape == (IDEAL_SIZE,):
            return self._ideal.predict(obs, state if isinstance(state, np.ndarray) else None, episode_start)
        if obs.shape != (SENSED_SIZE,):
            raise ValueError(f"observation must have {IDEAL_SIZE} (ideal) or {SENSED_SIZE} (sensed) values, got shape "
                             f"{np.shape(observation)}")
        if not np.isfinite(obs).all():
            raise ValueError(f"observation must be finite, got {obs.tolist()}")
        fresh = state is None or not isinstance(state, _Memory) or _starts(episode_start)
        memory = self.new_memory() if fresh else state.copy()
        rotation = self._attitude(memory, obs)
        self._frame(memory, obs)
        ideal = sensed_as_ideal(obs)
        n = memory.step
        first_delivery = _exposure_step(self.latency_frames, self.steps_per_frame)
        coast = int(round(self.coast_s / self.ctrl_dt))
        tracked = memory.seen_step is not None and memory.filter.initialised and \
            (obs[0] > 0.5 or n - memory.seen_step <= coast + self._history)
        if tracked:
            memory.search = None
            command = self._command(memory, rotation)
            action, memory.layer_last = self._layer.action(ideal, command, memory.layer_last)
        elif n < first_delivery:  # no frame can have arrived yet: hold the camera
            command = np.zeros(2)
            action, memory.layer_last = self._layer.action(ideal, command, memory.layer_last)
        else:
            if memory.search is None:
                memory.search = self._search.start(None if memory.seen_step is None else tuple(memory.seen_point))
            action = self._search.action(ideal, memory.search)
            memory.layer_last = None
            command = np.zeros(2)
        if memory.pending.maxlen:
            memory.pending.append(np.asarray(command, dtype=float))
        memory.step += 1
        return action, memory

    def _attitude(self, memory: _Memory, obs: np.ndarray) -> np.ndarray:
        """The camera's attitude now in the non-rotating frame (gyro-integrated base, encoder
        kinematics), recorded in the memory's history."""
        gyro = obs[14:17]
        if memory.gyro is not None:
            memory.base = memory.base @ _rotation(0.5 * (memory.gyro + gyro) * self.ctrl_dt)
        memory.gyro = gyro.copy()
        data = self._data
        data.qpos[7:10] = np.arctan2(obs[5:8], obs[8:11])
        mujoco.mj_kinematics(self._model, data)
        rotation = memory.base @ data.site_xmat[self._site].reshape(3, 3)
        memory.history.append((memory.step, rotation))
        return rotation

    def _frame(self, memory: _Memory, obs: np.ndarray) -> None:
        """Fuse the frame the camera delivers at this step, if one is due and sees the target."""
        n = memory.step
        k = memory.next_frame
        if _exposure_step(k + self.latency_frames, self.steps_per_frame) != n:
            return
        memory.next_frame += 1
        if obs[0] <= 0.5:
            return
        exposed = _exposure_step(k, self.steps_per_frame)
        rotation = next((R for step, R in reversed(memory.history) if step == exposed), None)
        if rotation is None:  # cannot happen with the history's length; the oldest kept otherwise
            rotation = memory.history[0][1]
        point = obs[1:3]
        sight = np.array([point[0], point[1], 1.0])
        direction = rotation @ (sight / math.sqrt(float(sight @ sight)))
        t = exposed * self.ctrl_dt
        if memory.basis is None or float(direction @ memory.basis[0]) < 0.3:
            memory.basis = _basis(direction, rotation[:, 0])
            memory.filter = self.new_filter()
        a0, a1, a2 = memory.basis
        along = float(direction @ a0)
        z = (float(direction @ a1) / along, float(direction @ a2) / along)
        if memory.filter.initialised and t < memory.filter.t:  # cannot happen: frames come in order
            return
        memory.filter.update(t, z, GATE_SIGMA, GATE_RAD)
        memory.seen_step = exposed
        memory.seen_point = np.array(point, dtype=float)

    def _command(self, memory: _Memory, rotation: np.ndarray) -> np.ndarray:
        """The commanded camera rate (2,) [rad/s] about the camera's x and y axes: P + I on the
        predicted line of sight plus the target's apparent motion (module docstring)."""
        lead = self.delay_steps * self.ctrl_dt if self.smith else 0.0
        t = memory.step * self.ctrl_dt + lead
        x = memory.filter.predicted(t)
        a0, a1, a2 = memory.basis
        p = a0 + x[0, 0] * a1 + x[0, 1] * a2
        norm = math.sqrt(float(p @ p))
        direction = p / norm
        rate = (x[1, 0] * a1 + x[1, 1] * a2) / norm
        rate = rate - direction * float(direction @ rate)  # d(direction)/dt
        sight = rotation.T @ direction
        if self.smith and memory.pending:
            turn = sum(memory.pending) * self.ctrl_dt
            sight = _rotation(np.array([turn[0], turn[1], 0.0])).T @ sight
        error = sight[:2]
        command = self.k * np.array([-error[1], error[0]])
        feedforward = np.zeros(2)
        if self.feedforward:
            feedforward = (rotation.T @ np.cross(direction, rate))[:2]
            command = command + feedforward
        if self.k_i > 0.0:
            command = command + self.k_i * np.array([-memory.integral[1], memory.integral[0]])
        clipped = np.clip(command, -1.0, 1.0)
        if self.k_i > 0.0 and np.array_equal(clipped, command):
            memory.integral = np.clip(memory.integral + error * self.ctrl_dt, -I_MAX / self.k_i, I_MAX / self.k_i)
        now = memory.filter.predicted(memory.step * self.ctrl_dt)[0]
        p_now = a0 + now[0] * a1 + now[1] * a2
        memory.prediction = {"now": rotation.T @ (p_now / math.sqrt(float(p_now @ p_now))), "time": t, "sight": sight, "point": sight[:2] / max(sight[2], 1e-9),
                             "rate": x[1].copy(), "feedforward": feedforward}
        return clipped


def _starts(episode_start) -> bool:
    if episode_start is None:
        return False
    return bool(np.any(episode_start))


def searching_predictive(**kwargs: Any) -> PredictivePointing:
    """The benchmark's ``predictive`` agent: :class:`PredictivePointing` with its tuned gains (it
    runs the sweep search itself while the target is out of view; on the ideal observation it is
    the proportional law)."""
    return PredictivePointing(**kwargs)

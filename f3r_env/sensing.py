"""Sensor models of a real camera arm: the eye camera, the joint encoders and the base gyro.

Each model is a small state machine stepped once per control step by the env; every random draw
comes from the ``numpy.random.Generator`` passed to ``reset``/``step`` (the env's ``np_random``),
so a seed reproduces the noise. Units: SI inside (m, s, rad); the configs state the parts'
magnitudes in the units of their datasheets (pixels, frames, counts, degrees).

* :class:`CameraSensor` measures the image point ``(error1, error2) = (e1/e3, e2/e3)``, the
  normalised image coordinates of the target, only while the target projects inside the image (in
  front of the camera and within the field of view), at the camera's frame rate, with Gaussian
  centroid noise and a quantisation in pixels, and delivers each frame ``latency_frames`` frames
  after its exposure. Its rate estimate is the finite difference of consecutive measurements.
* :class:`Encoders`: absolute joint encoders, counts per revolution and angle noise; the joint
  rate estimate is the finite difference of consecutive readings.
* :class:`Gyro`: the base gyro, white rate noise, a turn-on bias and a bias random walk.
* :class:`Sensors` bundles the three into the sensed observation (:data:`SENSED_OBSERVATION_NAMES`).

Configs (:class:`CameraConfig`, :class:`EncoderConfig`, :class:`GyroConfig`, and
:class:`SensingConfig` holding the three plus per-episode randomisation ranges) are frozen
dataclasses validated when built: a bad value raises ``ValueError`` naming the keyword and the
range it accepts. Their defaults are the realistic camera arm (``SENSING_PRESETS["camera"]``,
each value's part class in its docstring and in ``docs/sensing.md``); ``ideal()`` gives a
perfect instrument of each kind, to switch one imperfection on at a time.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from f3r_env.checks import config, count, scalar, vector

__all__ = ["CameraConfig", "EncoderConfig", "GyroConfig", "SensingConfig", "SENSING_PRESETS",
           "SENSED_OBSERVATION_NAMES", "CameraSensor", "Encoders", "Gyro", "Sensors", "sensing_config",
           "count", "check_fovy_deg", "check_latency", "EPISODE_S", "RandomisedConfig"]

LOST_OUTPUTS = ("zeros", "hold")
SENSED_OBSERVATION_NAMES = (
    "target_visible",
    "image_x", "image_y",
    "image_x_rate", "image_y_rate",
    "sin_theta1", "sin_theta2", "sin_theta3",
    "cos_theta1", "cos_theta2", "cos_theta3",
    "theta1_rate", "theta2_rate", "theta3_rate",
    "gyro_x", "gyro_y", "gyro_z",
)
"""The observation with sensing on: the camera's visibility flag (1 or 0), image point (normalised
image coordinates, the seed's error1/error2 as measured) and its rate estimate [1/s]; the
encoders' sin/cos and joint rate estimates [rad/s]; the gyro's base angular velocity [rad/s, base
frame {0}]."""

EPISODE_S = 10.0
"""The registered episode [s]: ``f3r_env.MAX_EPISODE_STEPS`` = 500 steps of the default
``ctrl_dt`` = 0.02 s. A camera latency (``latency_frames / frame_rate``) this long or longer would
deliver no frame the agent could act on, and is refused."""

_PI, _TWO_PI = math.pi, 2.0 * math.pi
_sin, _cos, _floor = math.sin, math.cos, math.floor  # bound once: the models' step runs every control step
_STEP_TOLERANCE = 1e-9
"""Frame schedules compare ``k * steps_per_frame`` with whole steps to this tolerance."""


def check_latency(frame_rate: float | None, latency_frames: int, where: str = "") -> None:
    """``ValueError`` if frames ``latency_frames`` late at ``frame_rate`` [Hz] arrive
    :data:`EPISODE_S` or more after their exposure (the camera would deliver nothing within an
    episode), naming the frame rate, the latency, the delay [s] and the episode. With
    ``frame_rate`` None (a frame per control step) the delay is at most 100 of the episode's 500
    steps: always accepted."""
    if frame_rate is None:
        return
    delay = latency_frames / frame_rate
    if delay >= EPISODE_S:
        raise ValueError(f"{where}latency_frames={latency_frames} at frame_rate={frame_rate:g} Hz is a delay of "
                         f"{delay:g} s, not shorter than the {EPISODE_S:g} s episode (f3r_env.MAX_EPISODE_STEPS = 500 "
                         f"steps of 0.02 s): the camera would deliver no frame in time; latency_frames / frame_rate "
                         f"must be below {EPISODE_S:g} s")


def check_fovy_deg(value: Any) -> float:
    """A vertical field of view [deg] in the open interval (0, 180), else ``ValueError``."""
    if isinstance(value, (bool, np.bool_)) or not _is_number(value) or not 0.0 < float(value) < 180.0:
        raise ValueError(f"fovy_deg must be a number in (0, 180) degrees, got {value!r}")
    return float(value)


# -- randomisation, shared by every config ------------------------------------------------------

class RandomisedConfig:
    """Mixin of the configs: ``RANDOMISABLE`` names each field that a per-episode randomisation
    may draw, with its kind: ``"float"`` (uniform in [low, high]), ``"int"`` (uniform over the
    integers low..high) or ``"joints"`` (3 floats, each uniform in its [low[i], high[i]]; a scalar
    low/high applies to every joint). ``ideal()`` is the perfect instrument."""

    RANDOMISABLE: ClassVar[dict[str, str]] = {}

    def replace(self, **changes: Any):
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def _range(self, name: str, bounds: Any) -> tuple[Any, Any]:
        """``bounds`` = (low, high) for the field ``name``, checked: both ends must be valid values
        of the field (the config built with each is validated) and low <= high."""
        kind = self.RANDOMISABLE.get(name)
        if kind is None:
            raise ValueError(f"cannot randomise {type(self).__name__}.{name}: randomisable fields are "
                             f"{sorted(self.RANDOMISABLE)}")
        try:
            low, high = bounds
        except (TypeError, ValueError):
            raise ValueError(f"the range of {name} must be (low, high), got {bounds!r}") from None
        if kind == "int":
            low, high = count(f"{name} range low", low), count(f"{name} range high", high)
        elif kind == "float":
            low, high = scalar(f"{name} range low", low), scalar(f"{name} range high", high)
        else:  # a scalar end applies to every joint
            low, high = (vector(f"{name} range {end}", (value,) * 3 if _is_number(value) else value, 3)
                         for end, value in (("low", low), ("high", high)))
        if np.any(np.asarray(low) > np.asarray(high)):
            raise ValueError(f"the range of {name} must have low <= high, got ({low}, {high})")
        self.replace(**{name: low}), self.replace(**{name: high})  # both ends are valid values
        return low, high

    def _drawn(self, ranges: tuple[tuple[str, Any, Any], ...], rng: np.random.Generator):
        """A copy with each named field drawn from its range (in the order given)."""
        changes = {}
        for name, low, high in ranges:
            kind = self.RANDOMISABLE[name]
            if kind == "int":
                changes[name] = int(rng.integers(low, high + 1))
            elif kind == "float":
                changes[name] = float(rng.uniform(low, high))
            else:
                changes[name] = tuple(float(x) for x in rng.uniform(low, high))
        return self.replace(**changes) if changes else self


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))


def _ranges(owner: str, randomise: Any, resolve) -> tuple[tuple[str, Any, Any], ...]:
    """``randomise`` (a mapping name -> (low, high), or the stored tuple of (name, low, high)) as a
    sorted tuple of checked (name, low, high); ``resolve(name)`` -> (config, field) for the check."""
    if isinstance(randomise, Mapping):
        items = [(name, bounds) for name, bounds in randomise.items()]
    else:
        try:
            items = [(entry[0], (entry[1], entry[2])) for entry in randomise]
        except (TypeError, IndexError):
            raise ValueError(f"{owner}.randomise must be a mapping of field name to (low, high), "
                             f"got {randomise!r}") from None
    checked = []
    for name, bounds in items:
        if not isinstance(name, str):
            raise ValueError(f"{owner}.randomise: field names must be strings, got {name!r}")
        config, field = resolve(name)
        try:
            checked.append((name, *config._range(field, bounds)))
        except ValueError as error:
            raise ValueError(f"{owner}.randomise[{name!r}] = {bounds!r}: {error}") from None
    names = [entry[0] for entry in checked]
    repeated = sorted({name for name in names if names.count(name) > 1})
    if repeated:
        raise ValueError(f"{owner}.randomise: each field may have one range, got more for {repeated}")
    return tuple(sorted(checked, key=lambda entry: entry[0]))


# -- configs ------------------------------------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class CameraConfig(RandomisedConfig):
    """The eye camera as a target tracker (defaults: a machine-vision VGA camera).

    Attributes:
        image_width, image_height: image size [px], integers in [1, 100000]; default 640 x 480
            (VGA, the common machine-vision format).
        fovy_deg: vertical field of view [deg], in (0, 180); None = the MJCF eye camera's
            ``fovy`` (60 deg in ``assets/floating3r.xml``). Square pixels: the focal length is
            ``(image_height / 2) / tan(fovy / 2)`` px in both directions, so the horizontal field
            follows from the width (75.2 deg at 640 x 480 and 60 deg).
        frame_rate: frames per second [Hz], in (0, 1000], at most the control rate; None = one
            frame per control step. Default 30 (machine-vision VGA cameras run at 30-60 fps).
        latency_frames: frames between a frame's exposure and its measurement reaching the
            controller (exposure, readout, transfer, centroiding), an integer in [0, 100];
            default 1 (about one frame period for such a pipeline). The delay
            ``latency_frames / frame_rate`` must be below the 10 s episode (:data:`EPISODE_S`).
        centroid_noise_px: standard deviation of the Gaussian centroid noise per image axis
            [px], in [0, 100]; default 0.25 (a well-exposed blob's centroid, of order 0.1-0.5 px).
        quantisation_px: the measured centroid is reported on a grid of this step about the
            image centre [px], in [0, 100]; 0 = not quantised. Default 1 (whole pixels).
        when_lost: what the image point and its rate read while the target is not visible:
            ``"zeros"`` (default) or ``"hold"`` (the last visible measurement and its rate
            estimate, both held); the visibility flag is 0 either way.
    """

    image_width: int = 640
    image_height: int = 480
    fovy_deg: float | None = None
    frame_rate: float | None = 30.0
    latency_frames: int = 1
    centroid_noise_px: float = 0.25
    quantisation_px: float = 1.0
    when_lost: str = "zeros"

    RANDOMISABLE: ClassVar[dict[str, str]] = {"frame_rate": "float", "latency_frames": "int",
                                              "centroid_noise_px": "float", "quantisation_px": "float"}

    def __post_init__(self) -> None:
        checked = {
            "image_width": count("image_width", self.image_width, 1, 100_000),
            "image_height": count("image_height", self.image_height, 1, 100_000),
            "latency_frames": count("latency_frames", self.latency_frames, 0, 100),
            "centroid_noise_px": scalar("centroid_noise_px", self.centroid_noise_px, low=0.0, high=100.0),
            "quantisation_px": scalar("quantisation_px", self.quantisation_px, low=0.0, high=100.0),
        }
        if self.fovy_deg is not None:
            checked["fovy_deg"] = check_fovy_deg(self.fovy_deg)
        if self.frame_rate is not None:
            checked["frame_rate"] = scalar("frame_rate", self.frame_rate, low=0.0, low_inclusive=False,
                                           high=1000.0)
        if self.when_lost not in LOST_OUTPUTS:
            raise ValueError(f"when_lost must be one of {LOST_OUTPUTS}, got {self.when_lost!r}")
        check_latency(checked.get("frame_rate"), checked["latency_frames"])
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @classmethod
    def ideal(cls, **changes: Any) -> CameraConfig:
        """A perfect tracker (one exact, immediate measurement per control step) with the field of
        view of a 640 x 480 image; ``changes`` set fields."""
        return cls(**{"frame_rate": None, "latency_frames": 0, "centroid_noise_px": 0.0,
                      "quantisation_px": 0.0, **changes})


@dataclasses.dataclass(frozen=True)
class EncoderConfig(RandomisedConfig):
    """The three joint encoders (defaults: a 14-bit magnetic absolute encoder, AS5048A class).

    Attributes:
        counts_per_revolution: resolution, an integer in [2, 2**32]; None = not quantised.
            Default 2**14 = 16384 (0.022 deg per count; magnetic absolute encoders give 14-17 bits).
        noise_deg: standard deviation of the angle noise [deg], in [0, 10]; default 0.06 (the
            AS5048A's stated maximum output noise, 2.7 counts rms at 14 bit).
    """

    counts_per_revolution: int | None = 2 ** 14
    noise_deg: float = 0.06

    RANDOMISABLE: ClassVar[dict[str, str]] = {"noise_deg": "float"}

    def __post_init__(self) -> None:
        if self.counts_per_revolution is not None:
            object.__setattr__(self, "counts_per_revolution",
                               count("counts_per_revolution", self.counts_per_revolution, 2, 2 ** 32))
        object.__setattr__(self, "noise_deg", scalar("noise_deg", self.noise_deg, low=0.0, high=10.0))

    @classmethod
    def ideal(cls, **changes: Any) -> EncoderConfig:
        """Exact angles; ``changes`` set fields."""
        return cls(**{"counts_per_revolution": None, "noise_deg": 0.0, **changes})


@dataclasses.dataclass(frozen=True)
class GyroConfig(RandomisedConfig):
    """The base gyro, three axes (defaults: an industrial MEMS IMU, ADIS16470 class).

    Each control step reads ``omega + bias + white``, ``white ~ N(0, (noise_density^2 / ctrl_dt))``
    per axis (white rate noise averaged over the step); the bias starts ~ N(0, bias_std^2) per axis
    at reset and walks by ``N(0, bias_walk^2 ctrl_dt)`` each step, so its variance grows as
    ``bias_std^2 + bias_walk^2 t``.

    Attributes:
        noise_density_deg: rate noise density [deg/s/sqrt(Hz)] (= angle random walk in
            deg/sqrt(s)), in [0, 10]; default 0.008 (ADIS16470's 0.008 deg/s/sqrt(Hz)).
        bias_std_deg: standard deviation of the turn-on bias per axis [deg/s], in [0, 100];
            default 0.05 (the residual of a start-up calibration at rest; an assumption, not a
            datasheet value).
        bias_walk_deg: bias random walk (rate random walk) [deg/s/sqrt(s)], in [0, 10]; default
            2.2e-4, the walk that reaches ADIS16470's 8 deg/h in-run bias stability (0.0022 deg/s)
            in about 100 s (an approximation: the in-run stability is a flicker floor).
    """

    noise_density_deg: float = 0.008
    bias_std_deg: float = 0.05
    bias_walk_deg: float = 2.2e-4

    RANDOMISABLE: ClassVar[dict[str, str]] = {"noise_density_deg": "float", "bias_std_deg": "float",
                                              "bias_walk_deg": "float"}

    def __post_init__(self) -> None:
        object.__setattr__(self, "noise_density_deg",
                           scalar("noise_density_deg", self.noise_density_deg, low=0.0, high=10.0))
        object.__setattr__(self, "bias_std_deg", scalar("bias_std_deg", self.bias_std_deg, low=0.0, high=100.0))
        object.__setattr__(self, "bias_walk_deg", scalar("bias_walk_deg", self.bias_walk_deg, low=0.0, high=10.0))

    @classmethod
    def ideal(cls, **changes: Any) -> GyroConfig:
        """The true angular velocity; ``changes`` set fields."""
        return cls(**{"noise_density_deg": 0.0, "bias_std_deg": 0.0, "bias_walk_deg": 0.0, **changes})


_SENSOR_FIELDS = ("camera", "encoders", "gyro")


@dataclasses.dataclass(frozen=True)
class SensingConfig:
    """The sensors of the observation and their per-episode randomisation.

    Attributes:
        camera, encoders, gyro: the three models' configs (a config or a dict of its fields).
        randomise: per-episode ranges, a mapping ``"camera.latency_frames": (0, 2)`` of dotted
            field names (``RANDOMISABLE`` of each config) to (low, high); at each reset the env
            draws each from its range (uniform; integers for counts) with its generator, in the
            names' sorted order. Stored as a sorted tuple of (name, low, high).
    """

    camera: CameraConfig = CameraConfig()
    encoders: EncoderConfig = EncoderConfig()
    gyro: GyroConfig = GyroConfig()
    randomise: Any = ()

    def __post_init__(self) -> None:
        for name, kind in zip(_SENSOR_FIELDS, (CameraConfig, EncoderConfig, GyroConfig)):
            value = getattr(self, name)
            if isinstance(value, Mapping):
                value = kind(**value)
            if not isinstance(value, kind):
                raise ValueError(f"{name} must be an f3r_env.sensing.{kind.__name__} or a dict, "
                                 f"got {type(value).__name__}")
            object.__setattr__(self, name, value)
        object.__setattr__(self, "randomise", _ranges("SensingConfig", self.randomise, self._resolve))
        ranges = {name: (low, high) for name, low, high in self.randomise}
        if "camera.frame_rate" in ranges and "camera.latency_frames" in ranges:  # one alone: checked at its ends
            check_latency(ranges["camera.frame_rate"][0], ranges["camera.latency_frames"][1],
                          "SensingConfig.randomise: the slowest frame rate with the longest latency, ")

    def _resolve(self, name: str) -> tuple[RandomisedConfig, str]:
        sensor, _, field = name.partition(".")
        if sensor not in _SENSOR_FIELDS or not field:
            raise ValueError(f"SensingConfig.randomise: {name!r} is not '<sensor>.<field>' with <sensor> "
                             f"one of {_SENSOR_FIELDS}")
        return getattr(self, sensor), field

    def sample(self, rng: np.random.Generator) -> SensingConfig:
        """This episode's config: each ``randomise`` field drawn from its range (no ranges left)."""
        if not self.randomise:
            return self
        grouped = {name: [] for name in _SENSOR_FIELDS}
        for dotted, low, high in self.randomise:
            sensor, _, field = dotted.partition(".")
            grouped[sensor].append((field, low, high))
        return SensingConfig(**{name: getattr(self, name)._drawn(tuple(grouped[name]), rng)
                                for name in _SENSOR_FIELDS})

    def replace(self, **changes: Any) -> SensingConfig:
        return dataclasses.replace(self, **changes)

    @classmethod
    def ideal(cls, **changes: Any) -> SensingConfig:
        """Perfect sensors: only the camera's field of view remains (see each ``ideal()``)."""
        return cls(**{"camera": CameraConfig.ideal(), "encoders": EncoderConfig.ideal(),
                      "gyro": GyroConfig.ideal(), **changes})


CAMERA_RANDOMISATION = {
    "camera.frame_rate": (25.0, 50.0),
    "camera.latency_frames": (0, 2),
    "camera.centroid_noise_px": (0.1, 0.5),
    "encoders.noise_deg": (0.0, 0.06),
    "gyro.noise_density_deg": (0.004, 0.016),
    "gyro.bias_std_deg": (0.0, 0.1),
    "gyro.bias_walk_deg": (0.0, 5e-4),
}
"""The per-episode ranges of the ``"camera-randomised"`` preset (frame rates up to the default
control rate, 50 Hz)."""

SENSING_PRESETS = {
    "camera": SensingConfig(),
    "camera-randomised": SensingConfig(randomise=CAMERA_RANDOMISATION),
}
"""Named sensing configs: ``"camera"``, the realistic camera arm (every default); and
``"camera-randomised"``, the same with :data:`CAMERA_RANDOMISATION` drawn per episode."""


def sensing_config(value: Any) -> SensingConfig | None:
    """The env's ``sensing=`` keyword as a config: None (off), a preset name, a
    :class:`SensingConfig` or a dict of its fields."""
    return config("sensing", value, SensingConfig, SENSING_PRESETS)


# -- models -------------------------------------------------------------------------------------

class CameraSensor:
    """The eye camera as a target tracker.

    Frame ``k`` is exposed at time ``k / frame_rate`` after reset; the env knows the state only at
    control steps, so the frame images the state of the first control step at or after that time
    (exactly on schedule when the frame period is a whole number of control steps; otherwise the
    frames fall 1 or 2 steps apart, at the mean rate ``frame_rate``). Frame ``k`` reaches the
    controller when frame ``k + latency_frames`` is exposed, and its measurement is held until the
    next one arrives; before the first arrives the camera reports nothing (flag 0, zeros).

    A frame sees the target when it is in front of the camera (``e3 > 0``) and projects inside the
    image, ``|e1/e3| <= image_width / (2 f)`` and ``|e2/e3| <= image_height / (2 f)`` (edges
    included) with ``f`` the focal length in pixels. Its measurement is the image point
    ``f (e1/e3, e2/e3)`` [px] plus the centroid noise, rounded to the ``quantisation_px`` grid
    about the image centre, then clipped to the image (in that order: a point rounded or pushed
    beyond an edge reads the edge, ``image_width / 2`` or ``image_height / 2`` px, which lies off
    the grid when the step does not divide it) and divided by ``f``: normalised image coordinates,
    the seed's (error1, error2) as measured. The rate estimate is the difference of this and the
    previous measurement over the difference of the times of the control steps the two frames
    imaged [1/s] (not of their exposure times ``k / frame_rate``: at 30 fps and 50 Hz the imaged
    steps are 0.02 or 0.04 s apart, the exposures 1/30 s), when both frames saw the target, else 0.
    While the target is lost the flag reads 0 and the image point and rate read 0
    (``when_lost="zeros"``) or keep their last values, the rate included (``"hold"``); the first
    frame that sees it again has rate 0 (its predecessor did not see it).

    Args:
        config: the camera's config (``fovy_deg`` None takes ``fovy_deg`` here).
        ctrl_dt: control period [s].
        fovy_deg: the MJCF camera's vertical field of view [deg], used when ``config.fovy_deg`` is None.
    """

    def __init__(self, config: CameraConfig, ctrl_dt: float, fovy_deg: float | None = None):
        self.config = config
        self.ctrl_dt = scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False)
        fovy = config.fovy_deg if config.fovy_deg is not None else fovy_deg
        if fovy is None:
            raise ValueError("fovy_deg: the camera config has none, so the MJCF camera's must be given")
        fovy = self.fovy_deg = check_fovy_deg(fovy)
        self.focal_px = 0.5 * config.image_height / math.tan(math.radians(fovy) / 2.0)
        self.half_width = 0.5 * config.image_width / self.focal_px   # normalised image extents
        self.half_height = 0.5 * config.image_height / self.focal_px
        control_rate = 1.0 / self.ctrl_dt
        if config.frame_rate is None:
            self.steps_per_frame = 1.0
        else:
            if config.frame_rate > control_rate * (1.0 + _STEP_TOLERANCE):
                raise ValueError(f"frame_rate must be in (0, {control_rate:g}] Hz, the control rate 1/ctrl_dt, "
                                 f"got {config.frame_rate:g}")
            self.steps_per_frame = max(1.0, control_rate / config.frame_rate)
        self._noise = config.centroid_noise_px
        self._grid = config.quantisation_px
        self._half_image_px = (0.5 * config.image_width, 0.5 * config.image_height)
        self._hold = config.when_lost == "hold"
        self._pipeline: deque = deque(maxlen=config.latency_frames + 1)
        self._step = 0
        self._frame = 0
        self._next_exposure = 0
        self._last: tuple[float, bool, float, float] | None = None  # the last delivered frame
        self.output = (0.0, 0.0, 0.0, 0.0, 0.0)

    def in_view(self, e1: float, e2: float, e3: float) -> bool:
        """Whether a target at ``e`` (camera frame, m) projects inside the image."""
        return e3 > 0.0 and abs(e1) <= self.half_width * e3 and abs(e2) <= self.half_height * e3

    def reset(self, rng: np.random.Generator, e: tuple[float, float, float]) -> tuple[float, ...]:
        """Start a new episode at control step 0 (frame 0 exposed now); returns :attr:`output`."""
        self._pipeline.clear()
        self._step = 0
        self._frame = 0
        self._next_exposure = 0
        self._last = None
        self.output = (0.0, 0.0, 0.0, 0.0, 0.0)
        return self._advance(rng, e)

    def step(self, rng: np.random.Generator, e: tuple[float, float, float]) -> tuple[float, ...]:
        """One control step later, the target at ``e``; returns :attr:`output`."""
        self._step += 1
        return self._advance(rng, e)

    def _advance(self, rng, e) -> tuple[float, ...]:
        if self._step < self._next_exposure:
            return self.output
        self._pipeline.append((self._step * self.ctrl_dt, *self._measure(rng, *e)))
        self._frame += 1
        self._next_exposure = math.ceil(self._frame * self.steps_per_frame - _STEP_TOLERANCE)
        if len(self._pipeline) == self._pipeline.maxlen:
            self._deliver(self._pipeline[0])
        return self.output

    def _measure(self, rng, e1: float, e2: float, e3: float) -> tuple[bool, float, float]:
        """(visible, x, y): the frame's measured image point, normalised; zeros when not visible."""
        if not self.in_view(e1, e2, e3):
            return False, 0.0, 0.0
        f = self.focal_px
        px, py = f * (e1 / e3), f * (e2 / e3)
        if self._noise:
            nx, ny = rng.standard_normal(2).tolist()
            px, py = px + self._noise * nx, py + self._noise * ny
        if self._grid:
            grid = self._grid
            px, py = grid * round(px / grid), grid * round(py / grid)
        half_w, half_h = self._half_image_px  # a centroid lies inside the image (also after rounding)
        return True, min(max(px, -half_w), half_w) / f, min(max(py, -half_h), half_h) / f

    def _deliver(self, frame: tuple[float, bool, float, float]) -> None:
        time, visible, x, y = frame
        last = self._last
        self._last = frame
        if visible:
            rate_x = rate_y = 0.0
            if last is not None and last[1]:
                dt = time - last[0]
                rate_x, rate_y = (x - last[2]) / dt, (y - last[3]) / dt
            self.output = (1.0, x, y, rate_x, rate_y)
        elif self._hold:
            self.output = (0.0, *self.output[1:])
        else:
            self.output = (0.0, 0.0, 0.0, 0.0, 0.0)

    def get_state(self) -> tuple:
        """Everything a copy needs to continue identically (for the env's deepcopy)."""
        return (tuple(self._pipeline), self._step, self._frame, self._next_exposure, self._last, self.output)

    def set_state(self, state: tuple) -> None:
        pipeline, self._step, self._frame, self._next_exposure, self._last, self.output = state
        self._pipeline.clear()
        self._pipeline.extend(pipeline)


class Encoders:
    """Three absolute joint encoders.

    A reading is the angle plus N(0, noise^2), counted as ``floor(angle / step)`` with
    ``step = 2 pi / counts_per_revolution`` and reported as ``count * step`` wrapped into [0, 2 pi)
    (an absolute encoder's count of the interval the angle is in; not quantised without
    ``counts_per_revolution``). The rate estimate is the difference of consecutive readings,
    wrapped into [-pi, pi), over ``ctrl_dt``; 0 at reset.
    """

    def __init__(self, config: EncoderConfig, ctrl_dt: float):
        self.config = config
        self.ctrl_dt = scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False)
        self._step = None if config.counts_per_revolution is None else _TWO_PI / config.counts_per_revolution
        self._noise = math.radians(config.noise_deg)
        self._last = (0.0, 0.0, 0.0)

    def measure(self, rng: np.random.Generator, angles) -> tuple[float, float, float]:
        """The three readings [rad] of the true ``angles`` [rad] (no state change)."""
        a0, a1, a2 = angles
        a0, a1, a2 = float(a0), float(a1), float(a2)
        if self._noise:
            noise = self._noise
            n0, n1, n2 = rng.standard_normal(3).tolist()
            a0, a1, a2 = a0 + noise * n0, a1 + noise * n1, a2 + noise * n2
        step = self._step
        if step is not None:
            a0, a1, a2 = ((_floor(a0 / step) * step) % _TWO_PI, (_floor(a1 / step) * step) % _TWO_PI,
                          (_floor(a2 / step) * step) % _TWO_PI)
        return a0, a1, a2

    def reset(self, rng: np.random.Generator, angles) -> tuple[float, ...]:
        """The first reading: (sin x3, cos x3, rate x3) with rates 0."""
        self._last = a0, a1, a2 = self.measure(rng, angles)
        return _sin(a0), _sin(a1), _sin(a2), _cos(a0), _cos(a1), _cos(a2), 0.0, 0.0, 0.0

    def step(self, rng: np.random.Generator, angles) -> tuple[float, ...]:
        """A reading one control step after the last: (sin x3, cos x3, rate estimate x3 [rad/s])."""
        l0, l1, l2 = self._last
        self._last = a0, a1, a2 = self.measure(rng, angles)
        dt = self.ctrl_dt
        return (_sin(a0), _sin(a1), _sin(a2), _cos(a0), _cos(a1), _cos(a2),
                ((a0 - l0 + _PI) % _TWO_PI - _PI) / dt, ((a1 - l1 + _PI) % _TWO_PI - _PI) / dt,
                ((a2 - l2 + _PI) % _TWO_PI - _PI) / dt)

    def get_state(self) -> tuple:
        return self._last

    def set_state(self, state: tuple) -> None:
        self._last = tuple(state)


class Gyro:
    """The base gyro: ``omega + bias + white`` per axis (see :class:`GyroConfig`), rad/s."""

    def __init__(self, config: GyroConfig, ctrl_dt: float):
        self.config = config
        self.ctrl_dt = scalar("ctrl_dt", ctrl_dt, low=0.0, low_inclusive=False)
        self._white = math.radians(config.noise_density_deg) / math.sqrt(self.ctrl_dt)
        self._walk = math.radians(config.bias_walk_deg) * math.sqrt(self.ctrl_dt)
        self._bias_std = math.radians(config.bias_std_deg)
        self.bias = (0.0, 0.0, 0.0)

    def _read(self, rng, omega) -> tuple[float, float, float]:
        w0, w1, w2 = omega
        w0, w1, w2 = float(w0), float(w1), float(w2)
        b0, b1, b2 = self.bias
        white = self._white
        if white:
            n0, n1, n2 = rng.standard_normal(3).tolist()
            return w0 + b0 + white * n0, w1 + b1 + white * n1, w2 + b2 + white * n2
        return w0 + b0, w1 + b1, w2 + b2

    def reset(self, rng: np.random.Generator, omega) -> tuple[float, float, float]:
        """Draw the turn-on bias, then the first reading of ``omega`` [rad/s, base frame]."""
        self.bias = (tuple((self._bias_std * rng.standard_normal(3)).tolist()) if self._bias_std
                     else (0.0, 0.0, 0.0))
        return self._read(rng, omega)

    def step(self, rng: np.random.Generator, omega) -> tuple[float, float, float]:
        """The bias walks one control step, then a reading of ``omega``."""
        walk = self._walk
        if walk:
            (b0, b1, b2), (n0, n1, n2) = self.bias, rng.standard_normal(3).tolist()
            self.bias = (b0 + walk * n0, b1 + walk * n1, b2 + walk * n2)
        return self._read(rng, omega)

    def get_state(self) -> tuple:
        return self.bias

    def set_state(self, state: tuple) -> None:
        self.bias = tuple(state)


class Sensors:
    """The three models together: ``reset``/``step`` return the 17 values of
    :data:`SENSED_OBSERVATION_NAMES` from the true quantities.

    Args:
        config: the sensing config (its ``randomise`` ranges are drawn by :meth:`reset`).
        ctrl_dt: control period [s].
        fovy_deg: the MJCF eye camera's vertical field of view [deg].
    """

    def __init__(self, config: SensingConfig, ctrl_dt: float, fovy_deg: float):
        self.config = config
        self.ctrl_dt = ctrl_dt
        self.fovy_deg = fovy_deg
        self._build(config.replace(randomise=()))  # until reset draws an episode's values
        for name, _, high in config.randomise:  # refused now, not at a later reset
            if name == "camera.frame_rate":
                CameraSensor(config.camera.replace(frame_rate=high), ctrl_dt, fovy_deg)

    def _build(self, episode: SensingConfig) -> None:
        self.episode = episode
        self.camera = CameraSensor(episode.camera, self.ctrl_dt, self.fovy_deg)
        self.encoders = Encoders(episode.encoders, self.ctrl_dt)
        self.gyro = Gyro(episode.gyro, self.ctrl_dt)

    def observation_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) float32 bounds of the observation (the image point within the image of the
        widest frame the config allows)."""
        camera = self.camera
        x, y = camera.half_width, camera.half_height
        high = np.array([1.0, x, y] + [np.inf] * 2 + [1.0] * 6 + [np.inf] * 6, dtype=np.float32)
        low = -high
        low[0] = 0.0
        return low, high

    def reset(self, rng: np.random.Generator, e, angles, omega) -> tuple[float, ...]:
        """Draw this episode's config (randomisation), then the first readings."""
        if self.config.randomise:
            self._build(self.config.sample(rng))
        return (*self.camera.reset(rng, e), *self.encoders.reset(rng, angles), *self.gyro.reset(rng, omega))

    def step(self, rng: np.random.Generator, e, angles, omega) -> tuple[float, ...]:
        return (*self.camera.step(rng, e), *self.encoders.step(rng, angles), *self.gyro.step(rng, omega))

    def get_state(self) -> tuple:
        return (self.episode, self.camera.get_state(), self.encoders.get_state(), self.gyro.get_state())

    def set_state(self, state: tuple) -> None:
        episode, camera, encoders, gyro = state
        self._build(episode)
        self.camera.set_state(camera)
        self.encoders.set_state(encoders)
        self.gyro.set_state(gyro)

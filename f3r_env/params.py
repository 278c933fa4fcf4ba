"""The seed's parameter table as values: physical parameters, initial state and scenarios.

Every value is validated when it is built: a wrong value raises ``ValueError`` naming the
parameter and its valid range, an unknown keyword raises ``TypeError``. All three classes are
frozen dataclasses whose array-like fields are stored as tuples (hashable, immutable); the
``*_array`` properties return fresh ``numpy`` copies.

Units are SI throughout: m, kg, s, rad, N m. Frames are the seed's: {E} earth (world), {0} base,
{1}..{3} links (modified Denavit-Hartenberg), {4} camera (x right, y down, z optical axis).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from f3r_env.checks import scalar, vector

__all__ = [
    "Params",
    "InitialState",
    "Scenario",
    "SCENARIOS",
    "scenario",
    "scenario_names",
]


@dataclasses.dataclass(frozen=True)
class Params:
    """Physical parameters of the floating base and the 3R arm (the seed's table, SI units).

    The defaults are the seed's example values (M0 = 20, M1..3 = 1 kg, L1..3 = 0.25 m, K = C = 0,
    g = 0, J = 2) plus the two quantities the seed leaves open, chosen here and explained in
    ``assets/floating3r.xml``: the link inertias and the torque limits.

    Attributes:
        base_mass: M0, mass of the base [kg], > 0.
        link_masses: (M1, M2, M3), mass of each link [kg], > 0, located at the origin of the
            link's frame {i} (the seed's "centre of mass at the start of the link").
        link_lengths: (L1, L2, L3) [m], > 0: the modified-DH a1 = L1, d3 = L2, d4 = L3.
        joint_stiffness: (K1, K2, K3), joint springs [N m/rad], >= 0, torque -K_i theta_i.
        joint_damping: (C1, C2, C3), viscous joint damping [N m s/rad], >= 0, torque -C_i dtheta_i.
        gravity: g [m/s^2], >= 0, acting along -Z of the earth frame.
        base_inertia: J [kg m^2], > 0: the base's inertia tensor about its centre of mass, J I3.
        link_inertias: 3x3, row i = principal moments (Ixx, Iyy, Izz) of link i+1 about its mass
            point, in its frame {i+1} [kg m^2], each > 0 (a point mass makes A(q) singular).
        torque_limits: (tau1_max, tau2_max, tau3_max) [N m], > 0: the actuator gear; an action
            of +-1 applies +-tau_max.
    """

    base_mass: float = 20.0
    link_masses: tuple[float, float, float] = (1.0, 1.0, 1.0)
    link_lengths: tuple[float, float, float] = (0.25, 0.25, 0.25)
    joint_stiffness: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint_damping: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gravity: float = 0.0
    base_inertia: float = 2.0
    link_inertias: tuple[tuple[float, float, float], ...] = ((0.002, 0.002, 0.002),) * 3
    torque_limits: tuple[float, float, float] = (1.0, 1.0, 0.1)

    def __post_init__(self) -> None:
        positive = dict(low=0.0, low_inclusive=False)
        checked = {
            "base_mass": scalar("base_mass", self.base_mass, **positive),
            "link_masses": vector("link_masses", self.link_masses, 3, **positive),
            "link_lengths": vector("link_lengths", self.link_lengths, 3, **positive),
            "joint_stiffness": vector("joint_stiffness", self.joint_stiffness, 3, low=0.0),
            "joint_damping": vector("joint_damping", self.joint_damping, 3, low=0.0),
            "gravity": scalar("gravity", self.gravity, low=0.0),
            "base_inertia": scalar("base_inertia", self.base_inertia, **positive),
            "torque_limits": vector("torque_limits", self.torque_limits, 3, **positive),
        }
        try:
            if any(isinstance(x, (str, bytes)) for x in np.ravel(np.asarray(self.link_inertias, dtype=object))):
                raise TypeError
            inertias = np.asarray(self.link_inertias, dtype=float)
        except (TypeError, ValueError):
            raise ValueError(f"link_inertias must be a 3x3 array of reals, got {self.link_inertias!r}") from None
        if inertias.shape != (3, 3):
            raise ValueError(f"link_inertias must have shape (3, 3), got shape {inertias.shape}")
        checked["link_inertias"] = tuple(
            vector(f"link_inertias[{i}]", row, 3, **positive) for i, row in enumerate(inertias)
        )
        for i, (a, b, c) in enumerate(checked["link_inertias"]):
            if a + b < c or b + c < a or a + c < b:
                raise ValueError(
                    f"link_inertias[{i}] = {(a, b, c)} violates the triangle inequality of principal "
                    "moments (each moment must be <= the sum of the other two)"
                )
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any]) -> Params:
        """Build from a mapping (a config file); unknown keys raise ``TypeError``."""
        return cls(**dict(values))

    def replace(self, **changes: Any) -> Params:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain-Python dict of every field (JSON-serialisable)."""
        return dataclasses.asdict(self)

    def mismatched(self, rng: np.random.Generator, bound: float) -> tuple[Params, dict[str, Any]]:
        """A model mismatch: these parameters with the masses, the inertias (the base's, and each
        link's three moments together) and the link lengths each scaled by a factor drawn
        uniformly in [1 - bound, 1 + bound] from ``rng`` (11 draws, in this order: base mass,
        base inertia, link masses 1..3, link inertias 1..3, link lengths 1..3; ``bound`` in
        [0, 1)). Returns ``(params, factors)``, ``factors`` as :meth:`scaled` takes them."""
        bound = scalar("bound", bound, low=0.0, high=1.0 - 1e-12)
        factors = {
            "base_mass": float(rng.uniform(1 - bound, 1 + bound)),
            "base_inertia": float(rng.uniform(1 - bound, 1 + bound)),
            "link_masses": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
            "link_inertias": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
            "link_lengths": rng.uniform(1 - bound, 1 + bound, 3).tolist(),
        }
        return self.scaled(factors), factors

    def scaled(self, factors: Mapping[str, Any]) -> Params:
        """These parameters with ``base_mass``, ``base_inertia`` (floats) and ``link_masses``,
        ``link_inertias`` (one factor per link, for its three moments), ``link_lengths`` (3
        floats each) multiplied by the factors of those names in ``factors`` (each > 0; all five
        keys required); the other fields are kept (validated again)."""
        return self.replace(
            base_mass=self.base_mass * factors["base_mass"],
            base_inertia=self.base_inertia * factors["base_inertia"],
            link_masses=tuple(np.multiply(self.link_masses, factors["link_masses"])),
            link_inertias=tuple(tuple(row * f) for row, f in zip(np.asarray(self.link_inertias),
                                                                 factors["link_inertias"])),
            link_lengths=tuple(np.multiply(self.link_lengths, factors["link_lengths"])),
        )


@dataclasses.dataclass(frozen=True)
class InitialState:
    """The seed's 18-value initial state, in the seed's coordinates.

    Attributes:
        position: (x, y, z) of the base origin in the earth frame {E} [m].
        angles: (alpha, beta, gamma), the base orientation as the seed's fixed X-Y-Z angles
            [rad]: R = Rz(alpha) Ry(beta) Rx(gamma) (gamma about X_E first, then beta about Y_E,
            then alpha about Z_E).
        joint_angles: (theta1, theta2, theta3) [rad].
        velocity: (dx, dy, dz), base velocity in the earth frame [m/s].
        angle_rates: (dalpha, dbeta, dgamma) [rad/s].
        joint_rates: (dtheta1, dtheta2, dtheta3) [rad/s].

    ``qpos``/``qvel`` convert to MuJoCo's free joint (quaternion; angular velocity in the base
    frame), see :func:`f3r_env.geometry.angle_rates_to_base_angular_velocity`.
    """

    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angles: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint_angles: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    angle_rates: tuple[float, float, float] = (0.0, 0.0, 0.0)
    joint_rates: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            object.__setattr__(self, field.name, vector(field.name, getattr(self, field.name), 3))

    @classmethod
    def from_array(cls, values: Any) -> InitialState:
        """From the seed's 18 values (x, y, z, alpha, beta, gamma, theta1..3, then their rates)."""
        state = np.asarray(vector("initial_state", values, 18))
        return cls(*(state[i:i + 3] for i in range(0, 18, 3)))

    def to_array(self) -> np.ndarray:
        """The seed's 18 values as a float64 array (positions q, then rates dq)."""
        return np.concatenate([getattr(self, f.name) for f in dataclasses.fields(self)])

    @property
    def qpos(self) -> np.ndarray:
        """MuJoCo qpos (10,): base position, base quaternion (w, x, y, z), joint angles."""
        from f3r_env.geometry import xyz_angles_to_quat

        return np.concatenate([self.position, xyz_angles_to_quat(self.angles), self.joint_angles])

    @property
    def qvel(self) -> np.ndarray:
        """MuJoCo qvel (9,): base linear velocity (earth frame), base angular velocity (base
        frame), joint rates."""
        from f3r_env.geometry import angle_rates_to_base_angular_velocity

        omega = angle_rates_to_base_angular_velocity(self.angles, self.angle_rates)
        return np.concatenate([self.velocity, omega, self.joint_rates])


@dataclasses.dataclass(frozen=True)
class Scenario:
    """The seed's whole table as one value: physical parameters, target and initial state.

    Attributes:
        params: the physical parameters.
        target: (d1, d2, d3), the target's position in the earth frame [m].
        initial_state: the 18-value initial state.
    """

    params: Params = Params()
    target: tuple[float, float, float] = (300.0, 400.0, -900.0)
    initial_state: InitialState = InitialState()

    def __post_init__(self) -> None:
        if not isinstance(self.params, Params):
            raise ValueError(f"params must be an f3r_env.Params, got {type(self.params).__name__}")
        if not isinstance(self.initial_state, InitialState):
            object.__setattr__(self, "initial_state", InitialState.from_array(self.initial_state))
        object.__setattr__(self, "target", vector("target", self.target, 3))


SCENARIOS: Mapping[str, Scenario] = {
    # Seed, example 1: target (300, 400, -900), all 18 positions and velocities zero.
    "seed-example-1": Scenario(Params(), (300.0, 400.0, -900.0), InitialState()),
    # Seed, example 2: target (300, 400, 5), base at z = 500, everything else zero.
    "seed-example-2": Scenario(Params(), (300.0, 400.0, 5.0), InitialState(position=(0.0, 0.0, 500.0))),
}


def scenario_names() -> list[str]:
    """Names accepted by :func:`scenario` and by ``env.reset(options={"scenario": name})``."""
    return sorted(SCENARIOS)


def scenario(name: str) -> Scenario:
    """The named scenario; an unknown name raises ``ValueError`` listing the valid ones."""
    try:
        return SCENARIOS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown scenario {name!r}; valid scenarios: {', '.join(scenario_names())}") from None

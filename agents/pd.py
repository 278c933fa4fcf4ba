"""The seed's decoupled PD law: tau1 from error1, tau2 from error2, tau3 holds the camera roll.

**Law** (observation only; not privileged)::

    tau1 = -sigma1 (kp1 error1 + kd1 d(error1)/dt)
    tau2 =        -(kp2 error2 + kd2 d(error2)/dt)
    tau3 = -kp3 wrap(theta3 - theta3_ref) - kd3 dtheta3

then each torque is clipped to its limit (the action is ``tau / tau_max`` in [-1, 1]).
``error1, error2`` come from :func:`f3r_env.geometry.pointing_errors` applied to the
observed line of sight (the ratio ``e1/e3`` does not depend on ``|e|``); their rates from the
observed line-of-sight rate, ``d(u1/u3)/dt = (du1 u3 - u1 du3) / u3^2``.

**Signs, from the geometry.** A camera rotation ``w`` (camera frame) moves the image point
``(x, y) = (error1, error2)`` of a static target as ``d(x, y)/dt = L w`` with the point
feature's rotational interaction matrix ``L = [[x y, -(1 + x^2), y], [1 + y^2, -x y, -x]]``. In the
camera frame {4} joint 2's axis is ``a2 = (sin theta3, cos theta3, 0)`` and joint 1's is
``a1 = (sin theta2 cos theta3, -sin theta2 sin theta3, -cos theta2)`` (rows of the seed's
``0T4``). The seed pairs tau1 with error1 and tau2 with error2; that pairing is right only when
joint 2 turns the camera about x4 and joint 1 about y4, i.e. at ``theta3 = +-pi/2``. At the seed's
start, theta3 = 0, it is the other way round (joint 2 turns about y4 and moves error1), and a
decoupled PD there drives error1 to 0 with error2 left and does not settle (``python
-m agents.pd --plain`` runs this law with the roll held at theta3_ref = 0
instead: in example 1 error1 reaches 0 at 1.66 s with 27.8 degrees of error2 left, and after
10 s the pointing angle is 90 degrees; example 2: 140 degrees after 10 s). So tau3 *holds* the roll at ``theta3_ref = pi/2``; there ``a2 = (1, 0, 0)``, so
``d error2 / d theta2 = 1 + y^2 > 0`` (sign +, hence the minus in tau2), and
``a1 = (0, -sin theta2, -cos theta2)``, so ``d error1 / d theta1 = sin theta2 (1 + x^2) - cos theta2 y``,
whose sign near the target is that of ``sin theta2``: ``sigma1 = sign(sin theta2)`` (+1 at 0).

**The singular start (theta2 = 0).** There joint 1's axis is the optical axis and tau1 can only
roll the image (``d error1 / d theta1 = -y``): tau1 has no first-order authority over error1.
The law handles this by its structure: error2 (nonzero in both seed examples) drives joint 2,
which moves theta2 off 0 within a fraction of a second and gives tau1 its authority
(``sin theta2``) back; the base's reaction (momentum conservation) only scales the gains.
Outside the seed's examples it has a genuine blind spot, which is why the model-based
controller (:mod:`agents.pointing`) exists: at theta2 = 0 with error2 = 0 and error1 != 0 it
does not move toward the target, and behind the camera (e3 < 0) the seed's tangent errors flip
sign so it is driven the wrong way. It never returns a non-finite action (errors are floored at
e3 = 0 by ``pointing_errors`` and the torques clipped).

**Closed-loop examples** (``python -m agents.pd``, figures in ``runs/classical/``; the
committed ones in ``results/classical/``, ``--out results/classical``): with the default gains (kp = 3, kd = 1.5, the same for both joints,
chosen from the grid ``GAIN_GRID`` on the two examples: ``python -m agents.pd --grid``
prints every row) both seed examples reach ``|error1|, |error2| < 1e-3`` and stay there
from ``SETTLING_TIME`` = 5 s on (:func:`error_settle_time`; measured: example 1 from 3.22 s,
example 2 from 2.88 s), with every torque within its limit (the law clips them; tau1, tau2
saturate at 1 N m early on). :func:`error_settle_time` is this module's own criterion on the
seed's errors, not the benchmark's :func:`f3r_eval.metrics.settling_time` on the pointing angle.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from agents.base import Agent
from agents.evaluation import record_episode
from agents.search import IDEAL_SIZE, SENSED_SIZE, Searching
from f3r_env import Params, geometry
from f3r_env.checks import scalar, vector
from f3r_env.env import Floating3REnv
from f3r_eval.cli import ArgumentParser, fail
from f3r_eval.files import atomic_write

__all__ = ["SeedPD", "searching_pd", "SETTLING_TIME", "GAIN_GRID", "run_seed_example", "error_settle_time"]

SETTLING_TIME = 5.0
"""Time [s] after which both seed examples stay below |error| < 1e-3 (checked by the tests)."""

GAIN_GRID = {"kp": (0.5, 1.0, 2.0, 3.0), "kd": (0.3, 0.5, 1.0, 1.5, 2.0)}
"""The gains tried on the two seed examples (``kp = kp1 = kp2``, ``kd = kd1 = kd2``; ``--grid``)."""


class SeedPD(Agent):
    """The seed's decoupled PD pointing law (see the module docstring for the signs).

    Args:
        kp: (kp1, kp2) proportional gains [N m per unit error].
        kd: (kd1, kd2) derivative gains on the error rates [N m s per unit error].
        kp3: roll-hold stiffness of joint 3 [N m/rad].
        kd3: roll damping of joint 3 [N m s/rad].
        theta3_ref: roll set-point of joint 3 [rad] (pi/2 makes the seed's pairing right).
        torque_limits: tau_max per joint [N m]; default ``f3r_env.Params().torque_limits``, and
            :meth:`reset` with an env takes the env's ``params.torque_limits``.

    Raises:
        ValueError: a negative or non-finite gain, a non-positive limit, or a wrong shape
            (naming the parameter); in :meth:`predict` and :meth:`torques`, an observation that is
            neither layout (18 ideal or 17 sensed values).
    """

    name = "seed-pd"
    privileged = False
    learned = False
    reads = "observation only: line of sight (ideal) / image point (camera), joint angles and rates"
    uses_model = "none (the seed's decoupled PD)"

    def __init__(self, kp=(3.0, 3.0), kd=(1.5, 1.5), kp3: float = 0.05, kd3: float = 0.01,
                 theta3_ref: float = math.pi / 2, torque_limits=None):
        self.kp = np.array(vector("kp", kp, 2, low=0.0))
        self.kd = np.array(vector("kd", kd, 2, low=0.0))
        self.kp3 = scalar("kp3", kp3, low=0.0)
        self.kd3 = scalar("kd3", kd3, low=0.0)
        self.theta3_ref = scalar("theta3_ref", theta3_ref)
        limits = Params().torque_limits if torque_limits is None else torque_limits
        self.torque_limits = np.array(vector("torque_limits", limits, 3, low=0.0, low_inclusive=False))

    def reset(self, env: Any = None) -> None:
        """Takes the torque limits from ``env`` if given (nothing else is read)."""
        if env is not None:
            self.torque_limits = np.asarray(env.unwrapped.params.torque_limits, dtype=float)

    def torques(self, observation: np.ndarray) -> np.ndarray:
        """The clipped joint torques [N m] for an observation: the ideal env's 18 values, or the
        camera sensor's 17 (``f3r_env.sensing.SENSED_OBSERVATION_NAMES``), whose image point is the
        seed's (error1, error2) as measured and its rate estimate their rates; while the camera does
        not see the target these read 0 and only the roll hold acts (:mod:`agents.search` adds a
        search). ``ValueError`` for an observation of any other shape."""
        obs = np.asarray(observation, dtype=float)
        if obs.shape == (SENSED_SIZE,):  # the camera sensor: the image point is (error1, error2)
            error1, error2, rate1, rate2 = obs[1], obs[2], obs[3], obs[4]
            sin_t, cos_t, dtheta = obs[5:8], obs[8:11], obs[11:14]
        elif obs.shape != (IDEAL_SIZE,):
            raise ValueError(f"observation must have {IDEAL_SIZE} (ideal) or {SENSED_SIZE} (sensed) values, got shape "
                             f"{np.shape(observation)}")
        else:
            u, du = obs[0:3], obs[3:6]
            sin_t, cos_t, dtheta = obs[6:9], obs[9:12], obs[12:15]
            error1, error2 = geometry.pointing_errors(u)
            u3 = u[2] if abs(u[2]) > geometry.E3_FLOOR else math.copysign(geometry.E3_FLOOR, u[2])
            rate1 = (du[0] * u3 - u[0] * du[2]) / (u3 * u3)
            rate2 = (du[1] * u3 - u[1] * du[2]) / (u3 * u3)
        sigma1 = 1.0 if sin_t[1] >= 0.0 else -1.0
        theta3 = math.atan2(sin_t[2], cos_t[2])
        tau = np.array([
            -sigma1 * (self.kp[0] * error1 + self.kd[0] * rate1),
            -(self.kp[1] * error2 + self.kd[1] * rate2),
            -self.kp3 * math.remainder(theta3 - self.theta3_ref, 2.0 * math.pi) - self.kd3 * dtheta[2],
        ])
        tau[~np.isfinite(tau)] = 0.0
        return np.clip(tau, -self.torque_limits, self.torque_limits)

    def predict(self, observation: np.ndarray, state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        action = self.torques(observation) / self.torque_limits
        return np.clip(action, -1.0, 1.0).astype(np.float32), state


def searching_pd() -> Searching:
    """The seed's PD law (:class:`agents.pd.SeedPD`, which reads the sensed image point as its
    error1/error2) with the sweep search: the benchmark's ``pd`` agent."""
    return Searching(SeedPD(), converts=False, reads="observation only (image point and its rate, encoders)",
                     uses_model="none (the seed's decoupled PD gains)")


def run_seed_example(name: str, agent: SeedPD | None = None, duration: float = 10.0) -> dict[str, np.ndarray]:
    """Run the PD law on a seed scenario for ``duration`` [s] (:func:`agents.evaluation.record_episode`);
    returns time [s], error1, error2, pointing angle [rad] at each sample and the applied joint
    torques [N m] (row k: applied from time[k] to time[k + 1])."""
    env = Floating3REnv()
    try:
        episode = record_episode(SeedPD() if agent is None else agent, env, None, options={"scenario": name},
                                 torques=True, seed_errors=True, max_steps=int(round(duration / env.ctrl_dt)))
    finally:
        env.close()
    return {"time": episode.time, "error1": episode.error1, "error2": episode.error2, "pointing_angle": episode.angle,
            "torque": episode.torque}


def error_settle_time(run: dict[str, np.ndarray], tol: float = 1e-3) -> float:
    """First time from which |error1| and |error2| stay below ``tol`` (inf if never): the seed
    examples' criterion on the seed's errors, not :func:`f3r_eval.metrics.settling_time`."""
    bad = np.flatnonzero(np.maximum(np.abs(run["error1"]), np.abs(run["error2"])) >= tol)
    if len(bad) == 0:
        return float(run["time"][0])
    if bad[-1] + 1 >= len(run["time"]):
        return math.inf
    return float(run["time"][bad[-1] + 1])


def plain_residual(name: str = "seed-example-1", duration: float = 10.0) -> dict[str, float]:
    """The seed's pairing without the roll hold's fix: the same law with ``theta3_ref = 0`` (the
    start's roll, where tau1/error1 and tau2/error2 are paired the wrong way round). Returns the
    time ``stall_time`` [s] of the smallest |error1| over the first half of the run, the angle
    ``error2_at_stall_deg`` = atan|error2| left then, and the pointing angle after ``duration``
    (``final_angle_deg``)."""
    run = run_seed_example(name, SeedPD(theta3_ref=0.0), duration)
    first_half = run["time"] <= duration / 2
    k = int(np.argmin(np.abs(run["error1"][first_half])))
    return {"stall_time": float(run["time"][k]), "error1_at_stall": float(abs(run["error1"][k])),
            "error2_at_stall_deg": math.degrees(math.atan(abs(float(run["error2"][k])))),
            "final_angle_deg": math.degrees(float(run["pointing_angle"][-1]))}


def gain_grid(duration: float = 10.0) -> list[tuple[float, float, float, float]]:
    """``(kp, kd, settle example 1, settle example 2)`` [s] for every pair of :data:`GAIN_GRID`
    (:func:`error_settle_time`, inf if not settled within ``duration``)."""
    rows = []
    for kp in GAIN_GRID["kp"]:
        for kd in GAIN_GRID["kd"]:
            times = [error_settle_time(run_seed_example(f"seed-example-{n}", SeedPD(kp=(kp, kp), kd=(kd, kd)),
                                                        duration)) for n in (1, 2)]
            rows.append((kp, kd, *times))
    return rows


def main(argv=None) -> int:
    """``python -m agents.pd``: write the seed's closed-loop figures (errors and torques vs time)
    into ``--out`` (default ``runs/classical``) and print settling times; ``--plain`` prints the
    plain pairing's residual, ``--grid`` the gain grid. Returns the exit status."""
    parser = ArgumentParser(prog="python -m agents.pd",
                            description="The seed's PD law in closed loop on the two seed examples.")
    parser.add_argument("--plain", action="store_true",
                        help="run the law with the roll held at theta3_ref = 0 (the seed's pairing as is) and print "
                             "where error1 reaches 0, the error2 left then, and the angle after 10 s")
    parser.add_argument("--grid", action="store_true", help="print the gain grid (GAIN_GRID) and the choice")
    parser.add_argument("--out", type=Path, default=Path("runs") / "classical",
                        help="folder of the figures (default runs/classical; the committed ones: results/classical)")
    args = parser.parse_args(argv)
    if args.plain:
        for number in (1, 2):
            r = plain_residual(f"seed-example-{number}")
            print(f"seed-example-{number}, theta3_ref = 0: |error1| smallest ({r['error1_at_stall']:.1e}) at "
                  f"t = {r['stall_time']:.2f} s with {r['error2_at_stall_deg']:.1f} deg of error2 left; pointing "
                  f"angle after 10 s {r['final_angle_deg']:.1f} deg")
        return 0
    if args.grid:
        rows = gain_grid()
        for kp, kd, t1, t2 in rows:
            print(f"kp={kp:g} kd={kd:g}: both errors < 1e-3 from {t1:.2f} s (example 1), {t2:.2f} s (example 2)")
        kp, kd, t1, t2 = min(rows, key=lambda row: max(row[2], row[3]))
        print(f"fastest (largest of the two times): kp={kp:g}, kd={kd:g} ({max(t1, t2):.2f} s)")
        return 0
    out = args.out
    if out.exists() and not out.is_dir():
        return fail("python -m agents.pd", f"--out {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        return fail("python -m agents.pd", f"--out {out}: cannot create the folder: {error.strerror or error}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    for number in (1, 2):
        name = f"seed-example-{number}"
        run = run_seed_example(name)
        t = run["time"]
        fig, (ax_e, ax_t) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        ax_e.plot(t, run["error1"], label="error1 = e1/e3")
        ax_e.plot(t, run["error2"], label="error2 = e2/e3")
        ax_e.axhline(0.0, color="k", lw=0.5)
        ax_e.set_ylabel("error (tan of angle)")
        ax_e.set_title(f"Seed PD law, closed loop, {name}")
        ax_e.legend()
        ax_e.grid(alpha=0.3)
        for j in range(3):
            ax_t.step(t[:-1], run["torque"][:, j], where="post", label=f"tau{j + 1}")
        ax_t.set_ylabel("torque [N m]")
        ax_t.set_xlabel("time [s]")
        ax_t.legend()
        ax_t.grid(alpha=0.3)
        fig.tight_layout()
        path = out / f"seed_closed_loop_example{number}.png"
        atomic_write(path, lambda f, fig=fig: fig.savefig(f, format="png", dpi=110))
        plt.close(fig)
        print(f"{name}: |error1|,|error2| < 1e-3 from t = {error_settle_time(run):.2f} s; "
              f"final error1 = {run['error1'][-1]:.2e}, error2 = {run['error2'][-1]:.2e}; "
              f"max |tau| = {np.abs(run['torque']).max(axis=0).round(4).tolist()} N m; figure {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

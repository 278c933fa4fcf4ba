"""The observation-only proportional pointing law on the camera-rate layer.

**Law**: the commanded camera angular velocity about the camera's x and y axes ({4}) is

    u = clip(k (-los_y, los_x), -1, 1)    [rad/s]

with ``(los_x, los_y)`` the line of sight's components across the optical axis, realised by
:class:`agents.pointing.CameraRateLayer` (the nominal model's generalized Jacobian and computed
torque, which also adds the line of sight's own rate as a feed-forward) from the observation
alone. It is the learned camera-rate agents' interface (``Floating3RCameraRate-v1``, 1 rad/s at a command of 1)
with the network replaced by one gain: the baseline a learned law has to beat.

On the ideal observation (18 values) ``los`` is obs[0:3]. On the camera sensor (17 values,
:mod:`f3r_env.sensing`) it is rebuilt from the measured image point (:func:`agents.search.sensed_as_ideal`);
while the target is not visible the benchmark's agent (:func:`searching_proportional`) runs the
scripted search of :mod:`agents.search`.

**Gain.** ``k`` [1/s] is tuned per observation kind (the ideal one and the camera sensor's) on
seeds of :data:`f3r_eval.seeds.TUNING` only, by :func:`tune` (``python -m agents.proportional
--tune``); the chosen values are :data:`TUNED_GAINS`; the run that chose them, its table per gain, is
``results/classical/proportional_tuning.json`` (the ``--tune --json`` format).
"""

from __future__ import annotations

import json
import math
from typing import Any

import gymnasium
import numpy as np

import f3r_env  # noqa: F401  (registers the envs the tuning runs)
from agents.base import Agent
from agents.evaluation import record_episode
from agents.search import IDEAL_SIZE, SENSED_SIZE, Searching, outside_view_target, sensed_as_ideal
from f3r_env.camera_rate import CameraRateLayer
from f3r_env.checks import scalar
from f3r_eval.cli import ArgumentParser, check_output_file
from f3r_eval.files import atomic_write_text
from f3r_eval.seeds import TUNING

__all__ = ["ProportionalPointing", "TUNED_GAINS", "GAIN_GRID", "TUNING_SEEDS", "TUNING_TASKS", "searching_proportional", "tune",
           "main"]

TUNED_GAINS = {"ideal": 48.0, "camera": 8.0}
"""The gain k [1/s] for each observation kind, chosen by :func:`tune` on the tuning seeds."""

GAIN_GRID = (1.0, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0, 64.0)
"""The gains :func:`tune` tries [1/s]."""

TUNING_SEEDS = TUNING[600:620]
"""The tuning episodes (10_600-10_619; disjoint from agents.pointing's 10_000-10_099 and 10_500-10_519)."""

class ProportionalPointing(Agent):
    """``u = clip(k (-los_y, los_x), -1, 1)`` rad/s through the camera-rate layer (module docstring).

    Args:
        k: gain [1/s]; None takes :data:`TUNED_GAINS` for the observation it is given (``"ideal"``
            for 18 values, ``"camera"`` for 17).
        params: the nominal robot the layer models (default ``Params()``).
        ctrl_dt: the control period [s].

    Raises:
        ValueError: ``k`` negative or not finite; an observation that is neither layout.
    """

    name = "proportional"
    privileged = False
    learned = False
    reads = "observation only (line of sight; on the camera: the image point, encoders, gyro)"
    uses_model = "the nominal model in its camera-rate layer"

    def __init__(self, k: float | None = None, params=None, ctrl_dt: float = 0.02,
                 sight_feedforward: bool | None = None):
        self.k = None if k is None else scalar("k", k, low=0.0)
        self.sight_feedforward = sight_feedforward
        self._layers = {on: CameraRateLayer(params, ctrl_dt, sight_feedforward=on) for on in (True, False)}

    def gain(self, size: int) -> float:
        """The gain for an observation of ``size`` values."""
        if self.k is not None:
            return self.k
        return TUNED_GAINS["ideal" if size == IDEAL_SIZE else "camera"]

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """The action for one observation (18 ideal or 17 sensed values; a sensed one is assumed
        visible) and the next state, the layer's last joint-rate command (None: a new episode)."""
        obs = np.asarray(observation, dtype=np.float64)
        sensed = obs.shape == (SENSED_SIZE,)
        if sensed:
            obs = sensed_as_ideal(obs)
        elif obs.shape != (IDEAL_SIZE,):
            raise ValueError(f"observation must have {IDEAL_SIZE} (ideal) or {SENSED_SIZE} (sensed) values, got shape "
                             f"{np.shape(observation)}")
        k = self.gain(SENSED_SIZE if sensed else IDEAL_SIZE)
        command = np.clip(k * np.array([-obs[1], obs[0]]), -1.0, 1.0)
        last = None if (state is None or _starts(episode_start)) else state
        feedforward = (not sensed) if self.sight_feedforward is None else self.sight_feedforward
        action, last = self._layers[feedforward].action(obs, command, last)
        return action, last


def _starts(episode_start) -> bool:
    if episode_start is None:
        return False
    return bool(np.any(episode_start))


def searching_proportional(k: float | None = None):
    """The proportional law with the sweep search (:class:`agents.search.Searching`): the
    benchmark's ``proportional`` agent."""
    agent = ProportionalPointing(k)
    return Searching(agent, converts=False, reads=agent.reads, uses_model=agent.uses_model)


# -- tuning ----------------------------------------------------------------------------------------

TUNING_TASKS = {
    "ideal": {"acquisition": {}, "circular-0.3": {"max_initial_pointing_error_deg": 25.0,
                                                 "target_motion": "circular", "target_angular_speed": 0.3}},
    "camera": {"in-view": {"max_initial_pointing_error_deg": 25.0}, "outside-view": {"outside_view": True},
               "circular-0.3": {"max_initial_pointing_error_deg": 25.0, "target_motion": "circular",
                                "target_angular_speed": 0.3}},
}
"""The tuning's tasks per observation kind: env keywords (``outside_view``: the start of
:func:`agents.search.outside_view_target` instead)."""


def tune(kind: str, gains=GAIN_GRID, seeds=TUNING_SEEDS, verbose: bool = True) -> dict[str, Any]:
    """The documented gain search for one observation ``kind`` ("ideal" or "camera").

    Episodes: ``seeds`` on each task of :data:`TUNING_TASKS` [kind], on ``Floating3R-v0``
    ("ideal") or ``Floating3RCamera-v0`` ("camera": the realistic sensors and actuators), the agent
    being :func:`searching_proportional` (the benchmark's). Score: (1) the number of episodes that
    succeed (:func:`f3r_eval.metrics.success`), (2) the median final pointing error, smaller is
    better. Returns the table and the choice."""
    if kind not in TUNING_TASKS:
        raise ValueError(f"kind must be one of {sorted(TUNING_TASKS)}, got {kind!r}")
    env_id = "Floating3R-v0" if kind == "ideal" else "Floating3RCamera-v0"
    rows = []
    for k in gains:
        agent = searching_proportional(k)
        held, finals = 0, []
        for kwargs in TUNING_TASKS[kind].values():
            kwargs = dict(kwargs)
            outside = kwargs.pop("outside_view", False)
            env = gymnasium.make(env_id, **kwargs)
            try:
                for seed in seeds:
                    options = {"target": outside_view_target(env, seed)} if outside else None
                    episode = record_episode(agent, env, seed, options=options)
                    final, success, _, _ = episode.pointing_metrics()
                    held += int(success)
                    finals.append(final)
            finally:
                env.close()
        row = {"k": float(k), "succeeded": held, "episodes": len(finals),
               "median_final_error_deg": float(np.median(finals))}
        rows.append(row)
        if verbose:
            print(f"{kind}: k = {k:g}: {held}/{row['episodes']} succeeded, median final error "
                  f"{row['median_final_error_deg']:.3g} deg", flush=True)
    best = max(rows, key=lambda row: (row["succeeded"], -row["median_final_error_deg"]))
    if verbose:
        print(f"{kind}: chosen k = {best['k']:g}")
    return {"kind": kind, "env_id": env_id, "seeds": [seeds[0], seeds[-1]], "tasks": TUNING_TASKS[kind],
            "rows": rows, "chosen_k": best["k"]}


def main(argv=None) -> int:
    """``python -m agents.proportional --tune [--kind ideal|camera] [--json PATH]``."""
    parser = ArgumentParser(prog="python -m agents.proportional",
                            description="Tune the proportional law's gain on the tuning seeds (f3r_env.seeds.TUNING).")
    parser.add_argument("--tune", action="store_true", help="run the gain search")
    parser.add_argument("--kind", choices=("ideal", "camera", "both"), default="both")
    parser.add_argument("--json", default=None, help="write the tables to this JSON file")
    args = parser.parse_args(argv)
    if not args.tune:
        parser.print_help()
        return 0
    path = check_output_file("--json", args.json) if args.json else None
    kinds = ("ideal", "camera") if args.kind == "both" else (args.kind,)
    results = {kind: tune(kind) for kind in kinds}
    if path is not None:
        atomic_write_text(path, json.dumps(results, indent=1) + "\n")
    return 0 if all(math.isfinite(r["chosen_k"]) for r in results.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())

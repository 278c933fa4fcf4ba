"""The report of :mod:`f3r_validate.run`: the verdict table (each check's measured figure, its
requirement and whether it passed), its Markdown, and the figures (matplotlib, written as PNG)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["fmt", "plots", "summary", "markdown", "integrator_markdown"]


def fmt(x: float) -> str:
    return f"{x:.3g}"


def plots(out: Path, results: dict[str, Any], sim_dt: float) -> list[str]:
    """The validation figures as PNG files in ``out``; their names. ``sim_dt`` [s]: the env's timestep."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []

    def save(fig, name):
        fig.tight_layout()
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        written.append(name)

    mm = results["mass_matrix"]
    fig, ax = plt.subplots(figsize=(7, 4))
    index = np.arange(mm["n_states"])
    ax.semilogy(index, np.maximum(mm["rel_errors"], 1e-17), ".", label="this model: A(q) vs T^T M T")
    ax.semilogy(index, mm["wrong_link_inertia_rel_errors"], "x", label="reference with link-1 Izz 10% off")
    ax.semilogy(index, mm["literal_base_velocity_rel_errors"], "+", label="seed's literal 0v0 = (dx, dy, dz)")
    ax.axhline(1e-9, color="k", ls="--", lw=1, label="tolerance 1e-9")
    ax.set_xlabel("random state (first half: seed's parameters; rest: random parameters)")
    ax.set_ylabel("relative error (Frobenius)")
    ax.set_title("Mass matrix: reference A(q) vs MuJoCo")
    ax.legend(fontsize=8)
    save(fig, "mass_matrix.png")

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for res in results["trajectories"]:
        s = res["series"]
        line, = axes[0].semilogy(s["time"][1:], np.maximum(s["state_error"][1:], 1e-16), label=res["case"])
        axes[0].semilogy(s["time"][1:], s["state_tolerance"][1:], color=line.get_color(), ls=":", lw=0.8)
        axes[1].semilogy(s["time"][1:], np.maximum(s["camera_error"][1:], 1e-16), label=res["case"])
    axes[0].set_title(f"State error, env (RK4, {sim_dt * 1e3:g} ms) vs reference\n(dotted: tolerance from RK4's Richardson estimate)")
    axes[1].set_title("Camera frame {4} error (position m / angle rad)")
    for ax in axes:
        ax.set_xlabel("time [s]")
        ax.legend(fontsize=7)
    save(fig, "trajectories.png")

    conv = results["convergence"]
    fig, ax = plt.subplots(figsize=(6, 4))
    dts = np.array([r["sim_dt"] for r in conv["rows"]])
    for key in ("state", "velocity", "camera"):
        ax.loglog(dts, [r[f"{key}_error"] for r in conv["rows"]], "o-", label=key)
    first = conv["rows"][0]["state_error"]
    ax.loglog(dts, first * (dts / dts[0]) ** 4, "k--", lw=1, label="slope 4")
    ax.set_xlabel("MuJoCo timestep [s]")
    ax.set_ylabel(f"max error over {conv['duration']:g} s")
    ax.set_title(f"Convergence, {conv['case']}")
    ax.legend(fontsize=8)
    save(fig, "convergence.png")

    cons, energy, zero = results["conservation"], results["energy"], results["zero_momentum_com"]
    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    axes[0].semilogy(cons["series"]["time"][1:], np.maximum(cons["series"]["linear_rel"][1:], 1e-18), label="linear")
    axes[0].semilogy(cons["series"]["time"][1:], np.maximum(cons["series"]["angular_rel"][1:], 1e-18), label="angular")
    axes[0].axhline(1e-6, color="k", ls="--", lw=1, label="1e-6")
    axes[0].set_title("Momentum drift / scale (RK4, 5 ms, g=K=C=0)")
    axes[1].plot(energy["series"]["time"], energy["series"]["rel_drift"])
    axes[1].set_title("Energy drift / max kinetic energy, tau = 0")
    axes[2].semilogy(zero["series"]["time"][1:], np.maximum(zero["series"]["com_shift"][1:], 1e-18), label="system CoM")
    axes[2].semilogy(zero["series"]["time"][1:], np.maximum(zero["series"]["camera_shift"][1:], 1e-18), label="camera")
    axes[2].set_title("Zero total momentum: displacement [m]")
    for ax in axes:
        ax.set_xlabel("time [s]")
    axes[0].legend(fontsize=8)
    axes[2].legend(fontsize=8)
    save(fig, "conservation.png")

    for i, example in enumerate(results["examples"], start=1):
        s = example["series"]
        fig, ax = plt.subplots(figsize=(6, 4))
        mj, rf = np.array(s["mujoco"]), np.array(s["reference"])
        ax.plot(s["time"], mj[:, 0], label="error1, MuJoCo env")
        ax.plot(s["time"], rf[:, 0], "--", label="error1, reference")
        ax.plot(s["time"], mj[:, 1], label="error2, MuJoCo env")
        ax.plot(s["time"], rf[:, 1], "--", label="error2, reference")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("error")
        ax.set_ylim(-1.1, 1.1)
        ax.set_title(f"Seed example {i}, open loop (tau = 0)\nworked values {example['worked'][0]:.5f}, {example['worked'][1]:.5f}")
        ax.legend(fontsize=8)
        save(fig, f"example{i}.png")

    table = results["integrators"]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for integrator in dict.fromkeys(r["integrator"] for r in table):
        rows = [r for r in table if r["integrator"] == integrator]
        dts = [r["sim_dt"] for r in rows]
        axes[0].loglog(dts, [max(r["angular_drift_rel"], r["linear_drift_rel"], 1e-17) for r in rows], "o-", label=integrator)
        axes[1].loglog(dts, [r["wall_ms_per_sim_s"] for r in rows], "o-", label=integrator)
    axes[0].axhline(1e-6, color="k", ls="--", lw=1)
    axes[0].set_title("10 s momentum drift / scale (max of linear, angular)")
    axes[1].set_title("wall time per simulated second [ms]")
    for ax in axes:
        ax.set_xlabel("timestep [s]")
        ax.legend(fontsize=8)
    save(fig, "integrators.png")
    return written


def summary(results: dict[str, Any]) -> list[tuple[str, str, str, bool]]:
    """(check, measured, requirement, passed) rows."""
    rows = []
    mm = results["mass_matrix"]
    rows.append((f"mass matrix, {mm['n_states']} random states: max rel. err of A(q) vs T^T M T",
                 fmt(mm["max_rel_error"]), "<= 1e-9", mm["max_rel_error"] <= 1e-9))
    rows.append(("  same, reference with link-1 Izz 10% off (must fail)", fmt(mm["wrong_link_inertia_min_rel_error"]),
                 "> 1e-6", mm["wrong_link_inertia_min_rel_error"] > 1e-6))
    rows.append(("  same, seed's literal 0v0 = (dx,dy,dz) (must fail)", fmt(mm["literal_base_velocity_max_rel_error"]),
                 "> 1e-3", mm["literal_base_velocity_max_rel_error"] > 1e-3))
    rows.append(("  point masses: min singular value / max of A", fmt(mm["point_masses_max_smallest_singular_value_over_largest"]),
                 "< 1e-12 (singular)", mm["point_masses_max_smallest_singular_value_over_largest"] < 1e-12))
    acc = results["accelerations"]
    rows.append((f"accelerations, {acc['n_states']} random states (K, C, g, tau on): max rel. err",
                 fmt(acc["max_rel_error"]), "<= 1e-9", acc["max_rel_error"] <= 1e-9))
    for res in results["trajectories"]:
        rows.append((f"trajectory {res['duration']:g} s, {res['case']}: state err [m|rad] (tol)",
                     f"{fmt(res['max_state_error'])} ({fmt(res['max_state_tolerance'])})",
                     "<= RK4 tolerance, all samples", res["passed"]))
    conv = results["convergence"]
    orders = [r["state_order"] for r in conv["rows"][1:]]
    rows.append((f"convergence order as dt halves ({conv['case']})", ", ".join(f"{o:.2f}" for o in orders),
                 "~4 (3.5..5)", all(3.5 <= o <= 5.0 for o in orders)))
    cons = results["conservation"]
    rows.append((f"linear momentum drift / scale, {cons['duration']:g} s aggressive, RK4 5 ms",
                 fmt(cons["linear_drift_rel"]), "<= 1e-6", cons["linear_drift_rel"] <= 1e-6))
    rows.append((f"angular momentum drift / scale, {cons['duration']:g} s aggressive, RK4 5 ms",
                 fmt(cons["angular_drift_rel"]), "<= 1e-6", cons["angular_drift_rel"] <= 1e-6))
    stress = results["conservation_stress"]
    rows.append((f"  same, 3x torque limits (joints to {stress['max_joint_rate']:.0f} rad/s): linear, angular",
                 f"{fmt(stress['linear_drift_rel'])}, {fmt(stress['angular_drift_rel'])}", "reported (no bound)", True))
    for key, label in (("energy", "g = K = C = 0"), ("energy_loaded", "g, K on, C = 0")):
        e = results[key]
        rows.append((f"energy drift / max kinetic energy, tau = 0, {e['duration']:g} s ({label})", fmt(e["energy_rel_drift"]),
                     "<= 1e-6", e["energy_rel_drift"] <= 1e-6))
    zero = results["zero_momentum_com"]
    rows.append((f"zero momentum: CoM displacement / camera displacement, {zero['duration']:g} s",
                 f"{fmt(zero['com_displacement_rel'])} ({fmt(zero['max_com_displacement'])} m)", "<= 1e-6",
                 zero["com_displacement_rel"] <= 1e-6))
    for ex in results["examples"]:
        rows.append((f"{ex['scenario']} open loop {ex['duration']:g} s: error1, error2 at t=0 (env)",
                     f"{ex['mujoco_initial'][0]:.5f}, {ex['mujoco_initial'][1]:.5f}",
                     f"{ex['worked'][0]:.5f}, {ex['worked'][1]:.5f}", ex["max_deviation_from_worked"] <= 5e-6))
        rows.append(("  change over time; env vs reference", f"{fmt(ex['max_change_over_time'])}; {fmt(ex['max_mujoco_reference_difference'])}",
                     "<= 1e-9; <= 1e-9", ex["max_change_over_time"] <= 1e-9 and ex["max_mujoco_reference_difference"] <= 1e-9))
    return rows


def markdown(rows) -> str:
    lines = ["| Check | Measured | Required | Pass |", "|---|---|---|---|"]
    lines += [f"| {c.strip()} | {m} | {r} | {'yes' if p else '**no**'} |" for c, m, r, p in rows]
    return "\n".join(lines)


def integrator_markdown(table) -> str:
    lines = ["| Integrator | dt [ms] | linear drift / scale | angular drift / scale | wall ms per sim s |",
             "|---|---|---|---|---|"]
    for r in table:
        lines.append(f"| {r['integrator']} | {r['sim_dt'] * 1e3:g} | {fmt(r['linear_drift_rel'])} | "
                     f"{fmt(r['angular_drift_rel'])} | {r['wall_ms_per_sim_s']:.2f} |")
    return "\n".join(lines)

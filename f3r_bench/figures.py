"""The benchmark's figures, drawn as PNG bytes (written with the report by :mod:`f3r_bench.output`).

Each figure that fails is noted and the others are still drawn.
"""

from __future__ import annotations

import io

import numpy as np

from agents.evaluation import describe
from f3r_bench.config import Config
from f3r_bench.report import agent_labels
from f3r_bench.scenarios import FRAME_SCENARIO
from f3r_eval import metrics

__all__ = ["draw_figures", "FIGURE_FOLDER"]

FIGURE_FOLDER = "figures"
"""The figures' folder, relative to the report."""


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110, bbox_inches="tight")
    return buffer.getvalue()


def draw_figures(config: Config, by_pair, frames, agent_info, notes: list[str],
                 report: dict | None = None) -> dict[str, tuple[str, bytes]]:
    """Draw every figure it can from the episodes (``by_pair``: (agent, scenario) -> episodes;
    ``frames``: agent -> its frame-strip episode) and the report's statistics (``report``: its
    ``results`` and ``margins``); a figure that fails is noted in ``notes`` and the others are
    still drawn. Returns {title: (path relative to the report, PNG bytes)}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = agent_labels({"agents": agent_info})
    colors = {label: plt.get_cmap("tab10")(i % 10) for i, (label, _) in enumerate(config.agents)}
    made: dict[str, tuple[str, bytes]] = {}
    jobs = []
    if config.figures:
        for spec in config.scenarios:
            if spec.full_traces:
                jobs.append((f"Closed loop, {spec.name}: error1, error2 and torques",
                             f"{spec.name}.png", lambda s=spec: _figure_closed_loop(plt, s, config, by_pair, labels, colors)))
        random_specs = [s for s in config.scenarios if s.episodes is None and s.track == "ideal"]
        if random_specs:
            jobs.append(("Final pointing error per scenario and agent", "final_errors.png",
                         lambda: _figure_final_errors(plt, random_specs, config, by_pair, labels, colors)))
        moving = [s for s in config.scenarios if s.name in ("moving-linear", "moving-circular", "disturbance")]
        if moving:
            jobs.append(("Pointing error against time: moving targets and the disturbance", "tracking.png",
                         lambda: _figure_tracking(plt, moving, config, by_pair, labels, colors)))
        realistic = [s for s in config.scenarios if s.track == "realistic"]
        if realistic and report is not None:
            jobs.append(("Realistic track: success rate per scenario and agent (95 % interval)", "realistic_success.png",
                         lambda: _figure_success(plt, realistic, config, report, labels, colors)))
            jobs.append(("Realistic track: final pointing error in the camera's pixels, one dot per episode",
                         "realistic_errors.png",
                         lambda: _figure_final_errors(plt, realistic, config, by_pair, labels, colors, pixels=True)))
        if report is not None and report.get("margins"):
            jobs.append(("Margins: success rate against each swept condition (command delay, torque saturation; the "
                         "camera's latency and frame rate, the target's speed)", "margins.png",
                         lambda: _figure_margins(plt, report["margins"], config, labels, colors)))
    if config.frames and frames:
        jobs.append((f"{FRAME_SCENARIO}, one episode per agent: the eye camera (green cross: image centre; red: "
                     "the target's direction) and the external camera", "eye_frames.png",
                     lambda: _figure_frames(plt, frames, config, labels, notes)))
    for title, name, draw in jobs:
        try:
            fig = draw()
            if fig is None:
                continue
            png = _png(fig)
            plt.close(fig)
            made[title] = (f"{FIGURE_FOLDER}/{name}", png)
        except Exception as error:  # noqa: BLE001
            plt.close("all")
            notes.append(f"figure {name} failed: {describe(error)}")
    return made


def _figure_closed_loop(plt, spec, config, by_pair, labels, colors):
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5), sharex=True)
    drawn = 0
    for label, _ in config.agents:
        for episode in by_pair.get((label, spec.name), []):
            if episode.status != "ok" or episode.error1 is None:
                continue
            t = episode.time
            kw = dict(color=colors[label], label=labels[label], lw=1.4)
            axes[0, 0].plot(t, episode.error1, **kw)
            axes[0, 1].plot(t, episode.error2, **kw)
            axes[0, 2].semilogy(t, np.maximum(episode.angle_deg, 1e-8), **kw)
            torque = episode.torque
            for j in range(3):
                axes[1, j].step(t[1:], torque[:, j], where="pre", **kw)
            drawn += 1
    if not drawn:
        plt.close(fig)
        return None
    titles = ["error1 = e1/e3", "error2 = e2/e3", "pointing angle (°)", "τ1 (N m)", "τ2 (N m)", "τ3 (N m)"]
    for ax, title in zip(axes.flat, titles):
        ax.set_title(title)
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    axes[0, 2].axhline(metrics.SUCCESS_THRESHOLD_DEG, color="k", ls=":", lw=1)
    for ax in axes[0, :2]:
        ax.axhline(0.0, color="k", lw=0.6)
    axes[0, 0].legend(loc="best", fontsize=8)
    fig.suptitle(f"{spec.name}: {spec.description}", fontsize=10)
    fig.tight_layout()
    return fig


def _figure_final_errors(plt, specs, config, by_pair, labels, colors, pixels: bool = False):
    from f3r_bench.aggregate import error_in_pixels

    def final(episode):
        angle = metrics.final_value(episode.angle_deg)
        return min(error_in_pixels(angle), 1e4) if pixels else angle

    agents = [(label, spec) for label, spec in config.agents if config.acts_on(spec, specs[0].track)]
    n_agents = len(agents)
    fig, ax = plt.subplots(figsize=(min(16, 3 + 1.7 * len(specs)), 4.8))
    width = 0.8 / max(n_agents, 1)
    rng = np.random.default_rng(0)
    every = [final(e) for label, _ in agents for spec in specs
             for e in by_pair.get((label, spec.name), []) if e.status == "ok"]
    floor = max(1e-9, 0.3 * min(every)) if every and min(every) > 0 else 1e-6
    if pixels:
        floor = min(floor, 0.03)
    ax.set_ylim(floor, 2e4 if pixels else 400.0)
    for a, (label, _) in enumerate(agents):
        if not any(e.status == "ok" for spec in specs for e in by_pair.get((label, spec.name), [])):
            ax.scatter([], [], s=8, color=colors[label], label=f"{labels[label]} (failed)")
        for k, spec in enumerate(specs):
            values = [final(e) for e in by_pair.get((label, spec.name), []) if e.status == "ok"]
            x = k - 0.4 + width * (a + 0.5)
            if not values:
                ax.text(x, floor * 1.5, "failed", rotation=90, ha="center", va="bottom", fontsize=7, color=colors[label])
                continue
            values = np.maximum(values, floor)
            first = all(e.status != "ok" for s in specs[:k] for e in by_pair.get((label, s.name), []))
            ax.scatter(x + rng.uniform(-0.3, 0.3, len(values)) * width, values, s=8, alpha=0.55,
                       color=colors[label], label=labels[label] if first else None, linewidths=0)
            ax.hlines(np.median(values), x - 0.4 * width, x + 0.4 * width, color=colors[label], lw=2.5)
    if pixels:
        ax.axhline(error_in_pixels(metrics.SUCCESS_THRESHOLD_DEG), color="k", ls=":", lw=1,
                   label=f"{metrics.SUCCESS_THRESHOLD_DEG:g}° = {error_in_pixels(metrics.SUCCESS_THRESHOLD_DEG):.1f} px (success)")
        ax.axhline(0.1, color="grey", ls="--", lw=0.8, label="0.1 px")
    else:
        ax.axhline(metrics.SUCCESS_THRESHOLD_DEG, color="k", ls=":", lw=1, label="0.5° (success)")
    ax.set_yscale("log")
    ax.set_xticks(range(len(specs)), [s.name for s in specs], rotation=15)
    ax.set_ylabel("final pointing error (px), log scale" if pixels else "final pointing error (°), log scale")
    ax.set_title("Final pointing error: one dot per episode, bar = median"
                 + (" (90° or more: at 10⁴ px)" if pixels else ""))
    ax.grid(alpha=0.3, axis="y")
    ax.legend(loc="upper left", fontsize=8, ncol=min(4, n_agents + 1))
    fig.tight_layout()
    return fig


def _figure_success(plt, specs, config, report, labels, colors):
    by_key = {(row["scenario"], row["agent"]): row for row in report["results"]}
    n_agents = len(config.agents)
    fig, ax = plt.subplots(figsize=(min(16, 3 + 1.5 * len(specs)), 4.5))
    width = 0.8 / max(n_agents, 1)
    for a, (label, _) in enumerate(config.agents):
        xs, values, low, high = [], [], [], []
        for k, spec in enumerate(specs):
            row = by_key.get((spec.name, label))
            if row is None or not row.get("metrics"):
                continue
            m = row["metrics"]["success_rate"]
            xs.append(k - 0.4 + width * (a + 0.5))
            values.append(100 * m["value"])
            low.append(100 * (m["value"] - m["ci_low"]) if m["n"] > 1 else 0.0)
            high.append(100 * (m["ci_high"] - m["value"]) if m["n"] > 1 else 0.0)
        ax.bar(xs, values, width * 0.9, color=colors[label], label=labels[label], yerr=[low, high], capsize=2,
               error_kw={"lw": 0.8})
    ax.set_xticks(range(len(specs)), [s.name for s in specs], rotation=20)
    ax.set_ylim(0, 105)
    ax.set_ylabel("success rate (%)")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8, ncol=min(4, n_agents), loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    fig.tight_layout()
    return fig


_SWEEP_AXES = {  # quantity: (x label, log scale and harder to the right as the value falls)
    "delay": ("command delay (control steps of 20 ms)", False),
    "saturation": ("torque saturation (fraction of the limit)", True),
    "latency": ("camera latency (frames of 33.3 ms), camera arm", False),
    "frame_rate": ("camera frame rate (frames/s), camera arm", True),
    "target_speed": ("circular target's angular rate (rad/s), camera arm", False),
}


def _figure_margins(plt, margins, config, labels, colors):
    sweeps = [q for q in (*_SWEEP_AXES, *margins) if q in margins]
    sweeps = list(dict.fromkeys(sweeps))
    columns = min(3, len(sweeps))
    rows = -(-len(sweeps) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(5.2 * columns, 4 * rows), squeeze=False)
    for ax in axes.flat[len(sweeps):]:
        ax.set_visible(False)
    markers, styles = "osD^vP", ("-", "--", "-.", ":")
    n_agents = len(config.agents)
    for ax, quantity in zip(axes.flat, sweeps):
        xlabel, falling = _SWEEP_AXES.get(quantity, (quantity, False))
        sweep = margins[quantity]
        values = np.asarray(sweep["values"], dtype=float)
        for a, (label, _) in enumerate(config.agents):
            entry = sweep["agents"].get(label)
            if entry is None:
                continue
            shift = (a - (n_agents - 1) / 2) * 0.06  # side by side, so that equal curves stay visible
            step = float(np.min(np.diff(np.sort(values)))) if len(values) > 1 else 1.0
            x = values * 10 ** (shift / 3) if falling else values + shift * step
            run = [i for i, r in enumerate(entry["success_rate"]) if r is not None]
            rates = 100 * np.asarray([entry["success_rate"][i] for i in run], dtype=float)
            ax.plot(x[run], rates, marker=markers[a % len(markers)], ls=styles[a % len(styles)], color=colors[label],
                    label=labels[label], lw=1.5, ms=5)
            if entry["margin"] is not None:
                k = list(values).index(entry["margin"])
                ax.plot([x[k]], [100 * entry["success_rate"][k]], "o", ms=12, mfc="none", color=colors[label])
        ax.axhline(90, color="k", ls=":", lw=1)
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.set_ylabel("success rate (%)")
        if falling:
            ax.set_xscale("log")
            ax.minorticks_off()
            ax.invert_xaxis()
        ax.set_xticks(values, [f"{v:g}" for v in values])
        ax.set_xlabel(xlabel)
        ax.set_title(f"{quantity.replace('_', ' ')} sweep: ring = margin; dotted: 90 %", fontsize=9)
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _figure_tracking(plt, specs, config, by_pair, labels, colors):
    fig, axes = plt.subplots(1, len(specs), figsize=(4.6 * len(specs), 4), sharey=True, squeeze=False)
    for ax, spec in zip(axes[0], specs):
        for label, _ in config.agents:
            traces = [e for e in by_pair.get((label, spec.name), []) if e.status == "ok"]
            if not traces:
                continue
            length = min(len(e.angle_deg) for e in traces)
            t = traces[0].time[:length]
            stack = np.maximum(np.stack([e.angle_deg[:length] for e in traces]), 1e-5)
            ax.semilogy(t, np.median(stack, axis=0), color=colors[label], label=labels[label], lw=1.5)
            if len(traces) > 1:
                ax.fill_between(t, np.percentile(stack, 25, axis=0), np.percentile(stack, 75, axis=0),
                                color=colors[label], alpha=0.2, lw=0)
        ax.axhline(metrics.SUCCESS_THRESHOLD_DEG, color="k", ls=":", lw=1)
        if spec.impulse is not None:
            ax.axvline(spec.impulse.get("time", 4.0), color="r", ls="--", lw=1)
        ax.set_title(spec.name)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("pointing angle (°): median, 25–75 %")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _figure_frames(plt, frames, config, labels, notes):
    rows = [(label, frames[label]) for label, _ in config.agents if label in frames]
    usable = []
    for label, episode in rows:
        if episode.frames:
            usable.append((label, episode))
        if episode.status != "ok":
            notes.append(f"eye-camera frames of {label}: {episode.status}: {episode.error}")
    if not usable:
        return None
    cols = max(len(e.frames) for _, e in usable)
    fig, axes = plt.subplots(2 * len(usable), cols, figsize=(1.9 * cols, 2.0 * 2 * len(usable)), squeeze=False)
    for r, (label, episode) in enumerate(usable):
        for view in range(2):  # 0: the eye camera, 1: the external camera
            for c in range(cols):
                ax = axes[2 * r + view, c]
                ax.set_xticks([])
                ax.set_yticks([])
                if c < len(episode.frames):
                    t, angle, *images = episode.frames[c]
                    ax.imshow(images[view])
                    if view == 0:
                        ax.set_title(f"t = {t:.1f} s, {angle:.2g}°", fontsize=8)
                else:
                    ax.axis("off")
                if c == 0:
                    ax.set_ylabel(f"{labels[label]}\n{'eye' if view == 0 else 'external'}", fontsize=9)
    fig.tight_layout()
    return fig



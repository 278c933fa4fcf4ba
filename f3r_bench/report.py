"""The benchmark's report: the JSON (every number, every episode) and the Markdown (the tables).

:func:`render_json` and :func:`render_markdown` only make text; :mod:`f3r_bench.output` writes it.
The Markdown has, for each track, a glance table (success rate and median final error in pixels),
the pointing accuracy (success, final error in pixels and degrees, settling time, control effort)
and the tracking table; then the margins of the sweeps, each learned agent against the best
observation-only classical law (per realistic scenario and margin setting), the paired comparisons
(which claims are decided at 95 % and which are not), failures and notes, figures and definitions.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from f3r_bench.config import REFERENCE_EPISODES
from f3r_eval import metrics

__all__ = ["definitions", "render_json", "render_markdown", "agent_labels", "agent_kind", "seed_range",
           "pixels"]


def definitions(bootstrap: int) -> dict[str, str]:
    """What each reported quantity is, with the thresholds and windows of :mod:`f3r_eval.metrics`
    (the ones the numbers were computed with) and ``bootstrap`` resamples per interval."""
    threshold, hold, window = metrics.SUCCESS_THRESHOLD_DEG, metrics.HOLD_S, metrics.TRACKING_WINDOW_S
    return {
        "success_rate": f"fraction of episodes whose pointing angle stays below {threshold:g} deg over the final "
                        f"{hold:g} s (every sample with t > t_end - {hold:g} s; failed or diverged episodes count as "
                        "unsuccessful)",
        "final_error": "pointing angle (optical axis to line of sight, f3r_env.geometry.pointing_angle) at the "
                       "end of the episode [deg]; median and 95th percentile over episodes",
        "settling_time": f"earliest time from which the pointing angle stays below {threshold:g} deg to the end [s]; "
                         f"infinite (n.s., not settled) if the final angle is not below {threshold:g} deg",
        "rms_tracking": f"RMS of the pointing angle over the final {window:g} s of the episode "
                        f"(t > t_end - {window:g} s) [deg]",
        "effort": "control effort: integral of |tau|^2 dt over the episode [N^2 m^2 s]",
        "peak_torque": "largest absolute joint torque over the episode [N m]",
        "base_rate": "largest change of the base's angular velocity (earth frame) from its initial value "
                     "[deg/s]: the rotation the arm's reaction (and, in 'disturbance', the impulse) gives the base",
        "ci": f"95 % percentile-bootstrap confidence interval over episodes ({bootstrap} resamples, fixed seeds)",
        "final_error_px": "the final pointing error as the target's distance from the image centre of the realistic "
                          "camera (640 x 480 px, 60 deg vertical field of view, f = 415.7 px): f tan(angle) [px]; "
                          "below 0.1 px shown as '< 0.1'",
        "agent_ms_per_step": "mean wall time of one agent.predict call [ms] (a batched agent's call shared evenly "
                             "among the episodes it acts for)",
        "margin": "the largest command delay, camera latency or target speed (smallest torque saturation or camera "
                  "frame rate) of the sweep at which the agent succeeds in at least 90 % of the sweep's episodes, "
                  "there and at every milder setting",
        "best_classical": "per scenario of the realistic track and per margin setting, the classical observation-only "
                          "agent (declared learned = False, privileged = False) of highest success there, ties to the "
                          "smaller median final error, then to the earlier agent",
        "learned_vs_classical": "each learned agent paired with the best observation-only classical law on the same "
                                "episodes (the paired success test below, A the learned agent), with Holm's correction "
                                "over that learned agent's tests on the realistic track, or on one margin sweep's "
                                "settings",
        "paired_success": "exact McNemar test on the episodes where exactly one of the two agents succeeds "
                          "(scipy.stats.binomtest of the discordant counts, p = 0.5, two-sided); the difference of "
                          "the success rates with a paired-bootstrap interval; decided at 95 % if p < 0.05, also "
                          "given after Holm's correction over every success test of the run (the decision and the "
                          "Holm-adjusted p-value)",
        "paired_error": "median over the shared episodes of log10(final error A / final error B) (a failed or "
                        "diverged episode at 180 deg), with a paired-bootstrap interval, shown as the ratio "
                        "10^median: below 1 A points more finely; decided at 95 % if the interval excludes 1 and at least "
                        "10 episodes are shared",
    }


def seed_range(seeds: list[int]) -> list[int]:
    """``[first, last]`` of a scenario's seeds (empty if none), as the report lists them."""
    return [seeds[0], seeds[-1]] if seeds else []


def _json_safe(value: Any) -> Any:
    """Plain JSON: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


def render_json(report: dict[str, Any]) -> str:
    """The report as plain JSON text (numpy values to Python, non-finite floats to null)."""
    return json.dumps(_json_safe(report), indent=1, allow_nan=False) + "\n"


def _num(x: float | None, inf_text: str = "inf") -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return inf_text if x > 0 else "-" + inf_text
    if x == 0:
        return "0"
    if abs(x) < 1e-3 or abs(x) >= 1e4:
        return f"{x:.1e}"
    return f"{x:.3g}"


def _cell(summary: dict[str, float] | None, scale: float = 1.0, inf_text: str = "inf", digits: int | None = None) -> str:
    if not summary or summary.get("n", 0) == 0:
        return "—"

    def fmt(v):
        if v is None or not math.isfinite(v):
            return _num(v, inf_text)
        v = v * scale
        return f"{v:.{digits}f}" if digits is not None else _num(v, inf_text)

    value = fmt(summary["value"])
    if summary["n"] < 2:
        return value
    return f"{value} [{fmt(summary['ci_low'])}, {fmt(summary['ci_high'])}]"


def agent_labels(report: dict[str, Any]) -> dict[str, str]:
    """Display name of each agent (its ``name``, or its label where names clash), † if privileged."""
    agents = report["agents"]
    names = [info["name"] for info in agents.values()]
    labels = {}
    for label, info in agents.items():
        name = info["name"] if names.count(info["name"]) == 1 else label
        labels[label] = name + (" †" if info.get("privileged") else "")
    return labels


def agent_kind(info: dict[str, Any]) -> str:
    """An agent's marks in words: "learned" or "classical", "privileged" or "observation-only"
    (the JSON's ``learned`` and ``privileged``; "—" for a mark not known, the agent not built)."""
    learned, privileged = info.get("learned"), info.get("privileged")
    return ", ".join(("—" if learned is None else "learned" if learned else "classical",
                      "—" if privileged is None else "privileged" if privileged else "observation-only"))


def pixels(x: float | None) -> str:
    """An error in pixels: ``"< 0.1"`` below a tenth of a pixel, else three digits."""
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "—"
    if math.isinf(x):
        return "inf"
    return "< 0.1" if x < 0.1 else f"{x:.3g}"


def _pixel_cell(summary: dict[str, float] | None) -> str:
    if not summary or summary.get("n", 0) == 0:
        return "—"
    value = pixels(summary["value"])
    if summary["n"] < 2:
        return value
    return f"{value} [{pixels(summary['ci_low'])}, {pixels(summary['ci_high'])}]"


TRACK_TITLES = {"ideal": "Ideal track", "realistic": "Realistic track"}


def render_markdown(report: dict[str, Any]) -> str:
    """The report as Markdown: the run, the agents, the scenarios, each track's tables, the margins,
    the paired comparisons, failures and notes, figures, definitions."""
    meta = report["meta"]
    labels = agent_labels(report)
    lines = ["# Floating3R benchmark: learned vs classical pointing, ideal and realistic", ""]
    lines.append(f"`{meta['command']}` · {meta['date']} · {meta['machine']} · {meta['workers']} worker(s) · "
                 f"wall time **{meta.get('wall_s', meta['episodes_wall_s'])} s**"
                 + (f" · commit `{meta['git_commit']}`" if meta.get("git_commit") else ""))
    lines += ["", "## Agents", "", "| Agent | Kind | Reads | Model | Import path |", "|---|---|---|---|---|"]
    for label, info in report["agents"].items():
        state = "" if info["loaded"] else " — **not available**" + (f": {info['load_error']}" if info["load_error"] else "")
        reads = info.get("reads") or ("privileged (simulator state)" if info.get("privileged") else "observation only")
        lines.append(f"| **{labels[label]}** | {agent_kind(info)} | {_md_escape(reads)} | "
                     f"{_md_escape(info.get('model') or '—')} | `{info['spec']}`{_md_escape(state)} |")
    lines.append("")
    if any(info.get("privileged") for info in report["agents"].values()):
        lines.append("† privileged: reads the simulator's state (true target position and velocities, the "
                     "model), not only the observation.")
    lines.append("On the realistic track each observation-only agent runs the scripted search of "
                 "`agents.search` while the camera does not see the target (and its own law while it does).")
    lines.append("")
    lines.append(f"Seeds: episode *i* of scenario number *k* (the order below) uses seed "
                 f"{meta['base_seed']:_} + {meta['seed_block']:_}·*k* + *i*; all agents see the same episodes. "
                 "Cells show the statistic over episodes and its 95 % bootstrap confidence interval.")
    lines.append("")
    lines += ["| # | Track | Scenario | Episodes | Seeds | Description |", "|---|---|---|---|---|---|"]
    counts = {}
    for row in report["results"]:
        counts.setdefault(row["scenario"], row["episodes"])
    shown = [(name, info) for name, info in report["scenarios"].items() if info.get("track", "ideal") != "margins"]
    for k, (name, info) in enumerate(shown):
        lines.append(f"| {k} | {info.get('track', 'ideal')} | {name} | {counts.get(name, '—')} | "
                     f"{_seed_text(info['seeds'])} | {info['description']} |")
    for track in TRACK_TITLES:
        names = [name for name, info in shown if info.get("track", "ideal") == track]
        if names:
            lines += _track_tables(report, labels, track, names)
    lines += _margin_section(report, labels)
    lines += _learned_section(report, labels)
    lines += _comparison_section(report, labels)
    lines += _failures_section(report, labels)
    if report.get("figures"):
        lines += ["", "## Figures", ""]
        for title, path in report["figures"].items():
            lines += [f"**{title}**", "", f"![{title}]({path})", ""]
    lines += ["", "## Definitions", ""]
    lines += [f"- **{key.replace('_', ' ')}**: {text}" for key, text in report["definitions"].items()]
    return "\n".join(lines).rstrip() + "\n"


def _seed_text(seeds: list[int]) -> str:
    if not seeds:
        return "—"
    return f"{seeds[0]}" if seeds[0] == seeds[-1] else f"{seeds[0]}–{seeds[-1]}"


def _track_tables(report: dict[str, Any], labels: dict[str, str], track: str, names: list[str]) -> list[str]:
    """A track's glance, accuracy and tracking tables."""
    title = TRACK_TITLES[track]
    agents_order = list(report["agents"])
    by_key = {(row["scenario"], row["agent"]): row for row in report["results"]}
    rows = [row for row in report["results"] if row["scenario"] in names]
    lines = ["", f"## {title}: at a glance, success rate and median final error", "",
             "| Scenario | " + " | ".join(labels[a] for a in agents_order) + " |",
             "|---|" + "---|" * len(agents_order)]
    absent = [label for label in agents_order if not any((name, label) in by_key for name in names)]
    for name in names:
        cells = []
        for label in agents_order:
            row = by_key.get((name, label))
            if row is None and label in absent:
                cells.append("—")
                continue
            if row is None or row["status"] == "failed" or not row["metrics"]:
                cells.append("failed")
                continue
            m = row["metrics"]
            cells.append(f"{_cell(m['success_rate'], 100.0, digits=0).split(' ')[0]} % · "
                         f"{pixels(m['final_error_median_px']['value'])} px")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    if absent:
        lines += ["", f"—: not run on this track: {', '.join(labels[a] for a in absent)} "
                  "(an agent's tracks: `f3r_bench.config.AGENT_TRACKS`)."]

    def episodes_cell(row):
        extra = [f"{row[key]} {key}" for key in ("failed", "diverged") if row.get(key)]
        return f"{row['episodes']}" + (f" ({', '.join(extra)})" if extra else "")

    def accuracy(row):
        m = row["metrics"]
        return [episodes_cell(row), _cell(m.get("success_rate"), 100.0, digits=0), _pixel_cell(m.get("final_error_median_px")),
                _cell(m.get("final_error_median_deg")), _cell(m.get("final_error_p95_deg")),
                _cell(m.get("settling_time_median_s"), inf_text="n.s."), _cell(m.get("effort_median"))]

    def accuracy_failed(row):
        reason = row["errors"][0] if row["errors"] else "failed"
        if report["agents"][row["agent"]].get("load_error"):
            reason = "agent not available (see below)"
        elif len(reason) > 90:
            reason = reason[:87] + "..."
        return [episodes_cell(row), f"**FAILED**: {_md_escape(reason)}"] + ["—"] * 5

    def tracking(row):
        m = row["metrics"]
        return [_cell(m.get("rms_tracking_median_deg")), _cell(m.get("peak_torque_median")),
                _cell(m.get("base_rate_median_deg_s")), _num(row.get("agent_ms_per_step"))]

    lines += ["", f"## {title}: pointing accuracy, settling and effort", ""]
    lines += _result_table(rows, labels, ("Episodes", "Success (%)", "Final error, median (px)", "Final error, median (°)",
                                          "Final error, p95 (°)", "Settling time, median (s)",
                                          "Effort ∫τ²dt, median (N²m²s)"), accuracy, accuracy_failed)
    lines += ["", f"## {title}: tracking and the base's reaction", ""]
    lines += _result_table(rows, labels, (f"RMS error, last {metrics.TRACKING_WINDOW_S:g} s, median (°)",
                                          "Peak torque, median (N m)", "Base rate change, median (°/s)",
                                          "Agent (ms/step)"),
                           tracking, lambda row: ["**FAILED**"] + ["—"] * 3)
    return lines


MARGIN_HEADINGS = {
    "delay": ("Largest delay (steps of 20 ms)", "delay"),
    "saturation": ("Smallest saturation (fraction of the limit)", "saturation"),
    "latency": ("Largest camera latency (frames of 33.3 ms)", "latency"),
    "frame_rate": ("Smallest frame rate (frames/s)", "frame rate"),
    "target_speed": ("Largest circular target rate (rad/s)", "target speed"),
}
"""Each margin sweep's table: the margin column's heading and the settings' label."""


def _margin_section(report: dict[str, Any], labels: dict[str, str]) -> list[str]:
    margins = report.get("margins") or {}
    if not margins:
        return []
    episodes = report["meta"].get("episodes_per_margin_setting")
    camera = report["meta"].get("episodes_per_camera_margin_setting", episodes)
    per_setting = f"{episodes} episodes per setting" + (
        f" ({camera} on the camera arm's sweeps)" if camera not in (episodes, 0) and
        any(q in margins for q in ("latency", "frame_rate", "target_speed")) else "")
    lines = ["", "## Margins: command delay, torque saturation, camera latency and frame rate, target speed", "",
             f"{per_setting}, the target starting in view (<= 25° off axis), the same episodes at "
             "every setting of a sweep. The delay and saturation sweeps: `Floating3R-v0` with the ideal sensors, "
             "a static target, the actuators ideal but for the swept quantity. The latency, frame-rate and "
             "target-speed sweeps: the realistic camera arm (`Floating3RCamera-v0`, every other imperfection at "
             "its realistic default; a circular target in the target-speed sweep, a static one in the others); a "
             "privileged agent, which does not read the camera, is not run on the latency and frame-rate sweeps. "
             "Margin: the largest delay, latency or target speed (smallest saturation or frame rate) at which the "
             "agent still succeeds in >= 90 % of the episodes, there and at every milder setting ('none': not even "
             "at the mildest). Then the success rate (%) at each setting ('—': not run, the sweep stops after two "
             "settings in a row below 90 %).", ""]
    for quantity, sweep in margins.items():
        heading, short = MARGIN_HEADINGS.get(quantity, (quantity, quantity))
        values = sweep["values"]
        if not sweep["agents"]:
            continue
        lines += [f"| Agent | {heading} | " + " | ".join(f"{short} {v:g}" for v in values) + " |",
                  "|---|---|" + "---|" * len(values)]
        for agent, entry in sweep["agents"].items():
            margin = "none" if entry["margin"] is None else f"{entry['margin']:g}"
            rates = " | ".join("—" if r is None else f"{100 * r:.0f}" for r in entry["success_rate"])
            lines.append(f"| {labels.get(agent, agent)} | **{margin}** | {rates} |")
        lines.append("")
    return lines[:-1]


def _family_title(family: str) -> str:
    if family == "realistic":
        return "realistic track"
    quantity = family.partition("/")[2]
    return f"{MARGIN_HEADINGS.get(quantity, (quantity, quantity))[1]} sweep"


def _learned_section(report: dict[str, Any], labels: dict[str, str]) -> list[str]:
    """Each learned agent against the best observation-only classical law (``learned_vs_classical``):
    a row per scenario of the realistic track, a row per learned agent and margin sweep (its
    settings' tests counted; every setting's test is in the JSON)."""
    found = report.get("learned_vs_classical") or {}
    best = found.get("best") or {}
    if not any(best.values()):
        return []
    lines = ["", "## Learned agents against the best observation-only classical law", "",
             "Per scenario of the realistic track and per margin setting, the best observation-only classical law "
             "is the classical, non-privileged agent of highest success there (ties: the smaller median final "
             "error); each learned agent is paired with it on the same episodes: exact McNemar test on success, "
             "Holm's correction over that learned agent's tests on the track (or on one sweep's settings). "
             "Computed from the marks of the Agents table (`learned_vs_classical` in the JSON, every setting's "
             "test included).", ""]
    comparisons = found.get("comparisons") or []
    if not comparisons:
        learned = [labels.get(a, a) for a, info in report["agents"].items() if info.get("learned")]
        lines.append("No comparison: " + ("no learned agent ran beside them." if not learned else
                                          f"{', '.join(learned)} ran on none of these scenarios."))
        return lines

    def verdict(s: dict[str, Any]) -> str:
        return f"**{labels.get(s['better'], s['better'])}**" if s.get("decided_holm") and s["better"] else "no"

    realistic = [c for c in comparisons if c["family"] == "realistic"]
    if realistic:
        lines += ["| Scenario | Best classical | Learned | Success learned / classical (%) | "
                  "Only learned / only classical | McNemar p | Holm p | Decided (Holm) |",
                  "|---|---|---|---|---|---|---|---|"]
        for c in realistic:
            s = c["success"]
            lines.append(f"| {c['scenario']} | {labels.get(c['b'], c['b'])} | {labels.get(c['a'], c['a'])} | "
                         f"{100 * s['a_rate']:.0f} / {100 * s['b_rate']:.0f} | {s['a_only']} / {s['b_only']} | "
                         f"{s['p_value']:.2g} | {s.get('p_value_holm', 1.0):.2g} | {verdict(s)} |")
        for learned in dict.fromkeys(c["a"] for c in realistic):
            mine = [c for c in realistic if c["a"] == learned]
            better = sum(1 for c in mine if c["success"].get("decided_holm") and c["success"]["better"] == learned)
            worse = sum(1 for c in mine if c["success"].get("decided_holm") and c["success"]["better"] == c["b"])
            lines += ["", f"**{labels.get(learned, learned)}** on the realistic track: decided better than the best "
                      f"observation-only classical law in {better} of {len(mine)} scenarios, decided worse in {worse} "
                      "(Holm)."]
    swept = [c for c in comparisons if c["family"] != "realistic"]
    if swept:
        margins = report.get("margins") or {}
        lines += ["", "| Sweep | Learned | Settings compared | Decided better (Holm) | "
                  "Decided worse (Holm) | Margin, learned | Margin, best classical |", "|---|---|---|---|---|---|---|"]
        classical = [a for a, info in report["agents"].items()
                     if info.get("learned") is False and info.get("privileged") is False]
        for family in dict.fromkeys(c["family"] for c in swept):
            quantity = family.partition("/")[2]
            sweep = margins.get(quantity) or {"values": [], "agents": {}}
            for learned in dict.fromkeys(c["a"] for c in swept if c["family"] == family):
                mine = [c for c in swept if c["family"] == family and c["a"] == learned]
                better = [c["scenario"] for c in mine
                          if c["success"].get("decided_holm") and c["success"]["better"] == learned]
                worse = [c["scenario"] for c in mine
                         if c["success"].get("decided_holm") and c["success"]["better"] == c["b"]]
                lines.append(f"| {_family_title(family)} | {labels.get(learned, learned)} | {len(mine)} | "
                             f"{', '.join(better) or 'none'} | {', '.join(worse) or 'none'} | "
                             f"{_margin_text(sweep, [learned], labels)} | {_margin_text(sweep, classical, labels, named=True)} |")
    return lines


def _margin_text(sweep: dict[str, Any], agents: Sequence[str], labels: dict[str, str], named: bool = False) -> str:
    """The hardest margin of ``agents`` in ``sweep`` (settings mildest first), ``named``: with its
    agent; "none" if none holds at the mildest, "—" if none of them ran it."""
    entries = {a: sweep["agents"][a] for a in agents if a in sweep.get("agents", {})}
    if not entries:
        return "—"
    values = sweep["values"]
    rank = {a: -1 if e["margin"] is None else values.index(e["margin"]) for a, e in entries.items()}
    hardest = max(entries, key=lambda a: rank[a])
    margin = entries[hardest]["margin"]
    text = "none" if margin is None else f"{margin:g}"
    return text + (f" ({labels.get(hardest, hardest)})" if named and margin is not None else "")


def _percent(x: float) -> str:
    return f"{100 * x:+.0f}" if x else "0"


def _comparison_section(report: dict[str, Any], labels: dict[str, str]) -> list[str]:
    comparisons = report.get("comparisons") or []
    if not comparisons:
        return []
    tracks = {name: info.get("track", "ideal") for name, info in report["scenarios"].items()}
    lines = ["", "## Paired comparisons: which differences are decided", "",
             "Each pair of agents on the same episodes (per-seed pairs). Success: exact McNemar test on the "
             "discordant episodes; final error: the median per-episode ratio A/B with its paired-bootstrap 95 % "
             "interval. Decided at 95 %: McNemar p < 0.05, or an error interval that excludes 1 (Holm: still "
             "decided after Holm's correction over all success tests of the run).", ""]
    largest = max(c["episodes"] for c in comparisons)
    if 2 * 0.5 ** largest >= 0.05 / len(comparisons):  # the smallest exact McNemar p there can be
        lines += [f"With at most {largest} episodes per scenario the smallest exact McNemar p is 2·0.5^{largest} = "
                  f"{2 * 0.5 ** largest:.2g}, not below Holm's first threshold 0.05/{len(comparisons)} = "
                  f"{0.05 / len(comparisons):.2g}: at this size no success difference can be decided after Holm's "
                  f"correction. The reference run (`--reference`, {REFERENCE_EPISODES['realistic']} episodes per scenario) "
                  "or `--full` can.", ""]
    for track, title in TRACK_TITLES.items():
        chosen = [c for c in comparisons if tracks.get(c["scenario"]) == track]
        if not chosen:
            continue
        decided = [c for c in chosen if c["success"]["decided"]]
        lines += [f"**{title}, success decided at 95 %** ({len(decided)} of {len(chosen)} pairs):", ""]
        if not decided:
            lines.append("- none: no pair's success rates differ at 95 % on these episodes.")
        for c in decided:
            s = c["success"]
            winner, loser = (c["a"], c["b"]) if c["success"]["better"] == c["a"] else (c["b"], c["a"])
            rate_w = s["a_rate"] if winner == c["a"] else s["b_rate"]
            rate_l = s["b_rate"] if winner == c["a"] else s["a_rate"]
            d = s["difference"] if winner == c["a"] else {k: -v for k, v in s["difference"].items() if k != "n"}
            low, high = sorted((d["ci_low"], d["ci_high"]))
            lines.append(f"- {c['scenario']}: **{labels[winner]}** over {labels[loser]}, {100 * rate_w:.0f} % vs "
                         f"{100 * rate_l:.0f} % ({_percent(d['value'])} pp [{_percent(low)}, {_percent(high)}]), "
                         f"p = {s['p_value']:.2g}" + (" (Holm: decided)" if s.get("decided_holm") else " (Holm: not decided)"))
        lines.append("")
        lines += ["| Scenario | A vs B | Success A / B (%) | Only A / only B | McNemar p | Decided | "
                  "Final error A/B, median ratio [95 % CI] | Decided |", "|---|---|---|---|---|---|---|---|"]
        for c in chosen:
            s, e = c["success"], c["final_error"]["ratio"]
            verdict = ("**" + labels[s["better"]] + "**" + (" (Holm)" if s.get("decided_holm") else "")) if s["decided"] \
                else "no"
            error_verdict = "**" + labels[c["final_error"]["better"]] + "**" if c["final_error"]["decided"] else "no"
            lines.append(f"| {c['scenario']} | {labels[c['a']]} vs {labels[c['b']]} | {100 * s['a_rate']:.0f} / "
                         f"{100 * s['b_rate']:.0f} | {s['a_only']} / {s['b_only']} | {s['p_value']:.2g} | {verdict} | "
                         f"{_num(e['value'])} [{_num(e['ci_low'])}, {_num(e['ci_high'])}] | {error_verdict} |")
        lines.append("")
    return lines[:-1]


def _failures_section(report: dict[str, Any], labels: dict[str, str]) -> list[str]:
    unavailable = {label for label, info in report["agents"].items() if info.get("load_error")}
    problems = [row for row in report["results"] if (row["failed"] or row["diverged"]) and row["agent"] not in unavailable]
    if not (problems or unavailable or report["notes"]):
        return []
    lines = ["", "## Failures and notes", ""]
    for label in unavailable:
        lines.append(f"- **{labels[label]}** not available (every episode reported failed): "
                     f"{_md_escape(report['agents'][label]['load_error'])}")
    scenarios_run = len(report["scenarios"])
    for label in dict.fromkeys(row["agent"] for row in problems):
        rows = [row for row in problems if row["agent"] == label]
        errors = {tuple(row["errors"]) for row in rows}
        if len(rows) == scenarios_run and len(errors) == 1 and all(row["status"] == "failed" for row in rows):
            reasons = "; ".join(_md_escape(e) for e in rows[0]["errors"][:3]) or "no message"
            lines.append(f"- **{labels[label]}** failed every episode of every scenario — {reasons}")
            continue
        for row in rows:
            what = ", ".join(f"{row[k]}/{row['episodes']} {k}" for k in ("failed", "diverged") if row[k])
            reasons = "; ".join(_md_escape(e) for e in row["errors"][:3]) or "no message"
            lines.append(f"- **{labels[label]}** on {row['scenario']}: {what} — {reasons}")
    for note in report["notes"]:
        if not any(note.startswith(f"eye-camera frames of {row['agent']}:") for row in problems) and \
                not any(note.startswith(f"eye-camera frames of {label}:") for label in unavailable):
            lines.append(f"- {_md_escape(note)}")
    return lines


def _result_table(rows: Sequence[dict[str, Any]], labels: dict[str, str], headers: Sequence[str], cells,
                  failed_cells) -> list[str]:
    """A Markdown table with a row per (scenario, agent) result: ``cells(row)`` for the columns
    ``headers``, or ``failed_cells(row)`` for a failed result."""
    lines = ["| Scenario | Agent | " + " | ".join(headers) + " |", "|---|---|" + "---|" * len(headers)]
    for row in rows:
        body = failed_cells(row) if row["status"] == "failed" else cells(row)
        lines.append(f"| {row['scenario']} | {labels[row['agent']]} | " + " | ".join(body) + " |")
    return lines


def _md_escape(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")

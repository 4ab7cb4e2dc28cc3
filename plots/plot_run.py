#!/usr/bin/python3
"""Plots that explain a bftsmpc run (run with /usr/bin/python3: Debian's matplotlib).

    /usr/bin/python3 plots/plot_run.py [--out DIR] RUN_DIR [RUN_DIR ...]

Each RUN_DIR holds a record.jsonl written by bftsmpc-sim (format: docs/scenarios.md, "Recording").
For every run it writes into the run's directory:
  trajectories.png  road, EV (solid) with its planned trajectories at marked steps, TPs (dashed),
                    candidate paths (dotted), footprints and the TPs' nominal safety ellipses at
                    marked times, each candidate's prediction with its 95 % covariance ellipses at
                    two instants, steps with a violation, a collision or a degraded plan marked
  beliefs.png       belief assignment over time per TP: singleton masses and uncertainty mu
  risk.png          per TP: beta and ellipse scale per candidate over time, and its active flag
  speed.png         EV longitudinal speed with v_ref
  cost.png          cumulative cost J_sim over time
With several runs it also writes into --out (default: the first run's parent directory):
  compare_trajectories.png (one panel per method, shared axes), compare_speed.png, compare_cost.png.

The layout comes from the extents of the road and of the trajectories, never from the scenario's
name: a region about as long as it is wide gets equal axes; a long, narrow one (a straight road)
gets wide panels stretched along x, several stacked along x when one would compress x too much.
"""
import argparse
import json
import math
import os
import sys
from dataclasses import dataclass

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Ellipse, Polygon  # noqa: E402

TP_COLOURS = ["tab:red", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive"]
CANDIDATE_STYLES = ["-", "--", "-.", ":"]
EV_COLOUR = "tab:blue"
METHOD_COLOURS = {
    "inverse_plausibility": "tab:blue",
    "tightening": "tab:orange",
    "most_likely": "tab:red",
    "all": "tab:green",
    "probability": "tab:purple",
}
DEGRADED_STATUSES = ("degraded_soft", "fallback_brake")  # plans that did not meet every constraint
MARK_EVERY_S = 2.0          # footprints, safety ellipses and plans every 2 s
INTERACTION_RADIUS_M = 30.0  # a TP counts for the plotted region while this close to the EV
EQUAL_MAX_RATIO = 6.0        # region length / width up to which the axes are equal
PANEL_ASPECT = 4.2           # width / height of one stretched panel (11 in wide, ~2.6 in high)
MAX_STRETCH = 12.0           # at most this many metres of x per metre of y in a stretched panel
KAPPA_95 = -2.0 * math.log(1.0 - 0.95)  # 2-D chi-square quantile of the covariance ellipses drawn


class RecordError(Exception):
    """A record.jsonl that is missing or lacks what the plots need; the message names file and key."""


# ----------------------------------------------------------------------------------------------
# Reading


def load(run_dir):
    path = os.path.join(run_dir, "record.jsonl")
    header, steps, summary = None, [], None
    try:
        f = open(path)
    except OSError as e:
        raise RecordError(f"{path}: cannot open ({e.strerror})") from None
    with f:
        for n, line in enumerate(f, 1):
            try:
                rec = json.loads(line)
            except json.JSONDecodeError as e:
                raise RecordError(f"{path}:{n}: malformed JSON ({e.msg})") from None
            kind = rec.get("type")
            if kind == "header":
                header = rec
            elif kind == "step":
                steps.append(rec)
            elif kind == "summary":
                summary = rec.get("summary")
            else:
                raise RecordError(f"{path}:{n}: unknown record type {kind!r} (valid: header, step, summary)")
    if header is None or not steps:
        raise RecordError(f"{path}: no header or no steps")
    for key in ("scenario", "method", "seed", "size_law", "step_s", "road", "ego", "tps"):
        if key not in header:
            raise RecordError(f"{path}: header: missing key '{key}'")
    return {"dir": run_dir, "header": header, "steps": steps, "summary": summary}


def series(run):
    """Times and states: index 0 is the initial state, then the state after each step."""
    st = run["steps"]
    dt = run["header"]["step_s"]
    t = [s["t_s"] for s in st] + [st[-1]["t_s"] + dt]
    ego = [s["ego"] for s in st] + [st[-1]["ego_next"]]
    tps = {}
    for i, tp in enumerate(run["header"]["tps"]):
        # true state at t_k: the step before's true_next; at t_0 the first measurement (close enough
        # for a plot, and documented).
        pts = [st[0]["tps"][i]["measured"]] + [s["tps"][i]["true_next"] for s in st]
        tps[tp["id"]] = pts
    cost = [0.0] + [s["metrics"]["cumulative_cost"] for s in st]
    return t, ego, tps, cost


def heading(state):
    if "heading_rad" in state:
        return state["heading_rad"]
    if abs(state["vx_mps"]) + abs(state["vy_mps"]) > 0.1:
        return math.atan2(state["vy_mps"], state["vx_mps"])
    return 0.0


def axis_extents(length, width, hd):
    """World-axis extents of a rectangle at heading hd (as the world's axis_aligned_extent)."""
    c, s = abs(math.cos(hd)), abs(math.sin(hd))
    return length * c + width * s, length * s + width * c


def footprint_factor(run):
    """planner.footprint_factor f, which record.jsonl does not carry, recovered from the recorded
    safety values: h = ((2 dx) / (f (l_EV + e_x)))^2 + ((2 dy) / (f (w_EV + e_y)))^2 (docs/scenarios.md,
    "Metrics") gives f^2 = q / h with q the bracket at f = 1. The median over all TP-steps; every
    step gives the same value up to rounding."""
    h = run["header"]
    ev = h["ego"]
    fs = []
    for s in run["steps"]:
        e = s["ego_next"]
        for i, tp in enumerate(h["tps"]):
            hv = s["tps"][i]["metrics"]["safety_value"]
            if hv is None or not hv > 1e-9:
                continue
            p = s["tps"][i]["true_next"]
            ex, ey = axis_extents(tp["length_m"], tp["width_m"], heading(p))
            q = (2 * (e["x_m"] - p["x_m"]) / (ev["length_m"] + ex)) ** 2 + \
                (2 * (e["y_m"] - p["y_m"]) / (ev["width_m"] + ey)) ** 2
            fs.append(math.sqrt(q / hv))
    if not fs:
        return math.sqrt(2.0)  # the shipped scenarios' factor; only reached without any TP-step
    fs.sort()
    return fs[len(fs) // 2]


# ----------------------------------------------------------------------------------------------
# Layout from extents


@dataclass
class Layout:
    x_ranges: list   # one (lo, hi) per stacked panel
    ylim: tuple
    equal: bool
    panel_w_in: float
    panel_h_in: float


def region(runs):
    """The region worth drawing: the EV's whole path, the TPs while they are within
    INTERACTION_RADIUS_M of the EV, the EV's road (its lanes), with a margin."""
    xs, ys = [], []
    for run in runs:
        _, ego, tps, _ = series(run)
        xs += [e["x_m"] for e in ego]
        ys += [e["y_m"] for e in ego]
        for pts in tps.values():
            for e, p in zip(ego, pts):
                if math.hypot(p["x_m"] - e["x_m"], p["y_m"] - e["y_m"]) <= INTERACTION_RADIUS_M:
                    xs.append(p["x_m"])
                    ys.append(p["y_m"])
        lanes = sorted(lane["centre_y_m"] for lane in run["header"]["road"]["lanes"])
        half = (min(b - a for a, b in zip(lanes, lanes[1:])) if len(lanes) > 1 else 3.5) / 2
        ys += [lanes[0] - half, lanes[-1] + half]
    x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
    pad = max(2.0, 0.04 * max(x1 - x0, y1 - y0))
    return x0 - pad, x1 + pad, y0 - min(pad, 2.0), y1 + min(pad, 2.0)


def layout_for(runs, width_in=8.6):
    x0, x1, y0, y1 = region(runs)
    xspan, yspan = x1 - x0, y1 - y0
    ratio = xspan / yspan
    if ratio <= EQUAL_MAX_RATIO:
        h = min(max(width_in / ratio, 1.8), 9.0)
        return Layout([(x0, x1)], (y0, y1), True, width_in, h)
    max_len = yspan * PANEL_ASPECT * MAX_STRETCH
    n = max(1, math.ceil(xspan / max_len))
    edges = [x0 + xspan * k / n for k in range(n + 1)]
    overlap = 0.02 * xspan / n
    ranges = [(edges[k] - (overlap if k else 0), edges[k + 1] + (overlap if k < n - 1 else 0)) for k in range(n)]
    return Layout(ranges, (y0, y1), False, width_in, width_in / PANEL_ASPECT)


def figure_with_legend_column(n_rows, panel_w_in, panel_h_in, legend_w_in=2.3, sharey=True):
    """n_rows data axes stacked, a legend column on the right outside the data."""
    fig = plt.figure(figsize=(panel_w_in + legend_w_in, n_rows * panel_h_in + 0.6), layout="constrained")
    gs = fig.add_gridspec(n_rows, 2, width_ratios=[panel_w_in, legend_w_in])
    axes = []
    for r in range(n_rows):
        axes.append(fig.add_subplot(gs[r, 0], sharey=axes[0] if (axes and sharey) else None))
    lax = fig.add_subplot(gs[:, 1])
    lax.axis("off")
    return fig, axes, lax


# ----------------------------------------------------------------------------------------------
# Drawing pieces


def extended(points, length):
    """A marking's points with both end segments extended by `length` (road drawn over the EV's
    whole path; as the scenario format extends candidate paths linearly beyond their ends)."""
    if len(points) < 2:
        return points

    def ext(p, q):  # from q through p, on by length
        dx, dy = p[0] - q[0], p[1] - q[1]
        n = math.hypot(dx, dy) or 1.0
        return [p[0] + dx / n * length, p[1] + dy / n * length]
    return [ext(points[0], points[1])] + list(points) + [ext(points[-1], points[-2])]


def draw_road(ax, header, reach):
    for m in header["road"]["markings"]:
        pts = extended(m["points"], reach)
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color="0.45",
                lw=1.2 if m["style"] == "solid" else 0.8,
                ls="-" if m["style"] == "solid" else (0, (6, 6)), zorder=1)


def footprint(ax, x, y, hd, length, width, colour):
    c, s = math.cos(hd), math.sin(hd)
    corners = [(x + c * dx - s * dy, y + s * dx + c * dy)
               for dx, dy in ((length / 2, width / 2), (-length / 2, width / 2),
                              (-length / 2, -width / 2), (length / 2, -width / 2))]
    ax.add_patch(Polygon(corners, closed=True, fill=False, ec=colour, lw=0.9, zorder=3))


def marked_steps(run):
    dt = run["header"]["step_s"]
    every = max(1, int(round(MARK_EVERY_S / dt)))
    return list(range(0, len(run["steps"]) + 1, every))


def prediction_instants(run):
    """Two instants worth a prediction: the most critical step (smallest safety value) and the
    step where the opinions are least certain (largest summed mu), else a third into the run."""
    st = run["steps"]
    crit = min(range(len(st)), key=lambda k: st[k]["metrics"]["min_safety_value"]
               if st[k]["metrics"]["min_safety_value"] is not None else math.inf)
    unc = max(range(len(st)), key=lambda k: sum(tp["opinion"]["uncertainty"] for tp in st[k]["tps"]))
    if abs(unc - crit) < 3:
        unc = len(st) // 3 if abs(len(st) // 3 - crit) >= 3 else (2 * len(st)) // 3
    return sorted({crit, unc})


def event_steps(run):
    """Indices into the state series (k + 1: the state after step k) of the steps with a safety
    violation, a collision, a degraded plan (the state at which the plan was made: k)."""
    st = run["steps"]
    viol = [k + 1 for k, s in enumerate(st) if s["metrics"]["safety_violation"] and not s["metrics"]["collision"]]
    coll = [k + 1 for k, s in enumerate(st) if s["metrics"]["collision"]]
    degr = [k for k, s in enumerate(st) if s["status"] in DEGRADED_STATUSES]
    return viol, coll, degr


def trajectories_on(ax, run, f, show_predictions=True):
    """Everything of one run on one axes, in data coordinates (correct for any aspect)."""
    h = run["header"]
    t, ego, tps, _ = series(run)
    ev = h["ego"]
    marks = marked_steps(run)
    for i, tp in enumerate(h["tps"]):
        c = TP_COLOURS[i % len(TP_COLOURS)]
        for cand in tp["candidates"]:
            ax.plot([p[0] for p in cand["path"]], [p[1] for p in cand["path"]], color=c, lw=0.6, ls=":", alpha=0.7)
        pts = tps[tp["id"]]
        ax.plot([p["x_m"] for p in pts], [p["y_m"] for p in pts], color=c, ls="--", lw=1.2)
        for k in marks:
            p = pts[k]
            if math.hypot(p["x_m"] - ego[k]["x_m"], p["y_m"] - ego[k]["y_m"]) > INTERACTION_RADIUS_M:
                continue  # footprints and ellipses only where the TP is near the EV
            hd = heading(p)
            footprint(ax, p["x_m"], p["y_m"], hd, tp["length_m"], tp["width_m"], c)
            ex, ey = axis_extents(tp["length_m"], tp["width_m"], hd)
            ax.add_patch(Ellipse((p["x_m"], p["y_m"]), f * (ev["length_m"] + ex), f * (ev["width_m"] + ey),
                                 fill=False, ec=c, lw=0.6, ls=(0, (2, 2)), alpha=0.8, zorder=2))
    for k in marks:
        if k < len(run["steps"]):
            plan = run["steps"][k]["plan"]
            ax.plot([p[0] for p in plan], [p[1] for p in plan], color="tab:cyan", lw=0.9, marker=".", ms=2.5, zorder=4)
    ax.plot([e["x_m"] for e in ego], [e["y_m"] for e in ego], color=EV_COLOUR, lw=1.8, zorder=5)
    for k in marks:
        e = ego[k]
        footprint(ax, e["x_m"], e["y_m"], math.atan2(e["vy_mps"], max(e["vx_mps"], 1e-3)),
                  ev["length_m"], ev["width_m"], EV_COLOUR)
        ax.annotate(f"{t[k]:.0f}s", (e["x_m"], e["y_m"]), fontsize=6, color=EV_COLOUR, ha="center",
                    va="top", xytext=(0, -5), textcoords="offset points", zorder=6, clip_on=True)
    if show_predictions:
        for k in prediction_instants(run):
            s = run["steps"][k]
            for i, tp in enumerate(h["tps"]):
                c = TP_COLOURS[i % len(TP_COLOURS)]
                m = s["tps"][i]["measured"]
                if math.hypot(m["x_m"] - ego[k]["x_m"], m["y_m"] - ego[k]["y_m"]) > INTERACTION_RADIUS_M:
                    continue
                for j, pred in enumerate(s["tps"][i]["predictions"]):
                    if not s["tps"][i]["risk"][j]["active"]:
                        continue
                    ls = CANDIDATE_STYLES[j % len(CANDIDATE_STYLES)]
                    ax.plot([p[0] for p in pred], [p[1] for p in pred], color=c, lw=1.0, ls=ls, marker="o",
                            ms=1.8, zorder=4)
                    for p in pred[1::2]:
                        ax.add_patch(Ellipse((p[0], p[1]), 2 * math.sqrt(KAPPA_95 * max(p[2], 0.0)),
                                             2 * math.sqrt(KAPPA_95 * max(p[3], 0.0)), fc=c, ec=c, alpha=0.18,
                                             lw=0.5, zorder=2))
            e = ego[k]
            ax.annotate(f"pred. t={t[k]:.1f}s", (e["x_m"], e["y_m"]), fontsize=6, color="k", ha="center",
                        va="bottom", xytext=(0, 6), textcoords="offset points", zorder=6, clip_on=True)
    viol, coll, degr = event_steps(run)
    for idx, marker, colour, size in ((viol, "x", "tab:red", 5), (coll, "*", "k", 8), (degr, "^", "tab:orange", 5)):
        if idx:
            ax.plot([ego[k]["x_m"] for k in idx], [ego[k]["y_m"] for k in idx], ls="none", marker=marker,
                    color=colour, ms=size, zorder=7)


def trajectory_legend(run, predictions=True):
    h = run["header"]
    handles = [Line2D([], [], color=EV_COLOUR, lw=1.8, label="EV (footprint every 2 s)"),
               Line2D([], [], color="tab:cyan", lw=0.9, marker=".", label="EV plan at marked steps")]
    for i, tp in enumerate(h["tps"]):
        c = TP_COLOURS[i % len(TP_COLOURS)]
        handles.append(Line2D([], [], color=c, ls="--", lw=1.2, label=f"{tp['id']} ({tp['type']})"))
    handles += [Line2D([], [], color="0.3", ls=":", lw=0.8, label="candidate paths"),
                Line2D([], [], color="0.3", ls=(0, (2, 2)), lw=0.8, label="nominal safety ellipse (TP within 30 m)")]
    if predictions:  # the predictions' marker and one line style per candidate index
        handles.append(Line2D([], [], color="0.3", marker="o", ms=6, ls="none", alpha=0.3,
                              label="prediction, 95 % cov. ellipse"))
        names = {}
        for tp in h["tps"]:
            for j, cand in enumerate(tp["candidates"]):
                names.setdefault(j, []).append(cand["name"])
        for j, ns in names.items():
            handles.append(Line2D([], [], color="0.3", lw=1.0, ls=CANDIDATE_STYLES[j % len(CANDIDATE_STYLES)],
                                  label="  candidate " + "/".join(dict.fromkeys(ns))))
    handles += [Line2D([], [], color="tab:red", marker="x", ls="none", label="safety violation"),
                Line2D([], [], color="k", marker="*", ls="none", ms=8, label="collision"),
                Line2D([], [], color="tab:orange", marker="^", ls="none", label="degraded plan")]
    return handles


def title_of(run):
    h = run["header"]
    return f"{h['scenario']} / {h['method']} (seed {h['seed']}, {h['size_law']})"


# ----------------------------------------------------------------------------------------------
# Figures (each function returns a matplotlib Figure; main() saves them)


def fig_trajectories(run, layout=None):
    lay = layout or layout_for([run])
    f = footprint_factor(run)
    fig, axes, lax = figure_with_legend_column(len(lay.x_ranges), lay.panel_w_in, lay.panel_h_in)
    reach = max(hi for _, hi in lay.x_ranges) - min(lo for lo, _ in lay.x_ranges) + 100.0
    for n, (ax, xr) in enumerate(zip(axes, lay.x_ranges)):
        draw_road(ax, run["header"], reach)
        trajectories_on(ax, run, f)
        ax.set_xlim(*xr)
        ax.set_ylim(*lay.ylim)
        if lay.equal:
            ax.set_aspect("equal", adjustable="box")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.25)
        if n == len(axes) - 1:
            ax.set_xlabel("x [m]")
    axes[0].set_title(title_of(run) + ("" if lay.equal or len(axes) == 1 else f" — {len(axes)} panels along x"),
                      fontsize=9)
    lax.legend(handles=trajectory_legend(run), loc="upper left", fontsize=7, frameon=False)
    return fig


def fig_beliefs(run):
    h = run["header"]
    n = len(h["tps"])
    fig, axes, lax = figure_with_legend_column(n, 7.5, 1.9, legend_w_in=2.0, sharey=False)
    t = [s["t_s"] for s in run["steps"]]
    handles = []
    for i, tp in enumerate(h["tps"]):
        ax = axes[i]
        for c, cand in enumerate(tp["candidates"]):
            ax.plot(t, [s["tps"][i]["opinion"]["masses"][c] for s in run["steps"]],
                    ls=CANDIDATE_STYLES[c % len(CANDIDATE_STYLES)], color=f"C{c}")
        ax.plot(t, [s["tps"][i]["opinion"]["uncertainty"] for s in run["steps"]], color="k", lw=1.4)
        ax.set_ylim(0, 1)
        ax.set_xlim(t[0], t[-1])
        ax.set_ylabel(f"{tp['id']} ({tp['type']})", fontsize=8)
        ax.grid(alpha=0.3)
        if i < n - 1:
            ax.tick_params(labelbottom=False)
        handles += [Line2D([], [], color="none", label=f"{tp['id']}:")]
        handles += [Line2D([], [], color=f"C{c}", ls=CANDIDATE_STYLES[c % len(CANDIDATE_STYLES)],
                           label=f"  b({cand['name']})") for c, cand in enumerate(tp["candidates"])]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    handles.append(Line2D([], [], color="k", lw=1.4, label="uncertainty μ"))
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title(f"Belief assignment over time — {title_of(run)}", fontsize=9)
    lax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)
    return fig


def active_spans(run, i, c):
    """(start, length) of the stretches of steps in which TP i's candidate c is active."""
    dt = run["header"]["step_s"]
    spans = []
    for s in run["steps"]:
        if not s["tps"][i]["risk"][c]["active"]:
            continue
        if spans and abs(spans[-1][0] + spans[-1][1] - s["t_s"]) < 1e-6 * dt:
            spans[-1] = (spans[-1][0], spans[-1][1] + dt)
        else:
            spans.append((s["t_s"], dt))
    return spans


def fig_risk(run):
    """Per TP: β (solid) and ellipse scale (dashed) per candidate over time; below, its active flag."""
    h = run["header"]
    n = len(h["tps"])
    fig = plt.figure(figsize=(9.5, 2.5 * n + 0.6), layout="constrained")
    ratios = []
    for _ in range(n):
        ratios += [3, 1]
    gs = fig.add_gridspec(2 * n, 2, width_ratios=[7.5, 2.0], height_ratios=ratios)
    t = [s["t_s"] for s in run["steps"]]
    dt = h["step_s"]
    first = None
    handles = []
    for i, tp in enumerate(h["tps"]):
        ax = fig.add_subplot(gs[2 * i, 0], sharex=first)
        first = first or ax
        bx = fig.add_subplot(gs[2 * i + 1, 0], sharex=first)
        m = len(tp["candidates"])
        handles.append(Line2D([], [], color="none", label=f"{tp['id']}:"))
        for c, cand in enumerate(tp["candidates"]):
            col = f"C{c}"
            ax.plot(t, [s["tps"][i]["risk"][c]["beta"] for s in run["steps"]], color=col, lw=1.3)
            ax.plot(t, [s["tps"][i]["risk"][c]["scale"] for s in run["steps"]], color=col, lw=1.0, ls="--")
            bx.broken_barh(active_spans(run, i, c), (m - 1 - c + 0.15, 0.7), color=col)
            handles.append(Line2D([], [], color=col, lw=4, label=f"  {cand['name']}"))
        ax.set_ylim(-0.02, 1.05)
        ax.set_ylabel(f"{tp['id']}\nβ, scale", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelbottom=False)
        bx.set_ylim(0, m)
        bx.set_yticks([m - 1 - c + 0.5 for c in range(m)])
        bx.set_yticklabels([cand["name"] for cand in tp["candidates"]], fontsize=6)
        bx.set_ylabel("active", fontsize=7)
        bx.grid(axis="x", alpha=0.3)
        if i < n - 1:
            bx.tick_params(labelbottom=False)
        else:
            bx.set_xlabel("t [s]")
    first.set_xlim(t[0], t[-1] + dt)
    first.set_title(f"Risk parameters per candidate — {title_of(run)}", fontsize=9)
    lax = fig.add_subplot(gs[:, 1])
    lax.axis("off")
    handles = [Line2D([], [], color="0.2", lw=1.3, label="β (risk level)"),
               Line2D([], [], color="0.2", lw=1.0, ls="--", label="ellipse scale γ^λ"),
               Line2D([], [], color="none", label="bars: candidate active")] + handles
    lax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)
    return fig


def fig_time_series(run, which):
    """which: 'speed' (EV v_x with v_ref) or 'cost' (cumulative J_sim)."""
    h = run["header"]
    t, ego, _, cost = series(run)
    fig, axes, lax = figure_with_legend_column(1, 7.0, 2.8, legend_w_in=2.0)
    ax = axes[0]
    colour = METHOD_COLOURS.get(h["method"], EV_COLOUR)
    handles = []
    if which == "speed":
        ax.plot(t, [e["vx_mps"] for e in ego], color=colour)
        ax.axhline(h["ego"]["v_ref_mps"], color="0.3", ls="--", lw=1.0)
        handles += [Line2D([], [], color=colour, label=f"EV v_x ({h['method']})"),
                    Line2D([], [], color="0.3", ls="--", label=f"v_ref = {h['ego']['v_ref_mps']:g} m/s")]
        ax.set_ylabel("EV v_x [m/s]")
        ys = [e["vx_mps"] for e in ego]
    else:
        ax.plot(t, cost, color=colour)
        handles.append(Line2D([], [], color=colour, label=f"J_sim ({h['method']})"))
        ax.set_ylabel("cumulative cost J_sim")
        ys = cost
    viol, coll, degr = event_steps(run)
    for idx, marker, c, label in ((viol, "x", "tab:red", "safety violation"), (coll, "*", "k", "collision"),
                                  (degr, "^", "tab:orange", "degraded plan")):
        if idx:
            ax.plot([t[k] for k in idx], [ys[k] for k in idx], ls="none", marker=marker, color=c)
            handles.append(Line2D([], [], ls="none", marker=marker, color=c, label=label))
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.set_title(title_of(run), fontsize=9)
    lax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)
    return fig


def single_figures(run):
    return {
        "trajectories.png": lambda: fig_trajectories(run),
        "beliefs.png": lambda: fig_beliefs(run),
        "risk.png": lambda: fig_risk(run),
        "speed.png": lambda: fig_time_series(run, "speed"),
        "cost.png": lambda: fig_time_series(run, "cost"),
    }


def fig_compare_trajectories(runs):
    """One panel per method, all with the same x and y limits (shared axes); predictions left out
    so that the panels compare paths."""
    lay = layout_for(runs)
    x0, x1 = lay.x_ranges[0][0], lay.x_ranges[-1][1]
    ratio = (x1 - x0) / (lay.ylim[1] - lay.ylim[0])
    if lay.equal:  # two columns only for regions about as high as wide; the height follows the ratio
        n_cols = 2 if len(runs) > 1 and ratio < 2.0 else 1
        n_rows = (len(runs) + n_cols - 1) // n_cols
        pw = lay.panel_w_in / n_cols * (1.15 if n_cols > 1 else 1.0)
        ph = min(max(pw / ratio + 0.45, 1.6), 6.0)
    else:
        n_cols, n_rows = 1, len(runs)
        pw, ph = lay.panel_w_in, max(lay.panel_w_in / PANEL_ASPECT * 0.8, 1.6)
    fig = plt.figure(figsize=(n_cols * pw + 2.3, n_rows * ph + 0.5), layout="constrained")
    gs = fig.add_gridspec(n_rows, n_cols + 1, width_ratios=[pw] * n_cols + [2.3])
    axes = []
    for k, run in enumerate(runs):
        ax = fig.add_subplot(gs[k // n_cols, k % n_cols], sharex=axes[0] if axes else None,
                             sharey=axes[0] if axes else None)
        axes.append(ax)
        draw_road(ax, run["header"], x1 - x0 + 100.0)
        trajectories_on(ax, run, footprint_factor(run), show_predictions=False)
        s = run["summary"] or {}
        j = s.get("j_sim")
        ax.set_title(f"{run['header']['method']}: J_sim={'n/a' if j is None else f'{j:.0f}'}, "
                     f"violations={s.get('safety_violations')}, collisions={s.get('collisions')}", fontsize=8)
        ax.grid(alpha=0.25)
    axes[0].set_xlim(x0, x1)
    axes[0].set_ylim(*lay.ylim)
    for k, ax in enumerate(axes):
        if lay.equal:
            ax.set_aspect("equal", adjustable="box")
        if k // n_cols == n_rows - 1 or k + n_cols >= len(runs):
            ax.set_xlabel("x [m]")
        if k % n_cols == 0:
            ax.set_ylabel("y [m]")
    lax = fig.add_subplot(gs[:, n_cols])
    lax.axis("off")
    h0 = runs[0]["header"]
    lax.set_title(f"{h0['scenario']}\nseed {h0['seed']}, {h0['size_law']}", fontsize=8, loc="left")
    lax.legend(handles=trajectory_legend(runs[0], predictions=False), loc="upper left", fontsize=7, frameon=False)
    return fig


def fig_compare_series(runs, which):
    fig, axes, lax = figure_with_legend_column(1, 7.0, 3.2, legend_w_in=2.2)
    ax = axes[0]
    handles = []
    for run in runs:
        t, ego, _, cost = series(run)
        m = run["header"]["method"]
        ax.plot(t, [e["vx_mps"] for e in ego] if which == "speed" else cost, color=METHOD_COLOURS.get(m))
        handles.append(Line2D([], [], color=METHOD_COLOURS.get(m), label=m))
    h0 = runs[0]["header"]
    if which == "speed":
        ax.axhline(h0["ego"]["v_ref_mps"], color="0.3", ls="--", lw=1.0)
        handles.append(Line2D([], [], color="0.3", ls="--", label=f"v_ref = {h0['ego']['v_ref_mps']:g} m/s"))
        ax.set_ylabel("EV v_x [m/s]")
    else:
        ax.set_ylabel("cumulative cost J_sim")
    ax.set_xlabel("t [s]")
    ax.grid(alpha=0.3)
    ax.set_title(f"{h0['scenario']} (seed {h0['seed']}, {h0['size_law']})", fontsize=9)
    lax.legend(handles=handles, loc="upper left", fontsize=7, frameon=False)
    return fig


def compare_figures(runs):
    return {
        "compare_trajectories.png": lambda: fig_compare_trajectories(runs),
        "compare_speed.png": lambda: fig_compare_series(runs, "speed"),
        "compare_cost.png": lambda: fig_compare_series(runs, "cost"),
    }


def save(fig, path, dpi=120):
    fig.savefig(path, dpi=dpi)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run directories holding record.jsonl")
    ap.add_argument("--out", default=None, help="directory of the comparison plots")
    a = ap.parse_args(argv)
    try:
        runs = [load(d) for d in a.runs]
    except RecordError as e:
        print(f"plot_run: {e}", file=sys.stderr)
        return 2
    for r in runs:
        for name, make in single_figures(r).items():
            save(make(), os.path.join(r["dir"], name))
    if len(runs) > 1:
        out = a.out or os.path.dirname(os.path.abspath(a.runs[0]))
        os.makedirs(out, exist_ok=True)
        for name, make in compare_figures(runs).items():
            save(make(), os.path.join(out, name))
    return 0


if __name__ == "__main__":
    sys.exit(main())

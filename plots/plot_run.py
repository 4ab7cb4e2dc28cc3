#!/usr/bin/python3
"""Plots of bftsmpc runs, like the paper's figures (run with /usr/bin/python3: Debian's matplotlib).

    /usr/bin/python3 plots/plot_run.py [--out DIR] RUN_DIR [RUN_DIR ...]

Each RUN_DIR holds a record.jsonl written by bftsmpc-sim (format: docs/scenarios.md, "Recording").
For every run it writes into the run's directory:
  trajectories.png  road, EV trajectory (solid), TP trajectories (dashed), candidate paths (dotted),
                    footprints every 2 s with the time
  beliefs.png       belief assignment over time per TP: singleton masses and uncertainty mu
  speed.png         EV longitudinal speed
  cost.png          cumulative cost J_sim over time
With several runs it also writes into --out (default: the first run's parent directory):
  compare_trajectories.png, compare_speed.png, compare_cost.png (one curve / panel per method).
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
import matplotlib.transforms as mtransforms  # noqa: E402

TP_COLOURS = ["tab:red", "tab:green", "tab:purple", "tab:brown", "tab:pink", "tab:olive"]
METHOD_COLOURS = {
    "inverse_plausibility": "tab:blue",
    "tightening": "tab:orange",
    "most_likely": "tab:red",
    "all": "tab:green",
    "probability": "tab:purple",
}


def load(run_dir):
    header, steps, summary = None, [], None
    with open(os.path.join(run_dir, "record.jsonl")) as f:
        for line in f:
            rec = json.loads(line)
            if rec["type"] == "header":
                header = rec
            elif rec["type"] == "step":
                steps.append(rec)
            elif rec["type"] == "summary":
                summary = rec["summary"]
    if header is None or not steps:
        raise SystemExit(f"{run_dir}/record.jsonl: no header or no steps")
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


def draw_road(ax, header):
    for m in header["road"]["markings"]:
        xs = [p[0] for p in m["points"]]
        ys = [p[1] for p in m["points"]]
        ax.plot(xs, ys, color="0.4", lw=1.2 if m["style"] == "solid" else 0.8,
                ls="-" if m["style"] == "solid" else (0, (6, 6)), zorder=1)


def footprint(ax, x, y, heading, length, width, colour, label=None):
    if ax.get_aspect() != 1.0:
        # Stretched axes (highway: 400 m by 12 m) would distort rectangles: mark the position instead.
        ax.plot([x], [y], marker="o", ms=3, color=colour, zorder=3)
        if label:
            ax.annotate(label, (x, y), fontsize=6, color=colour, ha="center", va="bottom",
                        xytext=(0, 3), textcoords="offset points", zorder=4)
        return
    r = Rectangle((x - length / 2, y - width / 2), length, width, fill=False, ec=colour, lw=1.0, zorder=3)
    r.set_transform(mtransforms.Affine2D().rotate_around(x, y, heading) + ax.transData)
    ax.add_patch(r)
    if label:
        ax.annotate(label, (x, y), fontsize=6, color=colour, ha="center", va="bottom",
                    xytext=(0, 3), textcoords="offset points", zorder=4)


def trajectories(ax, run, title=None):
    h = run["header"]
    if h["scenario"] != "highway":
        ax.set_aspect("equal")
    t, ego, tps, _ = series(run)
    draw_road(ax, h)
    for i, tp in enumerate(h["tps"]):
        c = TP_COLOURS[i % len(TP_COLOURS)]
        for cand in tp["candidates"]:
            ax.plot([p[0] for p in cand["path"]], [p[1] for p in cand["path"]], color=c, lw=0.6, ls=":", alpha=0.6)
        pts = tps[tp["id"]]
        ax.plot([p["x_m"] for p in pts], [p["y_m"] for p in pts], color=c, ls="--", lw=1.2, label=tp["id"])
    ax.plot([e["x_m"] for e in ego], [e["y_m"] for e in ego], color="tab:blue", lw=1.8, label="EV")
    dt = h["step_s"]
    every = max(1, int(round(2.0 / dt)))
    import math
    for k in range(0, len(t), every):
        e = ego[k]
        hd = math.atan2(e["vy_mps"], max(e["vx_mps"], 1e-3))
        footprint(ax, e["x_m"], e["y_m"], hd, h["ego"]["length_m"], h["ego"]["width_m"], "tab:blue", f"{t[k]:.0f}s")
        for i, tp in enumerate(h["tps"]):
            p = tps[tp["id"]][k]
            hd = p.get("heading_rad", math.atan2(p["vy_mps"], p["vx_mps"]) if abs(p["vx_mps"]) + abs(p["vy_mps"]) > 0.1 else 0.0)
            footprint(ax, p["x_m"], p["y_m"], hd, tp["length_m"], tp["width_m"], TP_COLOURS[i % len(TP_COLOURS)])
    xs = [e["x_m"] for e in ego] + [p["x_m"] for v in tps.values() for p in v]
    ys = [e["y_m"] for e in ego] + [p["y_m"] for v in tps.values() for p in v]
    ax.set_xlim(min(xs) - 10, max(xs) + 10)
    if h["scenario"] == "highway":
        ax.set_ylim(min(ys) - 4, max(ys) + 4)
    else:  # the TPs' far approach and exit are not interesting
        ax.set_ylim(max(min(ys) - 4, -25), min(max(ys) + 4, 25))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or f"{h['scenario']} / {h['method']} (seed {h['seed']}, {h['size_law']})", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")


def beliefs(run, path):
    h = run["header"]
    n = len(h["tps"])
    fig, axes = plt.subplots(n, 1, figsize=(7, 2.2 * n), sharex=True, squeeze=False)
    t = [s["t_s"] for s in run["steps"]]
    for i, tp in enumerate(h["tps"]):
        ax = axes[i][0]
        for c, cand in enumerate(tp["candidates"]):
            ax.plot(t, [s["tps"][i]["opinion"]["masses"][c] for s in run["steps"]], label=f"b({cand['name']})")
        ax.plot(t, [s["tps"][i]["opinion"]["uncertainty"] for s in run["steps"]], color="k", ls="--", label="μ")
        ax.set_ylim(0, 1)
        ax.set_ylabel(f"{tp['id']} ({tp['type']})")
        ax.legend(fontsize=7, loc="upper right", ncol=len(tp["candidates"]) + 1)
        ax.grid(alpha=0.3)
    axes[-1][0].set_xlabel("t [s]")
    fig.suptitle(f"Belief assignment over time — {h['scenario']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def single(run):
    d = run["dir"]
    h = run["header"]
    fig, ax = plt.subplots(figsize=(11, 4) if h["scenario"] == "highway" else (11, 5))
    trajectories(ax, run)
    if h["scenario"] != "highway":
        ax.set_aspect("equal")
    fig.tight_layout()
    fig.savefig(os.path.join(d, "trajectories.png"), dpi=130)
    plt.close(fig)
    beliefs(run, os.path.join(d, "beliefs.png"))
    t, ego, _, cost = series(run)
    for name, ys, yl in (("speed.png", [e["vx_mps"] for e in ego], "EV v_x [m/s]"),
                         ("cost.png", cost, "cumulative cost J_sim")):
        fig, ax = plt.subplots(figsize=(7, 3))
        ax.plot(t, ys, color=METHOD_COLOURS.get(h["method"], "tab:blue"))
        ax.set_xlabel("t [s]")
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        ax.set_title(f"{h['scenario']} / {h['method']}", fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(d, name), dpi=120)
        plt.close(fig)


def compare(runs, out):
    os.makedirs(out, exist_ok=True)
    h0 = runs[0]["header"]
    n = len(runs)
    hw = h0["scenario"] == "highway"
    fig, axes = plt.subplots(n, 1, figsize=(11, 2.6 * n), squeeze=False) if hw else \
        plt.subplots((n + 1) // 2, 2, figsize=(11, 5 * ((n + 1) // 2)), squeeze=False)
    flat = [a for row in axes for a in row]
    for ax, run in zip(flat, runs):
        s = run["summary"] or {}
        trajectories(ax, run, f"{run['header']['method']}: J_sim={s.get('j_sim', float('nan')):.0f}, "
                              f"violations={s.get('safety_violations')}, collisions={s.get('collisions')}")
        if not hw:
            ax.set_aspect("equal")
    for ax in flat[len(runs):]:
        ax.axis("off")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "compare_trajectories.png"), dpi=120)
    plt.close(fig)
    for name, idx, yl in (("compare_speed.png", 1, "EV v_x [m/s]"), ("compare_cost.png", 3, "cumulative cost J_sim")):
        fig, ax = plt.subplots(figsize=(7, 3.5))
        for run in runs:
            ser = series(run)
            ys = [e["vx_mps"] for e in ser[1]] if idx == 1 else ser[3]
            m = run["header"]["method"]
            ax.plot(ser[0], ys, label=m, color=METHOD_COLOURS.get(m))
        ax.set_xlabel("t [s]")
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        ax.set_title(f"{h0['scenario']} (seed {h0['seed']}, {h0['size_law']})", fontsize=9)
        fig.tight_layout()
        fig.savefig(os.path.join(out, name), dpi=120)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+")
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    runs = [load(d) for d in a.runs]
    for r in runs:
        single(r)
    if len(runs) > 1:
        compare(runs, a.out or os.path.dirname(os.path.abspath(a.runs[0])))
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""A self-contained HTML report of a bftsmpc campaign (run with /usr/bin/python3: Debian's matplotlib).

    /usr/bin/python3 plots/report.py DIR [--sim PATH] [--scenario NAME=FILE ...] [--no-worst] [--out FILE]

DIR is a campaign directory (`bftsmpc campaign ... --out DIR`): DIR/campaign.json (required) and
DIR/runs.jsonl (one run summary a line; optional). Writes DIR/report.html (or --out) with every
figure embedded as a base64 PNG: per scenario the methods' table (J_sim with its bootstrap
interval, collision and violation rates with Wilson intervals, further figures the campaign
gives), box plots of J_sim per method, the rates with their intervals, the paired differences,
the risk-audit calibration plot, the criticality distributions and the worst run per method
(trajectories and beliefs, from a re-run of bftsmpc-sim for that scenario, method, seed and size
law into DIR/worst/). Input format and the rules: docs/report.md.

Optional sections absent from the input are reported as "not in this campaign"; malformed input
stops the report with a message naming the file, the place and the key (exit 2).
"""
import argparse
import base64
import html
import io
import json
import math
import os
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_run  # noqa: E402

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOT_IN_CAMPAIGN = "not in this campaign"


class InputError(Exception):
    """Malformed campaign input; the message names the file, the place and the key."""


# ----------------------------------------------------------------------------------------------
# Reading and checking the input (docs/report.md, "Input")


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Checker:
    """Typed access to one JSON value with its place ("campaign.json: scenarios[0].methods[1]")."""

    def __init__(self, value, where):
        self.value, self.where = value, where

    def fail(self, key, msg):
        raise InputError(f"{self.where}: key '{key}': {msg}")

    def obj(self, key, required=True):
        if not isinstance(self.value, dict):
            raise InputError(f"{self.where}: expected an object, got {type(self.value).__name__}")
        if key not in self.value:
            if required:
                self.fail(key, "missing")
            return None
        return self.value[key]

    def number(self, key, lo=-math.inf, hi=math.inf, required=True, nullable=False):
        v = self.obj(key, required)
        if v is None and (not required or nullable):
            return None
        if not _is_number(v):
            self.fail(key, f"expected a number, got {json.dumps(v)}")
        if not lo <= v <= hi:
            self.fail(key, f"value {v} is out of range [{lo}, {hi}]")
        return float(v)

    def integer(self, key, lo=0, required=True):
        v = self.obj(key, required)
        if v is None and not required:
            return None
        if not isinstance(v, int) or isinstance(v, bool) or v < lo:
            self.fail(key, f"expected an integer >= {lo}, got {json.dumps(v)}")
        return v

    def string(self, key):
        v = self.obj(key)
        if not isinstance(v, str) or not v:
            self.fail(key, f"expected a non-empty string, got {json.dumps(v)}")
        return v

    def interval(self, key, required=True):
        """[lo, hi]; [null, null] (no estimate: no runs, no pairs) is kept as [None, None]."""
        v = self.obj(key, required)
        if v is None and not required:
            return None
        if v == [None, None]:
            return [None, None]
        if not (isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v)):
            self.fail(key, f"expected [lo, hi], got {json.dumps(v)}")
        if v[0] > v[1]:
            self.fail(key, f"interval [{v[0]}, {v[1]}] has lo > hi")
        return [float(v[0]), float(v[1])]

    def child(self, key, kind, required=True):
        v = self.obj(key, required)
        if v is None and not required:
            return None
        if not isinstance(v, kind):
            self.fail(key, f"expected {'an object' if kind is dict else 'a list'}, got {json.dumps(v)[:60]}")
        return v

    def at(self, sub, suffix):
        return Checker(sub, f"{self.where}{suffix}")


def read_estimate(c, key, value_key, lo=-math.inf, hi=math.inf, nullable=False):
    e = c.at(c.child(key, dict), f".{key}")
    out = {value_key: e.number(value_key, lo, hi, nullable=nullable), "ci95": e.interval("ci95")}
    if key == "j_sim":
        out["median"] = e.number("median", nullable=True)
    return out


def read_method(c, known_methods):
    m = {"method": c.string("method"), "runs": c.integer("runs")}
    m["j_sim"] = read_estimate(c, "j_sim", "mean", nullable=True)  # null: no runs
    for rate in ("collision_rate", "violation_rate"):
        m[rate] = read_estimate(c, rate, "value", 0.0, 1.0)
    paired = c.child("paired_vs", dict, required=False)
    if paired is not None:
        m["paired_vs"] = {}
        for other, d in paired.items():
            pc = c.at(d, f".paired_vs.{other}")
            if other not in known_methods:
                c.fail(f"paired_vs.{other}", f"no such method in this scenario (methods: {', '.join(known_methods)})")
            m["paired_vs"][other] = {"mean_diff": pc.number("mean_diff", nullable=True), "ci95": pc.interval("ci95"),
                                     "pairs": pc.integer("pairs", required=False)}
    audit = c.child("risk_audit", list, required=False)
    if audit is not None:
        m["risk_audit"] = []
        for i, b in enumerate(audit):
            bc = c.at(b, f".risk_audit[{i}]")
            m["risk_audit"].append({"beta_lo": bc.number("beta_lo", 0.0, 1.0), "beta_hi": bc.number("beta_hi", 0.0, 1.0),
                                    "constraints": bc.integer("constraints"), "outside": bc.integer("outside"),
                                    "allotted": bc.number("allotted_outside", 0.0, 1.0, nullable=True),
                                    "observed": bc.number("observed_outside", 0.0, 1.0, nullable=True),
                                    "ci95": bc.interval("ci95")})
            b = m["risk_audit"][-1]
            if b["outside"] > b["constraints"]:
                bc.fail("outside", f"{b['outside']} outside of {b['constraints']} constraints")
    crit = c.child("criticality", dict, required=False)
    if crit is not None:
        m["criticality"] = flatten(crit)
    used = {"method", "runs", "j_sim", "collision_rate", "violation_rate", "paired_vs", "risk_audit", "criticality"}
    # further figures (solve times, degraded steps, EV-moving / standing collisions, cost terms, ...)
    m["other"] = {k: v for k, v in flatten({k: v for k, v in c.value.items() if k not in used}).items()}
    return m


def flatten(d, prefix=""):
    """Leaves of nested objects as {"a.b": value}: numbers, null (a non-finite number), strings and
    lists of numbers (e.g. one value per TP); anything else is left out."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(flatten(v, key + "."))
        elif _is_number(v) or v is None or isinstance(v, str) or \
                (isinstance(v, list) and all(_is_number(x) or x is None for x in v)):
            out[key] = v
    return out


def read_campaign(path):
    try:
        with open(path) as f:
            data = json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot open ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise InputError(f"{path}:{e.lineno}: malformed JSON ({e.msg})") from None
    name = os.path.basename(path)
    top = Checker(data, name)
    scenarios = top.child("scenarios", list)
    if not scenarios:
        top.fail("scenarios", "empty list")
    out = []
    for i, s in enumerate(scenarios):
        sc = top.at(s, f": scenarios[{i}]")
        methods = sc.child("methods", list)
        if not methods:
            sc.fail("methods", "empty list")
        names = [sc.at(m, f".methods[{j}]").string("method") for j, m in enumerate(methods)]
        entry = {"scenario": sc.string("scenario"), "seeds": sc.integer("seeds", 1),
                 "size_law": sc.string("size_law") if "size_law" in s else None,
                 "first_seed": sc.integer("first_seed", required=False),
                 "vary_file": s.get("vary_file"),
                 "methods": [read_method(sc.at(m, f".methods[{j}]"), names) for j, m in enumerate(methods)],
                 "claims": None}
        claims = sc.child("claims", list, required=False)
        if claims is not None:
            entry["claims"] = []
            for j, cl in enumerate(claims):
                cc = sc.at(cl, f".claims[{j}]")
                c = {"claim": cc.string("claim"), "asserted": cc.obj("asserted") is True, "holds": cc.integer("holds"),
                     "of": cc.integer("of"), "ci95": cc.interval("ci95"), "margin": None}
                if c["holds"] > c["of"]:
                    cc.fail("holds", f"{c['holds']} > of = {c['of']}")
                mg = cc.child("margin", dict, required=False)
                if mg is not None:
                    mc = cc.at(mg, ".margin")
                    c["margin"] = {"what": mc.string("what"), "mean": mc.number("mean", nullable=True),
                                   "ci95": mc.interval("ci95")}
                entry["claims"].append(c)
        out.append(entry)
    return out


def read_runs(path):
    """runs.jsonl: one bftsmpc-sim summary a line (docs/scenarios.md, summary.json); None if absent."""
    if not os.path.exists(path):
        return None
    runs = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            if not line.strip():
                continue
            where = f"{os.path.basename(path)}:{n}"
            try:
                r = json.loads(line)
            except json.JSONDecodeError as e:
                raise InputError(f"{where}: malformed JSON ({e.msg})") from None
            c = Checker(r, where)
            runs.append({"scenario": c.string("scenario"), "method": c.string("method"), "seed": c.integer("seed"),
                         "size_law": c.string("size_law"), "j_sim": c.number("j_sim", nullable=True),
                         "collisions": c.integer("collisions"), "safety_violations": c.integer("safety_violations"),
                         "criticality": flatten(c.child("criticality", dict, required=False) or {}),
                         "line": n})
    return runs


# ----------------------------------------------------------------------------------------------
# Figures


def png(fig, dpi=110):
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def colour(method):
    return plot_run.METHOD_COLOURS.get(method, "0.4")


def fig_j_box(scenario, methods, runs):
    """runs: this section's runs (one scenario and size law)."""
    fig, ax = plt.subplots(figsize=(7.5, 3.4), layout="constrained")
    names = [m["method"] for m in methods]
    data = [[r["j_sim"] for r in runs if r["method"] == n and r["j_sim"] is not None] for n in names]
    bp = ax.boxplot(data, labels=names, showmeans=True, patch_artist=True)
    for patch, n in zip(bp["boxes"], names):
        patch.set_facecolor(colour(n))
        patch.set_alpha(0.35)
    for k, m in enumerate(methods, 1):
        lo, hi = m["j_sim"]["ci95"]
        if lo is not None:
            ax.plot([k + 0.3, k + 0.3], [lo, hi], color="k", lw=2)
    ax.set_ylabel("J_sim (lower is better)")
    ax.set_title(f"{scenario}: J_sim per method over the runs (box: quartiles, ▲ mean; bar right: 95 % CI of the mean)",
                 fontsize=8)
    ax.tick_params(axis="x", labelsize=7)
    ax.grid(axis="y", alpha=0.3)
    return fig


def fig_j_intervals(scenario, methods):
    """Without runs.jsonl: the campaign's mean and interval only."""
    fig, ax = plt.subplots(figsize=(7.5, 3.0), layout="constrained")
    for k, m in enumerate(methods):
        (lo, hi), mean, med = m["j_sim"]["ci95"], m["j_sim"]["mean"], m["j_sim"]["median"]
        if mean is None:
            continue  # no runs
        err = [[mean - lo], [hi - mean]] if lo is not None else None
        ax.errorbar([k], [mean], yerr=err, fmt="o", color=colour(m["method"]), capsize=4)
        if med is not None:
            ax.plot([k], [med], marker="_", ms=14, color="k")
    ax.set_xticks(range(len(methods)), [m["method"] for m in methods], fontsize=7)
    ax.set_ylabel("J_sim")
    ax.set_title(f"{scenario}: J_sim mean (●) with 95 % CI, median (–)", fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    return fig


def fig_rates(scenario, methods):
    fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.0), sharey=True, layout="constrained")
    for ax, rate, title in ((axes[0], "collision_rate", "collision rate"), (axes[1], "violation_rate", "violation rate")):
        for k, m in enumerate(methods):
            v, (lo, hi) = m[rate]["value"], m[rate]["ci95"]
            err = [[max(v - lo, 0)], [max(hi - v, 0)]] if lo is not None else None
            ax.errorbar([k], [v], yerr=err, fmt="o", color=colour(m["method"]), capsize=4)
        ax.set_xticks(range(len(methods)), [m["method"] for m in methods], rotation=30, ha="right", fontsize=7)
        ax.set_title(f"{title} (runs with ≥ 1), 95 % Wilson CI", fontsize=8)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("fraction of runs")
    fig.suptitle(scenario, fontsize=8)
    return fig


def fig_paired(scenario, methods):
    rows = [(m["method"], other, d) for m in methods for other, d in m.get("paired_vs", {}).items()
            if d["mean_diff"] is not None and d["ci95"][0] is not None]
    fig, ax = plt.subplots(figsize=(7.5, 0.35 * len(rows) + 1.2), layout="constrained")
    for k, (a, b, d) in enumerate(rows):
        lo, hi = d["ci95"]
        ax.errorbar([d["mean_diff"]], [k], xerr=[[d["mean_diff"] - lo], [hi - d["mean_diff"]]], fmt="o",
                    color=colour(a), capsize=3)
    ax.axvline(0, color="k", lw=0.8)
    ax.set_yticks(range(len(rows)), [f"{a} − {b}" for a, b, _ in rows], fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("ΔJ_sim on the same seeds (mean, 95 % bootstrap CI)")
    ax.set_title(f"{scenario}: paired differences; < 0: the first method is cheaper", fontsize=8)
    ax.grid(axis="x", alpha=0.3)
    return fig


def fig_calibration(scenario, methods):
    fig, ax = plt.subplots(figsize=(5.0, 4.6), layout="constrained")
    for m in methods:
        bins = [b for b in m.get("risk_audit", []) if b["constraints"] > 0 and b["allotted"] is not None
                and b["observed"] is not None and b["ci95"][0] is not None]
        if not bins:
            continue
        xs = [b["allotted"] for b in bins]
        ys = [b["observed"] for b in bins]
        err = [[max(b["observed"] - b["ci95"][0], 0) for b in bins], [max(b["ci95"][1] - b["observed"], 0) for b in bins]]
        ax.errorbar(xs, ys, yerr=err, fmt="o-", color=colour(m["method"]), capsize=3, ms=4, lw=1, label=m["method"])
    ax.plot([0, 1], [0, 1], color="k", ls="--", lw=0.8, label="calibrated")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.set_aspect("equal")
    ax.set_xlabel("allotted 1 − β (mean per β bin)")
    ax.set_ylabel("observed frequency outside the β-region")
    ax.set_title(f"{scenario}: risk audit (95 % Wilson CI)\nabove the diagonal: over-confident", fontsize=8)
    ax.legend(fontsize=7, loc="upper left")
    ax.grid(alpha=0.3)
    return fig


def crit_values(runs, method, key):
    """Finite values of criticality key over the runs of a method (runs: one section's)."""
    vals = []
    for r in runs:
        if r["method"] == method:
            v = r["criticality"].get(key)
            vals += [x for x in (v if isinstance(v, list) else [v]) if _is_number(x) and math.isfinite(x)]
    return vals


def fig_criticality(scenario, names, runs, keys):
    fig, axes = plt.subplots(len(keys), 1, figsize=(7.5, 2.2 * len(keys) + 0.4), layout="constrained", squeeze=False)
    for ax, key in zip((a for row in axes for a in row), keys):
        data = [crit_values(runs, n, key) for n in names]
        shown = [(n, d) for n, d in zip(names, data) if d]
        if shown:
            bp = ax.boxplot([d for _, d in shown], labels=[f"{n} (n={len(d)})" for n, d in shown], vert=False,
                            patch_artist=True)
            for patch, (n, _) in zip(bp["boxes"], shown):
                patch.set_facecolor(colour(n))
                patch.set_alpha(0.35)
        ax.set_title(f"{scenario}: {key} per run (a list: its values pooled; null, i.e. none, left out)", fontsize=8)
        ax.tick_params(axis="y", labelsize=7)
        ax.grid(axis="x", alpha=0.3)
    return fig


# ----------------------------------------------------------------------------------------------
# The worst run per method


def worst_run(runs, scenario, method):
    """Most collisions, then most violation steps, then the highest J_sim."""
    mine = [r for r in runs if r["scenario"] == scenario and r["method"] == method]
    if not mine:
        return None
    return max(mine, key=lambda r: (r["collisions"], r["safety_violations"],
                                    r["j_sim"] if r["j_sim"] is not None else math.inf))


def scenario_file(run, overrides, campaign_dir):
    """The scenario file of a run: --scenario NAME=FILE; else the file a --vary campaign wrote for
    the seed (DIR/scenarios/NAME-seedS.yaml); else the file DIR/manifest.json names; else the
    checkout's scenarios/NAME.yaml; else the name (bftsmpc-sim resolves built-in names)."""
    name = run["scenario"]
    if name in overrides:
        return overrides[name]
    varied = os.path.join(campaign_dir, "scenarios", f"{name}-seed{run['seed']}.yaml")
    if os.path.exists(varied):
        return varied
    try:
        with open(os.path.join(campaign_dir, "manifest.json")) as f:
            for s in json.load(f).get("scenarios", []):
                if isinstance(s, dict) and s.get("scenario") == name and isinstance(s.get("file"), str) \
                        and os.path.exists(s["file"]):
                    return s["file"]
    except (OSError, json.JSONDecodeError, AttributeError):
        pass  # no manifest: the campaign was made otherwise
    builtin = os.path.join(REPO, "scenarios", run["scenario"] + ".yaml")
    return builtin if os.path.exists(builtin) else run["scenario"]  # else bftsmpc-sim resolves the name


def rerun(sim, run, scen, out_dir):
    """bftsmpc-sim for the run's (scenario, method, seed, size law) into out_dir; the record, or an error."""
    rec = os.path.join(out_dir, "record.jsonl")
    if os.path.exists(rec):
        try:
            kept = plot_run.load(out_dir)
            h = kept["header"]
            if (h["method"], h["seed"], h["size_law"]) == (run["method"], run["seed"], run["size_law"]):
                return kept, None
        except plot_run.RecordError:
            pass
    cmd = [sim, scen, "--method", run["method"], "--seed", str(run["seed"]), "--size-law", run["size_law"],
           "--out", out_dir, "--no-plots"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        return None, f"`{' '.join(cmd)}` failed (exit {p.returncode}): {p.stderr.strip()[-300:]}"
    return plot_run.load(out_dir), None


def worst_section(sim, runs, scenario, names, overrides, campaign_dir):
    parts = []
    for n in names:
        w = worst_run(runs, scenario, n)
        if w is None:
            parts.append(f"<h4>{esc(n)}</h4><p class='na'>no run of this method in runs.jsonl</p>")
            continue
        out = os.path.join(campaign_dir, "worst", scenario, f"{n}-seed{w['seed']}-{w['size_law']}")
        rec, err = rerun(sim, w, scenario_file(w, overrides, campaign_dir), out)
        head = (f"<h4>{esc(n)}: seed {w['seed']} ({esc(w['size_law'])}) — collisions {w['collisions']}, "
                f"violation steps {w['safety_violations']}, J_sim {fmt(w['j_sim'])}</h4>")
        if err:
            parts.append(head + f"<p class='err'>re-run failed: {esc(err)}</p>")
            continue
        j = (rec["summary"] or {}).get("j_sim")
        same = j is not None and w["j_sim"] is not None and abs(j - w["j_sim"]) <= 1e-6 * max(1.0, abs(w["j_sim"]))
        check = ("<p class='ok'>re-run of bftsmpc-sim reproduces the campaign's J_sim</p>" if same else
                 f"<p class='err'>re-run J_sim {fmt(j)} differs from the campaign's {fmt(w['j_sim'])} "
                 f"(runs.jsonl line {w['line']}): the figures below are of the re-run</p>")
        parts.append(head + check + img(png(plot_run.fig_trajectories(rec)), f"worst {n} trajectories")
                     + img(png(plot_run.fig_beliefs(rec)), f"worst {n} beliefs"))
    return "".join(parts)


# ----------------------------------------------------------------------------------------------
# HTML


def esc(s):
    return html.escape(str(s))


def fmt(v, digits=1):
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        if not math.isfinite(v):
            return "n/a"
        return f"{v:.{digits}f}" if abs(v) >= 0.1 or v == 0 else f"{v:.3g}"
    if isinstance(v, list):
        return "[" + ", ".join(fmt(x, digits) for x in v) + "]"
    return str(v)


def img(b64, alt):
    return f"<img src='data:image/png;base64,{b64}' alt='{esc(alt)}'>"


def na(what):
    return f"<p class='na'>{esc(what)}: {NOT_IN_CAMPAIGN}</p>"


def methods_table(methods):
    head = ("<tr><th>method</th><th>runs</th><th>J_sim mean</th><th>median</th><th>95 % CI</th>"
            "<th>collision rate [CI]</th><th>violation rate [CI]</th></tr>")
    rows = []
    for m in methods:
        cr, vr = m["collision_rate"], m["violation_rate"]
        rows.append(f"<tr><td>{esc(m['method'])}</td><td>{m['runs']}</td><td>{fmt(m['j_sim']['mean'])}</td>"
                    f"<td>{fmt(m['j_sim']['median'])}</td><td>{fmt(m['j_sim']['ci95'])}</td>"
                    f"<td>{fmt(cr['value'], 3)} {fmt(cr['ci95'], 3)}</td><td>{fmt(vr['value'], 3)} {fmt(vr['ci95'], 3)}</td>"
                    "</tr>")
    return "<table>" + head + "".join(rows) + "</table>"


def by_key_table(methods, field):
    """Rows: the flattened keys of m[field] (e.g. solve_ms.p99); columns: the methods."""
    keys = sorted({k for m in methods for k in m.get(field, {})})
    head = "<tr><th></th>" + "".join(f"<th>{esc(m['method'])}</th>" for m in methods) + "</tr>"
    rows = [f"<tr><td>{esc(k)}</td>" + "".join(f"<td>{esc(fmt(m.get(field, {}).get(k), 2))}</td>" for m in methods)
            + "</tr>" for k in keys]
    return "<div class='wide'><table>" + head + "".join(rows) + "</table></div>"


def claims_table(claims):
    rows = []
    for c in claims:
        mg = c["margin"]
        rows.append(f"<tr><td>{esc(c['claim'])}</td><td>{'yes' if c['asserted'] else 'no'}</td>"
                    f"<td>{c['holds']} of {c['of']}</td><td>{fmt(c['ci95'], 2)}</td>"
                    f"<td>{esc(mg['what']) if mg else '–'}</td>"
                    f"<td>{(fmt(mg['mean'], 2) + ' ' + fmt(mg['ci95'], 2)) if mg else '–'}</td></tr>")
    return ("<div class='wide'><table><tr><th>claim</th><th>asserted by a test</th><th>holds in</th>"
            "<th>95 % Wilson CI of the rate</th><th>deciding difference</th><th>mean [95 % CI]</th></tr>"
            + "".join(rows) + "</table></div>")


def paired_table(methods):
    rows = [f"<tr><td>{esc(m['method'])} − {esc(o)}</td><td>{fmt(d['pairs'])}</td><td>{fmt(d['mean_diff'])}</td>"
            f"<td>{fmt(d['ci95'])}</td><td>{excludes_zero(d['ci95'])}</td></tr>"
            for m in methods for o, d in m.get("paired_vs", {}).items()]
    return ("<table><tr><th>pair</th><th>seeds paired</th><th>mean ΔJ_sim</th><th>95 % CI</th><th>CI excludes 0</th></tr>"
            + "".join(rows) + "</table>")


def excludes_zero(ci):
    if ci[0] is None:
        return "n/a"
    return "yes" if ci[1] < 0 or ci[0] > 0 else "no"


def audit_table(methods):
    rows = [f"<tr><td>{esc(m['method'])}</td><td>[{b['beta_lo']:.2f}, {b['beta_hi']:.2f})</td><td>{b['constraints']}</td>"
            f"<td>{b['outside']}</td><td>{fmt(b['allotted'], 3)}</td><td>{fmt(b['observed'], 3)}</td>"
            f"<td>{fmt(b['ci95'], 3)}</td></tr>"
            for m in methods for b in m.get("risk_audit", []) if b["constraints"] > 0]
    return ("<table><tr><th>method</th><th>β bin</th><th>constraints</th><th>outside</th><th>allotted 1 − β</th>"
            "<th>observed outside</th><th>95 % Wilson CI</th></tr>" + "".join(rows) + "</table>"
            "<p>Bins without constraints are left out.</p>")


CSS = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #eee; } td:first-child { text-align: left; }
.wide { overflow-x: auto; }
img { display: block; max-width: 100%; margin: 0.5em 0 1em; }
.na { color: #777; font-style: italic; } .err { color: #b00; } .ok { color: #070; }
h2 { border-bottom: 2px solid #ccc; padding-bottom: 0.2em; margin-top: 2em; }
"""


def scenario_section(s, runs, args, campaign_dir):
    name, law, methods = s["scenario"], s["size_law"], s["methods"]
    label = name + (f" ({law})" if law else "")
    names = [m["method"] for m in methods]
    mine = None if runs is None else [r for r in runs if r["scenario"] == name and (law is None or r["size_law"] == law)]
    seeds = f"{s['seeds']} seeds" + (f" from {s['first_seed']}" if s["first_seed"] is not None else "")
    varied = f", scenario varied per seed ({esc(s['vary_file'])})" if s["vary_file"] else ""
    out = [f"<h2>{esc(label)}</h2><p>{seeds}{varied}; methods: {esc(', '.join(names))}.</p>",
           "<h3>Methods</h3>", methods_table(methods)]
    if any(m["other"] for m in methods):
        out += ["<h4>Further figures</h4>", by_key_table(methods, "other")]
    out.append("<h3>J_sim per method</h3>")
    if mine:
        out.append(img(png(fig_j_box(label, methods, mine)), f"{label} J_sim box plot"))
    else:
        out.append(na("per-run J_sim (runs.jsonl)"))
        out.append(img(png(fig_j_intervals(label, methods)), f"{label} J_sim intervals"))
    out += ["<h3>Rates</h3>", img(png(fig_rates(label, methods)), f"{label} rates")]
    out.append("<h3>Paired differences</h3>")
    if any(m.get("paired_vs") for m in methods):
        out += [paired_table(methods), img(png(fig_paired(label, methods)), f"{label} paired differences")]
    else:
        out.append(na("paired differences (paired_vs)"))
    out.append("<h3>The paper's claims</h3>")
    out.append(claims_table(s["claims"]) if s["claims"] else na("claims"))
    out.append("<h3>Risk audit: calibration</h3>")
    audited = [m for m in methods if any(b["constraints"] > 0 for b in m.get("risk_audit", []))]
    if audited:
        out += [img(png(fig_calibration(label, methods)), f"{label} calibration"), audit_table(methods)]
        missing = [m["method"] for m in methods if m not in audited]
        if missing:
            out.append(f"<p class='na'>no audited constraint for {esc(', '.join(missing))}</p>")
    else:
        out.append(na("risk audit (risk_audit)"))
    out.append("<h3>Criticality</h3>")
    keys = sorted({k for r in (mine or []) for k, v in r["criticality"].items()
                   if any(_is_number(x) for x in (v if isinstance(v, list) else [v]))})
    has_table = any(m.get("criticality") for m in methods)
    if has_table:
        out.append(by_key_table(methods, "criticality"))
    if keys:
        out.append(img(png(fig_criticality(label, names, mine, keys)), f"{label} criticality distributions"))
    elif has_table:
        out.append(na("per-run criticality distributions (runs.jsonl criticality)"))
    else:
        out.append(na("criticality measures"))
    out.append("<h3>Worst run per method (most collisions, then violation steps, then highest J_sim)</h3>")
    if not mine:
        out.append(na("per-run summaries (runs.jsonl), needed to find the worst run"))
    elif args.no_worst:
        out.append("<p class='na'>not rendered (--no-worst)</p>")
    else:
        out.append(worst_section(args.sim, mine, name, names, args.scenario_files, campaign_dir))
    return "".join(out)


def render(campaign_dir, args):
    scenarios = read_campaign(os.path.join(campaign_dir, "campaign.json"))
    runs = read_runs(os.path.join(campaign_dir, "runs.jsonl"))
    body = [f"<h1>bftsmpc campaign report</h1><p>{esc(os.path.abspath(campaign_dir))}: "
            f"{len(scenarios)} scenario(s); "
            + (f"{len(runs)} runs in runs.jsonl" if runs is not None else f"runs.jsonl {NOT_IN_CAMPAIGN}")
            + ". Intervals are 95 %: J_sim by bootstrap, rates by Wilson, paired differences by bootstrap of the "
              "per-seed differences (docs/report.md).</p>"]
    body += [scenario_section(s, runs, args, campaign_dir) for s in scenarios]
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>bftsmpc campaign report</title>"
            f"<style>{CSS}</style></head><body>" + "".join(body) + "</body></html>\n")


def parse_overrides(items):
    out = {}
    for it in items:
        name, sep, path = it.partition("=")
        if not sep or not name or not path:
            raise InputError(f"--scenario {it!r}: expected NAME=FILE")
        out[name] = path
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="campaign directory with campaign.json (and runs.jsonl)")
    ap.add_argument("--out", default=None, help="output file (default DIR/report.html)")
    ap.add_argument("--sim", default=os.path.join(REPO, "build", "bin", "bftsmpc-sim"),
                    help="bftsmpc-sim used to re-run the worst runs (default: the checkout's build/bin)")
    ap.add_argument("--scenario", action="append", default=[], metavar="NAME=FILE", dest="scenario_list",
                    help="scenario file of scenario NAME for the re-runs (default: the run's scenario_file, "
                         "else the built-in NAME)")
    ap.add_argument("--no-worst", action="store_true", help="do not re-run and draw the worst runs")
    a = ap.parse_args(argv)
    try:
        a.scenario_files = parse_overrides(a.scenario_list)
        if not a.no_worst and not os.access(a.sim, os.X_OK):
            raise InputError(f"--sim {a.sim}: not an executable (build it: cmake --build build --target bftsmpc-sim, "
                             "or pass --no-worst)")
        page = render(a.dir, a)
    except InputError as e:
        print(f"report: {e}", file=sys.stderr)
        return 2
    out = a.out or os.path.join(a.dir, "report.html")
    with open(out, "w") as f:
        f.write(page)
    print(f"report: wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

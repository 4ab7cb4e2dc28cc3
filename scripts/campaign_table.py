#!/usr/bin/python3
"""Markdown tables of a campaign's results (README / docs/BENCHMARKS.md), from DIR/campaign.json.

    /usr/bin/python3 scripts/campaign_table.py DIR [--vs inverse_plausibility]

Per scenario and size law: J_sim mean with its bootstrap interval, the paired difference against
--vs on the same seeds, collision and violation rates with Wilson intervals (runs with at least one
collision / violation step), collision steps split EV-moving / EV-standing, and the claims
("holds in k of n", Wilson interval). Layout of campaign.json: docs/campaign.md.
"""
import argparse
import json
import os
import sys


def interval(ci, fmt="{:.1f}"):
    if ci is None or any(v is None for v in ci):
        return "–"
    return "[" + fmt.format(ci[0]) + ", " + fmt.format(ci[1]) + "]"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--vs", default="inverse_plausibility")
    a = ap.parse_args()
    path = os.path.join(a.dir, "campaign.json")
    try:
        with open(path) as f:
            c = json.load(f)
    except (OSError, ValueError) as e:
        sys.exit(f"campaign_table: {path}: {e}")
    for s in c["scenarios"]:
        print(f"{s['scenario']} ({s['size_law']}, {s['seeds']} seeds from {s['first_seed']}):\n")
        print(f"| method | J_sim mean [95 % CI] | ΔJ vs {a.vs} [95 % CI] | collision rate [95 % CI] |"
              " collision steps moving / standing | violation rate [95 % CI] | degraded steps |")
        print("|---|---|---|---|---|---|---|")
        for m in s["methods"]:
            j = m["j_sim"]
            pv = m["paired_vs"].get(a.vs)
            dj = "–" if pv is None else f"{pv['mean_diff']:.1f} {interval(pv['ci95'])}"
            cr, vr = m["collision_rate"], m["violation_rate"]
            deg = m["degraded_steps"]
            deg_s = f"{deg['total']:.0f} (in {deg['runs_with']} runs)"
            print(f"| {m['method']} | {j['mean']:.1f} {interval(j['ci95'])} | {dj} | "
                  f"{cr['runs_with']}/{m['runs']} {interval(cr['ci95'], '{:.3f}')} | "
                  f"{m['collisions_ev_moving']['steps']} / {m['collisions_ev_standing']['steps']} | "
                  f"{vr['runs_with']}/{m['runs']} {interval(vr['ci95'], '{:.3f}')} | {deg_s} |")
        claims = s.get("claims") or []
        if claims:
            print("\n| claim | holds in | 95 % CI |")
            print("|---|---|---|")
            for cl in claims:
                print(f"| {cl['claim']} | {cl['holds']} of {cl['of']} | {interval(cl['ci95'], '{:.2f}')} |")
        print()


if __name__ == "__main__":
    main()

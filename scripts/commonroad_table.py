#!/usr/bin/env python3
"""The docs/commonroad.md results table from `compare` outputs.

Usage: scripts/commonroad_table.py DIR...   (each DIR holds a comparison.json, as written by
`bftsmpc-sim compare FILE.xml --out DIR` or `bftsmpc compare FILE.xml --out DIR`)
Prints one Markdown row per (file, method): steps, goal, J_sim, collisions, safety violations,
degraded steps.
"""
import json
import sys


def goal_text(g):
    if g is None:
        return "no goal"
    if g["reached"]:
        return "yes, t = %.1f s, %.2f m/s" % (g["time_s"], g["speed_mps"])
    return "no (end %.2f m/s)" % g["speed_mps"]


def main(dirs):
    print("| file | method | steps | goal reached | J_sim | collisions | violations | degraded |")
    print("|---|---|---:|---|---:|---:|---:|---:|")
    for d in dirs:
        with open(d + "/comparison.json") as f:
            c = json.load(f)
        for r in c["runs"]:
            if r.get("status", "completed") != "completed":
                print("| %s | %s | | %s: %s | | | | |" % (c["scenario"], r.get("method", "?"), r.get("status"), r.get("reason", "")))
                continue
            print("| %s | %s | %d | %s | %.1f | %d | %d | %d |" % (
                c["scenario"], r["method"], r["steps"], goal_text(r.get("goal")), r["j_sim"] if r["j_sim"] is not None else float("nan"),
                r["collisions"], r["safety_violations"], r["degraded_steps"]))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])

#!/usr/bin/python3
"""Benchmark of the DDS services (a program, not a test): runs `bftsmpc run` repeatedly and reports
the step latency broken into DDS hops and solve time, and the wall time of whole runs.

Usage: bench_services.py [--bin build/bin] [--scenario highway] [--method inverse_plausibility]
                         [--repeats 5] [--domain-base 30]
Every figure comes from the runs' summary.json (docs/services.md, "Latency breakdown").
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import tempfile
import time

MODES = {
    "fastdds": ["--transport", "fastdds"],
    "cyclonedds": ["--transport", "cyclonedds"],
    "mixed": ["--transport", "fastdds", "--transport-of", "fusion=cyclonedds", "--transport-of", "planner=cyclonedds"],
}
HOPS = ["scenario_to_opinion", "opinion_to_risk", "risk_to_solve_start", "solve", "command_to_scenario"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin", default=os.path.join(os.path.dirname(__file__), "..", "..", "build", "bin"))
    ap.add_argument("--scenario", default="highway")
    ap.add_argument("--method", default="inverse_plausibility")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--domain-base", type=int, default=30)
    ap.add_argument("--sim-steps", type=int, default=0,
                    help="run a copy of the scenario file with simulation.steps replaced (e.g. 100 = 20 s at 0.2 s)")
    a = ap.parse_args()
    exe = os.path.join(a.bin, "bftsmpc")
    tmp_scenario = None
    if a.sim_steps:
        src = a.scenario if os.path.isfile(a.scenario) else os.path.join(a.bin, "..", "..", "scenarios", a.scenario + ".yaml")
        if not os.path.isfile(src):
            src = os.path.join(os.path.dirname(__file__), "..", "..", "scenarios", a.scenario + ".yaml")
        text = open(src).read()
        head, sep, tail = text.partition("simulation:")
        tail = re.sub(r"(\n\s+steps:\s*)\d+", lambda m: m.group(1) + str(a.sim_steps), tail, count=1)
        tmp_scenario = tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False)
        tmp_scenario.write(head + sep + tail)
        tmp_scenario.close()
        a.scenario = tmp_scenario.name
    print(f"scenario {a.scenario}{' (' + str(a.sim_steps) + ' steps)' if a.sim_steps else ''}, method {a.method}, {a.repeats} runs per transport; medians over runs of the "
          "per-run medians (ms) unless noted")
    print(f"{'transport':<11} {'steps':>5} {'wall_s':>7} {'wall_max':>8} {'ready_s':>7} {'lat_md':>7} {'lat_p99':>8} "
          f"{'ovh_md':>7} {'ovh_p99':>8} " + " ".join(f"{h[:12]:>12}" for h in HOPS))
    domain = a.domain_base
    for mode, args in MODES.items():
        rows = []
        for r in range(a.repeats):
            with tempfile.TemporaryDirectory() as d:
                t0 = time.monotonic()
                p = subprocess.run([exe, "run", a.scenario, "--method", a.method, "--no-plots", "--out", d,
                                    "--domain", str(domain)] + args, capture_output=True, text=True)
                outer = time.monotonic() - t0
                domain = a.domain_base + (domain - a.domain_base + 1) % 10
                if p.returncode != 0:
                    print(f"{mode}: run failed:\n{p.stdout}\n{p.stderr}")
                    continue
                s = json.load(open(os.path.join(d, "summary.json")))
                s["outer_wall_s"] = outer
                rows.append(s)
        if not rows:
            continue
        md = lambda xs: statistics.median(xs)
        wall = [r["outer_wall_s"] for r in rows]
        print(f"{mode:<11} {rows[0]['steps']:5d} {md(wall):7.2f} {max(wall):8.2f} {md([r['startup_wait_s'] for r in rows]):7.2f} "
              f"{md([r['step_latency_ms']['median'] for r in rows]):7.2f} "
              f"{md([r['step_latency_ms']['p99'] for r in rows]):8.2f} "
              f"{md([r['dds_overhead_ms']['median'] for r in rows]):7.2f} "
              f"{md([r['dds_overhead_ms']['p99'] for r in rows]):8.2f} " +
              " ".join(f"{md([r['latency_breakdown_ms'][h]['median'] for r in rows]):12.3f}" for h in HOPS))


if __name__ == "__main__":
    main()

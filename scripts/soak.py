#!/usr/bin/env python3
"""Real-time soak of the highway loop (issue 14, item 5; docs/BENCHMARKS.md, "Soak").

Starts bftsmpc-fusion, bftsmpc-belief and bftsmpc-planner ONCE and plays the highway scenario
over and over in real time (bftsmpc-scenario --realtime, a new run id per run) on the same
long-lived services until --minutes have passed. Every --sample-s seconds it reads VmRSS and the
CPU ticks of each service from /proc/PID/{status,stat}; every run's step latency (median, p99,
max), reused commands and status come from its summary.json. At the end it prints, per service,
the RSS of the first and the last sample and a least-squares slope, and the p99 step latency of
the first and the last runs — flat memory and flat latency are what the soak shows.

    scripts/soak.py --build build --minutes 10 --domain 19 --out out/soak

Writes OUT/samples.csv (time, service, rss_kb, cpu_s), OUT/load.csv (time, 1-min load average),
OUT/runs.csv (one line per run) and
OUT/soak.json (the summary printed). A benchmark, not a test: run it by hand, it takes --minutes.
"""
import argparse
import csv
import json
import os
import signal
import subprocess
import sys
import threading
import time

SERVICES = [("perception_fusion", "bftsmpc-fusion", "fusion.yaml"),
            ("belief", "bftsmpc-belief", "belief.yaml"),
            ("planner", "bftsmpc-planner", "planner.yaml")]
TICK = os.sysconf("SC_CLK_TCK")


def rss_kb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return 0


def cpu_s(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK  # utime + stime


def load1():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def slope(xs, ys):
    n = len(xs)
    if n < 2:
        return 0.0
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--domain", type=int, default=19)
    ap.add_argument("--transport", default="fastdds")
    ap.add_argument("--scenario", default="highway")
    ap.add_argument("--sample-s", type=float, default=5.0)
    ap.add_argument("--out", default="out/soak")
    ap.add_argument("--lockstep", action="store_true",
                    help="play the runs in lockstep (as fast as the services answer) instead of real time")
    a = ap.parse_args()
    repo = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    bindir = os.path.join(os.path.abspath(a.build), "bin")
    cfg = os.path.join(repo, "deploy", "config")
    os.makedirs(a.out, exist_ok=True)
    common = ["--domain", str(a.domain), "--transport", a.transport, "--log-level", "warn"]
    procs = {}
    for name, exe, conf in SERVICES:
        log = open(os.path.join(a.out, name + ".log"), "w")
        procs[name] = subprocess.Popen([os.path.join(bindir, exe), "--config", os.path.join(cfg, conf)] + common,
                                       stdout=log, stderr=subprocess.STDOUT)
    samples, loads, stop = [], [], threading.Event()
    t0 = time.monotonic()

    def sampler():
        while not stop.is_set():
            t = time.monotonic() - t0
            for name, p in procs.items():
                if p.poll() is None:
                    samples.append((round(t, 1), name, rss_kb(p.pid), round(cpu_s(p.pid), 2)))
            loads.append((round(t, 1), load1()))
            stop.wait(a.sample_s)

    th = threading.Thread(target=sampler)
    th.start()
    runs = []
    run_id = 1000
    try:
        while time.monotonic() - t0 < a.minutes * 60.0:
            run_id += 1
            out = os.path.join(a.out, f"run-{run_id}")
            start = time.monotonic() - t0
            rc = subprocess.call([os.path.join(bindir, "bftsmpc-scenario"), "--config", os.path.join(cfg, "scenario.yaml"),
                                  "--scenario", a.scenario] + ([] if a.lockstep else ["--realtime"]) + ["--run-id", str(run_id), "--out", out,
                                  "--no-plots"] + common,
                                 stdout=subprocess.DEVNULL, stderr=open(os.path.join(out + ".log"), "w"))
            try:
                with open(os.path.join(out, "summary.json")) as f:
                    s = json.load(f)
            except (OSError, ValueError):
                s = {}
            lat = s.get("step_latency_ms", {})
            runs.append({"run_id": run_id, "start_s": round(start, 1), "exit": rc, "status": s.get("status", "?"),
                         "steps": s.get("steps", 0), "lat_median_ms": lat.get("median"), "lat_p99_ms": lat.get("p99"),
                         "lat_max_ms": lat.get("max"), "reused_commands": s.get("reused_commands")})
            print(json.dumps(runs[-1]), flush=True)
            dead = [n for n, p in procs.items() if p.poll() is not None]
            if dead:
                print("service(s) exited during the soak: " + ", ".join(dead), file=sys.stderr)
                break
    finally:
        stop.set()
        th.join()
        for p in procs.values():
            if p.poll() is None:
                p.send_signal(signal.SIGTERM)
        for p in procs.values():
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
    with open(os.path.join(a.out, "samples.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "service", "rss_kb", "cpu_s"])
        w.writerows(samples)
    with open(os.path.join(a.out, "load.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["t_s", "load1"])
        w.writerows(loads)
    with open(os.path.join(a.out, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(runs[0].keys()) if runs else ["run_id"])
        w.writeheader()
        w.writerows(runs)
    report = {"minutes": round((time.monotonic() - t0) / 60.0, 2), "runs": len(runs),
              "load_average_1min": {"min": min(l for _, l in loads), "max": max(l for _, l in loads)} if loads else {},
              "completed": sum(1 for r in runs if r["status"] == "completed"),
              "services_alive_to_the_end": all(p.returncode in (0,) for p in procs.values()), "rss": {}, "latency": {}}
    # Memory: skip the first minute (start-up, first run's allocations), then first/last/slope.
    for name in procs:
        pts = [(t, r) for t, n, r, _ in samples if n == name]
        late = [(t, r) for t, r in pts if t >= 60.0] or pts
        cpu = [c for _, n, _, c in samples if n == name]
        report["rss"][name] = {"first_kb": pts[0][1] if pts else None, "after_1min_kb": late[0][1] if late else None,
                               "last_kb": late[-1][1] if late else None, "max_kb": max(r for _, r in pts) if pts else None,
                               "slope_kb_per_min": round(60.0 * slope([t for t, _ in late], [r for _, r in late]), 1),
                               "cpu_s": cpu[-1] if cpu else None}
    p99 = [r["lat_p99_ms"] for r in runs if r["lat_p99_ms"] is not None]
    k = max(1, len(p99) // 5)
    if p99:
        report["latency"] = {"p99_ms_first_runs": sorted(p99[:k])[k // 2], "p99_ms_last_runs": sorted(p99[-k:])[k // 2],
                             "p99_ms_max_run": max(p99), "runs_in_each_group": k,
                             "p99_slope_ms_per_run": round(slope(list(range(len(p99))), p99), 4)}
    with open(os.path.join(a.out, "soak.json"), "w") as f:
        json.dump(report, f, indent=2)
    print(json.dumps(report, indent=2))
    return 0 if runs and report["completed"] == len(runs) and report["services_alive_to_the_end"] else 1


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/python3
"""A dense scene end to end at 5 Hz with N fusion and N belief shards (a benchmark, not a test;
docs/BENCHMARKS.md "Sharded fusion and belief"). Runs `bftsmpc run SCENE --realtime
--fusion-shards N --belief-shards N` REPEATS times per N, the shard counts interleaved (one
repeat of every N, then the next), and prints per N the medians over the runs of each run's
step latency p50 and p99 (summary.json `step_latency_ms`), the reused commands, and the CPU
seconds of each process (`service_cpu_s`, `scenario_cpu_s`: user + system, whole process life),
with the load average (`/proc/loadavg`) at the start and end of each N's runs.

    /usr/bin/python3 scripts/gen_dense_highway.py --tps 50 --steps 50 > /tmp/dense_highway_50.yaml
    /usr/bin/python3 services/launcher/bench_shards_e2e.py --bin build/bin --scene /tmp/dense_highway_50.yaml \\
        --shards 1 2 4 --repeats 5 --domain 28
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile


def load():
    with open("/proc/loadavg") as f:
        return float(f.read().split()[0])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--scene", required=True)
    ap.add_argument("--shards", type=int, nargs="+", default=[1, 2, 4])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--domain", type=int, default=28)
    ap.add_argument("--transport", default="fastdds")
    a = ap.parse_args()
    runs = {n: [] for n in a.shards}
    loads = {n: [] for n in a.shards}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(a.repeats):
            for n in a.shards:
                out = f"{tmp}/run-{n}-{r}"
                loads[n].append(load())
                p = subprocess.run([f"{a.bin}/bftsmpc", "run", a.scene, "--realtime", "--no-plots", "--domain",
                                    str(a.domain), "--transport", a.transport, "--fusion-shards", str(n),
                                    "--belief-shards", str(n), "--out", out],
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                with open(f"{out}/summary.json") as f:
                    s = json.load(f)
                if p.returncode != 0 or not s.get("completed"):
                    sys.exit(f"{n} shards, repeat {r}: failed: {s.get('reason')}\n{p.stderr[-2000:]}")
                runs[n].append(s)
                loads[n].append(load())
    med = statistics.median
    print(f"| shards (fusion + belief) | runs | step latency p50 ms (median of runs) | p99 ms (median) | p99 ms (max) "
          f"| reused commands (median) | CPU s scenario | CPU s per fusion shard | CPU s per belief shard | CPU s planner "
          f"| load (1 min) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n in a.shards:
        rs = runs[n]
        cpu = lambda pre: med([med([v for k, v in s["service_cpu_s"].items() if k.startswith(pre)]) for s in rs])
        print(f"| {n} + {n} | {len(rs)} | {med([s['step_latency_ms']['median'] for s in rs]):.2f} "
              f"| {med([s['step_latency_ms']['p99'] for s in rs]):.2f} | {max(s['step_latency_ms']['p99'] for s in rs):.2f} "
              f"| {med([s.get('reused_commands', 0) for s in rs])} | {med([s['scenario_cpu_s'] for s in rs]):.2f} "
              f"| {cpu('fusion'):.2f} | {cpu('belief'):.2f} | {cpu('planner'):.2f} "
              f"| {min(loads[n]):.1f}–{max(loads[n]):.1f} |")


if __name__ == "__main__":
    main()

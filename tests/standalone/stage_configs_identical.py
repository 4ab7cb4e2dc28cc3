#!/usr/bin/env python3
"""Standalone.StageConfigsIdenticalAcrossScenarios: a stage service's config is not per scenario.

    stage_configs_identical.py --bin-dir build/bin --domain N --work-root DIR
                               [--scenarios highway,intersection]

Runs `bftsmpc run S --no-plots --out DIR/S --domain N` for each scenario, one after the other
(same domain, so the domain lines agree too), and compares OUT/config/{fusion,belief,planner}.yaml
byte for byte between the runs. Both runs must complete (exit 0). On a difference it prints a
unified diff. Exit code 0 on pass, 1 on failure.
"""

import argparse
import difflib
import os
import shutil
import subprocess
import sys
import time

STAGE_CONFIGS = ["fusion.yaml", "belief.yaml", "planner.yaml"]


def log(msg):
    print(f"[stage-configs {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--domain", required=True, type=int)
    ap.add_argument("--work-root", required=True)
    ap.add_argument("--scenarios", default="highway,intersection")
    ap.add_argument("--timeout-s", type=float, default=300.0, help="per run")
    a = ap.parse_args()
    t0 = time.monotonic()
    launcher = os.path.join(os.path.abspath(a.bin_dir), "bftsmpc")
    if not os.access(launcher, os.X_OK):
        print(f"FAILED: {launcher} not found: build all targets first")
        return 1
    scenarios = a.scenarios.split(",")
    if len(scenarios) < 2:
        print("FAILED: give at least two scenarios")
        return 1
    work = os.path.join(os.path.abspath(a.work_root), "stage-configs-" + "-".join(scenarios))
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    env = {k: v for k, v in os.environ.items() if not k.startswith(("BFTSMPC_", "FASTRTPS_", "CYCLONEDDS_"))}
    problems = []
    for s in scenarios:
        out = os.path.join(work, s)
        cmd = [launcher, "run", s, "--no-plots", "--out", out, "--domain", str(a.domain)]
        log("running " + " ".join(cmd))
        logf = os.path.join(work, s + ".log")
        with open(logf, "w") as lf:
            p = subprocess.Popen(cmd, stdout=lf, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, cwd=work, env=env)
            try:
                rc = p.wait(timeout=a.timeout_s)
            except subprocess.TimeoutExpired:
                p.terminate()  # the launcher stops its services on SIGTERM
                try:
                    p.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
                rc = None
        if rc != 0:
            with open(logf, errors="replace") as f:
                last = "".join("    " + l for l in f.readlines()[-10:])
            problems.append((f"bftsmpc run {s} did not finish within {a.timeout_s} s" if rc is None else
                             f"bftsmpc run {s} failed (exit code {rc})") + f"; its output ends with:\n{last}")

    first = scenarios[0]
    for name in STAGE_CONFIGS:
        texts = {}
        for s in scenarios:
            path = os.path.join(work, s, "config", name)
            try:
                with open(path, "rb") as f:
                    texts[s] = f.read()
            except OSError as e:
                problems.append(f"{path}: {e.strerror}")
        if len(texts) != len(scenarios):
            continue
        for s in scenarios[1:]:
            if texts[s] != texts[first]:
                diff = difflib.unified_diff(texts[first].decode(errors="replace").splitlines(),
                                            texts[s].decode(errors="replace").splitlines(),
                                            f"{first}/config/{name}", f"{s}/config/{name}", lineterm="")
                problems.append(f"config/{name} differs between {first} and {s}:\n"
                                + "\n".join("    " + l for l in diff))
            else:
                log(f"config/{name}: identical for {first} and {s} ({len(texts[s])} bytes)")
    wall = time.monotonic() - t0
    if problems:
        print(f"Standalone.StageConfigsIdenticalAcrossScenarios: FAILED after {wall:.1f} s (outputs in {work})")
        for pr in problems:
            print("  - " + pr)
        return 1
    print(f"Standalone.StageConfigsIdenticalAcrossScenarios: PASSED in {wall:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""Standalone.StageServicesOpenNoScenarioFile: the stage services read no scenario file.

    stage_file_opens.py --bin-dir build/bin --source-dir . --domain N --work-root DIR
                        [--scenario highway]

Runs `bftsmpc run SCENARIO --no-plots --out DIR --domain N` under
`strace -f -ff -y -e trace=execve,clone,clone3,fork,vfork,open,openat,openat2` and attributes
every traced thread to the program it runs (its last execve, else its creator's program when it
was cloned). Fails when a process running bftsmpc-fusion, bftsmpc-belief or bftsmpc-planner
opened (or tried to open) anything in a directory the services search for built-in scenarios
(the repository's scenarios/, BIN/../share/bftsmpc/scenarios), or any *.yaml / *.yml other than
its own --config file. The
player (bftsmpc-scenario) and the launcher may open what they like.

Positive controls, so that a broken trace cannot pass: each of the three stage programs must be
seen starting, and each must be seen opening its own config; the run must complete (exit 0).
Exit code 0 on pass, 1 on failure.
"""

import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import time

STAGES = ["bftsmpc-fusion", "bftsmpc-belief", "bftsmpc-planner"]
OPEN_CALLS = ("open", "openat", "openat2")


def log(msg):
    print(f"[stage-file-opens {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def unescape(s):
    """strace's quoting of a plain path: only \\" and \\\\ are escaped."""
    return re.sub(r"\\(.)", r"\1", s)


# One traced syscall per line with -ff (no interleaving): NAME(ARGS) = RESULT
LINE = re.compile(r"^(?P<call>\w+)\((?P<args>.*)\)\s+=\s+(?P<ret>.*)$")
QUOTED = re.compile(r'"((?:[^"\\]|\\.)*)"')
FD_PATH = re.compile(r"^(-?\d+)<(.*)>")


class Thread:
    def __init__(self, tid):
        self.tid = tid
        self.events = []  # (kind, data) in order: ("exec", (path, argv)), ("clone", (child, is_thread)), ("open", ...)


def parse_trace(prefix):
    threads = {}
    for path in glob.glob(prefix + ".*"):
        tid = int(path.rsplit(".", 1)[1])
        t = threads[tid] = Thread(tid)
        with open(path, errors="replace") as f:
            for raw in f:
                m = LINE.match(raw.rstrip("\n"))
                if not m:
                    continue  # signals, exits, "+++ exited" lines
                call, args, ret = m.group("call"), m.group("args"), m.group("ret")
                if call == "execve":
                    if not ret.startswith("0"):
                        continue  # a failed PATH lookup, not a new program
                    q = QUOTED.findall(args)
                    argv_part = args[args.find("[") + 1:args.find("]")] if "[" in args else ""
                    argv = [unescape(x) for x in QUOTED.findall(argv_part)]
                    t.events.append(("exec", (unescape(q[0]) if q else "?", argv)))
                elif call in ("clone", "clone3", "fork", "vfork"):
                    r = FD_PATH.match(ret) or re.match(r"^(-?\d+)", ret)
                    child = int(r.group(1)) if r else -1
                    if child > 0:
                        t.events.append(("clone", (child, "CLONE_THREAD" in args)))
                elif call in OPEN_CALLS:
                    q = QUOTED.findall(args)
                    if not q:
                        continue
                    name = unescape(q[0])
                    dirfd = FD_PATH.match(args)  # -y: openat(5</some/dir>, "x", ...)
                    base = dirfd.group(2) if dirfd and not name.startswith("/") else None
                    r = FD_PATH.match(ret)
                    opened = r.group(2) if r and int(r.group(1)) >= 0 else None
                    t.events.append(("open", (name, base, opened, ret)))
    return threads


def attribute(threads):
    """For every open event: (tid, program path, program argv, open data)."""
    parent_of = {}  # child tid -> (parent tid, index of the clone event in the parent)
    for t in threads.values():
        for i, (kind, data) in enumerate(t.events):
            if kind == "clone":
                parent_of[data[0]] = (t.tid, i)

    def program_at(tid, index, depth=0):
        t = threads.get(tid)
        if t is not None:
            for kind, data in reversed(t.events[:index]):
                if kind == "exec":
                    return data
        if tid in parent_of and depth < 1000:
            ptid, pidx = parent_of[tid]
            return program_at(ptid, pidx, depth + 1)
        return ("?", [])

    out = []
    for t in threads.values():
        for i, (kind, data) in enumerate(t.events):
            if kind == "open":
                prog, argv = program_at(t.tid, i)
                out.append((t.tid, prog, argv, data))
    return out


def config_of(argv):
    for i, a in enumerate(argv):
        if a == "--config" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--config="):
            return a.split("=", 1)[1]
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--domain", required=True, type=int)
    ap.add_argument("--work-root", required=True)
    ap.add_argument("--scenario", default="highway")
    ap.add_argument("--timeout-s", type=float, default=400.0)
    a = ap.parse_args()
    t0 = time.monotonic()

    strace = shutil.which("strace")
    if strace is None:
        print("FAILED: strace not found (scripts/install_deps.sh installs it)")
        return 1
    launcher = os.path.join(os.path.abspath(a.bin_dir), "bftsmpc")
    if not os.access(launcher, os.X_OK):
        print(f"FAILED: {launcher} not found: build all targets first")
        return 1
    bin_dir = os.path.abspath(a.bin_dir)
    # Where the services look for built-in scenarios (libs/service paths.cpp scenario_search_dirs).
    scenario_dirs = sorted({os.path.realpath(d) for d in (os.path.join(a.source_dir, "scenarios"),
                                                          os.path.join(bin_dir, "..", "..", "scenarios"),
                                                          os.path.join(bin_dir, "..", "share", "bftsmpc", "scenarios"))})
    work = os.path.join(os.path.abspath(a.work_root), f"stage-file-opens-{a.scenario}")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(os.path.join(work, "trace"))
    prefix = os.path.join(work, "trace", "t")
    out = os.path.join(work, "out")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("BFTSMPC_", "FASTRTPS_", "CYCLONEDDS_"))}
    cmd = [strace, "-f", "-ff", "-qq", "-y", "-s", "4096", "--seccomp-bpf",
           "-e", "trace=execve,clone,clone3,fork,vfork,open,openat,openat2", "-o", prefix,
           launcher, "run", a.scenario, "--no-plots", "--out", out, "--domain", str(a.domain)]
    log("running " + " ".join(cmd))
    with open(os.path.join(work, "launcher.log"), "w") as lf:
        p = subprocess.Popen(cmd, stdout=lf, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, cwd=work, env=env)
        try:
            rc = p.wait(timeout=a.timeout_s)
        except subprocess.TimeoutExpired:
            p.terminate()  # strace passes SIGTERM on to the launcher, which stops its services
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
            rc = None
    problems = []
    if rc != 0:
        with open(os.path.join(work, "launcher.log"), errors="replace") as f:
            last = "".join("    " + l for l in f.readlines()[-12:])
        problems.append(("the traced run did not finish within the timeout" if rc is None else
                         f"the traced run failed (exit code {rc})") + f"; launcher log ends with:\n{last}")

    opens = attribute(parse_trace(prefix))
    seen = {s: False for s in STAGES}
    own_config_opened = {s: False for s in STAGES}
    violations = []
    for tid, prog, argv, (name, base, opened, ret) in opens:
        exe = os.path.basename(prog)
        if exe not in STAGES:
            continue
        seen[exe] = True
        path = opened or os.path.normpath(os.path.join(base or work, name))
        real = os.path.realpath(path)
        own = config_of(argv)
        own_real = os.path.realpath(os.path.join(work, own)) if own else None
        if own_real and real == own_real:
            own_config_opened[exe] = True
            continue
        bad = (any(real == d or real.startswith(d + os.sep) for d in scenario_dirs)
               or real.endswith((".yaml", ".yml")))
        if bad:
            violations.append(f"{exe} (tid {tid}) opened {name!r} -> {real} = {ret}")
    for s in STAGES:
        if not seen[s]:
            problems.append(f"the trace shows no open by {s}: it did not start, or tracing failed")
        elif not own_config_opened[s]:
            problems.append(f"the trace does not show {s} opening its own --config file (tracing broken?)")
    if violations:
        problems.append(f"{len(violations)} open(s) of scenario or foreign YAML files by stage services:\n"
                        + "\n".join("    " + v for v in violations[:30]))
    wall = time.monotonic() - t0
    log(f"{len(opens)} traced opens; stage services seen: {sum(seen.values())}/3")
    if problems:
        print(f"Standalone.StageServicesOpenNoScenarioFile: FAILED after {wall:.1f} s (trace in {work}/trace)")
        for pr in problems:
            print("  - " + pr)
        return 1
    print(f"Standalone.StageServicesOpenNoScenarioFile: PASSED in {wall:.1f} s: no stage service opened a scenario "
          "file or another YAML file than its own config")
    return 0


if __name__ == "__main__":
    sys.exit(main())

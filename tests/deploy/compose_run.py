#!/usr/bin/env python3
"""Compose: the deployment of deploy/ brought up on a real container engine, checked against
the host's `bftsmpc run`.

    compose_run.py --bin-dir build/bin --source-dir . --compose-file deploy/docker-compose.yml
                   --backend fastdds|cyclonedds --domain N --work-root DIR [--scenario highway]
                   [--method inverse_plausibility] [--timeout-s 600]

Steps (docs/deploy.md, "The compose test"):
  1. the base image FROM debian:12 (deploy/base_image.sh: reused from podman's storage, else
     debootstrap of the configured Debian mirror, minutes);
  2. the image, stage `prebuilt` of deploy/Dockerfile: the runtime libraries and this build's
     executables (no compile in the image), from a small context staged under the work dir;
  3. in private network, mount and /dev/shm namespaces (nothing else on the machine shares the
     DDS domain, neither over the network nor over shared memory): the host's reference
     `bftsmpc run SCENARIO`; `podman system service` on a socket of its own (started here,
     stopped by its pid), `docker-compose up -d` against it, a wait (condition and deadline) for
     the player's container to exit, `docker-compose stop -t 2` and `down -t 2`.

Pass criteria: the player completed the run; its summary equals the reference's on every metric
key (kMetricKeys of tests/services/in_process_reference.hpp) and its per-step commands (record.jsonl)
equal the reference's; every stage container exited 0 on SIGTERM within the 2 s of `stop -t 2`;
`down` left no container. Anything that cannot be set up (not root, a tool missing, the engine
not starting) is a failure with the reason, never a skip. Containers, the network and the
engine are removed or stopped on every path. Exit code 0 on pass, 1 on failure.
"""

import argparse
import http.client
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "multihost"))
from multihost_run import Failure, die_with_parent, e2e_metric_keys, run, wait_until  # noqa: E402

IMAGE = "localhost/bftsmpc:ci-prebuilt"
PROJECT_PREFIX = "bftsmpcci"
STAGES = ["fusion", "belief", "planner"]
SERVICES = STAGES + ["player"]
EXECUTABLES = ["bftsmpc-scenario", "bftsmpc-fusion", "bftsmpc-belief", "bftsmpc-planner", "libpardiso.so"]
TOOLS = ["podman", "docker-compose", "unshare", "mount", "ip", "debootstrap"]


def log(msg):
    print(f"[compose {time.strftime('%H:%M:%S')}] {msg}", flush=True)


class Timer:
    """Wall time of the named steps, printed at the end (docs/BENCHMARKS.md quotes them)."""

    def __init__(self):
        self.steps = []

    def step(self, name, fn):
        t = time.monotonic()
        try:
            return fn()
        finally:
            self.steps.append((name, time.monotonic() - t))

    def text(self):
        return ", ".join(f"{n} {s:.1f} s" for n, s in self.steps)


def engine_env(source_dir):
    env = dict(os.environ)
    env["CONTAINERS_CONF"] = os.path.join(source_dir, "deploy", "podman", "containers.conf")
    return env


def _run_env(cmd, env, check=True, timeout=60):
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout, env=env)
    except FileNotFoundError:
        raise Failure(f"cannot run {cmd[0]}: not found (scripts/install_deps.sh installs it)")
    except subprocess.TimeoutExpired:
        raise Failure(f"{' '.join(cmd)} did not finish within {timeout} s")
    if check and p.returncode != 0:
        raise Failure(f"{' '.join(cmd)} failed ({p.returncode}): {p.stdout.strip()[-2000:]}")
    return p


def project_containers(env, project):
    """[(service, state, exit code, name)] of the project's containers, from podman's storage."""
    p = _run_env(["podman", "ps", "-a", "--filter", f"label=com.docker.compose.project={project}",
                  "--format", "json"], env)
    rows = []
    for c in json.loads(p.stdout or "[]"):
        labels = c.get("Labels") or {}
        rows.append((labels.get("com.docker.compose.service", "?"), c.get("State", "?"), c.get("ExitCode"),
                     (c.get("Names") or ["?"])[0]))
    return rows


def sweep_stale(env):
    """Removes containers of earlier runs whose script was killed (its pid is in the project name)."""
    p = _run_env(["podman", "ps", "-a", "--format", "{{.ID}} {{index .Labels \"com.docker.compose.project\"}}"],
                 env, check=False)
    for line in p.stdout.splitlines():
        parts = line.split()
        if len(parts) == 2 and parts[1].startswith(PROJECT_PREFIX):
            pid = parts[1][len(PROJECT_PREFIX):]
            if pid.isdigit() and not os.path.exists(f"/proc/{pid}"):
                log(f"removing container {parts[0]} left by a killed run (project {parts[1]})")
                _run_env(["podman", "rm", "-f", parts[0]], env, check=False)


def image_id(env, image):
    """The id of a tagged image, empty if there is none."""
    p = _run_env(["podman", "image", "inspect", "--format", "{{.Id}}", image], env, check=False)
    return p.stdout.strip() if p.returncode == 0 else ""


def stage_context(bin_dir, source_dir, ctx):
    """The build context of stage `prebuilt`: the Dockerfile's inputs only (a few MB, not build/)."""
    shutil.rmtree(ctx, ignore_errors=True)
    os.makedirs(os.path.join(ctx, "deploy"))
    os.makedirs(os.path.join(ctx, "build", "bin"))
    for f in ("Dockerfile", "runtime-packages.txt"):
        shutil.copy2(os.path.join(source_dir, "deploy", f), os.path.join(ctx, "deploy", f))
    shutil.copytree(os.path.join(source_dir, "scenarios"), os.path.join(ctx, "scenarios"))
    for e in EXECUTABLES:
        src = os.path.join(bin_dir, e)
        if not os.path.isfile(src):
            raise Failure(f"{src} not found: build the service targets first")
        shutil.copy2(src, os.path.join(ctx, "build", "bin", e))


def read_record_commands(path):
    """[(k, command)] of the step records of a record.jsonl."""
    out = []
    with open(path) as f:
        for line in f:
            r = json.loads(line)
            if r.get("type") == "step":
                out.append((r.get("k"), r.get("command")))
    return out


def compare_runs(ref_dir, got_dir, keys):
    """The differences between two run directories (summary keys, per-step commands)."""
    problems = []
    with open(os.path.join(ref_dir, "summary.json")) as f:
        want = json.load(f)
    path = os.path.join(got_dir, "summary.json")
    if not os.path.isfile(path):
        return [f"the player wrote no {path}"]
    with open(path) as f:
        got = json.load(f)
    if not got.get("completed", False):
        return [f"the compose run did not complete: {got.get('reason', got.get('status'))}"]
    for k in keys:
        if k not in want:
            problems.append(f"the reference summary lacks key {k}")
        elif got.get(k) != want[k]:
            problems.append(f"summary key {k}: compose {json.dumps(got.get(k))} != host {json.dumps(want[k])}")
    cw = read_record_commands(os.path.join(ref_dir, "record.jsonl"))
    cg = read_record_commands(os.path.join(got_dir, "record.jsonl"))
    if len(cw) != len(cg):
        problems.append(f"record.jsonl: {len(cg)} steps in compose, {len(cw)} on the host")
    for (kw, w), (kg, g) in zip(cw, cg):
        if (kw, w) != (kg, g):
            problems.append(f"record.jsonl step {kw}: compose command {json.dumps(g)} != host {json.dumps(w)}")
            break
    if not problems:
        log(f"compose run equals the host run on {len(keys)} summary keys and {len(cw)} per-step commands "
            f"(j_sim {got['j_sim']}, collisions {got['collisions']}, min distance {got['min_distance_m']:.3f} m)")
    return problems


class UnixHTTPConnection(http.client.HTTPConnection):
    def __init__(self, path, timeout=2.0):
        super().__init__("localhost", timeout=timeout)
        self.path = path

    def connect(self):
        s = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        s.settimeout(self.timeout)
        s.connect(self.path)
        self.sock = s


def engine_answers(sock_path):
    try:
        c = UnixHTTPConnection(sock_path)
        c.request("GET", "/_ping")
        ok = c.getresponse().read().strip() == b"OK"
        c.close()
        return ok
    except OSError:
        return False


def work_variant(a):
    """host (docker-compose.yml) or bridge (docker-compose.bridge.yml)."""
    return os.path.basename(a.compose_file)[:-len(".yml")].replace("docker-compose", "").strip(".") or "host"


def work_dir(a):
    """WORK_ROOT/compose-VARIANT-BACKEND."""
    return os.path.join(os.path.abspath(a.work_root), f"compose-{work_variant(a)}-{a.backend}")


# ---------------------------------------------------------------------------------------------
# Outside the namespaces: checks, base image, image build; then this script again, inside.

def outer(a):
    t0 = time.monotonic()
    timer = Timer()
    source_dir = os.path.abspath(a.source_dir)
    bin_dir = os.path.abspath(a.bin_dir)
    compose_file = os.path.abspath(a.compose_file)
    work = work_dir(a)
    env = engine_env(source_dir)
    problems = []
    inner = None

    def on_signal(sig, _frame):
        raise Failure(f"interrupted by {signal.Signals(sig).name}")
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, on_signal)

    try:
        if os.geteuid() != 0:
            raise Failure("needs root (rootful podman, namespaces, mounts); run the test as root")
        for tool in TOOLS:
            if shutil.which(tool) is None:
                raise Failure(f"'{tool}' not found: scripts/install_deps.sh installs the container packages")
        if not os.path.isfile(compose_file):
            raise Failure(f"compose file {compose_file} not found")
        if e2e_metric_keys(source_dir) is None:
            raise Failure("kMetricKeys not found in tests/services/in_process_reference.hpp: nothing to compare")
        shutil.rmtree(work, ignore_errors=True)
        os.makedirs(work)
        sweep_stale(env)

        def base():
            p = _run_env([os.path.join(source_dir, "deploy", "base_image.sh")], env, timeout=600)
            log(p.stdout.strip().splitlines()[-1] if p.stdout.strip() else "base image ready")
        timer.step("base image", base)

        def build():
            ctx = os.path.join(work, "context")
            stage_context(bin_dir, source_dir, ctx)
            # --network host: apt inside the build reaches the Debian archive; layers are cached
            # in podman's storage, so a rebuild with unchanged executables takes seconds.
            before = image_id(env, IMAGE)
            _run_env(["podman", "build", "--network", "host", "--target", "prebuilt", "-f",
                      os.path.join(ctx, "deploy", "Dockerfile"), "-t", IMAGE, ctx], env, timeout=900)
            if before and before != image_id(env, IMAGE):
                # The image of an earlier build (other executables): untagged now, 260 MB each.
                _run_env(["podman", "rmi", before], env, check=False)
            log(f"image {IMAGE} built (stage prebuilt of deploy/Dockerfile, executables of {bin_dir})")
        timer.step("image build", build)

        cmd = ["unshare", "--net", "--mount", "--propagation", "private", "--",
               sys.executable, os.path.abspath(__file__), "--inside"] + a.argv
        log("entering private network, mount and /dev/shm namespaces")
        deadline = t0 + a.timeout_s
        inner = subprocess.Popen(cmd, env=env, preexec_fn=die_with_parent)
        try:
            rc = inner.wait(timeout=max(1.0, deadline - time.monotonic()))
        except subprocess.TimeoutExpired:
            raise Failure(f"the deployment did not finish within {a.timeout_s} s of the test's start")
        if rc != 0:
            problems.append(f"the deployment check failed (exit code {rc}); see its messages above")
    except Failure as e:
        problems.append(str(e))
    except Exception as e:  # a bug in this script: still clean up and report it
        problems.append(f"{type(e).__name__}: {e}")
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)
        if inner is not None and inner.poll() is None:
            inner.send_signal(signal.SIGTERM)  # the inner part cleans up what it started
            try:
                inner.wait(timeout=60)
            except subprocess.TimeoutExpired:
                inner.kill()
                inner.wait()
                sweep_stale(env)

    wall = time.monotonic() - t0
    name = f"Compose {os.path.basename(compose_file)} {a.backend}"
    if problems:
        print(f"{name}: FAILED after {wall:.1f} s ({timer.text()}); files in {work}", flush=True)
        for p in problems:
            print("  - " + p, flush=True)
        return 1
    print(f"{name}: PASSED in {wall:.1f} s ({timer.text()})", flush=True)
    return 0


# ---------------------------------------------------------------------------------------------
# Inside the namespaces: engine, reference run, compose up, wait, compare, stop, down.

def inner(a):
    timer = Timer()
    source_dir = os.path.abspath(a.source_dir)
    bin_dir = os.path.abspath(a.bin_dir)
    compose_file = os.path.abspath(a.compose_file)
    work = work_dir(a)
    env = engine_env(source_dir)
    project = f"{PROJECT_PREFIX}{os.getpid()}"
    sock = a.socket or os.path.join(work, "podman.sock")
    problems = []
    engine = None
    engine_log = None
    up_started = False

    def on_signal(sig, _frame):
        raise Failure(f"interrupted by {signal.Signals(sig).name}")
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, on_signal)

    compose_env = dict(env)
    for k in list(compose_env):
        if k.startswith(("BFTSMPC_", "FASTRTPS_", "FASTDDS_", "CYCLONEDDS_", "ROS_", "DOCKER_", "COMPOSE_")):
            del compose_env[k]
    out_dir = os.path.join(work, "out")
    # A random run id unless given, as `bftsmpc run` picks one: the stages serve only it.
    run_id = a.run_id or 1 + secrets.randbelow(0xFFFFFFFE)
    compose_env.update({"DOCKER_HOST": f"unix://{sock}", "BFTSMPC_IMAGE": IMAGE, "BFTSMPC_OUT": out_dir,
                        "BFTSMPC_TRANSPORT": a.backend, "BFTSMPC_DOMAIN_ID": str(a.domain),
                        "BFTSMPC_RUN_ID": str(run_id), "BFTSMPC_SCENARIO": a.scenario,
                        "BFTSMPC_METHOD": a.method, "COMPOSE_HTTP_TIMEOUT": "120"})
    compose = ["docker-compose", "-p", project, "-f", compose_file]

    try:
        # Loopback with multicast (the only interface here) and a private /dev/shm.
        run(["ip", "link", "set", "lo", "up"])
        run(["ip", "link", "set", "lo", "multicast", "on"])
        run(["ip", "route", "add", "224.0.0.0/4", "dev", "lo"])
        run(["mount", "-t", "tmpfs", "-o", "size=256m,mode=1777", "bftsmpc-shm", "/dev/shm"])

        def start_engine():
            nonlocal engine, engine_log
            if os.path.exists(sock):
                os.unlink(sock)
            engine_log = open(os.path.join(work, "podman-service.log"), "w")
            engine = subprocess.Popen(["podman", "system", "service", "--time=0", f"unix://{sock}"], env=env,
                                      stdout=engine_log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                      preexec_fn=die_with_parent)
            log(f"podman system service started (pid {engine.pid}) on {sock}")

            def ready():
                if engine.poll() is not None:
                    engine_log.flush()
                    with open(engine_log.name, errors="replace") as f:
                        raise Failure(f"the container engine (podman system service) exited with code "
                                      f"{engine.returncode} before answering; its log:\n{f.read()[-2000:]}")
                return engine_answers(sock)
            wait_until(f"the container engine answering on {sock}", ready, 30)
        timer.step("engine start", start_engine)

        def reference():
            ref = os.path.join(work, "host")
            cmd = [os.path.join(bin_dir, "bftsmpc"), "run", a.scenario, "--method", a.method, "--transport",
                   a.backend, "--domain", str(a.domain), "--no-plots", "--out", ref]
            log("host reference: " + " ".join(cmd[1:]))
            _run_env(cmd, {k: v for k, v in compose_env.items() if not k.startswith("BFTSMPC_")}, timeout=300)
            return ref
        ref_dir = timer.step("host run", reference)

        os.makedirs(out_dir)
        os.chmod(out_dir, 0o777)  # the containers' uid 1000 writes here

        def up():
            nonlocal up_started
            up_started = True
            _run_env(compose + ["up", "-d", "--no-build"], compose_env, timeout=180)
            log(f"up: project {project}, run id {run_id}, {a.backend}, domain {a.domain}")
        timer.step("up", up)

        def wait_player():
            def done():
                rows = project_containers(env, project)
                early = [r for r in rows if r[0] in STAGES and r[1] != "running"]
                if early:
                    raise Failure("; ".join(f"stage {s} is {st} (exit code {c}) during the run; its log ends with:\n"
                                            f"{logs_of(compose, compose_env, s)}" for s, st, c, _ in early))
                return any(r[0] == "player" and r[1] == "exited" for r in rows)
            wait_until("the player's container exiting", done, a.run_timeout_s, interval_s=0.2)
            code = [r[2] for r in project_containers(env, project) if r[0] == "player"][0]
            log(f"player exited with code {code}")
            if code != 0:
                problems.append(f"the player exited with code {code}; its log ends with:\n"
                                f"{logs_of(compose, compose_env, 'player')}")
        timer.step("run", wait_player)

        problems.extend(compare_runs(ref_dir, out_dir, e2e_metric_keys(source_dir)))
        problems.extend(check_shared_memory(env, project, work_variant(a), a.backend))

        def stop():
            t_stop = time.time()
            _run_env(compose + ["stop", "-t", "2"] + STAGES, compose_env, timeout=60)
            took = []
            for s, st, code, name in project_containers(env, project):
                if s not in STAGES:
                    continue
                if code != 0:
                    problems.append(f"stage {s} ({name}) ended with code {code} on SIGTERM (137: it was killed "
                                    f"after the 2 s of stop -t 2); its log ends with:\n{logs_of(compose, compose_env, s)}")
                took.append(f"{s} {signal_to_exit_s(env, name)}")
            log(f"stop -t 2 took {time.time() - t_stop:.1f} s; SIGTERM to exit: " + ", ".join(took))
        timer.step("stop", stop)

        def down():
            _run_env(compose + ["down", "-t", "2"], compose_env, timeout=60)
            left = project_containers(env, project)
            if left:
                problems.append(f"containers left after down: {[r[3] for r in left]}")
        timer.step("down", down)
        up_started = False
    except Failure as e:
        problems.append(str(e))
    except Exception as e:
        problems.append(f"{type(e).__name__}: {e}")
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)
        if up_started:
            log("taking the deployment down after a failure")
            if engine is not None and engine.poll() is None:
                _run_env(compose + ["down", "-t", "2"], compose_env, check=False, timeout=60)
            for row in project_containers(env, project):
                _run_env(["podman", "rm", "-f", row[3]], env, check=False)
            for n in _run_env(["podman", "network", "ls", "--format", "{{.Name}}"], env, check=False).stdout.split():
                if n.startswith(project):
                    _run_env(["podman", "network", "rm", "-f", n], env, check=False)
        if engine is not None:
            if engine.poll() is None:
                engine.send_signal(signal.SIGTERM)
                try:
                    engine.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    engine.kill()
                    engine.wait()
            log(f"podman system service (pid {engine.pid}) stopped")
        if engine_log is not None:
            engine_log.close()

    log("steps: " + timer.text())
    for p in problems:
        print("  - " + p, flush=True)
    return 1 if problems else 0


def signal_to_exit_s(env, name):
    """'0.05 s': from the service's log line 'signal 15' to the container's exit (podman's
    FinishedAt), both UTC times of day; '?' if either is missing."""
    p = _run_env(["podman", "inspect", "--format", "{{.State.FinishedAt}}", name], env, check=False)
    m = re.search(r" (\d\d):(\d\d):(\d\d(?:\.\d+)?) \+0000", p.stdout)
    logs = _run_env(["podman", "logs", name], env, check=False).stdout
    g = re.findall(r"^\[(\d\d):(\d\d):(\d\d\.\d+)\] .*signal 15", logs, re.M)
    if not m or not g:
        return "?"
    day = lambda h, mi, sec: int(h) * 3600 + int(mi) * 60 + float(sec)  # noqa: E731
    return f"{day(*m.groups()) - day(*g[-1]):.2f} s"


def check_shared_memory(env, project, variant, backend):
    """Host variant, Fast DDS: the containers (uid 1000) created Fast DDS shared-memory files in
    the engine's /dev/shm (ipc: host), so data went through shared memory. Bridge variant: no
    container has a file in its own /dev/shm (UDP only)."""
    if variant == "host":
        if backend != "fastdds":
            log("host variant, Cyclone DDS: no shared-memory transport configured, nothing to check")
            return []
        files = [f for f in os.listdir("/dev/shm") if os.stat(os.path.join("/dev/shm", f)).st_uid == 1000]
        if not any(f.startswith("fastrtps_") for f in files):
            return [f"host variant: no Fast DDS shared-memory file of uid 1000 in /dev/shm ({sorted(files)[:4]}): "
                    "the containers did not share the host's IPC namespace or ran as different users"]
        log(f"host variant: {len(files)} shared-memory files of the containers' uid 1000 in /dev/shm")
        return []
    problems = []
    for s, state, _, name in project_containers(env, project):
        if state != "running":
            continue
        p = _run_env(["podman", "exec", name, "ls", "-A", "/dev/shm"], env, check=False)
        if p.returncode != 0:
            problems.append(f"cannot list /dev/shm in {name}: {p.stdout.strip()}")
        elif p.stdout.split():
            problems.append(f"bridge variant: {s} has shared-memory files {p.stdout.split()[:4]}: the UDP-only "
                            "transport profile was not applied")
    if not problems:
        log("bridge variant: no shared-memory file in any stage container")
    return problems


def logs_of(compose, env, service, lines=15):
    p = _run_env(compose + ["logs", "--no-color", "--tail", str(lines), service], env, check=False)
    return "".join("    " + l + "\n" for l in p.stdout.splitlines()[-lines:])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--inside", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--compose-file", required=True)
    ap.add_argument("--backend", required=True, choices=["fastdds", "cyclonedds"])
    ap.add_argument("--domain", required=True, type=int)
    ap.add_argument("--work-root", required=True)
    ap.add_argument("--scenario", default="highway")
    ap.add_argument("--method", default="inverse_plausibility")
    ap.add_argument("--timeout-s", type=float, default=600.0, help="the whole test must end within this")
    ap.add_argument("--run-id", type=int, default=0, help="the run id (default: a random one, printed)")
    ap.add_argument("--socket", default="", help="the engine's socket (default WORK/podman.sock)")
    ap.add_argument("--run-timeout-s", type=float, default=240.0, help="the player must exit within this of up")
    argv = [x for x in sys.argv[1:] if x != "--inside"]
    a = ap.parse_args()
    a.argv = argv
    return inner(a) if a.inside else outer(a)


if __name__ == "__main__":
    sys.exit(main())

#!/usr/bin/env python3
"""MultiHost: the four services on four "hosts" (network namespaces) joined by a bridge.

    multihost_run.py --bin-dir build/bin --source-dir . --backend fastdds|cyclonedds --domain N
                     --work-root DIR [--scenario highway] [--method inverse_plausibility]
                     [--stage-files hidden|visible] [--timeout-s 300]

What it builds (every name carries this process's pid, so two runs can overlap):
  * a hub namespace holding the bridge br0 (STP and multicast snooping off);
  * one namespace per service (scenario player, fusion, belief, planner), each with `lo` up and
    one veth (`eth0`, 10.77.0.11-14/24) whose peer is a port of br0, plus a multicast route
    (224.0.0.0/4 via eth0) so that SPDP multicast discovery crosses the bridge;
  * each service runs from its own empty working directory holding only its own service config
    (the format the launcher writes); only the player's directory holds the scenario file;
  * each service runs in its own mount namespace with a private, empty /dev/shm, so that no
    shared-memory path exists between them; Fast DDS gets an XML profile with the UDPv4
    transport only (builtin transports off), Cyclone DDS a CYCLONEDDS_URI naming eth0;
  * with --stage-files hidden (the default) the stage services also see an empty tmpfs over the
    repository's scenarios/ directory and over the player's directory: they must run from what
    the player publishes alone.

Pass criteria: the player completes the run; the summary equals the in-process run
(bftsmpc-sim) on every metric key; every stage service exits 0 on SIGTERM; every veth carried
traffic both ways; no process created a shared-memory file. Anything that cannot be set up
(not root, no `ip`/`unshare`, namespaces refused) is a failure with the reason, never a skip.
Exit code 0 on pass, 1 on failure.
"""

import argparse
import ctypes
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

# The summary keys tests/services/in_process_reference.hpp (kMetricKeys) compares with the in-process run.
METRIC_KEYS = ["scenario", "method", "seed", "steps", "j_sim", "collisions", "collisions_ev_moving",
               "collisions_ev_standing", "safety_violations",
               "min_safety_value", "min_distance_m", "mean_speed_mps", "progress_m", "min_speed_mps",
               "tp_collisions", "tp_safety_violations", "degraded_steps", "status_counts",
               "overtake_time_s"]

SERVICES = ["scenario", "fusion", "belief", "planner"]
STAGES = ["fusion", "belief", "planner"]
SUBNET = "10.77.0"
HOST_OF = {"scenario": 11, "fusion": 12, "belief": 13, "planner": 14}
NS_PREFIX = "bmh"  # bftsmpc multihost
PR_SET_PDEATHSIG = 1


class Failure(Exception):
    """A failed check or a set-up step that could not be done; the message is the reason."""


def log(msg):
    print(f"[multihost {time.strftime('%H:%M:%S')}] {msg}", flush=True)


def run(cmd, check=True, timeout=30):
    """Runs a short command; raises Failure with its output when it fails and `check`."""
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=timeout)
    except FileNotFoundError:
        raise Failure(f"cannot run {cmd[0]}: not found (scripts/install_deps.sh installs it)")
    except subprocess.TimeoutExpired:
        raise Failure(f"{' '.join(cmd)} did not finish within {timeout} s")
    if check and p.returncode != 0:
        raise Failure(f"{' '.join(cmd)} failed ({p.returncode}): {p.stdout.strip()}")
    return p


def wait_until(what, predicate, timeout_s, interval_s=0.05):
    """Polls `predicate` until it is true; Failure naming `what` after `timeout_s`."""
    deadline = time.monotonic() + timeout_s
    while True:
        if predicate():
            return
        if time.monotonic() >= deadline:
            raise Failure(f"{what}: not reached within {timeout_s} s")
        time.sleep(interval_s)


def pid_alive(pid):
    try:
        os.kill(pid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True


def die_with_parent():
    """preexec_fn: the child (and what it execs) gets SIGKILL if this script dies, even by SIGKILL."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)


def tail(path, lines=15):
    try:
        with open(path, errors="replace") as f:
            return "".join("    " + l for l in f.readlines()[-lines:])
    except OSError as e:
        return f"    (cannot read {path}: {e})\n"


class Network:
    """The hub namespace with the bridge and one namespace per service."""

    def __init__(self, tag):
        self.tag = tag
        self.hub = f"{tag}-hub"
        self.ns = {s: f"{tag}-{s}" for s in SERVICES}
        self.created = []

    @staticmethod
    def sweep_stale():
        """Deletes namespaces of earlier runs whose script was killed (its pid is in the name)."""
        p = run(["ip", "netns", "list"], check=False)
        for line in p.stdout.splitlines():
            m = re.match(rf"^({NS_PREFIX}(\d+)[a-z]-\S+)", line)
            if m and not pid_alive(int(m.group(2))):
                log(f"removing namespace {m.group(1)} left by a killed run (pid {m.group(2)})")
                run(["ip", "netns", "del", m.group(1)], check=False)

    def add_ns(self, name):
        p = run(["ip", "netns", "add", name], check=False)
        if p.returncode != 0:
            raise Failure(f"cannot create network namespace {name}: {p.stdout.strip()} "
                          "(needs root / CAP_SYS_ADMIN and a kernel with network namespaces)")
        self.created.append(name)

    def create(self):
        self.add_ns(self.hub)
        run(["ip", "-n", self.hub, "link", "set", "lo", "up"])
        run(["ip", "-n", self.hub, "link", "add", "br0", "type", "bridge", "stp_state", "0", "mcast_snooping", "0"])
        run(["ip", "-n", self.hub, "link", "set", "br0", "up"])
        for s in SERVICES:
            ns = self.ns[s]
            self.add_ns(ns)
            port = self.port(s)
            # Created inside the hub, the peer moved straight into the service's namespace: no
            # interface ever appears in the root namespace.
            run(["ip", "-n", self.hub, "link", "add", port, "type", "veth", "peer", "name", "eth0", "netns", ns])
            run(["ip", "-n", self.hub, "link", "set", port, "master", "br0"])
            run(["ip", "-n", self.hub, "link", "set", port, "up"])
            run(["ip", "-n", ns, "link", "set", "lo", "up"])
            run(["ip", "-n", ns, "addr", "add", f"{self.address(s)}/24", "dev", "eth0"])
            run(["ip", "-n", ns, "link", "set", "eth0", "up"])
            run(["ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", "eth0"])
        # A DDS participant started before its interface is operational may never discover its
        # peers: wait until every veth end is UP and every bridge port forwards.
        def all_up():
            for s in SERVICES:
                if "state UP" not in run(["ip", "-n", self.ns[s], "-o", "link", "show", "eth0"]).stdout:
                    return False
                d = run(["ip", "-n", self.hub, "-d", "-o", "link", "show", self.port(s)]).stdout
                if "state UP" not in d or "state forwarding" not in d:
                    return False
            return True
        wait_until("every veth UP and every bridge port forwarding", all_up, 15)

    @staticmethod
    def port(s):
        return "v-" + s[:8]

    @staticmethod
    def address(s):
        return f"{SUBNET}.{HOST_OF[s]}"

    def port_bytes(self, s):
        """(rx, tx) bytes of the service's bridge port, seen from the hub."""
        p = run(["ip", "-n", self.hub, "-j", "-s", "link", "show", "dev", self.port(s)])
        try:
            st = json.loads(p.stdout)[0]["stats64"]
            return int(st["rx"]["bytes"]), int(st["tx"]["bytes"])
        except (ValueError, KeyError, IndexError) as e:
            raise Failure(f"cannot read the counters of {self.port(s)} ({e}): {p.stdout.strip()}")

    def destroy(self):
        # Deleting a namespace deletes the veth ends in it, and with them their peers.
        for name in reversed(self.created):
            p = run(["ip", "netns", "del", name], check=False)
            if p.returncode != 0:
                log(f"WARNING: could not delete namespace {name}: {p.stdout.strip()}")
        self.created = []


def fastdds_profile(address):
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<!-- UDPv4 on {address} only: the builtin transports (shared memory + UDPv4) are off. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>udp_only</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>{address}</address></interfaceWhiteList>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="bftsmpc_udp_only" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>udp_only</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
  <!-- Data-sharing delivery (a DataWriter/DataReader QoS, also through /dev/shm) off too. -->
  <data_writer profile_name="bftsmpc_no_data_sharing_writer" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
  </data_writer>
  <data_reader profile_name="bftsmpc_no_data_sharing_reader" is_default_profile="true">
    <qos><data_sharing><kind>OFF</kind></data_sharing></qos>
  </data_reader>
</profiles>
"""


CYCLONE_URI = ("<CycloneDDS><Domain Id=\"any\"><General><Interfaces>"
               "<NetworkInterface name=\"eth0\" multicast=\"true\"/>"
               "</Interfaces></General></Domain></CycloneDDS>")


def service_block(domain, backend):
    # The `service:` block services/launcher/main.cpp (Session::service_block) writes.
    return (f"service:\n  domain_id: {domain}\n  transport: {backend}\n  log_level: info\n"
            "  heartbeat_period_s: 0.5\n")


def stage_body(s):
    # The per-service sections services/launcher/main.cpp (Session::start_services) writes.
    return {"fusion": "fusion:\n  max_pending_steps: 16\n",
            "belief": "belief:\n  method: from_run\n",
            "planner": "planner:\n  size_law: from_run\n  deadline_s: 0.2\n  max_pending_steps: 16\n  solver: {}\n"}[s]


def player_body(scenario_file, method):
    # The scenario section the launcher writes (Session::run_one), lockstep, no plots.
    return (f"scenario:\n  scenario: {scenario_file}\n  method: {method}\n  seed: -1\n  mode: lockstep\n"
            "  step_timeout_s: 10.0\n  startup_timeout_s: 30.0\n  record: true\n  plots: false\n")


class Services:
    """The four service processes, each: ip netns exec NS unshare --mount ... exec BINARY."""

    def __init__(self):
        self.procs = {}  # service -> Popen (its pid is the service's own pid after the execs)
        self.logs = {}

    def start(self, s, netns, workdir, argv, env, hide, log_path):
        # `ip netns exec` and `unshare` exec (no fork), and the shell execs the service: the pid
        # Popen returns is the service's. Mounts stay inside the private mount namespace.
        mounts = ["mount -t tmpfs -o size=16m,mode=1777 bftsmpc-shm /dev/shm"]
        for d in hide:
            mounts.append(f"mount -t tmpfs -o size=1m,mode=0555 bftsmpc-hidden '{d}'")
        script = " && ".join(mounts + [f"cd '{workdir}'", 'exec "$@"'])
        cmd = ["ip", "netns", "exec", netns, "unshare", "--mount", "--propagation", "private", "--",
               "/bin/sh", "-c", script, "sh"] + argv
        out = open(log_path, "w")
        try:
            self.procs[s] = subprocess.Popen(cmd, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                             env=env, preexec_fn=die_with_parent)
        finally:
            out.close()
        self.logs[s] = log_path
        log(f"started {s} (pid {self.procs[s].pid}) in {netns}, cwd {workdir}")

    def exited_early(self, names):
        return [s for s in names if s in self.procs and self.procs[s].poll() is not None]

    def stop(self, s, grace_s=15):
        """SIGTERM by pid, then SIGKILL after `grace_s`; returns the exit status (negative: signal)."""
        p = self.procs.get(s)
        if p is None:
            return None
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
            try:
                p.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                log(f"{s} (pid {p.pid}) ignored SIGTERM for {grace_s} s: SIGKILL")
                p.kill()
                p.wait(timeout=10)
        return p.returncode

    def stop_all(self):
        for s in list(self.procs):
            if self.procs[s].poll() is None:
                self.procs[s].send_signal(signal.SIGTERM)
        return {s: self.stop(s) for s in list(self.procs)}


def files_seen_by(pid, exe, directory):
    """The entries of `directory` as the live process `pid` sees it (through its own mount
    namespace), once it runs `exe` (before that it is still `ip`/`unshare`/`sh` and sees the
    host's mounts); None otherwise."""
    try:
        if os.path.basename(os.readlink(f"/proc/{pid}/exe")) != os.path.basename(exe):
            return None
        return set(os.listdir(f"/proc/{pid}/root{directory}"))
    except OSError:
        return None


def shm_files(pid, exe):
    return files_seen_by(pid, exe, "/dev/shm")


def e2e_metric_keys(source_dir):
    """kMetricKeys of tests/services/in_process_reference.hpp, or None if it is not found there."""
    try:
        with open(os.path.join(source_dir, "tests", "services", "in_process_reference.hpp")) as f:
            m = re.search(r"kMetricKeys\[\]\s*=\s*\{(.*?)\};", f.read(), re.S)
    except OSError:
        return None
    return re.findall(r'"([^"]+)"', m.group(1)) if m else None


def describe(code):
    if code is None:
        return "not started"
    return f"exit code {code}" if code >= 0 else f"killed by signal {signal.Signals(-code).name}"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin-dir", required=True)
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--backend", required=True, choices=["fastdds", "cyclonedds"])
    ap.add_argument("--domain", required=True, type=int)
    ap.add_argument("--work-root", required=True, help="a fresh DIR/multihost-<scenario>-<backend> per run")
    ap.add_argument("--scenario", default="highway")
    ap.add_argument("--method", default="inverse_plausibility")
    ap.add_argument("--stage-files", default="hidden", choices=["hidden", "visible"],
                    help="hidden (default): the stages cannot see scenarios/ nor the player's directory")
    ap.add_argument("--timeout-s", type=float, default=300.0, help="the player's run must end within this")
    a = ap.parse_args()

    t0 = time.monotonic()
    bin_dir = os.path.abspath(a.bin_dir)
    source_dir = os.path.abspath(a.source_dir)
    scenario_src = os.path.join(source_dir, "scenarios", a.scenario + ".yaml")
    work = os.path.join(os.path.abspath(a.work_root), f"multihost-{a.scenario}-{a.backend}")
    tag = f"{NS_PREFIX}{os.getpid()}{a.backend[0]}"
    net = Network(tag)
    svcs = Services()
    problems = []

    def on_signal(sig, _frame):
        raise Failure(f"interrupted by {signal.Signals(sig).name}")
    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, on_signal)

    try:
        # --- preconditions: fail with the reason, never skip
        if os.geteuid() != 0:
            raise Failure("needs root (network namespaces, bridge, mounts); run the test as root")
        for tool in ("ip", "unshare", "mount"):
            if shutil.which(tool) is None:
                raise Failure(f"'{tool}' not found (scripts/install_deps.sh installs iproute2 and util-linux)")
        exes = {s: os.path.join(bin_dir, "bftsmpc-" + s) for s in SERVICES + ["sim"]}
        for s, e in exes.items():
            if not os.access(e, os.X_OK):
                raise Failure(f"{e} not found: build all targets first")
        if not os.path.isfile(scenario_src):
            raise Failure(f"scenario file {scenario_src} not found")
        e2e_keys = e2e_metric_keys(source_dir)
        if e2e_keys is None:
            log("kMetricKeys not found in tests/services/in_process_reference.hpp: using this script's list")
        elif e2e_keys != METRIC_KEYS:
            raise Failure(f"METRIC_KEYS here {METRIC_KEYS} differ from kMetricKeys of tests/services/in_process_reference.hpp "
                          f"{e2e_keys}: update this script")

        shutil.rmtree(work, ignore_errors=True)
        dirs = {s: os.path.join(work, "hosts", s) for s in SERVICES}
        for d in list(dirs.values()) + [os.path.join(work, x) for x in ("logs", "transport", "out", "in_process")]:
            os.makedirs(d)

        # --- the in-process reference
        log(f"in-process reference: bftsmpc-sim {a.scenario} --method {a.method}")
        ref_dir = os.path.join(work, "in_process")
        p = run([exes["sim"], scenario_src, "--method", a.method, "--no-plots", "--out", ref_dir], timeout=240)
        with open(os.path.join(ref_dir, "summary.json")) as f:
            want = json.load(f)

        # --- the network
        Network.sweep_stale()
        log(f"creating namespaces {net.hub} (bridge br0) and {', '.join(net.ns.values())}")
        net.create()

        # --- per-host working directories: the own config only; the player also gets the scenario
        scenario_copy = os.path.join(dirs["scenario"], a.scenario + ".yaml")
        shutil.copyfile(scenario_src, scenario_copy)
        header = "# written by the MultiHost test, in the format the launcher writes\n"
        for s in STAGES:
            with open(os.path.join(dirs[s], s + ".yaml"), "w") as f:
                f.write(header + service_block(a.domain, a.backend) + stage_body(s))
        with open(os.path.join(dirs["scenario"], "scenario.yaml"), "w") as f:
            f.write(header + service_block(a.domain, a.backend) + player_body(a.scenario + ".yaml", a.method))
        for s in SERVICES:
            listing = sorted(os.listdir(dirs[s]))
            log(f"{s}'s working directory holds {listing}")

        base_env = {k: v for k, v in os.environ.items()
                    if not k.startswith(("BFTSMPC_", "FASTRTPS_", "FASTDDS_", "CYCLONEDDS_", "ROS_"))}
        hide = [os.path.join(source_dir, "scenarios"), dirs["scenario"]] if a.stage_files == "hidden" else []
        if hide:
            log("stage services see an empty tmpfs over " + ", ".join(hide))
        out_dir = os.path.join(work, "out")
        for s in STAGES + ["scenario"]:
            env = dict(base_env)
            if a.backend == "fastdds":
                xml = os.path.join(work, "transport", s + ".xml")
                with open(xml, "w") as f:
                    f.write(fastdds_profile(net.address(s)))
                env["FASTRTPS_DEFAULT_PROFILES_FILE"] = xml
            else:
                env["CYCLONEDDS_URI"] = CYCLONE_URI
            argv = [exes[s], "--config", s + ".yaml"]
            if s == "scenario":
                argv += ["--out", out_dir]
            svcs.start(s, net.ns[s], dirs[s], argv, env, hide if s in STAGES else [],
                       os.path.join(work, "logs", s + ".log"))

        # --- wait for the player; a stage that ends early fails the run at once
        shm_seen = {}
        deadline = time.monotonic() + a.timeout_s
        player = svcs.procs["scenario"]
        while player.poll() is None:
            for s, pr in svcs.procs.items():
                files = shm_files(pr.pid, exes[s])
                if files:
                    shm_seen.setdefault(s, set()).update(files)
            early = svcs.exited_early(STAGES)
            if early:
                raise Failure("; ".join(f"{s} ended during the run ({describe(svcs.procs[s].returncode)}); "
                                        f"its log ends with:\n{tail(svcs.logs[s])}" for s in early))
            if time.monotonic() >= deadline:
                raise Failure(f"the player did not finish within {a.timeout_s} s; its log ends with:\n"
                              f"{tail(svcs.logs['scenario'])}")
            try:
                player.wait(timeout=0.5)
            except subprocess.TimeoutExpired:
                pass
        log(f"player finished: {describe(player.returncode)}")
        for s in STAGES:  # the stages are still up: their last view of /dev/shm
            files = shm_files(svcs.procs[s].pid, exes[s])
            if files:
                shm_seen.setdefault(s, set()).update(files)
            for d in hide:  # and the hidden directories really are empty for them
                seen = files_seen_by(svcs.procs[s].pid, exes[s], d)
                if seen is None:
                    problems.append(f"cannot look into {s}'s mount namespace (pid {svcs.procs[s].pid})")
                elif seen:
                    problems.append(f"{s} sees {sorted(seen)[:4]} in {d}, which should be hidden from it")

        summary_path = os.path.join(out_dir, "summary.json")
        got = {}
        if os.path.isfile(summary_path):
            with open(summary_path) as f:
                got = json.load(f)
        if not got.get("completed", False):
            problems.append(f"the run did not complete ({describe(player.returncode)}): "
                            f"{got.get('reason', 'no summary.json')}\n  player log ends with:\n"
                            f"{tail(svcs.logs['scenario'], 4)}")
        else:
            for k in METRIC_KEYS:
                if k not in want:
                    problems.append(f"in-process summary lacks key {k}")
                elif got.get(k) != want[k]:
                    problems.append(f"summary key {k}: multi-host {json.dumps(got.get(k))} != "
                                    f"in-process {json.dumps(want[k])}")
            if not problems:
                log(f"summary equals the in-process run on all {len(METRIC_KEYS)} metric keys "
                    f"(j_sim {got['j_sim']}, steps {got['steps']}, collisions {got['collisions']})")

        # --- stop the stages by pid; each must exit 0
        codes = {s: svcs.stop(s) for s in STAGES}
        for s in STAGES:
            if codes[s] != 0:
                problems.append(f"{s} did not exit cleanly on SIGTERM ({describe(codes[s])}); log ends with:\n"
                                f"{tail(svcs.logs[s])}")

        # --- everything went over the bridge; nothing over shared memory
        for s in SERVICES:
            rx, tx = net.port_bytes(s)
            log(f"bridge port of {s}: {rx} bytes from it, {tx} bytes to it")
            if rx == 0 or tx == 0:
                problems.append(f"no traffic on {s}'s veth (rx {rx}, tx {tx} bytes)")
        for s, files in shm_seen.items():
            why = ("Fast DDS did not apply the UDPv4-only participant profile of FASTRTPS_DEFAULT_PROFILES_FILE, "
                   "so its shared-memory transport is on" if a.backend == "fastdds" else
                   "the shared-memory transport is on")
            problems.append(f"{s} created shared-memory files {sorted(files)[:4]}: {why} (the data still crossed "
                            "the bridge: every process has a private /dev/shm)")
        if not shm_seen:
            log("no process created a shared-memory file")
    except Failure as e:
        problems.append(str(e))
    except Exception as e:  # a bug in this script: still clean up and report it
        problems.append(f"{type(e).__name__}: {e}")
    finally:
        for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
            signal.signal(sig, signal.SIG_IGN)  # finish the clean-up
        left = [s for s, p in svcs.procs.items() if p.poll() is None]
        if left:
            log("stopping " + ", ".join(f"{s} (pid {svcs.procs[s].pid})" for s in left))
            svcs.stop_all()
        net.destroy()

    wall = time.monotonic() - t0
    if problems:
        print(f"MultiHost {a.scenario} {a.backend} (stage files {a.stage_files}): FAILED after {wall:.1f} s; "
              f"logs in {work}/logs", flush=True)
        for p in problems:
            print("  - " + p, flush=True)
        return 1
    print(f"MultiHost {a.scenario} {a.backend} (stage files {a.stage_files}): PASSED in {wall:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

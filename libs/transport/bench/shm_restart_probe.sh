#!/bin/bash
# One trial of the shared-memory restart experiment (docs/services.md, "Shared memory after a
# kill"): a writer with a latched sample; a reader (MODE block: its receive thread busy in a
# callback; idle) is killed with SIGKILL and started again; prints whether and when the second
# reader got the sample (20 s at most) and the shared-memory ports each reader held.
#   libs/transport/bench/shm_restart_probe.sh BUILD_DIR DOMAIN block|idle
# Environment: PROBE_UDP=1 every process UDPv4 only; R2UDP=1 only the second reader;
# CLEAN=1 `fastdds shm clean` between the kill and the restart.
set -u
P=$1/bin/shm_restart_probe; D=$2; M=$3; T=$(mktemp -d)
ports() { ls -l /proc/$1/fd 2>/dev/null | grep -o "fastrtps_port[0-9]*_el" | sort -u | tr '\n' ' '; }
wait_for() { for _ in $(seq 1 $3); do grep -q "$2" "$1" && return 0; sleep 0.05; done; return 1; }
"$P" writer "$D" > "$T/w" 2>&1 & W=$!
"$P" reader "$D" "$M" > "$T/r1" 2>&1 & R1=$!
if [ "$M" = block ]; then wait_for "$T/r1" BLOCKING 200; else wait_for "$T/r1" GOT 200; fi || echo "first reader: no sample"
p1=$(ports $R1)
kill -9 $R1; wait $R1 2>/dev/null
[ -n "${CLEAN:-}" ] && fastdds shm clean > /dev/null 2>&1
if [ -n "${R2UDP:-}" ]; then PROBE_UDP=1 "$P" reader "$D" idle > "$T/r2" 2>&1 & R2=$!
else "$P" reader "$D" idle > "$T/r2" 2>&1 & R2=$!; fi
if wait_for "$T/r2" GOT 400; then r2=$(grep -o 'after [0-9]* ms' "$T/r2" | head -1); else r2="nothing in 20 s"; fi
p2=$(ports $R2)
kill $R2 $W; wait $R2 $W 2>/dev/null
echo "domain $D $M: second reader: $r2; ports: first [$p1] second [$p2]"
rm -rf "$T"

#!/bin/bash
# The Slurm campaign backend's overhead per run against the local backend, A/B in one go on the
# same private single-node cluster (build/bin/slurm_test_cluster, stopped by PID at the end):
# the same campaign REPS times on each backend, alternating, each into a fresh directory; the
# same two cores either way (local: --jobs 2; Slurm: --tasks TASKS of --jobs JOBS
# workers each, --wait). Note: with the kernel's autogroup scheduling (/proc/sys/kernel/sched_autogroup_enabled)
# each Slurm batch task is an autogroup of its own (setsid) and so gets its own share of a loaded machine, while the
# local workers share one: compare TASKS=1 JOBS=2 with local --jobs 2 for the backend's own overhead.
# Prints each wall time, the medians and the overhead per run = (median Slurm − median local) / runs.
# Usage: scripts/bench_slurm_campaign.sh [REPS=5] [SEEDS=8] [SCENARIO=libs/scenario/tests/data/minimal.yaml] [TASKS=2] [JOBS=1]
# Needs: a Release build (cmake --build build --target bftsmpc bftsmpc-sim slurm_test_cluster),
# the Debian packages slurm-wlm and munge, root (the test cluster runs its daemons as root).
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${1:-5}
SEEDS=${2:-8}
SCENARIO=${3:-libs/scenario/tests/data/minimal.yaml}
TASKS=${4:-2}
JOBS=${5:-1}
BIN=$PWD/build/bin
WORK=$(mktemp -d /tmp/bftsmpc-bench-slurm.XXXXXX)
chmod 755 "$WORK"  # munged wants every directory above its socket traversable
coproc CLUSTER { "$BIN/slurm_test_cluster" "$WORK/cluster" 2>&1; }
CLUSTER_PID_SAVED=$CLUSTER_PID
stop_cluster() { eval "exec ${CLUSTER[1]}>&-" 2>/dev/null || true; wait "$CLUSTER_PID_SAVED" 2>/dev/null || true; rm -rf "$WORK"; }
trap stop_cluster EXIT
read -r -t 180 READY <&"${CLUSTER[0]}" || true
case "$READY" in
  SLURM_CONF=*) export "$READY" ;;
  *) echo "the cluster did not start: $READY"; cat <&"${CLUSTER[0]}" || true; exit 1 ;;
esac
runs=$(( SEEDS * 5 ))
now() { date +%s.%N; }
calc() { awk "BEGIN {print $1}"; }
declare -a LOCAL SLURM
for i in $(seq "$REPS"); do
  t0=$(now)
  "$BIN/bftsmpc" campaign "$SCENARIO" --seeds "$SEEDS" --jobs 2 --out "$WORK/local-$i" >/dev/null 2>"$WORK/local-$i.err" \
    || { cat "$WORK/local-$i.err"; exit 1; }
  t1=$(now)
  "$BIN/bftsmpc" campaign "$SCENARIO" --seeds "$SEEDS" --backend slurm --tasks "$TASKS" --jobs "$JOBS" --wait --out "$WORK/slurm-$i" \
    >/dev/null 2>"$WORK/slurm-$i.err" || { cat "$WORK/slurm-$i.err"; exit 1; }
  t2=$(now)
  LOCAL+=("$(calc "$t1 - $t0")"); SLURM+=("$(calc "$t2 - $t1")")
  printf 'rep %d: local %.2f s, slurm %.2f s\n' "$i" "${LOCAL[-1]}" "${SLURM[-1]}"
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
maxof() { printf '%s\n' "$@" | sort -g | tail -1; }
ml=$(median "${LOCAL[@]}"); ms=$(median "${SLURM[@]}")
printf '%d runs (%s, %d seeds x 5 methods), %d repetitions each\n' "$runs" "$(basename "$SCENARIO")" "$SEEDS" "$REPS"
printf 'local --jobs 2: median %.2f s, max %.2f s\n' "$ml" "$(maxof "${LOCAL[@]}")"
printf 'slurm --tasks %d --jobs %d --wait: median %.2f s, max %.2f s\n' "$TASKS" "$JOBS" "$ms" "$(maxof "${SLURM[@]}")"
printf 'overhead: %.2f s per campaign, %.3f s per run\n' "$(calc "$ms - $ml")" "$(calc "($ms - $ml) / $runs")"

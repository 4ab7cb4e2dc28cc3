#!/usr/bin/env bash
# Secured Fast DDS runs over a lossy network: how often a pair of participants never matches
# (the run fails at start-up or at step 0), and whether the player's rejoin heals it
# (docs/security.md "Pairs that never match"; figures in docs/BENCHMARKS.md "Security over a
# lossy network").
#
#   scripts/secure_loss_runs.sh [RUNS] [LOSS_PERCENT] [REJOIN_AFTER_S] [LOSS_FOR_S]
#     RUNS            secured highway runs, one after the other (default 12)
#     LOSS_PERCENT    share of UDP packets dropped on input, 1..99 (default 15)
#     REJOIN_AFTER_S  the launcher's --secure-rejoin-after (default 10; 0: never rejoin)
#     LOSS_FOR_S      drop packets only in the first LOSS_FOR_S seconds of each run (from the
#                     launcher's start), then none: a pair still unmatched after that is stuck,
#                     not slow (default 0: the whole run)
#
# Runs in private network, mount and /dev/shm namespaces it makes (unshare; needs root): loopback
# only, Fast DDS over UDPv4 only (so that every packet crosses the filter), an iptables rule on
# INPUT dropping LOSS_PERCENT % of UDP packets at random. Prints one line per run (ok/FAILED, wall
# time, rejoins, the failure) and a total; exits 0 when every run completed, 1 otherwise.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
runs=${1:-12}
loss=${2:-15}
rejoin=${3:-10}
loss_for=${4:-0}
bin=${BFTSMPC_BIN:-$root/build/bin}
[[ $runs =~ ^[0-9]+$ && $runs -ge 1 ]] || { echo "secure_loss_runs: RUNS '$runs': expected a whole number >= 1" >&2; exit 2; }
[[ $loss =~ ^[0-9]+$ && $loss -ge 1 && $loss -le 99 ]] || { echo "secure_loss_runs: LOSS_PERCENT '$loss': expected 1..99" >&2; exit 2; }
[[ $loss_for =~ ^[0-9]+$ ]] || { echo "secure_loss_runs: LOSS_FOR_S '$loss_for': expected whole seconds" >&2; exit 2; }
[ -x "$bin/bftsmpc" ] || { echo "secure_loss_runs: no $bin/bftsmpc (build first, or set BFTSMPC_BIN)" >&2; exit 2; }
command -v iptables >/dev/null || { echo "secure_loss_runs: iptables not found (apt-get install iptables)" >&2; exit 2; }

if [ -z "${SECURE_LOSS_INSIDE:-}" ]; then
  export SECURE_LOSS_INSIDE=1
  exec unshare --net --mount --propagation private bash -c \
    'ip link set lo up && mount -t tmpfs -o size=1g tmpfs /dev/shm && exec "$@"' secure_loss "$0" "$runs" "$loss" "$rejoin" "$loss_for"
fi

work=$(mktemp -d /tmp/bftsmpc-secure-loss.XXXXXX)
bash "$root/scripts/make_security.sh" "$work/sec" "bftsmpc CA" > "$work/make_security.log" 2>&1
cat > "$work/udp_only.xml" <<'XML'
<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor><transport_id>udp_only</transport_id><type>UDPv4</type></transport_descriptor>
  </transport_descriptors>
  <participant profile_name="udp_only" is_default_profile="true">
    <rtps>
      <userTransports><transport_id>udp_only</transport_id></userTransports>
      <useBuiltinTransports>false</useBuiltinTransports>
    </rtps>
  </participant>
</profiles>
XML
export FASTRTPS_DEFAULT_PROFILES_FILE=$work/udp_only.xml
drop_rule=(INPUT -p udp -m statistic --mode random --probability "$(printf '0.%02d' "$loss")" -j DROP)
window=$([ "$loss_for" -gt 0 ] && echo "in the first $loss_for s of each run" || echo "for the whole run")
echo "secure_loss_runs: $runs secured Fast DDS highway runs, ${loss} % of UDP packets dropped $window, rejoin after ${rejoin} s ($work)"
[ "$loss_for" -eq 0 ] && iptables -A "${drop_rule[@]}"
ok=0
for i in $(seq 1 "$runs"); do
  t0=$SECONDS
  out=$work/run$i
  [ "$loss_for" -gt 0 ] && iptables -A "${drop_rule[@]}"
  "$bin/bftsmpc" run highway --secure "$work/sec" --transport fastdds --domain 20 --out "$out" --no-plots \
    --step-timeout 60 --secure-rejoin-after "$rejoin" > "$work/run$i.log" 2>&1 &
  run_pid=$!
  if [ "$loss_for" -gt 0 ]; then
    sleep "$loss_for"  # a benchmark script, not a test: the window is wall time by design
    iptables -D "${drop_rule[@]}"
  fi
  if wait "$run_pid"; then
    ok=$((ok + 1)); status=ok
  else
    status=FAILED
  fi
  info=$(python3 - "$out/summary.json" <<'PY'
import json, sys
try:
    s = json.load(open(sys.argv[1]))
except (OSError, ValueError) as e:
    print(f"no summary ({e})")
    sys.exit()
print(f"rejoins {s.get('secure_rejoins', '?')}, startup {s.get('startup_wait_s', 0):.1f} s"
      + ("" if s.get("status") == "completed" else f", {s.get('reason', '')[:160]}"))
PY
)
  echo "run $i: $status $((SECONDS - t0)) s, $info"
done
echo "secure_loss_runs: $ok of $runs completed (loss ${loss} % $window, rejoin after ${rejoin} s)"
[ "$ok" -eq "$runs" ]

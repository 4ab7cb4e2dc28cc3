#!/usr/bin/env bash
# Runs one libFuzzer target for CTest (fuzz/CMakeLists.txt):
#   run.sh BINARY CORPUS_DIR WORK_DIR SECONDS [DICT]   a bounded run: new inputs go to WORK_DIR (emptied
#                                                      first), the committed CORPUS_DIR is only read
#   run.sh --once BINARY DIR...                        every file of the DIRs once (regressions)
# Exit status: libFuzzer's (0 = no crash, leak, timeout or sanitizer report).
set -euo pipefail
if [ "${1:-}" = "--once" ]; then
  shift
  bin=$1; shift
  files=()
  for d in "$@"; do
    [ -d "$d" ] || continue
    for f in "$d"/*; do [ -f "$f" ] && files+=("$f"); done
  done
  if [ ${#files[@]} -eq 0 ]; then
    echo "run.sh: no input in $*" >&2
    exit 1
  fi
  echo "run.sh: ${#files[@]} inputs"
  exec "$bin" -runs=1 "${files[@]}"
fi
bin=$1 corpus=$2 work=$3 seconds=$4 dict=${5:-}
[ -d "$corpus" ] || { echo "run.sh: no seed corpus $corpus" >&2; exit 1; }
rm -rf "$work"
mkdir -p "$work"
args=(-seed=1 -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -print_final_stats=1
      -artifact_prefix="$work/")
[ -n "$dict" ] && args+=(-dict="$dict")
exec "$bin" "${args[@]}" "$work" "$corpus"

#!/usr/bin/env bash
# The libFuzzer targets of fuzz/ (docs/testing.md "Fuzzing"), built with clang in build-fuzz/:
#   scripts/fuzz.sh [ci]        build, then `ctest -R '^fuzz\.'`: each target a few seconds
#                               (FUZZ_SECONDS, default 5) from its seed corpus, and every saved
#                               crash input of fuzz/regressions/ once (the .ci/run step)
#   scripts/fuzz.sh bench [S [TARGET...]]
#                               build, then each target (default all four) S seconds (default 60) from its seed
#                               corpus; prints execs/s, coverage, corpus size, duration per target
#                               (the docs/BENCHMARKS.md figures). New inputs: build-fuzz/fuzz-bench/.
# The whole project is compiled with -fsanitize=fuzzer-no-link,address,undefined (coverage for the
# fuzzer, ASan + UBSan on every input); UBSan findings abort. A crash leaves its input in the work
# directory (crash-*, leak-*, timeout-*): copy it to fuzz/regressions/<target>/ with the fix.
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-ci}
case "$mode" in
  ci|bench) ;;
  *) echo "fuzz: unknown mode '$mode' (expected ci or bench)" >&2; exit 2 ;;
esac
./scripts/install_deps.sh
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -gline-tables-only"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release -DBFTSMPC_FUZZ=ON "${launcher[@]}" \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" -DBFTSMPC_FUZZ_SECONDS="${FUZZ_SECONDS:-5}" >/dev/null
seconds=${2:-60}
targets=(fuzz_scenario_loader fuzz_tool_protocol fuzz_codec fuzz_service_config)
[ "$mode" = bench ] && [ $# -gt 2 ] && targets=("${@:3}")
if [ "$mode" = ci ]; then
  cmake --build build-fuzz -j"${JOBS:-2}" --target fuzz_targets
else
  cmake --build build-fuzz -j"${JOBS:-2}" --target "${targets[@]}"
fi
export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

if [ "$mode" = ci ]; then
  exec ctest --test-dir build-fuzz --output-on-failure -j"${JOBS:-2}" -R '^fuzz\.'
fi

echo "fuzz bench: ${seconds} s per target, $(nproc) cores, load: $(uptime | sed 's/.*load average: //')"
printf '%-22s %8s %10s %8s %8s %12s %12s %s\n' target seconds execs execs/s cov features "corpus" seeds
status=0
for t in "${targets[@]}"; do
  work=build-fuzz/fuzz-bench/$t log=build-fuzz/fuzz-bench/$t.log
  rm -rf "$work"; mkdir -p "$work"
  dict=()
  [ -f fuzz/dict/$t.dict ] && dict=(-dict=fuzz/dict/$t.dict)
  seeds=$(ls fuzz/corpus/$t | wc -l)
  t0=$(date +%s.%N)
  rc=0
  build-fuzz/bin/fuzz/$t -seed=1 -max_total_time="$seconds" -timeout=20 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$work/" "${dict[@]}" "$work" fuzz/corpus/$t >"$log" 2>&1 || rc=$?
  t1=$(date +%s.%N)
  [ $rc -eq 0 ] || { status=1; echo "fuzz bench: $t exit $rc, see $log"; }
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
  eps=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
  last=$(grep -E '^#[0-9]+' "$log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9a-zA-Z]*\).*/\1/p' <<<"$last")
  printf '%-22s %8.1f %10s %8s %8s %12s %12s %s\n' "$t" "$(awk "BEGIN{print $t1 - $t0}")" "$execs" "$eps" "$cov" "$ft" "$corp" \
    "$seeds"
done
exit $status

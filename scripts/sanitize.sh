#!/usr/bin/env bash
# Sanitizer builds of the whole project (docs/testing.md "Sanitizers"):
#   scripts/sanitize.sh [asan|tsan|all] [ctest args...]
#   asan  build-asan/: everything with AddressSanitizer + UndefinedBehaviorSanitizer (gcc), then
#         the whole ctest suite (unit, service, launcher, end-to-end tests)
#   tsan  build-tsan/: everything with ThreadSanitizer, then the transport and service tests
#         (the code with threads: DDS listeners, service loops, the launcher)
#   all   (default) asan, then tsan
# SANITIZE_TARGETS="t1 t2 ..." builds only those targets (then pass -R to select their tests), for
# a quicker look at one part: SANITIZE_TARGETS=test_belief scripts/sanitize.sh asan -R '^Belief'
# The DDS libraries (Fast DDS, Cyclone DDS) and Ipopt come from Debian and are NOT instrumented;
# what is reported inside them is filtered by the suppression files in scripts/sanitizers/, each
# entry with its reason. Any other report fails the test that produced it (halt_on_error).
# Every process writes its reports to build-*/sanitizer-reports/ (log_path), the services a test
# starts as child processes included (their stderr goes to log files no one reads): after ctest,
# any report file there fails the run and is printed.
# Not run by `asan` (ASAN_EXCLUDE below): the container tests (deploy.*: they build and run their
# own images), the Slurm tests (*Slurm*: a cluster of uninstrumented daemons) and MultiHost.*
# (network namespaces of their own). The strace-based Standalone test runs in a second pass
# without LeakSanitizer (ASAN_PTRACED below). The ctest arguments given come after that -E (a -E of
# their own replaces it).
# Exit status: 0 when every selected suite passed, 1 otherwise. Slow: on 2 busy cores the ASan
# build alone took well over an hour (docs/testing.md "Sanitizers": what has run so far).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
which=${1:-all}
[ $# -gt 0 ] && shift
case "$which" in
  asan|tsan|all) ;;
  *) echo "sanitize: unknown mode '$which' (expected asan, tsan or all)" >&2; exit 2 ;;
esac
./scripts/install_deps.sh --build-only
supp=$root/scripts/sanitizers
jobs=${JOBS:-2}

configure_build() {  # dir, flags
  local dir=$1 flags=$2 launcher=()
  # ccache (not a dependency) when the machine has it: a rebuild is then mostly cache hits.
  command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
  cmake -S . -B "$dir" -DCMAKE_BUILD_TYPE=RelWithDebInfo "${launcher[@]}" \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="$flags" -DCMAKE_SHARED_LINKER_FLAGS="$flags" >/dev/null
  local targets=()
  [ -n "${SANITIZE_TARGETS:-}" ] && targets=(--target ${SANITIZE_TARGETS})
  cmake --build "$dir" -j"$jobs" "${targets[@]}"
}

run_suite() {  # dir, ctest args...
  local dir=$1; shift
  fastdds shm clean >/dev/null 2>&1 || true
  local t0=$SECONDS rc=0
  ctest --test-dir "$dir" --output-on-failure -j"$jobs" "$@" || rc=$?
  echo "sanitize: $dir: ctest exit $rc after $((SECONDS - t0)) s"
  local reports=("$dir"/sanitizer-reports/*)
  if [ -e "${reports[0]}" ]; then
    echo "sanitize: $dir: ${#reports[@]} sanitizer report file(s) in $dir/sanitizer-reports:"
    for f in "${reports[@]}"; do echo "== $f"; head -n 60 "$f"; done
    rc=1
  fi
  return $rc
}

reports_dir() {  # dir: an empty report directory for this run; prints its path
  rm -rf "$root/$1/sanitizer-reports"
  mkdir -p "$root/$1/sanitizer-reports"
  echo "$root/$1/sanitizer-reports"
}

status=0
if [ "$which" = asan ] || [ "$which" = all ]; then
  configure_build build-asan "-fsanitize=address,undefined -fno-omit-frame-pointer -g"
  log="log_path=$(reports_dir build-asan)/report:log_exe_name=1"
  # new_delete_type_mismatch=0: Fast DDS 2.9 (Debian's build, with statistics) deletes the
  # StatisticsWriterImpl / StatisticsReaderImpl part of every writer and reader through a base
  # without a virtual destructor (in RTPSWriter::~RTPSWriter / RTPSReader::~RTPSReader), so
  # every deleted DDS endpoint was reported; ASan cannot suppress this report by stack (asan.supp
  # filters interceptor reports only). The same mistake in the project's code is a compile
  # warning (-Wdelete-non-virtual-dtor, in -Wall).
  export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:detect_stack_use_after_return=0:new_delete_type_mismatch=0:suppressions=$supp/asan.supp:$log"
  export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0:$log"
  export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp:$log"
  ASAN_EXCLUDE='^(deploy|MultiHost)\.|Slurm'
  # Standalone.StageServicesOpenNoScenarioFile runs the launcher under strace (ptrace) to record
  # the files each process opens. LeakSanitizer cannot work in a traced process (it suspends the
  # threads with ptrace itself): the traced processes hang at exit and the test times out (2026-12-17).
  # It runs alone afterwards with detect_leaks=0, AddressSanitizer and UBSan still on; with ctest
  # arguments of your own only when they select it.
  ASAN_PTRACED='Standalone\.StageServicesOpenNoScenarioFile'
  run_suite build-asan -E "$ASAN_EXCLUDE|$ASAN_PTRACED" "$@" || status=1
  if [ $# -eq 0 ] || [ "$(ctest --test-dir build-asan -N "$@" | grep -c "$ASAN_PTRACED")" -gt 0 ]; then
    ASAN_OPTIONS=${ASAN_OPTIONS/detect_leaks=1/detect_leaks=0} run_suite build-asan -R "$ASAN_PTRACED" || status=1
  fi
  unset ASAN_OPTIONS LSAN_OPTIONS UBSAN_OPTIONS
fi
if [ "$which" = tsan ] || [ "$which" = all ]; then
  TSAN_TESTS='^(Transport|FusionService|BeliefService|PlannerService|ScenarioService|Service|Launcher|BftsmpcRun|BftsmpcCompare|ConcurrentRuns|E2e)'
  configure_build build-tsan "-fsanitize=thread -fno-omit-frame-pointer -g"
  export TSAN_OPTIONS="halt_on_error=0:second_deadlock_stack=1:suppressions=$supp/tsan.supp:log_path=$(reports_dir build-tsan)/report:log_exe_name=1"
  # The code with threads: transport (DDS listeners), the services and their library, the launcher.
  run_suite build-tsan -R "$TSAN_TESTS" "$@" || status=1
  unset TSAN_OPTIONS
fi
exit $status

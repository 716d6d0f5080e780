#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz/<name>_fuzz.cc; clang, -fsanitize=fuzzer,address,undefined,
# -O1) into build-fuzz and runs each for SECONDS (default 20: the CI smoke run) starting from its
# seed corpus tests/fuzz/corpus/<name>/. Prints executions and the result per target; exits 1 if
# any target found a crash, a sanitizer report, a leak or a hang (reproducer in build-fuzz/artifacts/).
#
#   tools/run-fuzz.sh                     smoke run, every target 20 s
#   tools/run-fuzz.sh 3600 ply colmap_text   long run of some targets (one hour each)
#   FUZZ_BUILD_ONLY=1 tools/run-fuzz.sh   build only
#   reproduce: build-fuzz/<name>_fuzz build-fuzz/artifacts/<name>-crash-...
#
# Inputs found during a run are kept in build-fuzz/corpus/<name>/ (not tracked) and reused by
# the next run; add small interesting ones to tests/fuzz/corpus/<name>/ by hand.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-${FUZZ_SECONDS:-20}}
shift || true
BUILD_DIR=${FUZZ_BUILD_DIR:-build-fuzz}

export CXX=${FUZZ_CXX:-clang++}
BUILD_DIR=$BUILD_DIR BUILD_TYPE=RelWithDebInfo BUILD_TARGETS=psfm_fuzz tools/build.sh \
  -DCMAKE_CXX_COMPILER="$CXX" -DPSFM_FUZZ=ON -DPSFM_BUILD_TESTS=OFF -DPSFM_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1
[[ -n ${FUZZ_BUILD_ONLY:-} ]] && exit 0

if [[ $# -gt 0 ]]; then
  names=("$@")
else
  names=()
  for src in tests/fuzz/*_fuzz.cc; do names+=("$(basename "$src" _fuzz.cc)"); done
fi

export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TMPDIR=${TMPDIR:-/tmp}
mkdir -p "$BUILD_DIR/artifacts" "$BUILD_DIR/logs"
failed=0 total=0
printf '%-16s %12s %10s %8s  %s\n' target executions exec/s corpus result
for name in "${names[@]}"; do
  work="$BUILD_DIR/corpus/$name" log="$BUILD_DIR/logs/$name.log"
  mkdir -p "$work"
  seeds=()
  [[ -d tests/fuzz/corpus/$name ]] && seeds=("tests/fuzz/corpus/$name")
  rc=0
  "$BUILD_DIR/${name}_fuzz" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
    -print_final_stats=1 -artifact_prefix="$BUILD_DIR/artifacts/$name-" "$work" "${seeds[@]}" >"$log" 2>&1 || rc=$?
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  speed=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  corpus=$(find "$work" -type f | wc -l)
  result=ok
  if [[ $rc -ne 0 ]]; then
    result="FAILED (exit $rc): $(grep -m1 -E 'ERROR: |runtime error|==ERROR|deadly signal|timeout' "$log" || true); log $log"
    failed=$((failed + 1))
  fi
  total=$((total + ${execs:-0}))
  printf '%-16s %12s %10s %8s  %s\n' "$name" "${execs:-?}" "${speed:-?}" "$corpus" "$result"
done
echo "fuzz: ${#names[@]} targets x ${seconds} s, $total executions, $failed failed"
[[ $failed -eq 0 ]]

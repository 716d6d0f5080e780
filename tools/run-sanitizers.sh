#!/usr/bin/env bash
# Sanitizer lanes of the test suite (README "Sanitizer lanes"). Each builds only the test
# targets it runs, with GCC at -O1 -g1, in its own build directory:
#
#   tools/run-sanitizers.sh asan   ASan + UBSan (build-asan): the geometry, features, scene, ba,
#                                  georef, mapper and tools suites and the small parallel pipeline
#                                  test. Run by tools/run-tests.sh (= .ci/run).
#   tools/run-sanitizers.sh tsan   ThreadSanitizer (build-tsan): the thread pool, jobs, merging
#                                  and parallel pipeline tests.
#   tools/run-sanitizers.sh asan-all   ASan + UBSan on the whole suite (slow: ~30 min of tests).
#
# A sanitizer report fails the test that triggered it (halt_on_error / exitcode), so ctest's
# summary lists it.
set -euo pipefail
cd "$(dirname "$0")/.."
lane=${1:-asan}

layers=() extra_targets=() extra_regex=""
case "$lane" in
  asan)
    sanitize=address,undefined BUILD_DIR=${BUILD_DIR:-build-asan}
    layers=(geometry features scene ba georef mapper tools)
    extra_targets=(parallel_pipeline_test)
    extra_regex='^PipelineTest\.ParallelRegistersAllAndMatchesIncrementalAccuracy$'
    ;;
  asan-all)
    sanitize=address,undefined BUILD_DIR=${BUILD_DIR:-build-asan}
    ;;
  tsan)
    sanitize=thread BUILD_DIR=${BUILD_DIR:-build-tsan}
    extra_targets=(core_thread_pool_test parallel_jobs_test parallel_merging_test parallel_pipeline_test)
    extra_regex='^(ParallelFor|ResolveThreads|Jobs|JobJson|AlignModels|MergeClusters|FilterObservations|PipelineTest)'
    ;;
  *) echo "usage: $0 asan|tsan|asan-all" >&2; exit 2 ;;
esac

targets=()
for layer in "${layers[@]}"; do
  for src in tests/"$layer"/*_test.cc; do targets+=("${layer}_$(basename "$src" .cc)"); done
done
targets+=("${extra_targets[@]}")
[[ $lane == asan-all ]] && targets=()       # everything
[[ ${#layers[@]} -gt 0 ]] && targets+=(psfm)  # the tools suites may run the binary

export BUILD_DIR
BUILD_TYPE=RelWithDebInfo BUILD_TARGETS="${targets[*]}" tools/build.sh \
  -DPSFM_SANITIZE="$sanitize" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -DPSFM_BUILD_BENCH=OFF

export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
cd "$BUILD_DIR"
rc=0
if [[ $lane == asan-all ]]; then
  ctest --output-on-failure -j "$(nproc)" --timeout 1800 || rc=$?
else
  if [[ ${#layers[@]} -gt 0 ]]; then
    label_regex=$(IFS='|'; echo "^(${layers[*]})\$")
    ctest --output-on-failure -j "$(nproc)" --timeout 1200 -L "$label_regex" || rc=$?
  fi
  ctest --output-on-failure -j "$(nproc)" --timeout 1200 -R "$extra_regex" || rc=$?
fi
exit $rc

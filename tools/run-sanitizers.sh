#!/usr/bin/env bash
# Sanitizer lanes of the test suite (README "Sanitizer lanes"). Each builds only the test
# targets it runs (GCC, -O1 -g1, Ninja and lld when installed, ccache) in its own build directory:
#
#   tools/run-sanitizers.sh asan   ASan + UBSan (build-asan): every test of the folders
#                                  tests/{geometry,features,mapper,scene,ba,georef,tools} that
#                                  exist (selected by ctest label) and the small parallel pipeline
#                                  test. Run by tools/run-tests.sh (= .ci/run).
#   tools/run-sanitizers.sh tsan   ThreadSanitizer (build-tsan): the tests that run code on several
#                                  threads (thread pool, match graph, jobs, merging, pipeline).
#   tools/run-sanitizers.sh asan-all   ASan + UBSan on the whole suite (slow: ~30 min of tests).
#   SAN_BUILD_ONLY=1 tools/run-sanitizers.sh LANE   build only
#   SAN_EXCLUDE=REGEX tools/run-sanitizers.sh LANE  leave out the ctest tests REGEX matches
#   SAN_TIMEOUT=S tools/run-sanitizers.sh LANE     per-test timeout (1200 s; tsan 3600 s)
#
# A sanitizer report fails the test that triggered it (halt_on_error / exitcode), so ctest's
# summary lists it. No suppression file is used: psfm's own findings are fixed, not suppressed;
# a report inside a third-party library would get a suppression file with the reason per entry.
set -euo pipefail
cd "$(dirname "$0")/.."
lane=${1:-asan}
timeout=${SAN_TIMEOUT:-1200}  # per test, seconds

layers=() extra_targets=() extra_regex=""
case "$lane" in
  asan)
    sanitize=address,undefined BUILD_DIR=${BUILD_DIR:-build-asan}
    # By test folder (= ctest label); folders that do not exist (yet) are skipped.
    layers=()
    for layer in geometry features mapper scene ba georef tools; do
      [[ -d tests/$layer ]] && layers+=("$layer")
    done
    extra_targets=(parallel_pipeline_test)
    extra_regex='^PipelineTest\.ParallelRegistersAllAndMatchesIncrementalAccuracy$'
    ;;
  asan-all)
    sanitize=address,undefined BUILD_DIR=${BUILD_DIR:-build-asan}
    ;;
  tsan)
    sanitize=thread BUILD_DIR=${BUILD_DIR:-build-tsan}
    # Under TSan the pipeline tests' shared set-up alone takes ~500 s on a busy 2-core machine.
    timeout=${SAN_TIMEOUT:-3600}
    # The tests that run code on several threads: ParallelFor, the match graph, concurrent
    # reconstruction jobs, merging (multi-threaded BA) and the whole pipeline.
    extra_targets=(core_thread_pool_test parallel_match_graph_test parallel_jobs_test parallel_merging_test
                   parallel_cluster_merging_test parallel_pipeline_test)
    extra_regex='^(ParallelFor|ResolveThreads|BuildMatchGraph|LoadMatchGraph|JobsTest|AlignModels|FilterObservations|MergeClusters|PipelineTest|PipelineSelfCalibration)\.'
    ;;
  *) echo "usage: $0 asan|tsan|asan-all" >&2; exit 2 ;;
esac

targets=()
for layer in "${layers[@]}"; do
  for src in tests/"$layer"/*_test.cc; do targets+=("${layer}_$(basename "$src" .cc)"); done
done
targets+=("${extra_targets[@]}")
[[ $lane == asan-all ]] && targets=()       # everything
[[ " ${layers[*]} " == *" tools "* ]] && targets+=(psfm)  # the tools suites run the binary

# Ninja builds all the requested targets in one parallel graph (make builds them one after
# another); lld links the sanitized test executables several times faster than ld.bfd.
generator=() linker=()
if command -v ninja >/dev/null 2>&1 && ! grep -qs '^CMAKE_GENERATOR:INTERNAL=Unix Makefiles' "$BUILD_DIR/CMakeCache.txt"; then
  generator=(-G Ninja)
fi
command -v ld.lld >/dev/null 2>&1 && linker=(-DCMAKE_EXE_LINKER_FLAGS=-fuse-ld=lld)

export BUILD_DIR
BUILD_TYPE=RelWithDebInfo BUILD_TARGETS="${targets[*]}" tools/build.sh "${generator[@]}" "${linker[@]}" \
  -DPSFM_SANITIZE="$sanitize" -DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -DPSFM_BUILD_BENCH=OFF
[[ -n ${SAN_BUILD_ONLY:-} ]] && exit 0

export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export TSAN_OPTIONS=${TSAN_OPTIONS:-halt_on_error=1:second_deadlock_stack=1}
cd "$BUILD_DIR"
# SAN_EXCLUDE=REGEX leaves out the ctest tests it matches (e.g. to trim the lane on a slow machine).
exclude=()
[[ -n ${SAN_EXCLUDE:-} ]] && exclude=(-E "$SAN_EXCLUDE")
start=$SECONDS rc=0
if [[ $lane == asan-all ]]; then
  ctest --output-on-failure -j "$(nproc)" --timeout 1800 "${exclude[@]}" || rc=$?
else
  if [[ ${#layers[@]} -gt 0 ]]; then
    label_regex=$(IFS='|'; echo "^(${layers[*]})\$")
    ctest --output-on-failure -j "$(nproc)" --timeout "$timeout" -L "$label_regex" "${exclude[@]}" || rc=$?
  fi
  ctest --output-on-failure -j "$(nproc)" --timeout "$timeout" -R "$extra_regex" "${exclude[@]}" || rc=$?
fi
echo "run-sanitizers: $lane tests took $((SECONDS - start)) s"
exit $rc

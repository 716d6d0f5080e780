#!/usr/bin/env bash
# The test command of the README (= .ci/run): installs what is missing, then
#   1. builds (Release) and runs the whole ctest suite          -> the test results come first
#   2. the fuzz smoke run, every libFuzzer target FUZZ_SECONDS (default 20) s (tools/run-fuzz.sh)
#   3. the ASan + UBSan lane (tools/run-sanitizers.sh asan: the geometry, features, scene, ba,
#      georef, mapper and tools suites and one small pipeline test) -> build-asan;
#      PSFM_ASAN=0 leaves it out (e.g. for a quick local run)
# Every part runs even if an earlier one failed; the exit status is non-zero if any failed.
# PSFM_TESTS_ONLY=1 runs part 1 only (the quick local check).
set -uo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh || exit 1
failed=()
part() {  # part NAME COMMAND...: runs one part, timing it
  local name=$1 start=$SECONDS
  shift
  echo "=== run-tests: $name"
  "$@" || failed+=("$name")
  echo "=== run-tests: $name took $((SECONDS - start)) s"
}
release_tests() {
  tools/build.sh || return 1
  (cd "${BUILD_DIR:-build}" && ctest --output-on-failure -j "$(nproc)" --timeout 600 2>&1 | tee ctest.log
   exit "${PIPESTATUS[0]}")
}
part "release build + tests" release_tests
if [[ -z ${PSFM_TESTS_ONLY:-} ]]; then
  part "fuzz smoke run" tools/run-fuzz.sh "${FUZZ_SECONDS:-20}"
fi
if [[ -z ${PSFM_TESTS_ONLY:-} && ${PSFM_ASAN:-1} != 0 ]]; then
  # The heaviest tests stay out of the CI lane (each ran 5-10 min under ASan on a busy 2-core
  # machine; they run in the release suite and in `tools/run-sanitizers.sh asan` by hand):
  # the whole-block incremental mapper runs, the absolute BA, GCP geo-referencing, and the tests
  # that run whole reconstructions through Slurm, MPI or kill-and-resume.
  default_exclude='^(RunIncrementalMapper\.(GridScene.*|DisconnectedInputGivesTwoModels|DeterministicForSeedWithOneThread|Synthetic.*Block)|AbsoluteBundleAdjust\..*|GeoreferenceWithGcps\..*|tools_(slurm|mpi|cli_kill_resume)_test)$'
  part "ASan+UBSan lane" env -u BUILD_DIR SAN_EXCLUDE="${SAN_EXCLUDE-$default_exclude}" tools/run-sanitizers.sh asan
fi
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "run-tests: FAILED: ${failed[*]}"
else
  echo "run-tests: all parts passed"
fi
# The suite's count as the closing line ("N passed, N failed"), after every part's output.
summary=$(grep -E "tests passed, [0-9]+ tests failed out of [0-9]+" "${BUILD_DIR:-build}/ctest.log" 2>/dev/null | tail -n 1)
if [[ $summary =~ ([0-9]+)\ tests\ failed\ out\ of\ ([0-9]+) ]]; then
  echo "ctest: $((BASH_REMATCH[2] - BASH_REMATCH[1])) passed, ${BASH_REMATCH[1]} failed"
fi
[[ ${#failed[@]} -eq 0 ]]

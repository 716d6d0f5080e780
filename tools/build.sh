#!/usr/bin/env bash
# Configures and builds psfm (Release) into ./build. Extra arguments go to cmake configure,
# e.g. tools/build.sh -DPSFM_SANITIZE=address,undefined  (use another BUILD_DIR for that).
# BUILD_TYPE (default Release), BUILD_DIR (default build) and BUILD_TARGETS (default all) are read.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
launcher=()
if command -v ccache >/dev/null 2>&1; then
  # ccache is optional; the base dir lets clones at other paths share one cache.
  export CCACHE_BASEDIR=${CCACHE_BASEDIR:-$(cd .. && pwd)} CCACHE_NOHASHDIR=${CCACHE_NOHASHDIR:-true}
  launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
fi
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "${launcher[@]}" "$@" >/dev/null
# BUILD_TARGETS (space-separated) builds only those targets, e.g. the sanitizer lane's tests.
targets=()
for t in ${BUILD_TARGETS:-}; do targets+=(--target "$t"); done
cmake --build "$BUILD_DIR" -j "$(nproc)" "${targets[@]}"

#!/usr/bin/env bash
# Configures and builds psfm (Release) into ./build. Extra arguments go to cmake configure,
# e.g. tools/build.sh -DPSFM_SANITIZE=address,undefined  (use another BUILD_DIR for that).
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "$(nproc)"

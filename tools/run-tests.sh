#!/usr/bin/env bash
# The test command of the README: installs what is missing, builds, runs the whole ctest suite.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
tools/build.sh
BUILD_DIR=${BUILD_DIR:-build}
cd "$BUILD_DIR" && ctest --output-on-failure -j "$(nproc)" --timeout 600

#!/usr/bin/env bash
# The main command of the README: installs what is missing, builds, renders the built-in
# synthetic UAV survey and reconstructs it with the parallel (WCDS) pipeline.
# Output: ./demo (images, ground truth, database, models, report).
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
tools/build.sh
OUT=${DEMO_DIR:-demo}
build/psfm synth --output "$OUT"
build/psfm reconstruct --images "$OUT/images" --camera "$OUT/cameras.txt" --gcps "$OUT/gcp_list.txt" \
  --control "$OUT/control.txt" --output "$OUT/out"
echo "demo finished: see $OUT/out (report.html, report.json, sparse model)"

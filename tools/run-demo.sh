#!/usr/bin/env bash
# The main command of the README: installs what is missing, builds, renders the built-in
# synthetic UAV survey (63 nadir images, 1600x1200, 8 GCPs), reconstructs it with the parallel
# pipeline (vocabulary-tree pairs, match graph, WCDS, normalized-cut clusters, parallel jobs,
# merging, final BA), geo-references it with 3 control GCPs and prints the check-point table
# and the error against ground truth. Output: ./demo (or $DEMO_DIR).
# The survey is small, so clusters of at most 16 images (the paper's default is 100) show the
# parallel structure; all other parameters are the paper's defaults.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
tools/build.sh
OUT=${DEMO_DIR:-demo}
if [[ ! -f $OUT/cameras.txt ]]; then
  build/psfm synth --output "$OUT"
fi
build/psfm reconstruct --images "$OUT/images" --camera "$OUT/cameras.txt" --gcps "$OUT/gcp_list.txt" \
  --control "$OUT/control.txt" --cluster-size "${CLUSTER_SIZE:-16}" --output "$OUT/out"
echo
echo "== check-point accuracy (paper Table 3 columns; metres and GSD)"
sed "s/,/\t/g" "$OUT/out/georef/accuracy.csv"
echo
echo "== camera centres against ground truth"
build/psfm compare --model "$OUT/out/sparse" --ground-truth "$OUT/ground_truth" --output "$OUT/out/comparison.json"
echo
echo "demo finished: $OUT/out/report.html, report.json, sparse/ (COLMAP), model.ply, georef/"

#!/usr/bin/env bash
# Issue 18 item 1: how psfm's time grows past 1,000 images. Runs `psfm reconstruct` with the
# defaults on synthetic track-level blocks (bench/reconstruct_vs_colmap.sh, psfm parallel only
# unless told otherwise) and prints, per block, wall time, CPU time and peak memory per stage,
# registered images and centre RMSE, and the growth exponent of the wall and CPU time between
# consecutive blocks of the same rig: log(t2 / t1) / log(n2 / n1), and the physical reference
# (one global BA of the final model, see bench/reconstruct_vs_colmap.sh) with the run's multiple of it.
#
#   bench/growth.sh [BLOCKS] [WORK_DIR]
#   BLOCKS default "nadir:1000 nadir:2000 nadir:4000 oblique:2000"
# Env: everything bench/reconstruct_vs_colmap.sh reads; SKIP_COLMAP and SKIP_INCREMENTAL default
# to 1 here (COLMAP cannot do 4,000 images in a session on 2 cores; compare it at 1,000 and 2,000
# with bench/reconstruct_vs_colmap.sh).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BLOCKS=${1:-"nadir:1000 nadir:2000 nadir:4000 oblique:2000"}
WORK=${2:-$(mktemp -d)}
export SKIP_COLMAP=${SKIP_COLMAP:-1} SKIP_INCREMENTAL=${SKIP_INCREMENTAL:-1}
mkdir -p "$WORK"
for block in $BLOCKS; do
  "$ROOT/bench/reconstruct_vs_colmap.sh" "$block" "$WORK"
done
python3 - "$WORK" $BLOCKS <<'PY'
import json, math, os, sys
work, blocks = sys.argv[1], sys.argv[2:]
print(f"\n{'block':14s} {'images':>6s} {'wall s':>8s} {'CPU s':>8s} {'peak MiB':>9s} {'jobs s':>8s} {'merge s':>8s} "
      f"{'registered':>10s} {'RMSE GSD':>9s} {'exp wall':>9s} {'exp CPU':>8s} {'ref BA s':>8s} {'x ref':>6s}")
last = {}
for b in blocks:
    rig, n = b.split(":")
    w = os.path.join(work, f"{rig}_{n}")
    rep = json.load(open(os.path.join(w, "parallel/report.json")))
    cmp = json.load(open(os.path.join(w, "par_cmp.json"))) if os.path.exists(os.path.join(w, "par_cmp.json")) else {}
    st = {s["name"]: s for s in rep["stages"]}
    wall = sum(s["time_s"] for s in rep["stages"])
    cpu = sum(s.get("cpu_s", 0) for s in rep["stages"])
    peak = max(s["peak_memory_mb"] for s in rep["stages"])
    images = rep["table2"]["num_images"]
    exp_w = exp_c = ""
    if rig in last:
        n0, w0, c0 = last[rig]
        exp_w = f"{math.log(wall / w0) / math.log(images / n0):.2f}"
        exp_c = f"{math.log(cpu / c0) / math.log(images / n0):.2f}" if cpu > 0 and c0 > 0 else ""
    last[rig] = (images, wall, cpu)
    ref_path = os.path.join(w, "reference.json")
    ref = json.load(open(ref_path))["benchmarks"][0]["real_time"] if os.path.exists(ref_path) else 0
    print(f"{b:14s} {images:6d} {wall:8.1f} {cpu:8.1f} {peak:9.0f} {st.get('jobs', {}).get('time_s', 0):8.1f} "
          f"{st.get('merge', {}).get('time_s', 0):8.1f} {rep['table2']['num_registered']:10d} "
          f"{cmp.get('center_error_rmse_gsd', float('nan')):9.3f} {exp_w:>9s} {exp_c:>8s} {ref:8.1f} "
          f"{(wall / ref if ref > 0 else float('nan')):6.2f}")
PY

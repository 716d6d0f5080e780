#!/usr/bin/env bash
# Issue 4 benchmark: psfm's incremental mapper vs COLMAP 3.8 `colmap mapper` on the same
# synthetic track-level block database (0.5 px noise, 15% outlier matches), in one invocation.
# Prints wall time, peak memory, registered images, points, mean reprojection error and the
# ground-truth camera-centre errors of both (psfm compare), and the time ratio COLMAP/psfm.
#
#   bench/mapper_vs_colmap.sh [nadir|oblique] [NUM_IMAGES] [WORK_DIR]
#   e.g. bench/mapper_vs_colmap.sh nadir 250 ; bench/mapper_vs_colmap.sh oblique 750
# Both mappers keep the intrinsics fixed (the paper's setting) and use 2 threads.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/bench/common.sh"
RIG=${1:-nadir}
N=${2:-250}
WORK=${3:-$(mktemp -d)}
PSFM=${PSFM:-$ROOT/build/psfm}
THREADS=${THREADS:-2}
export QT_QPA_PLATFORM=offscreen
rm -rf "$WORK/block" "$WORK/psfm_model" "$WORK/colmap_model"
mkdir -p "$WORK/colmap_model" "$WORK/empty_images"

"$PSFM" synth-block --output "$WORK/block" --images "$N" --rig "$RIG" --seed 1
DB=$WORK/block/database.db
GT=$WORK/block/ground_truth
GSD=$(python3 -c "import json; print(json.load(open('$WORK/block/ground_truth/synth_block.json'))['gsd_m'])")

run_timed PSFM "$WORK/psfm_map.log" "$PSFM" map --database "$DB" --output "$WORK/psfm_model" --threads "$THREADS"
cp "$DB" "$WORK/colmap.db"
run_timed COLMAP "$WORK/colmap_map.log" colmap mapper --database_path "$WORK/colmap.db" \
  --image_path "$WORK/empty_images" --output_path "$WORK/colmap_model" --Mapper.num_threads "$THREADS" \
  --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0 --Mapper.ba_refine_extra_params 0

"$PSFM" compare --model "$WORK/psfm_model/0" --ground-truth "$GT" --gsd "$GSD" --output "$WORK/psfm_cmp.json" > /dev/null
"$PSFM" compare --model "$WORK/colmap_model/0" --ground-truth "$GT" --gsd "$GSD" --output "$WORK/colmap_cmp.json" > /dev/null

python3 - "$WORK" "$WALL_PSFM" "$RSS_PSFM" "$WALL_COLMAP" "$RSS_COLMAP" "$RIG" "$N" <<'PY'
import json, sys
work, wp, rp, wc, rc, rig, n = sys.argv[1:]
p = json.load(open(f"{work}/psfm_cmp.json")); c = json.load(open(f"{work}/colmap_cmp.json"))
rows = [("wall time [s]", wp, wc), ("peak memory [MiB]", rp, rc)]
for key, label in [("num_registered", "registered images"), ("num_points3D", "3D points"),
                   ("mean_reprojection_error_px", "mean reproj. error [px]"),
                   ("center_error_rmse_m", "centre RMSE [m]"), ("center_error_rmse_gsd", "centre RMSE [GSD]"),
                   ("rotation_error_median_deg", "rotation error median [deg]")]:
    rows.append((label, p.get(key, "n/a"), c.get(key, "n/a")))
print(f"\nblock: {rig}, {n} images (work dir {work})")
print(f"{'':32s} {'psfm':>14s} {'COLMAP 3.8':>14s}")
for label, a, b in rows:
    fa = f"{a:.4g}" if isinstance(a, float) else str(a); fb = f"{b:.4g}" if isinstance(b, float) else str(b)
    print(f"{label:32s} {fa:>14s} {fb:>14s}")
print(f"time ratio COLMAP/psfm: {float(wc)/float(wp):.2f}")
PY

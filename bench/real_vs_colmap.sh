#!/usr/bin/env bash
# Issues 3 and 5 on a real image set, in one invocation:
#  1. bench/features_vs_colmap.sh: extraction + matching, psfm vs COLMAP 3.8 (time ratios,
#     verified pairs and inliers);
#  2. on psfm's database: `psfm reconstruct` (parallel), `psfm reconstruct --mode incremental`
#     and `colmap mapper`, each timed with /usr/bin/time (wall, peak memory), with registered
#     images, 3D points and mean reprojection error (`psfm compare` without ground truth);
#  3. with GCPS=gcp_list.txt: `psfm georef` of the parallel model (all GCPs control unless
#     CONTROL=file names them), printing the check-point table.
#
#   bench/real_vs_colmap.sh IMAGE_DIR [WORK_DIR] [exhaustive|vocab]
# Env: PSFM (build/psfm), THREADS (2), CLUSTER_SIZE (default 10: real sets here are small, so
# the clusters are made small to exercise WCDS + merging), REFINE (1: intrinsics are refined by
# every mapper, since real sets carry EXIF focal priors, not calibrations; 0: fixed), GCPS, CONTROL,
# SKIP_FEATURES=1 (reuse WORK_DIR/psfm.db of an earlier run), CAMERA=cameras.txt (calibrated
# camera for both extractors, see features_vs_colmap.sh), GROUND_TRUTH=model dir (COLMAP model of
# the true cameras, matched by image name; adds camera-centre and rotation errors after a
# similarity alignment, in metres: GSD defaults to 1), GSD.
# A calibrated set with ground truth (Strecha's fountain-P11):
#   bench/strecha_ground_truth.py ../shared/data/strecha_fountain_p11/gt_dense_cameras /tmp/f
#   CAMERA=/tmp/f/cameras.txt GROUND_TRUTH=/tmp/f/ground_truth REFINE=0 \
#     bench/real_vs_colmap.sh ../shared/data/strecha_fountain_p11/images /tmp/f
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/bench/common.sh"
IMAGES=$(cd "$1" && pwd)
WORK=${2:-$(mktemp -d)}
MODE=${3:-exhaustive}
PSFM=${PSFM:-$ROOT/build/psfm}
THREADS=${THREADS:-2}
CLUSTER_SIZE=${CLUSTER_SIZE:-10}
REFINE=${REFINE:-1}
export QT_QPA_PLATFORM=offscreen
mkdir -p "$WORK"

if [[ ${SKIP_FEATURES:-0} != 1 ]]; then
  PSFM="$PSFM" CAMERA="${CAMERA:-}" bash "$ROOT/bench/features_vs_colmap.sh" "$IMAGES" "$WORK" "$MODE"
fi
DB=$WORK/psfm.db

PSFM_REFINE=(--intrinsics fixed); COLMAP_REFINE=(--Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0
                               --Mapper.ba_refine_extra_params 0)
if [[ $REFINE == 1 ]]; then
  PSFM_REFINE=(--intrinsics refine)
  COLMAP_REFINE=(--Mapper.ba_refine_focal_length 1 --Mapper.ba_refine_principal_point 1
                 --Mapper.ba_refine_extra_params 1)
fi
rm -rf "$WORK/parallel" "$WORK/incremental" "$WORK/colmap_model"; mkdir -p "$WORK/colmap_model"
run_timed PAR "$WORK/parallel.log" "$PSFM" reconstruct --database "$DB" --output "$WORK/parallel" \
  --threads "$THREADS" --cluster-size "$CLUSTER_SIZE" --seed 1 "${PSFM_REFINE[@]}" || true
run_timed INC "$WORK/incremental.log" "$PSFM" reconstruct --database "$DB" --output "$WORK/incremental" \
  --mode incremental --threads "$THREADS" --seed 1 "${PSFM_REFINE[@]}" || true
RSS_PAR=$(psfm_peak_mib "$WORK/parallel/report.json" "${RSS_PAR:-0}")
RSS_INC=$(psfm_peak_mib "$WORK/incremental/report.json" "${RSS_INC:-0}")
cp "$DB" "$WORK/colmap_mapper.db"
run_timed COL "$WORK/colmap_mapper.log" colmap mapper --database_path "$WORK/colmap_mapper.db" \
  --image_path "$IMAGES" --output_path "$WORK/colmap_model" --Mapper.num_threads "$THREADS" \
  "${COLMAP_REFINE[@]}" || true
for m in parallel:"$WORK/parallel/sparse" incremental:"$WORK/incremental/sparse" colmap:"$WORK/colmap_model/0"; do
  name=${m%%:*}; dir=${m#*:}
  GT_ARGS=(); [[ -n ${GROUND_TRUTH:-} ]] && GT_ARGS=(--ground-truth "$GROUND_TRUTH" --gsd "${GSD:-1}")
  if [[ -d $dir ]]; then "$PSFM" compare --model "$dir" "${GT_ARGS[@]}" --output "$WORK/${name}_cmp.json" > /dev/null || true; fi
done
python3 - "$WORK" "$IMAGES" "$WALL_PAR" "$RSS_PAR" "$WALL_INC" "$RSS_INC" "$WALL_COL" "$RSS_COL" <<'PY'
import json, os, sys
w, images, wp, rp, wi, ri, wc, rc = sys.argv[1:]
def load(name):
    path = f"{w}/{name}_cmp.json"
    return json.load(open(path)) if os.path.exists(path) else {}
cmp = [load("parallel"), load("incremental"), load("colmap")]
n = len([f for f in os.listdir(images) if not f.startswith(".")])
print(f"\nreal set {images} ({n} files), psfm database {w}/psfm.db")
rows = [("wall time [s]", wp, wi, wc), ("peak memory [MiB]", rp, ri, rc)]
for key, label in [("num_registered", "registered images"), ("num_points3D", "3D points"),
                   ("mean_track_length", "mean track length"),
                   ("mean_reprojection_error_px", "mean reproj. error [px]"),
                   ("center_error_rmse_m", "centre RMSE [GT units]"), ("center_error_max_m", "centre max [GT units]"),
                   ("rotation_error_median_deg", "rotation median [deg]"),
                   ("rotation_error_max_deg", "rotation max [deg]")]:
    if not any(key in c for c in cmp): continue
    rows.append((label,) + tuple(c.get(key, "n/a") for c in cmp))
print(f"{'':26s} {'psfm parallel':>14s} {'psfm incr.':>14s} {'COLMAP 3.8':>14s}")
for label, *vals in rows:
    print(f"{label:26s} " + " ".join(f"{v:>14.4g}" if isinstance(v, float) else f"{str(v):>14s}" for v in vals))
rep = f"{w}/parallel/report.json"
if os.path.exists(rep):
    r = json.load(open(rep))
    print(f"parallel: WCDS {r['wcds']['size']} images, {r['clusters']['count']} clusters, "
          f"{len(r['missing_images'])} missing")
PY
if [[ -n ${GCPS:-} && -d $WORK/parallel/sparse ]]; then
  CONTROL_ARGS=(); [[ -n ${CONTROL:-} ]] && CONTROL_ARGS=(--control "$CONTROL")
  "$PSFM" georef --model "$WORK/parallel/sparse" --gcps "$GCPS" "${CONTROL_ARGS[@]}" --output "$WORK/georef" || true
  [[ -f $WORK/georef/accuracy.csv ]] && cat "$WORK/georef/accuracy.csv"
fi

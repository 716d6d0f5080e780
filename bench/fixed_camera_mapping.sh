#!/usr/bin/env bash
# Issue 14: how accurate a model each side's matches give when the camera is known. Maps the
# psfm and COLMAP databases of a features_vs_colmap.sh run on a rendered survey (psfm synth)
# with the survey's TRUE camera fixed, in psfm's mapper and/or COLMAP's, and compares each model
# with the ground truth (camera-centre RMSE in GSD, rotation error). With the camera right, the
# differences come from the matches, not from how a wrong camera model bends.
#
#   bench/fixed_camera_mapping.sh MATCH_WORK SURVEY_DIR WORK
#   MATCH_WORK: the WORK folder of `bench/features_vs_colmap.sh SURVEY_DIR/images MATCH_WORK vocab`
#   (psfm.db, colmap.db); SURVEY_DIR: the `psfm synth` output (ground_truth/, images/).
# Env: PSFM (default build/psfm), MAPPERS (default "psfm colmap"), DBS (default "psfm colmap").
# psfm's keypoints use OpenCV's pixel convention, COLMAP's put pixel centres at +0.5, so COLMAP's
# database gets the principal point + 0.5.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
MATCH_WORK=$1; SURVEY=$2; WORK=$3
PSFM=${PSFM:-$ROOT/build/psfm}
export QT_QPA_PLATFORM=offscreen
mkdir -p "$WORK"
for db in ${DBS:-psfm colmap}; do
  for mapper in ${MAPPERS:-psfm colmap}; do
    run=${mapper}_map_${db}_matches
    cp "$MATCH_WORK/$db.db" "$WORK/$run.db"
    python3 - "$WORK/$run.db" "$SURVEY/ground_truth/cameras.txt" "$db" <<'PY'
import sqlite3, struct, sys
fields = [l for l in open(sys.argv[2]) if l.strip() and not l.startswith('#')][0].split()
if fields[1] != 'OPENCV':
    sys.exit(f"{sys.argv[2]}: expected an OPENCV camera, got {fields[1]}")
p = [float(v) for v in fields[4:12]]
if sys.argv[3] == 'colmap':
    p[2] += 0.5; p[3] += 0.5
db = sqlite3.connect(sys.argv[1])
db.execute("UPDATE cameras SET model = 4, params = ?, prior_focal_length = 1", (struct.pack('<8d', *p),))
db.commit()
PY
    rm -rf "$WORK/$run"; mkdir -p "$WORK/$run"
    if [[ $mapper == psfm ]]; then
      "$PSFM" map --database "$WORK/$run.db" --output "$WORK/$run" --threads 2 --seed 1 > "$WORK/$run.log" 2>&1
    else
      colmap mapper --database_path "$WORK/$run.db" --image_path "$SURVEY/images" --output_path "$WORK/$run" \
        --Mapper.num_threads 2 --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0 \
        --Mapper.ba_refine_extra_params 0 > "$WORK/$run.log" 2>&1
    fi
    model=$(ls -d "$WORK/$run"/*/ | head -1)
    "$PSFM" compare --model "$model" --ground-truth "$SURVEY/ground_truth" --output "$WORK/$run.json" > /dev/null
    python3 - "$WORK/$run.json" "$run" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
print(f"{sys.argv[2]:28s} registered {d['num_registered']:4d}  points {d['num_points3D']:7d}  track {d['mean_track_length']:.2f}"
      f"  reproj {d['mean_reprojection_error_px']:.3f} px  centre RMSE {d['center_error_rmse_gsd']:.3f} GSD"
      f"  rotation median {d['rotation_error_median_deg']:.4f} deg")
PY
  done
done

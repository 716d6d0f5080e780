#!/usr/bin/env bash
# Issues 3 and 14 benchmark: feature extraction + matching, psfm vs COLMAP 3.8 (CPU), on the same
# image folder and the same pairs in one invocation. Prints per-stage wall time and peak memory,
# matching time per pair (wall, and CPU = user + system of all threads, which other load on a
# shared machine disturbs less), the ratios COLMAP/psfm, feature counts, verified pairs and inliers
# (also over the pairs both verified), and with MAP=1 the model `colmap mapper` builds from each
# side's matches (registered images, points, reprojection error: the same mapper, so the
# difference is the matches).
#
#   bench/features_vs_colmap.sh IMAGE_DIR [WORK_DIR] [exhaustive|vocab]
#
# exhaustive: all pairs on both sides (psfm match without --pairs, colmap exhaustive_matcher);
# vocab: psfm's retrieval pairs, given to COLMAP too (colmap matches_importer on the same list).
# Needs: build/psfm (tools/build.sh), colmap (tools/install-deps.sh --bench).
# Both tools get the same limits: MAX_FEATURES (8192), MAX_IMAGE_SIZE (3200), THREADS (2), CPU.
# Env: CAMERA=cameras.txt (COLMAP text, one camera): a calibrated camera given to both extractors
# (psfm --camera; COLMAP --ImageReader.camera_model/camera_params) instead of EXIF focal priors.
# EQUAL_FEATURES=1: COLMAP extracts first and psfm is asked for COLMAP's mean keypoint locations
# per image (COLMAP overshoots max_num_features by whole octaves; psfm's limit is exact), so that
# matching is compared at equal feature counts.
# MATCHER=exact|flann (psfm's engine), ORIENTATIONS (psfm --max-orientations, default 2 as COLMAP), MAP=1 (mapping of both databases;
# psfm's PINHOLE priors get the camera model of COLMAP's database unless MAP_SAME_CAMERA=0), SKIP_EXTRACT=1 (reuse
# WORK_DIR's databases, re-match only).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/bench/common.sh"
IMAGES=$(cd "$1" && pwd)
WORK=${2:-$(mktemp -d)}
MODE=${3:-exhaustive}
PSFM=${PSFM:-$ROOT/build/psfm}
THREADS=${THREADS:-2}
MAX_FEATURES=${MAX_FEATURES:-8192}
MAX_IMAGE_SIZE=${MAX_IMAGE_SIZE:-3200}
MATCHER=${MATCHER:-exact}
ORIENTATIONS=${ORIENTATIONS:-2}
export QT_QPA_PLATFORM=offscreen
mkdir -p "$WORK"

CAMERA_PSFM=(); CAMERA_COLMAP=()
if [[ -n ${CAMERA:-} ]]; then
  read -r cam_model cam_params <<< "$(awk '!/^#/ && NF >= 5 {p=$5; for (i = 6; i <= NF; ++i) p = p "," $i; print $2, p; exit}' "$CAMERA")"
  [[ -n ${cam_model:-} ]] || { echo "CAMERA=$CAMERA: no camera line" >&2; exit 1; }
  CAMERA_PSFM=(--camera "$CAMERA")
  CAMERA_COLMAP=(--ImageReader.camera_model "$cam_model" --ImageReader.camera_params "$cam_params")
fi
count() {  # verified pairs and total inliers of a database
  sqlite3 "$1" "SELECT COUNT(*), COALESCE(SUM(rows),0) FROM two_view_geometries WHERE rows > 0;"
}
features() {  # mean and min keypoints per image
  sqlite3 "$1" "SELECT CAST(AVG(rows) AS INT), MIN(rows) FROM keypoints;"
}

locations() {  # mean keypoint locations per image (a location with 2 orientations counts once)
  python3 - "$1" <<'PY'
import sqlite3, struct, sys
db = sqlite3.connect(f"file:{sys.argv[1]}?immutable=1", uri=True)
total = n = 0
for rows, cols, data in db.execute("SELECT rows, cols, data FROM keypoints WHERE rows > 0"):
    v = struct.unpack(f"<{rows * cols}f", data)
    total += len({(v[i * cols], v[i * cols + 1]) for i in range(rows)}); n += 1
print(round(total / max(n, 1)))
PY
}
psfm_extract() {
  run_timed PEX "$WORK/psfm_extract.log" "$PSFM" extract --images "$IMAGES" --database "$WORK/psfm.db" \
    --max-features "$1" --max-orientations "$ORIENTATIONS" --max-image-size "$MAX_IMAGE_SIZE" \
    --threads "$THREADS" "${CAMERA_PSFM[@]}"
}
colmap_extract() {
  run_timed CEX "$WORK/colmap_extract.log" colmap feature_extractor --database_path "$WORK/colmap.db" \
    --image_path "$IMAGES" --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0 \
    --SiftExtraction.num_threads "$THREADS" --SiftExtraction.max_num_features "$MAX_FEATURES" \
    --SiftExtraction.max_image_size "$MAX_IMAGE_SIZE" "${CAMERA_COLMAP[@]}"
}
PSFM_MAX_FEATURES=$MAX_FEATURES
if [[ ${SKIP_EXTRACT:-0} != 1 ]]; then
  rm -f "$WORK"/psfm.db "$WORK"/colmap.db
  if [[ ${EQUAL_FEATURES:-0} == 1 ]]; then
    # COLMAP's max_num_features keeps whole octaves, coarsest first, until the count passes the
    # limit, so it delivers more locations than asked for (10,768 for 8,192 on fountain-P11);
    # psfm's limit is exact. Equal quality: psfm is asked for COLMAP's mean count per image.
    echo "== extraction (COLMAP, then psfm with COLMAP's mean locations per image)"
    colmap_extract
    PSFM_MAX_FEATURES=$(locations "$WORK/colmap.db")
    psfm_extract "$PSFM_MAX_FEATURES"
  else
    echo "== extraction (psfm, then COLMAP)"
    psfm_extract "$MAX_FEATURES"
    colmap_extract
  fi
else
  WALL_PEX=n/a; RSS_PEX=n/a; WALL_CEX=n/a; RSS_CEX=n/a
fi
# Matching starts from the extracted features each time.
for db in psfm colmap; do
  sqlite3 "$WORK/$db.db" "DELETE FROM matches; DELETE FROM two_view_geometries;"
done

echo "== matching (psfm, then COLMAP)"
PAIRS_ARGS=()
if [[ $MODE == vocab ]]; then
  "$PSFM" pairs --database "$WORK/psfm.db" --output "$WORK/pairs.txt" --method retrieval > "$WORK/psfm_pairs.log"
  PAIRS_ARGS=(--pairs "$WORK/pairs.txt")
fi
run_timed PMA "$WORK/psfm_match.log" "$PSFM" match --database "$WORK/psfm.db" "${PAIRS_ARGS[@]}" \
  --threads "$THREADS" --matcher "$MATCHER"
if [[ $MODE == vocab ]]; then
  run_timed CMA "$WORK/colmap_match.log" colmap matches_importer --database_path "$WORK/colmap.db" \
    --match_list_path "$WORK/pairs.txt" --match_type pairs --SiftMatching.use_gpu 0 \
    --SiftMatching.num_threads "$THREADS"
else
  run_timed CMA "$WORK/colmap_match.log" colmap exhaustive_matcher --database_path "$WORK/colmap.db" \
    --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$THREADS"
fi
npairs=$(sqlite3 "$WORK/psfm.db" "SELECT COUNT(*) FROM matches;")
cpairs=$(sqlite3 "$WORK/colmap.db" "SELECT COUNT(*) FROM matches;")

IFS='|' read -r p_pairs p_inl <<< "$(count "$WORK/psfm.db")"
IFS='|' read -r c_pairs c_inl <<< "$(count "$WORK/colmap.db")"
IFS='|' read -r p_feat p_min <<< "$(features "$WORK/psfm.db")"
IFS='|' read -r c_feat c_min <<< "$(features "$WORK/colmap.db")"
# Inliers over the pairs both verified (pairs by image names: ids may differ).
read -r common p_common c_common <<< "$(python3 - "$WORK/psfm.db" "$WORK/colmap.db" <<'PY'
import sqlite3, sys
def load(path):
    db = sqlite3.connect(path)
    names = dict(db.execute("SELECT image_id, name FROM images"))
    out = {}
    for pid, rows in db.execute("SELECT pair_id, rows FROM two_view_geometries WHERE rows > 0"):
        b = pid % 2147483647; a = (pid - b) // 2147483647
        out[frozenset((names[a], names[b]))] = rows
    return out
p, c = load(sys.argv[1]), load(sys.argv[2])
both = set(p) & set(c)
print(len(both), sum(p[k] for k in both), sum(c[k] for k in both))
PY
)"
share=$(grep -o "verification [0-9.]* thread-s ([0-9]*%" "$WORK/psfm_match.log" | grep -o "[0-9]*%" || echo n/a)
per_pair() { python3 -c "print(f'{1000*$1/$2:.0f}' if $2 > 0 else 'n/a')"; }
r() { [[ $1 == n/a || $2 == n/a ]] && echo n/a || ratio "$1" "$2"; }
n=$(ls "$IMAGES" | wc -l)
echo
echo "images: $n   pairs: $MODE ($npairs psfm, $cpairs COLMAP)   threads: $THREADS   max features: $MAX_FEATURES" \
     "(psfm asked for $PSFM_MAX_FEATURES; locations per image: psfm $(locations "$WORK/psfm.db"), COLMAP $(locations "$WORK/colmap.db"))" \
     "  max image size: $MAX_IMAGE_SIZE   psfm matcher: $MATCHER, orientations $ORIENTATIONS   work dir: $WORK"
printf "%-30s %12s %12s %12s\n" "" "psfm" "COLMAP 3.8" "COLMAP/psfm"
printf "%-30s %12s %12s %12s\n" "extraction [s]" "$WALL_PEX" "$WALL_CEX" "$(r "$WALL_CEX" "$WALL_PEX")"
printf "%-30s %12s %12s\n" "extraction peak [MiB]" "$RSS_PEX" "$RSS_CEX"
printf "%-30s %12s %12s %12s\n" "features per image (min)" "$p_feat ($p_min)" "$c_feat ($c_min)" "$(r "$c_feat" "$p_feat")"
printf "%-30s %12s %12s %12s\n" "match+verify [s]" "$WALL_PMA" "$WALL_CMA" "$(r "$WALL_CMA" "$WALL_PMA")"
printf "%-30s %12s %12s %12s\n" "per pair [ms]" "$(per_pair "$WALL_PMA" "$npairs")" "$(per_pair "$WALL_CMA" "$cpairs")" \
  "$(python3 -c "print(f'{($WALL_CMA/$cpairs)/($WALL_PMA/$npairs):.2f}')")"
printf "%-30s %12s %12s %12s\n" "match+verify CPU [s]" "$CPU_PMA" "$CPU_CMA" "$(r "$CPU_CMA" "$CPU_PMA")"
printf "%-30s %12s %12s %12s\n" "CPU per pair [ms]" "$(per_pair "$CPU_PMA" "$npairs")" "$(per_pair "$CPU_CMA" "$cpairs")" \
  "$(python3 -c "print(f'{($CPU_CMA/$cpairs)/($CPU_PMA/$npairs):.2f}')")"
printf "%-30s %12s %12s\n" "matching peak [MiB]" "$RSS_PMA" "$RSS_CMA"
printf "%-30s %12s\n" "verification share (psfm)" "$share"
printf "%-30s %12s %12s %12s\n" "verified pairs" "$p_pairs" "$c_pairs" "$(r "$p_pairs" "$c_pairs") (psfm/COLMAP)"
printf "%-30s %12s %12s %12s\n" "verified inliers" "$p_inl" "$c_inl" "$(r "$p_inl" "$c_inl") (psfm/COLMAP)"
printf "%-30s %12s %12s %12s\n" "inliers on $common common pairs" "$p_common" "$c_common" \
  "$(r "$p_common" "$c_common") (psfm/COLMAP)"

if [[ ${MAP:-0} == 1 ]]; then
  echo
  echo "== colmap mapper on each side's matches"
  for db in psfm colmap; do
    rm -rf "$WORK/map_$db"; mkdir -p "$WORK/map_$db"
    cp "$WORK/$db.db" "$WORK/map_$db.db"
    if [[ $db == psfm && ${MAP_SAME_CAMERA:-1} == 1 ]]; then
      # psfm's database declares its EXIF priors as PINHOLE (psfm's own mapper self-calibrates the
      # distortion); COLMAP's mapper keeps a database's camera model, so psfm's cameras get the
      # model of COLMAP's database (distortion 0) and both mappings refine the same intrinsics.
      python3 - "$WORK/map_psfm.db" "$WORK/colmap.db" <<'PY'
import sqlite3, struct, sys
target = sqlite3.connect(f"file:{sys.argv[2]}?immutable=1", uri=True).execute("SELECT model FROM cameras LIMIT 1").fetchone()[0]
extra = {0: 0, 1: 0, 2: 1, 3: 2, 4: 4}  # SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV
db = sqlite3.connect(sys.argv[1])
for cid, model, blob in db.execute("SELECT camera_id, model, params FROM cameras").fetchall():
    if model not in (0, 1) or target not in extra or target == model: continue
    p = struct.unpack(f"<{len(blob) // 8}d", blob)
    f, cx, cy = (p[0], p[1], p[2]) if model == 0 else ((p[0] + p[1]) / 2, p[2], p[3])
    params = [f, f, cx, cy] if target in (1, 4) else [f, cx, cy]
    params += [0.0] * extra[target]
    db.execute("UPDATE cameras SET model = ?, params = ? WHERE camera_id = ?",
               (target, struct.pack(f"<{len(params)}d", *params), cid))
db.commit()
PY
    fi
    run_timed MAP "$WORK/map_$db.log" colmap mapper --database_path "$WORK/map_$db.db" --image_path "$IMAGES" \
      --output_path "$WORK/map_$db" --Mapper.num_threads "$THREADS" || true
    best=$(ls -d "$WORK/map_$db"/*/ 2>/dev/null | head -1 || true)
    if [[ -n $best ]]; then
      "$PSFM" compare --model "$best" --output "$WORK/map_${db}_cmp.json" > /dev/null || true
    fi
  done
  python3 - "$WORK" <<'PY'
import json, os, sys
w = sys.argv[1]
def load(db):
    p = f"{w}/map_{db}_cmp.json"
    return json.load(open(p)) if os.path.exists(p) else {}
ps, cs = load("psfm"), load("colmap")
print(f"{'':30s} {'psfm matches':>14s} {'COLMAP matches':>14s}")
for key, label in [("num_registered", "registered images"), ("num_points3D", "3D points"),
                   ("mean_track_length", "mean track length"), ("mean_reprojection_error_px", "mean reproj. error [px]")]:
    fmt = lambda v: f"{v:>14.4g}" if isinstance(v, float) else f"{str(v):>14s}"
    print(f"{label:30s} {fmt(ps.get(key, 'n/a'))} {fmt(cs.get(key, 'n/a'))}")
PY
fi

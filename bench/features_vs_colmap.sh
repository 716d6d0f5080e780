#!/usr/bin/env bash
# Issue 3 benchmark: feature extraction + matching, psfm vs COLMAP 3.8 (CPU), on the same image
# folder in one invocation. Prints per-stage wall time, the time ratio COLMAP/psfm and the
# number of verified pairs and inliers in each database (both use COLMAP's schema).
#
#   bench/features_vs_colmap.sh IMAGE_DIR [WORK_DIR] [exhaustive|vocab]
#
# Needs: build/psfm (tools/build.sh), colmap (tools/install-deps.sh --bench).
# Both tools get the same limits: max 8192 features, max image size 3200, all cores.
# Env: CAMERA=cameras.txt (COLMAP text, one camera): a calibrated camera given to both extractors
# (psfm --camera; COLMAP --ImageReader.camera_model/camera_params) instead of EXIF focal priors.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
IMAGES=$(cd "$1" && pwd)
WORK=${2:-$(mktemp -d)}
MODE=${3:-exhaustive}
PSFM=${PSFM:-$ROOT/build/psfm}
export QT_QPA_PLATFORM=offscreen
mkdir -p "$WORK"
rm -f "$WORK"/psfm.db "$WORK"/colmap.db "$WORK"/pairs.txt

CAMERA_PSFM=(); CAMERA_COLMAP=()
if [[ -n ${CAMERA:-} ]]; then
  read -r cam_model cam_params <<< "$(awk '!/^#/ && NF >= 5 {p=$5; for (i = 6; i <= NF; ++i) p = p "," $i; print $2, p; exit}' "$CAMERA")"
  [[ -n ${cam_model:-} ]] || { echo "CAMERA=$CAMERA: no camera line" >&2; exit 1; }
  CAMERA_PSFM=(--camera "$CAMERA")
  CAMERA_COLMAP=(--ImageReader.camera_model "$cam_model" --ImageReader.camera_params "$cam_params")
fi

now() { date +%s.%N; }
elapsed() { python3 -c "print(f'{$2-$1:.2f}')"; }
count() {  # verified pairs and total inliers of a database
  sqlite3 "$1" "SELECT COUNT(*), COALESCE(SUM(rows),0) FROM two_view_geometries WHERE rows > 0;"
}

echo "== psfm"
t0=$(now)
"$PSFM" extract --images "$IMAGES" --database "$WORK/psfm.db" --max-features 8192 --max-image-size 3200 \
  "${CAMERA_PSFM[@]}"
t1=$(now)
if [[ $MODE == vocab ]]; then
  "$PSFM" pairs --database "$WORK/psfm.db" --output "$WORK/pairs.txt" --method retrieval
else
  "$PSFM" pairs --database "$WORK/psfm.db" --output "$WORK/pairs.txt" --method exhaustive
fi
"$PSFM" match --database "$WORK/psfm.db" --pairs "$WORK/pairs.txt"
t2=$(now)

echo "== COLMAP"
c0=$(now)
colmap feature_extractor --database_path "$WORK/colmap.db" --image_path "$IMAGES" \
  --ImageReader.single_camera 1 --SiftExtraction.use_gpu 0 --SiftExtraction.max_num_features 8192 \
  --SiftExtraction.max_image_size 3200 "${CAMERA_COLMAP[@]}" > "$WORK/colmap_extract.log" 2>&1
c1=$(now)
if [[ $MODE == vocab ]]; then
  colmap vocab_tree_builder --database_path "$WORK/colmap.db" --vocab_tree_path "$WORK/colmap_tree.bin" \
    --num_visual_words 4096 > "$WORK/colmap_tree.log" 2>&1
  colmap vocab_tree_matcher --database_path "$WORK/colmap.db" --VocabTreeMatching.vocab_tree_path \
    "$WORK/colmap_tree.bin" --SiftMatching.use_gpu 0 > "$WORK/colmap_match.log" 2>&1
else
  colmap exhaustive_matcher --database_path "$WORK/colmap.db" --SiftMatching.use_gpu 0 \
    > "$WORK/colmap_match.log" 2>&1
fi
c2=$(now)

pe=$(elapsed "$t0" "$t1"); pm=$(elapsed "$t1" "$t2")
ce=$(elapsed "$c0" "$c1"); cm=$(elapsed "$c1" "$c2")
IFS='|' read -r p_pairs p_inl <<< "$(count "$WORK/psfm.db")"
IFS='|' read -r c_pairs c_inl <<< "$(count "$WORK/colmap.db")"
n=$(ls "$IMAGES" | wc -l)
echo
echo "images: $n   matching: $MODE   work dir: $WORK"
printf "%-22s %12s %12s %10s\n" stage "psfm [s]" "COLMAP [s]" "COLMAP/psfm"
printf "%-22s %12s %12s %10s\n" extraction "$pe" "$ce" "$(python3 -c "print(f'{$ce/$pe:.2f}')")"
printf "%-22s %12s %12s %10s\n" "pairs+match+verify" "$pm" "$cm" "$(python3 -c "print(f'{$cm/$pm:.2f}')")"
printf "%-22s %12s %12s\n" "verified pairs" "$p_pairs" "$c_pairs"
printf "%-22s %12s %12s\n" "verified inliers" "$p_inl" "$c_inl"

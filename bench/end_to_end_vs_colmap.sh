#!/usr/bin/env bash
# Issue 13 benchmark: a user's folder of uncalibrated images, end to end, psfm against COLMAP 3.8
# (CPU) in one invocation, both with their defaults and no calibration:
#   psfm:   `psfm reconstruct --images DIR` (EXIF cameras, self-calibration, retrieval + GPS pairs,
#           WCDS + clusters + merging, GPS alignment)
#   COLMAP: feature_extractor (one camera per image from EXIF, its default), spatial_matcher when
#           the images carry GPS (else exhaustive_matcher), mapper.
# Prints the wall time of each and the ratio, registered images (psfm's one model against
# COLMAP's largest), reprojection error, the agreement of the two models (similarity-aligned camera
# centres, RMSE as a share of the survey's extent) and psfm's GPS residuals (median horizontal).
#
#   bench/end_to_end_vs_colmap.sh IMAGE_DIR [WORK_DIR]
# Env: PSFM (build/psfm), THREADS (2), PSFM_ARGS (extra reconstruct options, e.g.
# "--cluster-size 20" to force small clusters), SKIP_COLMAP=1 (reuse WORK_DIR/colmap of an
# earlier run), MAX_FEATURES / MAX_IMAGE_SIZE (8192 / 3200, both tools; COLMAP's defaults), GSD.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/bench/common.sh"
IMAGES=$(cd "$1" && pwd)
WORK=${2:-$(mktemp -d)}
PSFM=${PSFM:-$ROOT/build/psfm}
THREADS=${THREADS:-2}
MAX_FEATURES=${MAX_FEATURES:-8192}
MAX_IMAGE_SIZE=${MAX_IMAGE_SIZE:-3200}
read -r -a EXTRA <<< "${PSFM_ARGS:-}"
export QT_QPA_PLATFORM=offscreen
mkdir -p "$WORK"

rm -rf "$WORK/psfm"
echo "== psfm reconstruct ${EXTRA[*]}"
run_timed PSF "$WORK/psfm.log" "$PSFM" reconstruct --images "$IMAGES" --output "$WORK/psfm" \
  --threads "$THREADS" --seed 1 --max-features "$MAX_FEATURES" --max-image-size "$MAX_IMAGE_SIZE" "${EXTRA[@]}" || true
RSS_PSF=$(psfm_peak_mib "$WORK/psfm/report.json" "${RSS_PSF:-0}")

if [[ ${SKIP_COLMAP:-0} != 1 ]]; then
  rm -rf "$WORK/colmap"; mkdir -p "$WORK/colmap/model"
  C=$WORK/colmap
  echo "== COLMAP feature_extractor + matcher + mapper"
  t0=$(date +%s.%N)
  run_timed CEX "$C/extract.log" colmap feature_extractor --database_path "$C/db.db" --image_path "$IMAGES" \
    --SiftExtraction.use_gpu 0 --SiftExtraction.num_threads "$THREADS" \
    --SiftExtraction.max_num_features "$MAX_FEATURES" --SiftExtraction.max_image_size "$MAX_IMAGE_SIZE"
  gps=$(sqlite3 "$C/db.db" "SELECT COUNT(*) FROM images WHERE prior_tx IS NOT NULL AND prior_tx != 0;")
  if [[ $gps -ge 3 ]]; then
    MATCHER=spatial
    run_timed CMA "$C/match.log" colmap spatial_matcher --database_path "$C/db.db" \
      --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$THREADS"
  else
    MATCHER=exhaustive
    run_timed CMA "$C/match.log" colmap exhaustive_matcher --database_path "$C/db.db" \
      --SiftMatching.use_gpu 0 --SiftMatching.num_threads "$THREADS"
  fi
  run_timed CMP "$C/mapper.log" colmap mapper --database_path "$C/db.db" --image_path "$IMAGES" \
    --output_path "$C/model" --Mapper.num_threads "$THREADS" || true
  t1=$(date +%s.%N)
  WALL_COL=$(python3 -c "print(f'{$t1-$t0:.2f}')")
  RSS_COL=$(printf '%s\n' "$RSS_CEX" "$RSS_CMA" "$RSS_CMP" | sort -n | tail -1)
  echo "$WALL_COL $RSS_COL $WALL_CEX $WALL_CMA $WALL_CMP $MATCHER" > "$C/times.txt"
fi
read -r WALL_COL RSS_COL WALL_CEX WALL_CMA WALL_CMP MATCHER < "$WORK/colmap/times.txt"
# COLMAP's largest model (sub-models are numbered 0, 1, ...).
best=""; best_n=0
for d in "$WORK"/colmap/model/*/; do
  [[ -f $d/images.bin ]] || continue
  n=$(colmap model_analyzer --path "$d" 2>&1 | awk '/Registered images/ {print $NF}')
  if [[ ${n:-0} -gt $best_n ]]; then best=$d; best_n=$n; fi
done
nmodels=$(ls -d "$WORK"/colmap/model/*/ 2>/dev/null | wc -l)
if [[ -d $WORK/psfm/sparse ]]; then
  "$PSFM" compare --model "$WORK/psfm/sparse" --output "$WORK/psfm_cmp.json" > /dev/null || true
  if [[ -n $best ]]; then
    "$PSFM" compare --model "$WORK/psfm/sparse" --ground-truth "$best" --gsd "${GSD:-1}" \
      --output "$WORK/agreement.json" > /dev/null || true
  fi
fi
if [[ -n $best ]]; then
  "$PSFM" compare --model "$best" --output "$WORK/colmap_cmp.json" > /dev/null || true
  rm -rf "$WORK/colmap/best_txt"; mkdir -p "$WORK/colmap/best_txt"
  colmap model_converter --input_path "$best" --output_path "$WORK/colmap/best_txt" --output_type TXT > /dev/null
fi
python3 - "$WORK" "$IMAGES" "$WALL_PSF" "$RSS_PSF" "$WALL_COL" "$RSS_COL" "$WALL_CEX" "$WALL_CMA" "$WALL_CMP" \
  "$MATCHER" "$nmodels" "$best" <<'PY'
import json, os, sys, math
w, images, wp, rp, wc, rc, cex, cma, cmp_, matcher, nmodels, best = sys.argv[1:]
def load(p):
    p = os.path.join(w, p)
    return json.load(open(p)) if os.path.exists(p) else {}
ps, cs, ag, rep = load("psfm_cmp.json"), load("colmap_cmp.json"), load("agreement.json"), load("psfm/report.json")
n = len([f for f in os.listdir(images) if not f.startswith(".")])
stages = {s["name"]: s["time_s"] for s in rep.get("stages", [])}
def colmap_extent():  # bounding-box diagonal of COLMAP's camera centres
    path = os.path.join(w, "colmap/best_txt/images.txt")
    if not os.path.exists(path): return None
    lines = [l.split() for l in open(path) if l.strip() and not l.startswith("#")][0::2]
    cs = []
    for l in lines:
        qw, qx, qy, qz, tx, ty, tz = map(float, l[1:8])
        R = [[1-2*(qy*qy+qz*qz), 2*(qx*qy-qz*qw), 2*(qx*qz+qy*qw)],
             [2*(qx*qy+qz*qw), 1-2*(qx*qx+qz*qz), 2*(qy*qz-qx*qw)],
             [2*(qx*qz-qy*qw), 2*(qy*qz+qx*qw), 1-2*(qx*qx+qy*qy)]]
        cs.append([-(R[0][i]*tx + R[1][i]*ty + R[2][i]*tz) for i in range(3)])
    return math.sqrt(sum((max(c[i] for c in cs) - min(c[i] for c in cs))**2 for i in range(3)))
print(f"\nimages: {images} ({n} files)   work dir: {w}")
print(f"{'':34s} {'psfm':>12s} {'COLMAP 3.8':>12s} {'COLMAP/psfm':>12s}")
print(f"{'end to end [s]':34s} {float(wp):12.1f} {float(wc):12.1f} {float(wc)/float(wp):12.2f}")
print(f"{'  stages':34s} {' '.join(f'{k} {v:.0f}' for k, v in stages.items())}")
print(f"{'  COLMAP extract/match/map [s]':34s} {'':12s} {float(cex):.0f}/{float(cma):.0f}/{float(cmp_):.0f} ({matcher})")
print(f"{'peak memory [MiB]':34s} {rp:>12s} {rc:>12s}")
print(f"{'registered (largest model)':34s} {str(ps.get('num_registered','n/a')):>12s} {str(cs.get('num_registered','n/a')):>12s}"
      f"   COLMAP models: {nmodels}")
def f(v, spec=".3f"): return format(v, spec) if isinstance(v, (int, float)) else "n/a"
print(f"{'mean reprojection error [px]':34s} {f(ps.get('mean_reprojection_error_px')):>12s} {f(cs.get('mean_reprojection_error_px')):>12s}")
print(f"{'3D points':34s} {str(ps.get('num_points3D','n/a')):>12s} {str(cs.get('num_points3D','n/a')):>12s}")
if ag:
    extent = colmap_extent()
    rmse = ag.get("center_error_rmse_m")
    share = f"{100*rmse/extent:.3f}% of extent {extent:.3g}" if extent and rmse is not None else ""
    print(f"{'centres vs COLMAP: RMSE':34s} {f(rmse, '.4g'):>12s} {share}")
    print(f"{'  common images / rotation median [deg]':34s} {str(ag.get('num_alignment_inliers','n/a')):>12s} {f(ag.get('rotation_error_median_deg'), '.3f'):>12s}")
gps = rep.get("gps_alignment", {})
if gps:
    print(f"{'GPS alignment':34s} {str(gps.get('success')):>12s}  inliers {gps.get('num_inliers')}/{gps.get('num_images_with_gps')}"
          f", median |horizontal| {f(gps.get('median_horizontal_m'), '.2f')} m, vertical {f(gps.get('median_vertical_m'), '.2f')} m")
m = rep.get("merge", {})
if m: print(f"{'merge':34s} {len(m.get('merges', []))} merged, unmerged {m.get('unmerged')}, resected {m.get('resected_images')}")
print(f"{'WCDS / clusters':34s} {rep.get('wcds', {}).get('size','?')} images, cluster sizes {rep.get('clusters', {}).get('sizes','?')}")
cal = rep.get("intrinsics")
if cal: print(f"{'intrinsics':34s} {json.dumps(cal)[:300]}")
PY

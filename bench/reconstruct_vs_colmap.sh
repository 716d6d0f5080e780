#!/usr/bin/env bash
# Issue 5 benchmark: `psfm reconstruct` (parallel: WCDS + clusters + merging) vs
# `psfm reconstruct --mode incremental` vs COLMAP 3.8 `colmap mapper`, on the same synthetic
# track-level block database, in one invocation. For each block prints wall time, peak memory
# (/usr/bin/time -v; for psfm the larger of it and report.json's), registered images, 3D points, mean reprojection error and ground-truth
# errors (psfm compare), and the time ratios.
#
#   bench/reconstruct_vs_colmap.sh [BLOCKS] [WORK_DIR]
#   BLOCKS: space-separated rig:images list, default "nadir:1000 oblique:750" (the issue's sizes);
#   e.g. bench/reconstruct_vs_colmap.sh "nadir:250" /tmp/rb    (a quick first run)
# Env: PSFM (default build/psfm), THREADS (default 2), CLUSTER_SIZE (default 100), SKIP_COLMAP=1,
# SKIP_INCREMENTAL=1 (leave out the psfm --mode incremental run), INTRINSICS (fixed; auto: psfm
# self-calibrates, as `psfm reconstruct` does by default on a database without --camera),
# REPEAT_AFTER=1 (run psfm parallel once more after COLMAP, into parallel_after/, and print both
# ratios: the machine's speed drifts, so two psfm runs bracketing COLMAP's give the spread),
# SKIP_REFERENCE=1 (leave out the physical reference: right after the psfm parallel run, one
# global BA of its final model from a perturbed start, BA_BENCH (default build/ba_solver_bench)
# --benchmark_filter=Reference, and the parallel run's wall time as a multiple of it; issue 18),
# SYNTH_ARGS (extra `psfm synth-block` options for every block, e.g. the dense oblique block of
# issue 18: SYNTH_ARGS="--forward-overlap 0.85 --side-overlap 0.8"; the work folders then end in
# _dense).
# All three keep the intrinsics fixed (the paper's setting: the blocks' camera is exact). Before
# session 13 psfm was not told so and self-calibrated since session 7 (its default on a database
# without --camera) while COLMAP kept them fixed.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/bench/common.sh"
BLOCKS=${1:-"nadir:1000 oblique:750"}
WORK=${2:-$(mktemp -d)}
PSFM=${PSFM:-$ROOT/build/psfm}
THREADS=${THREADS:-2}
CLUSTER_SIZE=${CLUSTER_SIZE:-100}
export QT_QPA_PLATFORM=offscreen

for block in $BLOCKS; do
  RIG=${block%%:*}; N=${block##*:}
  W=$WORK/${RIG}_$N${SYNTH_ARGS:+_dense}
  rm -rf "$W"; mkdir -p "$W/colmap_model" "$W/empty_images"
  "$PSFM" synth-block --output "$W/block" --images "$N" --rig "$RIG" --seed 1 ${SYNTH_ARGS:-} > "$W/synth.log"
  DB=$W/block/database.db
  GT=$W/block/ground_truth
  GSD=$(python3 -c "import json; print(json.load(open('$W/block/ground_truth/synth_block.json'))['gsd_m'])")
  run_timed PAR "$W/parallel.log" "$PSFM" reconstruct --database "$DB" --output "$W/parallel" \
    --threads "$THREADS" --cluster-size "$CLUSTER_SIZE" --seed 1 --intrinsics "${INTRINSICS:-fixed}"
  RSS_PAR=$(psfm_peak_mib "$W/parallel/report.json" "$RSS_PAR")
  REF_S=0
  BA_BENCH=${BA_BENCH:-$ROOT/build/ba_solver_bench}
  if [[ "${SKIP_REFERENCE:-0}" != 1 && -x "$BA_BENCH" ]]; then
    PSFM_BA_MODEL="$W/parallel/sparse" "$BA_BENCH" --benchmark_filter=Reference --benchmark_format=json \
      > "$W/reference.json" 2> "$W/reference.log"
    REF_S=$(python3 -c "import json; print(json.load(open('$W/reference.json'))['benchmarks'][0]['real_time'])")
  fi
  "$PSFM" compare --model "$W/parallel/sparse" --ground-truth "$GT" --gsd "$GSD" --output "$W/par_cmp.json" > /dev/null
  WALL_INC=0; RSS_INC=0
  if [[ "${SKIP_INCREMENTAL:-0}" != 1 ]]; then
    run_timed INC "$W/incremental.log" "$PSFM" reconstruct --database "$DB" --output "$W/incremental" \
      --mode incremental --threads "$THREADS" --seed 1 --intrinsics "${INTRINSICS:-fixed}"
    RSS_INC=$(psfm_peak_mib "$W/incremental/report.json" "$RSS_INC")
    "$PSFM" compare --model "$W/incremental/sparse" --ground-truth "$GT" --gsd "$GSD" --output "$W/inc_cmp.json" > /dev/null
  fi
  WALL_COL=0; RSS_COL=0
  if [[ "${SKIP_COLMAP:-0}" != 1 ]]; then
    cp "$DB" "$W/colmap.db"
    run_timed COL "$W/colmap.log" colmap mapper --database_path "$W/colmap.db" --image_path "$W/empty_images" \
      --output_path "$W/colmap_model" --Mapper.num_threads "$THREADS" \
      --Mapper.ba_refine_focal_length 0 --Mapper.ba_refine_principal_point 0 --Mapper.ba_refine_extra_params 0
    "$PSFM" compare --model "$W/colmap_model/0" --ground-truth "$GT" --gsd "$GSD" --output "$W/col_cmp.json" > /dev/null
  fi
  WALL_PAR2=0
  if [[ "${REPEAT_AFTER:-0}" == 1 ]]; then
    run_timed PAR2 "$W/parallel_after.log" "$PSFM" reconstruct --database "$DB" --output "$W/parallel_after" \
      --threads "$THREADS" --cluster-size "$CLUSTER_SIZE" --seed 1 --intrinsics "${INTRINSICS:-fixed}"
    echo "psfm parallel after COLMAP: wall $WALL_PAR2 s, CPU $CPU_PAR2 s (before COLMAP: wall $WALL_PAR s, CPU $CPU_PAR s)"
  fi
  python3 - "$W" "$RIG" "$N" "$WALL_PAR" "$RSS_PAR" "$WALL_INC" "$RSS_INC" "$WALL_COL" "$RSS_COL" "$WALL_PAR2" "$REF_S" <<'PY'
import json, os, sys
w, rig, n, wp, rp, wi, ri, wc, rc, wp2, ref = sys.argv[1:]
def load(name):
    path = f"{w}/{name}_cmp.json"
    return json.load(open(path)) if os.path.exists(path) else {}
cmp = [load("par"), load("inc"), load("col")]
rep = json.load(open(f"{w}/parallel/report.json"))
rows = [("wall time [s]", wp, wi, wc), ("peak memory [MiB]", rp, ri, rc)]
for key, label in [("num_registered", "registered images"), ("num_points3D", "3D points"),
                   ("mean_reprojection_error_px", "mean reproj. error [px]"),
                   ("center_error_rmse_m", "centre RMSE [m]"), ("center_error_rmse_gsd", "centre RMSE [GSD]"),
                   ("center_error_max_m", "centre max error [m]"),
                   ("rotation_error_median_deg", "rotation error median [deg]")]:
    rows.append((label,) + tuple(c.get(key, "n/a") for c in cmp))
print(f"\nblock: {rig}, {n} images (work dir {w}); WCDS {rep['wcds']['size']} images "
      f"({100*rep['wcds']['ratio']:.1f}%), {rep['clusters']['count']} clusters, "
      f"{len(rep['missing_images'])} images missing in the parallel model")
print(f"{'':30s} {'psfm parallel':>14s} {'psfm incr.':>14s} {'COLMAP 3.8':>14s}")
for label, *vals in rows:
    print(f"{label:30s} " + " ".join(f"{v:>14.4g}" if isinstance(v, float) else f"{str(v):>14s}" for v in vals))
for s in rep["stages"]:
    print(f"  parallel stage {s['name']:14s} {s['time_s']:8.2f} s  CPU {s.get('cpu_s', 0):8.2f} s  "
          f"{s['peak_memory_mb']:8.1f} MiB  {s['summary']}")
if float(wp) > 0:
    ratios = [f"{name}/parallel: {float(v)/float(wp):.2f}" for name, v in [("incremental", wi), ("COLMAP", wc)] if float(v) > 0]
    if ratios: print("time ratio " + ", ".join(ratios))
if float(ref) > 0:
    b = json.load(open(f"{w}/reference.json"))["benchmarks"][0]
    print(f"physical reference: one global BA of the parallel model from a perturbed start {float(ref):.1f} s "
          f"({b.get('label', '')}, {b.get('ba_iterations', 0):.0f} iterations); parallel wall time / reference: "
          f"{float(wp)/float(ref):.2f}x (goal <= 3)")
if float(wp2) > 0 and float(wc) > 0:
    print(f"time ratio COLMAP/parallel, psfm run after COLMAP: {float(wc)/float(wp2):.2f} "
          f"(spread of the two psfm runs: {float(wp):.1f} and {float(wp2):.1f} s)")
PY
done

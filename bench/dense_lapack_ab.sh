#!/usr/bin/env bash
# Session 21 benchmark: `psfm reconstruct` with the dense Schur BAs factored by LAPACK (OpenBLAS,
# the default from 200 variable images: --dense-lapack-min-images 200) against Eigen
# (--dense-lapack-min-images 0), same binary, same database, in one invocation. For each block the
# runs alternate Eigen, LAPACK, LAPACK, Eigen (REPEATS=2; 1: Eigen, LAPACK), so a drift of the
# machine's speed shows as the spread of the two runs of each. Prints per run wall and CPU time,
# the final BA's time, solver, dense library and iterations, the registered images and the centre
# RMSE against the ground truth (psfm compare), and the time ratios Eigen / LAPACK.
#
#   bench/dense_lapack_ab.sh [BLOCKS] [WORK_DIR]
#   BLOCKS: space-separated rig:images[:dense], default "oblique:750 oblique:750:dense";
#   dense: the dense oblique block of issue 18 (--forward-overlap 0.85 --side-overlap 0.8).
# Env: PSFM (default build/psfm), THREADS (default 2), CLUSTER_SIZE (default 100), REPEATS (2).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
source "$ROOT/bench/common.sh"
BLOCKS=${1:-"oblique:750 oblique:750:dense"}
WORK=${2:-$(mktemp -d)}
PSFM=${PSFM:-$ROOT/build/psfm}
THREADS=${THREADS:-2}
CLUSTER_SIZE=${CLUSTER_SIZE:-100}
REPEATS=${REPEATS:-2}

for block in $BLOCKS; do
  IFS=: read -r RIG N DENSE <<< "$block"
  SYNTH=()
  [[ "${DENSE:-}" == dense ]] && SYNTH=(--forward-overlap 0.85 --side-overlap 0.8)
  W=$WORK/${RIG}_$N${DENSE:+_dense}
  mkdir -p "$W"
  if [[ ! -f "$W/block/database.db" ]]; then
    "$PSFM" synth-block --output "$W/block" --images "$N" --rig "$RIG" --seed 1 "${SYNTH[@]}" > "$W/synth.log"
  fi
  GSD=$(python3 -c "import json; print(json.load(open('$W/block/ground_truth/synth_block.json'))['gsd_m'])")
  order=(eigen lapack)
  [[ "$REPEATS" == 2 ]] && order=(eigen lapack lapack2 eigen2)
  for run in "${order[@]}"; do
    min=200
    [[ $run == eigen* ]] && min=0
    rm -rf "$W/$run"
    run_timed RUN "$W/$run.log" "$PSFM" reconstruct --database "$W/block/database.db" --output "$W/$run" \
      --threads "$THREADS" --cluster-size "$CLUSTER_SIZE" --seed 1 --intrinsics fixed --dense-lapack-min-images "$min"
    "$PSFM" compare --model "$W/$run/sparse" --ground-truth "$W/block/ground_truth" --gsd "$GSD" \
      --output "$W/${run}_cmp.json" > /dev/null
    echo "$WALL_RUN $CPU_RUN" > "$W/$run.time"
  done
  python3 - "$W" "$block" "${order[@]}" <<'PY'
import json, sys
w, block, runs = sys.argv[1], sys.argv[2], sys.argv[3:]
print(f"\nblock {block} ({w})")
print(f"{'run':8s} {'wall s':>8s} {'CPU s':>8s} {'final BA s':>10s} {'solver':>12s} {'dense':>6s} {'iters':>5s} "
      f"{'merge s':>8s} {'jobs s':>8s} {'reg.':>5s} {'RMSE GSD':>9s}")
walls = {}
for r in runs:
    wall, cpu = map(float, open(f"{w}/{r}.time").read().split())
    rep = json.load(open(f"{w}/{r}/report.json"))
    cmp = json.load(open(f"{w}/{r}_cmp.json"))
    ba = rep["merge"]["final_ba"]
    stages = {s["name"]: s["time_s"] for s in rep["stages"]}
    walls.setdefault(r.rstrip("2"), []).append(wall)
    print(f"{r:8s} {wall:8.1f} {cpu:8.1f} {ba['time_s']:10.1f} {ba['solver']:>12s} {ba.get('dense_library', ''):>6s} "
          f"{ba['iterations']:5d} {stages.get('merge', 0):8.1f} {stages.get('jobs', 0):8.1f} "
          f"{cmp['num_registered']:5d} {cmp['center_error_rmse_gsd']:9.5f}")
e, l = walls["eigen"], walls["lapack"]
print("wall time Eigen / LAPACK: " + ", ".join(f"{a / b:.2f}" for a, b in zip(e, l)))
PY
done

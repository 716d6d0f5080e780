#!/usr/bin/env bash
# Measures the peak memory of the Slurm elements of `psfm reconstruct --executor slurm` and prints
# it next to the --mem that psfm asks for them (tools/slurm_estimates.h):
#   extract  `--slurm-step extract` (what extract.sbatch runs) on 2, 4, 8 and 18 real-size images,
#            --threads 1 and 2 (brighton_beach 4000x2250, boruszyn_kap 4608x3456; SIFT sees them
#            downscaled to 3200 px long side, default --max-features 8192)
#   pairs    `--slurm-step pairs` (gathers the extraction shard, selects the pairs)
#   match    `--slurm-step match` (match.sbatch) on all pairs of 4 and of 8 images, --threads 1 and
#            2, and on one 18-image block (17 pairs)
#   job      `psfm reconstruct --job SPEC` (jobs.sbatch) of the WCDS and cluster jobs of synthetic
#            blocks (`psfm synth-block --images 80|200|400 --points-per-image 250`)
#   merge    the merge job (merge.sbatch: --merge-only) of the 80- and 200-image blocks
# Peak = "Maximum resident set size" of /usr/bin/time -v (for the merge, the larger of that and
# report.json's largest stage peak: psfm resets the kernel's peak mark per stage). The planning
# runs use stand-in sbatch/squeue/scancel commands (nothing is submitted); each element is then
# run here, one at a time, as its sbatch script would run it.
#   usage: bench/slurm_memory_estimates.sh PSFM WORK [BRIGHTON_IMAGES BORUSZYN_IMAGES]
#   env:   NICE (default 10), SKIP_EXTRACT=1, SKIP_JOBS=1, EXTRACT_CASES (SET:IMAGES:THREADS ...,
#          default "brighton:2:1 brighton:4:2 brighton:8:2 boruszyn:2:1 boruszyn:4:2"),
#          STAR_CASE (SET:IMAGES, default brighton:18: one block of that many images matched as a
#          star, image 1 against every other, 2 threads; "none" skips it),
#          BLOCKS ("80 200 400"), POINTS (--points-per-image, 250), CLUSTER_SIZE (40),
#          MAX_CLUSTER_JOBS (cluster jobs run per block beyond the WCDS job; default 2 for the
#          400-image block, all for the others)
# Output: WORK/raw.tsv (the measurements, appended to by each run) and WORK/memory.tsv (case,
# threads, measured MiB, estimate MiB, estimate / measured, wall s, CPU s). SKIP_EXTRACT=1
# SKIP_JOBS=1 only recomputes memory.tsv from raw.tsv with PSFM's estimates.
set -euo pipefail
PSFM=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
WORK=$2
SRC=$(cd "$(dirname "$0")/.." && pwd)
BRIGHTON=${3:-$SRC/../shared/data/brighton_beach/images}
BORUSZYN=${4:-$SRC/../shared/data/boruszyn_kap/images}
NICE=${NICE:-10}
source "$SRC/bench/common.sh"
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
RAW=$WORK/raw.tsv  # the measurements; the estimates are added at the end (psfm's own formulas)
[ -f "$RAW" ] || printf "case\tkind\timages\tthreads\tpixels\tfeatures\tmeasured_mib\tseconds\tcpu_seconds\n" >"$RAW"
renice -n "$NICE" $$ >/dev/null 2>&1 || true
measure() {  # case kind images threads pixels features measured seconds cpu_seconds
  printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n" "$@" | tee -a "$RAW"
}
# Pixels of one image as SIFT sees it (long side at most 3200 px, --max-image-size's default).
sift_pixels() {
  file -L "$1" | grep -o 'precision 8, [0-9]*x[0-9]*' | grep -o '[0-9]*x[0-9]*' |
    awk -Fx '{ s = ($1 > $2 ? $1 : $2); f = s > 3200 ? 3200 / s : 1; printf "%d", int($1 * f) * int($2 * f) }'
}

# ---- extraction and matching: the Slurm steps on real-size images ----------------------------
# A one-shard layout as `psfm reconstruct --images --executor slurm` writes it (slurm/prep.json,
# images.list); then the steps run exactly as the array scripts call them.
layout() {  # OUT IMAGE_DIR
  mkdir -p "$1/slurm"
  ls "$2" | LC_ALL=C sort >"$1/slurm/images.list"
  printf '{"extract_shards": 1, "match_shards": 1}\n' >"$1/slurm/prep.json"
}
subset() {  # DIR SOURCE N: the first N images of SOURCE (symbolic links)
  mkdir -p "$1"
  ls "$2" | LC_ALL=C sort | head -n "$3" | while read -r f; do ln -sf "$2/$f" "$1/$f"; done
}
STEP=(reconstruct --no-gps --executor slurm)
# SET N THREADS: the first N images of SET as one extraction shard (THREADS threads), then the
# pairs step (2 threads), both measured; sets name, out and pixels for the steps that follow.
extract_and_pair() {
  local set=$1 n=$2 threads=$3 src=$BRIGHTON
  [ "$set" = boruszyn ] && src=$BORUSZYN
  name=${set}_${n}
  out=$WORK/ex_$name
  rm -rf "$out" "$WORK/img_$name"
  subset "$WORK/img_$name" "$src" "$n"
  layout "$out" "$WORK/img_$name"
  run_timed EX "$WORK/ex_$name.log" "$PSFM" "${STEP[@]}" --images "$WORK/img_$name" --output "$out" --threads "$threads" \
    --slurm-step extract --slurm-shard 0
  pixels=$(sift_pixels "$WORK/img_$name/$(ls "$WORK/img_$name" | head -1)")
  measure "extract $name" extract "$n" "$threads" "$pixels" 8192 "$RSS_EX" "$WALL_EX" "$CPU_EX"
  run_timed PAIRS "$WORK/pairs_$name.log" "$PSFM" "${STEP[@]}" --images "$WORK/img_$name" --output "$out" --threads 2 \
    --slurm-step pairs
  measure "pairs $name" pairs "$n" 2 "$pixels" 8192 "$RSS_PAIRS" "$WALL_PAIRS" "$CPU_PAIRS"
}
if [ "${SKIP_EXTRACT:-0}" != 1 ]; then
  for spec in ${EXTRACT_CASES:-brighton:2:1 brighton:4:2 brighton:8:2 boruszyn:2:1 boruszyn:4:2}; do
    IFS=: read -r set n threads <<<"$spec"
    extract_and_pair "$set" "$n" "$threads"
    if [ "$n" -ge 4 ]; then
      for t in 1 2; do
        [ "$n" -eq 8 ] && [ "$t" -eq 1 ] && continue  # 28 pairs: only with 2 threads
        rm -rf "$out/shards/match"
        run_timed MATCH "$WORK/match_${name}_$t.log" "$PSFM" "${STEP[@]}" --images "$WORK/img_$name" --output "$out" \
          --threads "$t" --slurm-step match --slurm-shard 0
        measure "match $name ($((n * (n - 1) / 2)) pairs)" match "$n" "$t" "$pixels" 8192 "$RSS_MATCH" "$WALL_MATCH" "$CPU_MATCH"
      done
    fi
  done
fi

# One large block (the matcher holds the features of every image of a block): all images of a
# shard, but only the pairs of the first image with the others (IMAGES - 1 pairs), so that the
# block's memory is measured without matching all IMAGES x (IMAGES - 1) / 2 pairs.
if [ "${SKIP_EXTRACT:-0}" != 1 ] && [ "${STAR_CASE:-brighton:18}" != none ]; then
  IFS=: read -r set n <<<"${STAR_CASE:-brighton:18}"
  extract_and_pair "$set" "$n" 2
  first=$(head -1 "$out/slurm/images.list")
  tail -n +2 "$out/slurm/images.list" | sed "s|^|$first |" >"$out/shards/pairs.txt"
  run_timed MATCH "$WORK/match_${name}_star.log" "$PSFM" "${STEP[@]}" --images "$WORK/img_$name" --output "$out" \
    --threads 2 --slurm-step match --slurm-shard 0
  measure "match $name (star: $((n - 1)) pairs)" match "$n" 2 "$pixels" 8192 "$RSS_MATCH" "$WALL_MATCH" "$CPU_MATCH"
fi

# ---- reconstruction jobs and the merge on synthetic blocks -----------------------------------
if [ "${SKIP_JOBS:-0}" != 1 ]; then
  fake=$WORK/fake-slurm
  mkdir -p "$fake"
  printf '#!/bin/sh\necho $$\n' >"$fake/sbatch"      # a job id; nothing runs
  printf '#!/bin/sh\nexit 0\n' >"$fake/squeue"
  printf '#!/bin/sh\nexit 0\n' >"$fake/scancel"
  chmod +x "$fake"/*
  points=${POINTS:-250}
  for n in ${BLOCKS:-80 200 400}; do
    block=$WORK/block_${n}_p$points
    [ -f "$block/database.db" ] || "$PSFM" synth-block --output "$block" --images "$n" --points-per-image "$points" \
      --seed 3 >"$WORK/synth_${n}_p$points.log" 2>&1
    out=$WORK/rec_${n}_p$points
    rm -rf "$out"
    PATH=$fake:$PATH "$PSFM" reconstruct --database "$block/database.db" --output "$out" --executor slurm --threads 2 \
      --seed 7 --cluster-size "${CLUSTER_SIZE:-40}" --no-gps >"$WORK/plan_${n}_p$points.log" 2>&1
    max_clusters=${MAX_CLUSTER_JOBS:-$([ "$n" -ge 400 ] && echo 2 || echo 1000000)}
    # name images keypoints threads spec, WCDS first (the cluster jobs take its intrinsics)
    python3 - "$out/slurm/plan.json" <<'PY' >"$WORK/jobs_${n}_p$points.txt"
import json, sys
for j in json.load(open(sys.argv[1]))["jobs"]:
    print(j["name"], j["images"], j["keypoints"], j["threads"], j["spec"])
PY
    k=0
    all=1
    while read -r name images keypoints threads spec; do
      if [ "$name" != wcds ]; then
        k=$((k + 1))
        if [ "$k" -gt "$max_clusters" ]; then all=0; continue; fi
      fi
      run_timed JOB "$WORK/job_${n}_p${points}_$name.log" "$PSFM" reconstruct --job "$spec"
      measure "job block${n}_p$points $name" job "$images" "$threads" 0 "$keypoints" "$RSS_JOB" "$WALL_JOB" "$CPU_JOB"
    done <"$WORK/jobs_${n}_p$points.txt"
    if [ "$all" = 1 ]; then  # every job finished: the merge job, as merge.sbatch runs it
      mapfile -t margs < <(python3 -c "import json,sys; print('\n'.join(json.load(open(sys.argv[1]))['merge_arguments']))" \
        "$out/slurm/plan.json")
      run_timed MERGE "$WORK/merge_${n}_p$points.log" "$PSFM" reconstruct "${margs[@]}"
      total=$(awk '{s += $3} END {print s}' "$WORK/jobs_${n}_p$points.txt")
      measure "merge block${n}_p$points" merge "$(wc -l <"$WORK/jobs_${n}_p$points.txt")" 2 0 "$total" \
        "$(psfm_peak_mib "$out/report.json" "$RSS_MERGE")" "$WALL_MERGE" "$CPU_MERGE"
    fi
  done
fi
# ---- measured vs psfm's estimate -----------------------------------------------------------
# `psfm reconstruct --slurm-estimate KIND:...` prints the --mem (MiB) psfm asks for an element
# (tools/slurm_estimates.h): extract:PIXELS:THREADS, match:BLOCK_IMAGES:FEATURES:THREADS,
# pairs:IMAGES:FEATURES, job:KEYPOINTS (the merge: job over all keypoints).
TSV=$WORK/memory.tsv
printf "case\tthreads\tmeasured_mib\testimate_mib\testimate/measured\tseconds\tcpu_seconds\n" >"$TSV"
tail -n +2 "$RAW" | while IFS=$'\t' read -r name kind images threads pixels features measured seconds cpu; do
  case $kind in
    extract) spec=extract:$pixels:$threads ;;
    match) spec=match:$images:$features:$threads ;;
    pairs) spec=pairs:$images:$features ;;
    job | merge) spec=job:$features ;;
  esac
  est=$("$PSFM" reconstruct --slurm-estimate "$spec")
  printf "%s\t%s\t%s\t%s\t%s\t%s\t%s\n" "$name" "$threads" "$measured" "$est" "$(ratio "$est" "$measured")" "$seconds" "${cpu:--}" >>"$TSV"
done
echo "memory table: $TSV"
column -t -s $'\t' "$TSV"

#!/usr/bin/env bash
# psfm reconstruct --executor slurm on a one-node Slurm cluster that tools/start-slurm.sh brings
# up inside this test's temporary folder (stopped by PID at the end):
#   1. a 150-image synthetic block through --executor slurm --wait gives the threaded run's model
#      (same registered images, camera centres within 1e-6 m; same seed); job contract: the
#      planning run, the jobs and the merge job read the shared database immutable (the merge log
#      says so), create no -wal/-shm files beside it, and leave the file unchanged (md5);
#   2. fault: one array element is cancelled (scancel) -> --wait fails naming it, the merge job
#      never runs (no model); --resume resubmits only that element and the merge, and the result equals (1);
#   3. --images on a tiny rendered survey: extraction and matching as job arrays over shards,
#      pairs and the plan as single jobs, then the jobs and the merge: same model as the threaded
#      run and the same database content (images, cameras, keypoints, descriptors, matches,
#      two-view geometries);
#   4. fault before the jobs: a cancelled extraction element stops the chain (no pairs, no
#      plan); --resume with a matching element made to fail (PSFM_TEST_FAIL_SHARD) stops before
#      the plan; a last --resume resubmits only that element and the stages after it, and the
#      result equals (3).
#   usage: slurm_test.sh PATH/TO/psfm
# Exit 77 (ctest: skipped) only when Slurm cannot be started on this machine (no packages, not
# root); in CI tools/install-deps.sh installs it and this script starts it.
set -euo pipefail
PSFM=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
SRC=$(cd "$(dirname "$0")/../.." && pwd)
source "$SRC/tests/tools/executor_common.sh"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/psfm_slurm.XXXXXX")
trap '"$SRC/tools/start-slurm.sh" --stop "$WORK/cluster"; rm -rf "$WORK"' EXIT
cd "$WORK"
fail() {
  echo "FAIL: $*" >&2
  for log in "$WORK"/*.log "$WORK"/*/slurm/logs/*.log; do [ -f "$log" ] && { echo "--- $log" >&2; tail -8 "$log" >&2; }; done
  exit 1
}

set +e
"$SRC/tools/start-slurm.sh" "$WORK/cluster" >start.log 2>&1
rc=$?
set -e
if [ $rc -eq 2 ]; then
  echo "SKIP: Slurm cannot be started here: $(cat start.log)"
  exit 77
fi
[ $rc -eq 0 ] || fail "tools/start-slurm.sh failed: $(cat start.log)"
source "$WORK/cluster/env.sh"
cat start.log

synth_block block || fail "synth-block"
db_sum=$(md5sum <block/database.db)
REC=(reconstruct --database block/database.db --threads 2 --seed 7 --cluster-size 40 --no-gps)  # a flag too: passed to the merge job
SLURM=(--executor slurm --slurm-poll 0.3)

# ---- 1. threads vs slurm ------------------------------------------------------------------
start=$(date +%s.%N)
"$PSFM" "${REC[@]}" --output threads >threads.log 2>&1 || fail "threaded run"
threads_s=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
# A copy with nothing beside it, so that any -wal/-shm file there comes from the Slurm run.
mkdir shared && cp block/database.db shared/database.db
"$PSFM" "${REC[@]/block\/database.db/shared/database.db}" --output slurm "${SLURM[@]}" --wait >slurm.log 2>&1 ||
  fail "slurm run"
slurm_s=$(echo "$(date +%s.%N) - $start" | bc)
grep -q "merge done\|model in" slurm.log || fail "slurm --wait did not report the model"
same_model threads/sparse slurm/sparse || fail "slurm model differs from the threaded one"
[ -f slurm/slurm/jobs.sbatch ] && [ -f slurm/slurm/merge.sbatch ] || fail "no sbatch scripts in the output folder"
[ "$(md5sum <block/database.db)" = "$db_sum" ] || fail "a run changed the database"
[ "$(md5sum <shared/database.db)" = "$db_sum" ] || fail "a job or the merge changed the shared database"
[ ! -e shared/database.db-wal ] && [ ! -e shared/database.db-shm ] ||
  fail "a Slurm job opened the shared database through SQLite's WAL: $(ls shared)"
grep -q "shared/database.db: read only, with SQLite's immutable=1" slurm/slurm/logs/merge-*.log ||
  fail "the merge job did not open the database immutable"
num_jobs=$(wc -l <slurm/slurm/jobs.list)
printf "threads %.1f s, slurm %.1f s (%d array elements + merge)\n" "$threads_s" "$slurm_s" "$num_jobs"

# ---- 2. a cancelled element: no merge; --resume resubmits only it --------------------------
# --wait on it must end with the failure (and not merge).
"$PSFM" "${REC[@]}" --output fault "${SLURM[@]}" --slurm-max-running 1 --wait >fault.log 2>&1 &
waiter=$!
for ((i = 0; i < 600; ++i)); do [ -f fault/slurm/submissions.json ] && break; sleep 0.2; done
last=$((num_jobs - 1))
array=$(grep -o '"[0-9]*_'"$last"'"' fault/slurm/submissions.json | tr -d '"')
[ -n "$array" ] || fail "element $last not in fault/slurm/submissions.json"
scancel "$array"
set +e
wait $waiter
rc=$?
set -e
name=$(basename "$(sed -n "$((last + 1))p" fault/slurm/jobs.list)" .spec.json)
[ $rc -eq 1 ] || fail "--wait returned $rc after an element was cancelled (expected 1)"
grep -q "element(s) failed: $name; the merge does not run" fault.log || fail "--wait did not name the failed element"
merge=$(grep -o '"merge_job": "[0-9]*"' fault/slurm/submissions.json | grep -o '[0-9]*')
for ((i = 0; i < 600; ++i)); do  # until every element has left the queue
  [ "$(squeue -h -r -o %i | grep -c _)" -eq 0 ] && break
  sleep 0.2
done
[ "$(squeue -h -r -o %i | grep -c _)" -eq 0 ] || fail "elements still queued after 120 s"
sleep 2  # the scheduler marks the merge's dependency as failed
reason=$(squeue -h -j "$merge" -o %r)
[ "$reason" = DependencyNeverSatisfied ] || fail "merge job $merge: reason '$reason', expected DependencyNeverSatisfied"
[ ! -e fault/sparse ] && [ ! -e fault/slurm/state/merge.done ] || fail "the merge ran on partial results"
[ ! -e "fault/jobs/$name/job.json" ] || fail "the cancelled element $array finished anyway"
finished=$(ls fault/jobs/*/job.json | wc -l)
[ "$finished" -eq "$last" ] || fail "$finished of $last other elements finished"
echo "fault: element $array ($name) cancelled, merge $merge never ran, $finished/$num_jobs jobs finished"
"$PSFM" reconstruct "${SLURM[@]}" --resume fault --wait >resume.log 2>&1 || fail "resume"
grep -q "cancelled the earlier merge job $merge" resume.log || fail "resume did not cancel the stale merge job"
grep -q "submitted 1 array element(s) of $num_jobs" resume.log || fail "resume did not resubmit exactly one element"
same_model threads/sparse fault/sparse || fail "resumed model differs from the threaded one"
"$PSFM" reconstruct "${SLURM[@]}" --resume fault >resume2.log 2>&1 || fail "second resume"
grep -q "nothing to resume" resume2.log || fail "a finished run was resubmitted"

# ---- 3. --images: the stages before the jobs on Slurm --------------------------------------
"$PSFM" synth --output survey --images 24 --width 480 --height 360 --focal-px 420 --threads 2 --seed 5 \
  >synth.log 2>&1 || fail "synth"
IMG=(reconstruct --images survey/images --threads 2 --seed 7 --max-features 800 --top-k 6 --gps-neighbors 6
     --intrinsics fixed --cluster-size 12)
SHARDS=(--slurm-extract-shards 3 --slurm-match-shards 3)
db_digest() {  # content of every table, in key order (not the file's page layout)
  for t in cameras images keypoints descriptors matches two_view_geometries; do
    sqlite3 -readonly "$1" ".dump $t"
  done | md5sum
}
db_counts() {
  sqlite3 -readonly "$1" "select (select count(*) from images), (select sum(rows) from keypoints),
    (select count(*) from matches), (select sum(rows) from two_view_geometries)"
}
start=$(date +%s.%N)
"$PSFM" "${IMG[@]}" --output img_threads >img_threads.log 2>&1 || fail "threaded --images run"
img_threads_s=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
"$PSFM" "${IMG[@]}" --output img_slurm "${SLURM[@]}" "${SHARDS[@]}" --wait >img_slurm.log 2>&1 || fail "slurm --images run"
img_slurm_s=$(echo "$(date +%s.%N) - $start" | bc)
grep -q "model in" img_slurm.log || fail "slurm --images --wait did not report the model"
for f in extract pairs match plan jobs merge; do [ -f "img_slurm/slurm/$f.sbatch" ] || fail "no $f.sbatch"; done
[ "$(ls img_slurm/shards/extract/*.shard | wc -l)" -eq 3 ] && [ "$(ls img_slurm/shards/match/*.shard | wc -l)" -eq 3 ] ||
  fail "expected 3 extraction and 3 matching shards"
same_model img_threads/sparse img_slurm/sparse || fail "slurm --images model differs from the threaded one"
[ "$(db_digest img_threads/database.db)" = "$(db_digest img_slurm/database.db)" ] ||
  fail "database content differs: threads $(db_counts img_threads/database.db), slurm $(db_counts img_slurm/database.db)"
cmp -s img_threads/database.db img_slurm/database.db && identical="byte-identical file" || identical="same content"
printf "images: threads %.1f s, slurm %.1f s; database %s (images|keypoints|pairs|inliers %s)\n" "$img_threads_s" \
  "$img_slurm_s" "$identical" "$(db_counts img_slurm/database.db)"

# ---- 4. faults before the jobs --------------------------------------------------------------
"$PSFM" "${IMG[@]}" --output img_fault "${SLURM[@]}" "${SHARDS[@]}" --slurm-max-running 1 --wait >img_fault.log 2>&1 &
waiter=$!
for ((i = 0; i < 600; ++i)); do [ -f img_fault/slurm/prep_submissions.json ] && break; sleep 0.1; done
element=$(grep -o '"extract_00002": "[0-9_]*"' img_fault/slurm/prep_submissions.json | grep -o '[0-9]*_2')
[ -n "$element" ] || fail "extract_00002 not in img_fault/slurm/prep_submissions.json"
scancel "$element"
set +e
wait $waiter
rc=$?
set -e
[ $rc -eq 1 ] || fail "--wait returned $rc after an extraction element was cancelled (expected 1)"
grep -q "element(s) failed: extract_00002" img_fault.log || fail "--wait did not name the cancelled extraction element"
[ ! -e img_fault/shards/pairs.txt ] && [ ! -e img_fault/database.db ] || fail "the pairs step ran on partial extraction"
PSFM_TEST_FAIL_SHARD=match_00001 "$PSFM" reconstruct "${SLURM[@]}" --resume img_fault --wait >img_resume1.log 2>&1 &&
  fail "resume with a failing matching element succeeded"
grep -q "submitted extraction 1/3 shard(s), pairs 1, matching 3/3" img_resume1.log ||
  fail "the first resume did not resubmit exactly the missing extraction shard and the stages after it"
grep -q "element(s) failed: match_00001" img_resume1.log || fail "--wait did not name the failed matching element"
[ ! -e img_fault/slurm/plan.json ] && [ ! -e img_fault/sparse ] || fail "the plan ran on partial matches"
"$PSFM" reconstruct "${SLURM[@]}" --resume img_fault --wait >img_resume2.log 2>&1 || fail "second resume"
grep -q "submitted extraction 0/3 shard(s), pairs done, matching 1/3" img_resume2.log ||
  fail "the second resume did not resubmit exactly the failed matching shard"
same_model img_threads/sparse img_fault/sparse || fail "resumed --images model differs from the threaded one"
[ "$(db_digest img_threads/database.db)" = "$(db_digest img_fault/database.db)" ] || fail "resumed database content differs"
echo "images fault: extraction element $element cancelled and match_00001 failed; resumed model and database equal"
echo "slurm: PASS"

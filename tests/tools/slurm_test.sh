#!/usr/bin/env bash
# psfm reconstruct --executor slurm on a one-node Slurm cluster that tools/start-slurm.sh brings
# up inside this test's temporary folder (stopped by PID at the end):
#   1. a 150-image synthetic block through --executor slurm --wait gives the threaded run's model
#      (same registered images, camera centres within 1e-6 m; same seed), and the jobs leave the
#      shared database unchanged;
#   2. fault: one array element is cancelled (scancel) -> --wait fails naming it, the merge job
#      never runs (no model); --resume resubmits only that element and the merge, and the result equals (1).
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
"$PSFM" "${REC[@]}" --output slurm "${SLURM[@]}" --wait >slurm.log 2>&1 || fail "slurm run"
slurm_s=$(echo "$(date +%s.%N) - $start" | bc)
grep -q "merge done\|model in" slurm.log || fail "slurm --wait did not report the model"
same_model threads/sparse slurm/sparse || fail "slurm model differs from the threaded one"
[ -f slurm/slurm/jobs.sbatch ] && [ -f slurm/slurm/merge.sbatch ] || fail "no sbatch scripts in the output folder"
[ "$(md5sum <block/database.db)" = "$db_sum" ] || fail "a job changed the shared database"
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
echo "slurm: PASS"

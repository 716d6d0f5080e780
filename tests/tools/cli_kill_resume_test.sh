#!/usr/bin/env bash
# kill -9 in the middle of extract, match, map and reconstruct, then rerun: the rerun must
# resume and complete, the database must pass `PRAGMA integrity_check`, and the result must
# equal an uninterrupted run of the same command on the same input (features, verified pairs
# and models compared byte for byte, timings aside).
#   usage: cli_kill_resume_test.sh PATH/TO/psfm
# Prints "kill-resume: N trials, M lost" at the end; any difference is a failure (exit 1).
set -euo pipefail
PSFM=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
command -v sqlite3 >/dev/null || { echo "sqlite3 (the command-line shell) is needed" >&2; exit 1; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/psfm_kill_resume.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
TRIALS=0

fail() {
  echo "FAIL: $*" >&2
  for log in "$WORK"/*.log; do [ -f "$log" ] && { echo "--- $log" >&2; tail -5 "$log" >&2; }; done
  exit 1
}
sql() { [ -f "$1" ] && sqlite3 -readonly "$1" "$2" 2>/dev/null || echo 0; }
integrity() { [ "$(sqlite3 -readonly "$1" 'PRAGMA integrity_check')" = ok ] || fail "$1 fails PRAGMA integrity_check"; }

# kill_when LOG CONDITION CMD...: runs CMD in the background and sends SIGKILL as soon as the
# shell condition holds (polled every 20 ms). Fails when CMD ends before that (not mid-stage).
kill_when() {
  local log=$1 cond=$2
  shift 2
  "$@" >"$log" 2>&1 &
  local pid=$! i
  for ((i = 0; i < 6000; ++i)); do
    if ! kill -0 "$pid" 2>/dev/null; then
      wait "$pid" || true
      fail "'$*' ended before the kill point ($cond)"
    fi
    if eval "$cond" 2>/dev/null; then
      kill -9 "$pid" 2>/dev/null || { wait "$pid" || true; fail "'$*' ended before the kill point ($cond)"; }
      wait "$pid" 2>/dev/null || true
      TRIALS=$((TRIALS + 1))
      return 0
    fi
    sleep 0.02
  done
  kill -9 "$pid"
  fail "'$*': kill point never reached ($cond)"
}

# What a feature database holds, by image name (ids may differ), blobs hashed.
features_of() {
  sql "$1" "SELECT i.name, k.rows, hex(k.data), d.rows, hex(d.data) FROM images i JOIN keypoints k USING(image_id)
            JOIN descriptors d USING(image_id) ORDER BY i.name" | md5sum
}
pairs_of() {
  sql "$1" "SELECT i1.name, i2.name, t.rows, t.config, hex(t.data), hex(m.data) FROM two_view_geometries t
            JOIN matches m USING(pair_id)
            JOIN images i1 ON i1.image_id = t.pair_id / 2147483647
            JOIN images i2 ON i2.image_id = t.pair_id % 2147483647 ORDER BY 1, 2" | md5sum
}
# Model files of a folder (recursively), hashed; timing files (stats.json, report.*) left out.
models_of() {
  (cd "$1" && find . -type f \( -name '*.bin' -o -name '*.txt' -o -name '*.ply' \) | LC_ALL=C sort | xargs md5sum)
}

# ---- input: a small rendered survey -------------------------------------------------------
"$PSFM" synth --output survey --images 12 --width 480 --height 360 --seed 5 >synth.log 2>&1 || fail "synth"
NUM_IMAGES=$(find survey/images -type f | wc -l)
[ "$NUM_IMAGES" -ge 8 ] || fail "synth wrote $NUM_IMAGES images"
EXTRACT=(extract --images survey/images --threads 1 --max-features 800)

# ---- extract ------------------------------------------------------------------------------
"$PSFM" "${EXTRACT[@]}" --database ref.db >ref_extract.log 2>&1 || fail "extract (reference)"
kill_when kill_extract.log "[ \"\$(sql kill.db 'SELECT count(*) FROM descriptors')\" -ge 3 ]" \
  "$PSFM" "${EXTRACT[@]}" --database kill.db
done_at_kill=$(sql kill.db 'SELECT count(*) FROM descriptors')
integrity kill.db
[ "$done_at_kill" -lt "$NUM_IMAGES" ] || fail "extract finished before the kill"
"$PSFM" "${EXTRACT[@]}" --database kill.db >resume_extract.log 2>&1 || fail "extract (resumed)"
grep -q "already in the" resume_extract.log || fail "extract rerun did not resume"
integrity kill.db
[ "$(features_of kill.db)" = "$(features_of ref.db)" ] || fail "extract: resumed features differ from the reference"
echo "extract: killed after $done_at_kill/$NUM_IMAGES images, resumed, features identical"

# after_half SECONDS: a kill condition true once half of a reference run's time has passed.
after_half() { echo "[ \$(echo \"\$(date +%s.%N) - $(date +%s.%N) > $1 / 2\" | bc) = 1 ]"; }
timed() { local start; start=$(date +%s.%N); "$@"; ELAPSED=$(echo "$(date +%s.%N) - $start" | bc); }

# ---- match (one transaction per block of images: here one block, written at its end) ----------
"$PSFM" pairs --database ref.db --output pairs.txt --method exhaustive >pairs.log 2>&1 || fail "pairs"
NUM_PAIRS=$(wc -l <pairs.txt)
MATCH=(match --pairs pairs.txt --threads 1)
timed "$PSFM" "${MATCH[@]}" --database ref.db >ref_match.log 2>&1 || fail "match (reference)"
kill_when kill_match.log "$(after_half "$ELAPSED")" "$PSFM" "${MATCH[@]}" --database kill.db
done_at_kill=$(sql kill.db 'SELECT count(*) FROM two_view_geometries')
integrity kill.db
[ "$done_at_kill" -lt "$NUM_PAIRS" ] || fail "match finished before the kill"
"$PSFM" "${MATCH[@]}" --database kill.db >resume_match.log 2>&1 || fail "match (resumed)"
integrity kill.db
[ "$(pairs_of kill.db)" = "$(pairs_of ref.db)" ] || fail "match: resumed pairs differ from the reference"
echo "match: killed at half its run time with $done_at_kill/$NUM_PAIRS pairs committed, resumed, verified pairs identical"

# ---- map ----------------------------------------------------------------------------------
MAP=(map --database ref.db --threads 1)
timed "$PSFM" "${MAP[@]}" --output map_ref >ref_map.log 2>&1 || fail "map (reference)"
map_s=$ELAPSED
db_sum=$(md5sum <ref.db)
kill_when kill_map.log "$(after_half "$map_s")" "$PSFM" "${MAP[@]}" --output map_kill
[ ! -e map_kill ] || [ -z "$(ls -A map_kill)" ] || fail "map: a killed run left a partial map_kill/"
"$PSFM" "${MAP[@]}" --output map_kill >resume_map.log 2>&1 || fail "map (rerun)"
[ "$(models_of map_kill)" = "$(models_of map_ref)" ] || fail "map: rerun model differs from the reference"
[ "$(md5sum <ref.db)" = "$db_sum" ] || fail "map changed its input database"
integrity ref.db
echo "map: killed at half its run time ($map_s s), rerun identical, database untouched"

# ---- reconstruct (extract .. jobs .. merge), killed twice ------------------------------------
REC=(reconstruct --images survey/images --threads 1)
"$PSFM" "${REC[@]}" --output rec_ref >ref_rec.log 2>&1 || fail "reconstruct (reference)"
kill_when kill_rec1.log "[ \"\$(sql rec_kill/database.db 'SELECT count(*) FROM descriptors')\" -ge 3 ]" \
  "$PSFM" "${REC[@]}" --output rec_kill
integrity rec_kill/database.db
kill_when kill_rec2.log "ls rec_kill/jobs/*.spec.json >/dev/null 2>&1" "$PSFM" "${REC[@]}" --output rec_kill
integrity rec_kill/database.db
"$PSFM" "${REC[@]}" --output rec_kill >resume_rec.log 2>&1 || fail "reconstruct (resumed)"
integrity rec_kill/database.db
[ "$(features_of rec_kill/database.db)" = "$(features_of rec_ref/database.db)" ] || fail "reconstruct: features differ"
[ "$(pairs_of rec_kill/database.db)" = "$(pairs_of rec_ref/database.db)" ] || fail "reconstruct: pairs differ"
[ "$(models_of rec_kill/sparse)" = "$(models_of rec_ref/sparse)" ] || fail "reconstruct: resumed model differs"
echo "reconstruct: killed in extract and in jobs, resumed, database and model identical"

echo "kill-resume: $TRIALS trials, 0 lost"

#!/usr/bin/env bash
# The psfm binary on damaged or foreign inputs (issue 16, defects 2, 3 and 6): a corrupt
# database is exit 2 with a message naming it (never a short read with exit 0); read-only
# commands leave another tool's database byte for byte unchanged; unphysical cameras.txt
# parameters are exit 2 naming the file; 1x1 and blank images are warned about and left out.
#   usage: cli_input_integrity_test.sh PATH/TO/psfm
set -euo pipefail
PSFM=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
command -v sqlite3 >/dev/null || { echo "sqlite3 (the command-line shell) is needed" >&2; exit 1; }
WORK=$(mktemp -d "${TMPDIR:-/tmp}/psfm_input_integrity.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
CASES=0

fail() { echo "FAIL: $*" >&2; exit 1; }
# expect CODE NEEDLE CMD...: CMD exits with CODE and its stderr+stdout contain NEEDLE.
expect() {
  local code=$1 needle=$2 rc=0
  shift 2
  "$@" >out.log 2>&1 || rc=$?
  [ "$rc" = "$code" ] || { cat out.log >&2; fail "'$*' exited $rc, expected $code"; }
  grep -qF -- "$needle" out.log || { cat out.log >&2; fail "'$*' does not say '$needle'"; }
  CASES=$((CASES + 1))
}

# A block database with verified pairs, then one of its two_view_geometries leaf pages overwritten.
"$PSFM" synth-block --output block --images 20 --seed 3 >synth.log 2>&1 || fail "synth-block"
cp block/database.db corrupt.db
pages=$(($(stat -c %s corrupt.db) / 4096))
root=$(sqlite3 corrupt.db "SELECT rootpage FROM sqlite_master WHERE name='two_view_geometries'")
leaf=$(sqlite3 corrupt.db "SELECT pageno FROM dbstat WHERE name='two_view_geometries' AND pagetype='leaf'
                           ORDER BY pageno LIMIT 1 OFFSET 3" 2>/dev/null || true)
[ -n "$leaf" ] || leaf=$((pages - 3))
printf '\xff%.0s' $(seq 16) | dd of=corrupt.db bs=1 seek=$(((leaf - 1) * 4096)) conv=notrunc status=none
[ "$(sqlite3 corrupt.db 'PRAGMA integrity_check' 2>/dev/null | head -1)" != ok ] || fail "the page overwrite did not corrupt"
for cmd in "database --info" "graph --output g" "map --output m"; do
  # shellcheck disable=SC2086
  expect 2 "corrupt.db: the database is corrupt" "$PSFM" $cmd --database corrupt.db
  grep -qF 'PRAGMA integrity_check' out.log || fail "$cmd: no integrity_check hint"
done

# Another tool's database (two COLMAP tables, rollback journal): read-only commands fail by
# name and change nothing (same bytes, no new table, journal mode still delete).
sqlite3 other.db "CREATE TABLE cameras (camera_id INTEGER PRIMARY KEY, model INTEGER, width INTEGER,
                  height INTEGER, params BLOB, prior_focal_length INTEGER);
                  CREATE TABLE images (image_id INTEGER PRIMARY KEY, name TEXT, camera_id INTEGER,
                  prior_tx REAL, prior_ty REAL, prior_tz REAL);"
sum=$(md5sum <other.db)
for cmd in "database --info" "pairs --output p.txt" "graph --output g2" "map --output m2"; do
  # shellcheck disable=SC2086
  expect 2 "other.db: has no table" "$PSFM" $cmd --database other.db
  [ "$(md5sum <other.db)" = "$sum" ] || fail "$cmd changed other.db"
done
[ "$(sqlite3 other.db 'PRAGMA journal_mode')" = delete ] || fail "journal mode changed"
[ "$(sqlite3 other.db "SELECT count(*) FROM sqlite_master WHERE type='table'")" = 2 ] || fail "tables added"
[ ! -e other.db-wal ] || fail "other.db-wal created"
# A complete database in rollback-journal mode stays so after --info.
cp block/database.db full.db
sqlite3 full.db 'PRAGMA journal_mode=DELETE' >/dev/null
sum=$(md5sum <full.db)
expect 0 "verified pairs" "$PSFM" database --info --database full.db
[ "$(md5sum <full.db)" = "$sum" ] && [ "$(sqlite3 full.db 'PRAGMA journal_mode')" = delete ] ||
  fail "database --info changed a complete database"

# A database in WAL mode with nothing beside it (as synth-block leaves it): `reconstruct
# --database` reads it immutable, so its bytes stay and no -wal/-shm file appears beside it.
mkdir walcopy && cp block/database.db walcopy/database.db
sum=$(md5sum <walcopy/database.db)
expect 0 "read only, with SQLite's immutable=1" "$PSFM" reconstruct --database walcopy/database.db --output rec_wal
[ "$(md5sum <walcopy/database.db)" = "$sum" ] || fail "reconstruct --database changed its input database"
[ "$(ls walcopy)" = database.db ] || fail "reconstruct --database left files beside its input: $(ls walcopy)"

# Images: a 1x1 PNG and a blank one are warned about by name and left out.
mkdir images
"$PSFM" synth --output survey --images 4 --width 320 --height 240 --seed 2 >synth2.log 2>&1 || fail "synth"
cp "$(find survey/images -type f | sort | head -1)" images/good.jpg
printf 'P5\n1 1\n255\n\x80' >images/tiny.pgm
{ printf 'P5\n200 150\n255\n'; head -c 30000 /dev/zero | tr '\0' 'Z'; } >images/blank.pgm
expect 0 "tiny.pgm: image is 1x1 pixels, too small" "$PSFM" extract --images images --database img.db
grep -qF "blank.pgm: only 0 features found" out.log || fail "the blank image was not warned about"
[ "$(sqlite3 img.db 'SELECT count(*) FROM images')" = 1 ] || fail "the 1x1 image was written to the database"

# cameras.txt: principal point outside the image, k1 = 5.
for params in "PINHOLE 320 240 300 300 9000 120" "SIMPLE_RADIAL 320 240 300 160 120 5"; do
  echo "1 $params" >cameras.txt
  expect 2 "cameras.txt:1: camera 1:" "$PSFM" extract --images images --database cam.db --camera cameras.txt
done
grep -qF "not physical" out.log || fail "k1 = 5 without the reason"

echo "input-integrity: $CASES cases, all handled"

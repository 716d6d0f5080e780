#!/usr/bin/env bash
# Issue 14 "Pairs": how many pairs each selection rule proposes and what share of the pairs that
# really match it recalls. The truth is the database's own exhaustive verification: pairs with
# at least MIN_INLIERS (50, the match-graph threshold) verified inliers after `psfm match`
# without --pairs (run it first, or give a database that has it).
#
#   bench/pairs_recall.sh DATABASE [WORK_DIR] ["ARGS1" "ARGS2" ...]
# Each ARGS is one `psfm pairs` configuration, default: the paper's top-K 100, top-K 50, 30, 20,
# the adaptive default, GPS neighbours and both.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DB=$1
WORK=${2:-$(mktemp -d)}
shift $(( $# >= 2 ? 2 : $# ))
PSFM=${PSFM:-$ROOT/build/psfm}
MIN_INLIERS=${MIN_INLIERS:-50}
CONFIGS=("$@")
if [[ ${#CONFIGS[@]} -eq 0 ]]; then
  CONFIGS=("--method retrieval --top-k 100" "--method retrieval --top-k 50" "--method retrieval --top-k 30"
           "--method retrieval --top-k 20" "--method retrieval" "--method gps" "--method both")
fi
mkdir -p "$WORK"
n=$(sqlite3 "$DB" "SELECT COUNT(*) FROM images;")
truth=$(sqlite3 "$DB" "SELECT COUNT(*) FROM two_view_geometries WHERE rows >= $MIN_INLIERS;")
echo "database $DB: $n images, $truth pairs with >= $MIN_INLIERS verified inliers (of $((n * (n - 1) / 2)) pairs)"
printf "%-46s %8s %8s %8s\n" "psfm pairs" "pairs" "share" "recall"
i=0
for cfg in "${CONFIGS[@]}"; do
  i=$((i + 1))
  read -r -a args <<< "$cfg"
  out=$WORK/pairs_$i.txt
  rm -f "$out"
  if ! "$PSFM" pairs --database "$DB" --output "$out" "${args[@]}" > "$WORK/pairs_$i.log" 2>&1; then
    printf "%-46s %8s\n" "$cfg" "failed: $(tail -1 "$WORK/pairs_$i.log")"; continue
  fi
  python3 - "$DB" "$out" "$MIN_INLIERS" "$cfg" <<'PY'
import sqlite3, sys
db, path, min_inl, cfg = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
names = dict(con.execute("SELECT image_id, name FROM images"))
truth = set()
for pid, rows in con.execute("SELECT pair_id, rows FROM two_view_geometries WHERE rows >= ?", (min_inl,)):
    b = pid % 2147483647; a = (pid - b) // 2147483647
    truth.add(frozenset((names[a], names[b])))
pairs = {frozenset(l.split()[:2]) for l in open(path) if l.strip() and not l.startswith("#")}
n = len(names)
recall = len(truth & pairs) / len(truth) if truth else float("nan")
print(f"{cfg:46s} {len(pairs):8d} {len(pairs) / (n * (n - 1) / 2):8.1%} {recall:8.3f}")
PY
done

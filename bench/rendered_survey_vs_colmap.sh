#!/usr/bin/env bash
# Issues 13 and 14 on a rendered survey with ground truth, in one invocation: `psfm synth` renders
# a survey (real JPEGs with EXIF focal and GPS, Brown distortion, the principal point off centre),
# then bench/end_to_end_vs_colmap.sh runs psfm and COLMAP 3.8 end to end on its images with no
# calibration, and this script adds what only the ground truth gives:
#  - camera-centre RMSE of both models against the true cameras (similarity-aligned, in GSD);
#  - the recall of the truly overlapping pairs (ground_truth/overlap_pairs.txt, pairs sharing at
#    least MIN_OVERLAP of their footprint) by the pairs each side matched, and by the pairs each
#    side verified (psfm: >= 15 inliers, COLMAP: any two-view geometry with inliers), with the
#    number of pairs matched.
#
#   bench/rendered_survey_vs_colmap.sh [NUM_IMAGES] [WORK_DIR]
# Env: RIG (nadir|oblique, default nadir), SYNTH_ARGS (extra `psfm synth` options), MIN_OVERLAP
# (0.3), SKIP_SYNTH=1 (reuse WORK_DIR/survey), and everything end_to_end_vs_colmap.sh reads
# (PSFM, THREADS, PSFM_ARGS, SKIP_COLMAP).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
N=${1:-150}
WORK=${2:-$(mktemp -d)}
PSFM=${PSFM:-$ROOT/build/psfm}
export PSFM
THREADS=${THREADS:-2}
MIN_OVERLAP=${MIN_OVERLAP:-0.3}
read -r -a SYNTH_EXTRA <<< "${SYNTH_ARGS:-}"
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
SURVEY=$WORK/survey
if [[ ${SKIP_SYNTH:-0} != 1 ]]; then
  echo "== psfm synth --images $N --rig ${RIG:-nadir} ${SYNTH_EXTRA[*]}"
  "$PSFM" synth --output "$SURVEY" --images "$N" --rig "${RIG:-nadir}" --threads "$THREADS" "${SYNTH_EXTRA[@]}" \
    > "$WORK/synth.log" 2>&1
fi
GSD=$(python3 -c "import json; print(json.load(open('$SURVEY/ground_truth/synth_block.json'))['gsd_m'])")
export GSD
"$ROOT/bench/end_to_end_vs_colmap.sh" "$SURVEY/images" "$WORK/e2e"

E=$WORK/e2e
[[ -d $E/psfm/sparse ]] && "$PSFM" compare --model "$E/psfm/sparse" --ground-truth "$SURVEY/ground_truth" \
  --output "$WORK/psfm_gt.json" > /dev/null || true
[[ -d $E/colmap/best_txt ]] && "$PSFM" compare --model "$E/colmap/best_txt" --ground-truth "$SURVEY/ground_truth" \
  --output "$WORK/colmap_gt.json" > /dev/null || true
python3 - "$WORK" "$SURVEY" "$MIN_OVERLAP" "$GSD" <<'PY'
import json, os, sqlite3, sys
work, survey, min_overlap, gsd = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
truth = set()
for line in open(os.path.join(survey, "ground_truth/overlap_pairs.txt")):
    if line.startswith("#") or not line.strip(): continue
    a, b, ov = line.split()
    if float(ov) >= min_overlap: truth.add(tuple(sorted((a, b))))
def pairs(db, min_inliers):
    con = sqlite3.connect(f"file:{db}?immutable=1", uri=True)
    names = dict(con.execute("SELECT image_id, name FROM images"))
    def named(rows):
        out = set()
        for pid, in rows:
            i2 = pid % 2147483647; i1 = (pid - i2) // 2147483647
            out.add(tuple(sorted((names[i1], names[i2]))))
        return out
    matched = named(con.execute("SELECT pair_id FROM matches"))
    verified = named(con.execute("SELECT pair_id FROM two_view_geometries WHERE rows >= ?", (min_inliers,)))
    return matched, verified
def load(p):
    p = os.path.join(work, p)
    return json.load(open(p)) if os.path.exists(p) else {}
print(f"\nrendered survey {survey}: GSD {gsd:.4f} m, {len(truth)} pairs share >= {min_overlap:.0%} of their footprint")
print(f"{'':34s} {'psfm':>12s} {'COLMAP 3.8':>12s}")
res = {}
for side, db, k in (("psfm", "e2e/psfm/database.db", 15), ("colmap", "e2e/colmap/db.db", 1)):
    path = os.path.join(work, db)
    res[side] = pairs(path, k) if os.path.exists(path) else (set(), set())
def recall(s): return len(s & truth) / len(truth) if truth else 1.0
print(f"{'pairs matched':34s} {len(res['psfm'][0]):12d} {len(res['colmap'][0]):12d}")
print(f"{'recall of overlapping, matched':34s} {recall(res['psfm'][0]):12.3f} {recall(res['colmap'][0]):12.3f}")
print(f"{'pairs verified':34s} {len(res['psfm'][1]):12d} {len(res['colmap'][1]):12d}")
print(f"{'recall of overlapping, verified':34s} {recall(res['psfm'][1]):12.3f} {recall(res['colmap'][1]):12.3f}")
ps, cs = load("psfm_gt.json"), load("colmap_gt.json")
def f(d, k, spec):
    v = d.get(k); return format(v, spec) if isinstance(v, (int, float)) else "n/a"
print(f"{'registered / true images':34s} {f(ps, 'num_registered', 'd'):>12s} {f(cs, 'num_registered', 'd'):>12s}")
print(f"{'centre RMSE vs truth [GSD]':34s} {f(ps, 'center_error_rmse_gsd', '.3f'):>12s} {f(cs, 'center_error_rmse_gsd', '.3f'):>12s}")
print(f"{'rotation error median [deg]':34s} {f(ps, 'rotation_error_median_deg', '.4f'):>12s} {f(cs, 'rotation_error_median_deg', '.4f'):>12s}")
PY

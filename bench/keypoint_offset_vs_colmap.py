"""Issue 14: offset of psfm's keypoints against COLMAP's on the same images (the same location
within 0.6 px and scale within 10%), by scale band. COLMAP's coordinates are shifted by -0.5 to
OpenCV's pixel convention, psfm's.

    python3 bench/keypoint_offset_vs_colmap.py PSFM_DB COLMAP_DB [NUM_IMAGES]
(the databases of a bench/features_vs_colmap.sh run; NUM_IMAGES: the first N by name, default 3)
"""
import math, sqlite3, struct, sys
from collections import defaultdict

def open_db(path):
    return sqlite3.connect(f"file:{path}?immutable=1", uri=True)

def keypoints(db, iid):
    rows, cols, blob = db.execute("select rows, cols, data from keypoints where image_id=?", (iid,)).fetchone()
    vals = struct.unpack(f"<{rows * cols}f", blob)
    out = []
    for r in range(rows):
        v = vals[r * cols:(r + 1) * cols]
        scale = math.hypot(v[2], v[4]) if cols == 6 else v[2]
        out.append((v[0], v[1], scale))
    return out

P, C = open_db(sys.argv[1]), open_db(sys.argv[2])
n_images = int(sys.argv[3]) if len(sys.argv) > 3 else 3
pn = {n: i for i, n in P.execute("select image_id, name from images")}
cn = {n: i for i, n in C.execute("select image_id, name from images")}
bands = [(0, 1.5), (1.5, 3), (3, 6), (6, 12), (12, 1e9)]
acc = defaultdict(lambda: [0, 0.0, 0.0])
for name in sorted(pn)[:n_images]:
    p, c = keypoints(P, pn[name]), keypoints(C, cn[name])
    grid = defaultdict(list)
    for x, y, s in c:
        grid[(int(x - 0.5), int(y - 0.5))].append((x - 0.5, y - 0.5, s))
    for x, y, s in p:
        best = None
        for gx in range(int(x) - 1, int(x) + 2):
            for gy in range(int(y) - 1, int(y) + 2):
                for q in grid.get((gx, gy), ()):
                    d = math.hypot(q[0] - x, q[1] - y)
                    if d < 0.6 and abs(math.log(s / q[2])) < 0.1 and (best is None or d < best[0]):
                        best = (d, q)
        if best is None:
            continue
        q = best[1]
        for lo, hi in bands:
            if lo <= s < hi:
                a = acc[(lo, hi)]
                a[0] += 1; a[1] += x - q[0]; a[2] += y - q[1]
for (lo, hi), (n, dx, dy) in sorted(acc.items()):
    print(f"scale {lo:>5}-{hi:<6} n={n:6d}  mean offset psfm - COLMAP: dx {dx / n:+.3f} dy {dy / n:+.3f} px")

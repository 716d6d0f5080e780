"""Issue 14: how far each side's verified matches lie from the TRUE epipolar geometry of a
rendered survey (psfm synth: ground_truth/cameras.txt, one OPENCV camera, and images.txt).
For a sample of pairs both sides verified, prints the share of inlier matches whose symmetric
epipolar distance (undistorted pixels, true poses and camera) exceeds 0.5 / 1 / 2 px, and the
median, per side. psfm's keypoints are in OpenCV's pixel convention, COLMAP's at +0.5.

    python3 bench/true_epipolar_error.py PSFM_DB COLMAP_DB GROUND_TRUTH_DIR [NUM_PAIRS]
"""
import math, sqlite3, struct, sys

def open_db(p):
    return sqlite3.connect(f"file:{p}?immutable=1", uri=True)

def read_camera(path):
    f = [l for l in open(path) if l.strip() and not l.startswith('#')][0].split()
    assert f[1] == 'OPENCV', f[1]
    return [float(v) for v in f[4:12]]

def read_poses(path):
    lines = [l for l in open(path) if not l.startswith('#')]
    poses = {}
    for i in range(0, len(lines), 2):
        f = lines[i].split()
        if len(f) < 10: continue
        qw, qx, qy, qz, tx, ty, tz = map(float, f[1:8])
        R = [[1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy - qz * qw), 2 * (qx * qz + qy * qw)],
             [2 * (qx * qy + qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz - qx * qw)],
             [2 * (qx * qz - qy * qw), 2 * (qy * qz + qx * qw), 1 - 2 * (qx * qx + qy * qy)]]
        poses[f[9]] = (R, [tx, ty, tz])
    return poses

def undistort(cam, u, v):
    fx, fy, cx, cy, k1, k2, p1, p2 = cam
    xd, yd = (u - cx) / fx, (v - cy) / fy
    x, y = xd, yd
    for _ in range(20):
        r2 = x * x + y * y
        rad = 1 + k1 * r2 + k2 * r2 * r2
        dx = 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        dy = p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        x, y = (xd - dx) / rad, (yd - dy) / rad
    return x, y

def matmul(A, B): return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]
def transpose(A): return [[A[j][i] for j in range(3)] for i in range(3)]

def essential(p1, p2):
    (R1, t1), (R2, t2) = p1, p2
    R = matmul(R2, transpose(R1))
    Rt1 = [sum(R[i][k] * t1[k] for k in range(3)) for i in range(3)]
    t = [t2[i] - Rt1[i] for i in range(3)]
    tx = [[0, -t[2], t[1]], [t[2], 0, -t[0]], [-t[1], t[0], 0]]
    return matmul(tx, R)

def keypoints(db, iid, shift):
    rows, cols, blob = db.execute("select rows, cols, data from keypoints where image_id=?", (iid,)).fetchone()
    v = struct.unpack(f"<{rows * cols}f", blob)
    return [(v[r * cols] - shift, v[r * cols + 1] - shift) for r in range(rows)]

def inliers(db, pair_id):
    row = db.execute("select rows, data from two_view_geometries where pair_id=?", (pair_id,)).fetchone()
    if not row or not row[0]: return []
    v = struct.unpack(f"<{2 * row[0]}I", row[1])
    return [(v[2 * i], v[2 * i + 1]) for i in range(row[0])]

def pair_id(i, j):
    if i > j: i, j = j, i
    return i * 2147483647 + j

def errors(db, shift, name1, name2, ids, cam, poses, f):
    i1, i2 = ids[name1], ids[name2]
    pid = pair_id(i1, i2)
    m = inliers(db, pid)
    if i1 > i2:
        m = [(b, a) for a, b in m]
    k1, k2 = keypoints(db, i1, shift), keypoints(db, i2, shift)
    E = essential(poses[name1], poses[name2])
    out = []
    for a, b in m:
        x1 = undistort(cam, *k1[a]) + (1.0,)
        x2 = undistort(cam, *k2[b]) + (1.0,)
        l2 = [sum(E[r][c] * x1[c] for c in range(3)) for r in range(3)]
        l1 = [sum(E[c][r] * x2[c] for c in range(3)) for r in range(3)]
        e = sum(x2[r] * l2[r] for r in range(3))
        d2 = abs(e) / math.hypot(l2[0], l2[1]) * f
        d1 = abs(e) / math.hypot(l1[0], l1[1]) * f
        out.append(max(d1, d2))
    return out

P, C = open_db(sys.argv[1]), open_db(sys.argv[2])
cam = read_camera(sys.argv[3] + "/cameras.txt")
poses = read_poses(sys.argv[3] + "/images.txt")
n_pairs = int(sys.argv[4]) if len(sys.argv) > 4 else 20
pn = {n: i for i, n in P.execute("select image_id, name from images")}
cn = {n: i for i, n in C.execute("select image_id, name from images")}
pname = {i: n for n, i in pn.items()}
pairs = []
for pid, rows in P.execute("select pair_id, rows from two_view_geometries where rows >= 15 order by pair_id"):
    i, j = pid // 2147483647, pid % 2147483647
    n1, n2 = pname[i], pname[j]
    cr = C.execute("select rows from two_view_geometries where pair_id=?", (pair_id(cn[n1], cn[n2]),)).fetchone()
    if cr and cr[0] >= 15: pairs.append((n1, n2))
step = max(1, len(pairs) // n_pairs)
for side, db, ids, shift in (("psfm", P, pn, float(sys.argv[5]) if len(sys.argv) > 5 else 0.0), ("COLMAP", C, cn, 0.5)):
    es = []
    for n1, n2 in pairs[::step][:n_pairs]:
        es += errors(db, shift, n1, n2, ids, cam, poses, cam[0])
    es.sort()
    share = lambda t: sum(1 for e in es if e > t) / len(es)
    print(f"{side:7s} {len(es):7d} inliers on {min(n_pairs, len(pairs))} pairs: median {es[len(es) // 2]:.3f} px, "
          f"> 0.5 px {100 * share(0.5):.1f}%, > 1 px {100 * share(1):.1f}%, > 2 px {100 * share(2):.1f}%, > 4 px {100 * share(4):.1f}%")

#!/usr/bin/env python3
"""Converts Strecha et al.'s ground-truth cameras (`<image>.camera` files: K rows, a distortion
line, R rows, camera centre C, image size; R maps camera to world axes, so x = K R^T (X - C))
into what the benchmarks need:

  OUT/cameras.txt          one calibrated PINHOLE camera for `psfm extract --camera`
  OUT/ground_truth/        a COLMAP text model (cameras, images, no points) for `psfm compare`

    bench/strecha_ground_truth.py GT_CAMERA_DIR OUT_DIR

All images of the set must share one camera (they do in the Strecha sets); a different one is
an error rather than a silent average.
"""
import math
import os
import sys


def parse(path):
    v = [float(x) for x in open(path).read().split()]
    if len(v) != 26:
        raise SystemExit(f"{path}: expected 26 numbers (K 9, distortion 3, R 9, C 3, size 2), found {len(v)}")
    return {"K": [v[0:3], v[3:6], v[6:9]], "dist": v[9:12], "R": [v[12:15], v[15:18], v[18:21]],
            "C": v[21:24], "size": (int(v[24]), int(v[25]))}


def quaternion(m):  # rotation matrix (rows) -> (w, x, y, z)
    t = m[0][0] + m[1][1] + m[2][2]
    if t > 0:
        s = 2 * math.sqrt(1 + t)
        return (s / 4, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    i = max(range(3), key=lambda k: m[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2 * math.sqrt(1 + m[i][i] - m[j][j] - m[k][k])
    q = [0.0] * 4
    q[0] = (m[k][j] - m[j][k]) / s
    q[1 + i] = s / 4
    q[1 + j] = (m[j][i] + m[i][j]) / s
    q[1 + k] = (m[k][i] + m[i][k]) / s
    return tuple(q)


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    gt_dir, out = sys.argv[1:]
    files = sorted(f for f in os.listdir(gt_dir) if f.endswith(".camera"))
    if not files:
        raise SystemExit(f"{gt_dir}: no .camera files")
    cams = {f[: -len(".camera")]: parse(os.path.join(gt_dir, f)) for f in files}
    first = next(iter(cams.values()))
    for name, c in cams.items():
        if c["K"] != first["K"] or c["size"] != first["size"] or any(c["dist"]):
            raise SystemExit(f"{name}: camera differs from the first one or has distortion")
    K, (w, h) = first["K"], first["size"]
    # K is used as is: a half-pixel difference of pixel-centre convention is far below what the
    # benchmark measures (see README, file formats).
    camera_line = f"1 PINHOLE {w} {h} {K[0][0]} {K[1][1]} {K[0][2]} {K[1][2]}\n"
    os.makedirs(os.path.join(out, "ground_truth"), exist_ok=True)
    header = "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
    for path in (os.path.join(out, "cameras.txt"), os.path.join(out, "ground_truth", "cameras.txt")):
        with open(path, "w") as f:
            f.write(header + camera_line)
    with open(os.path.join(out, "ground_truth", "images.txt"), "w") as f:
        for image_id, (name, c) in enumerate(sorted(cams.items()), start=1):
            R, C = c["R"], c["C"]
            Rt = [[R[j][i] for j in range(3)] for i in range(3)]  # world -> camera
            t = [-sum(Rt[i][j] * C[j] for j in range(3)) for i in range(3)]
            q = quaternion(Rt)
            f.write(f"{image_id} {' '.join(f'{x:.12g}' for x in q)} {' '.join(f'{x:.12g}' for x in t)} 1 {name}\n\n")
    open(os.path.join(out, "ground_truth", "points3D.txt"), "w").close()
    print(f"{len(cams)} ground-truth cameras ({w}x{h}, f = {K[0][0]:.2f} px) written to {out}")


if __name__ == "__main__":
    main()

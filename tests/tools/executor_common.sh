# Helpers of the executor tests (slurm_test.sh, mpi_test.sh); sourced, not run.
#   centres MODEL_DIR          "name cx cy cz" per registered image of MODEL_DIR/images.txt, sorted
#                              (camera centre C = -R^T t in the model frame, metres)
#   same_model A B [TOL_M]     fails unless A and B register the same images with camera centres
#                              within TOL_M (default 1e-6 m); prints the largest difference
#   synth_block DIR            a small synthetic block (the tests' input)

centres() {
  awk '!/^#/ && NF >= 10 && !skip {
         qw = $2; qx = $3; qy = $4; qz = $5; tx = $6; ty = $7; tz = $8
         # R^T t with R from the unit quaternion (w, x, y, z), as COLMAP stores cam_from_world
         r00 = 1 - 2*(qy*qy + qz*qz); r01 = 2*(qx*qy - qw*qz); r02 = 2*(qx*qz + qw*qy)
         r10 = 2*(qx*qy + qw*qz); r11 = 1 - 2*(qx*qx + qz*qz); r12 = 2*(qy*qz - qw*qx)
         r20 = 2*(qx*qz - qw*qy); r21 = 2*(qy*qz + qw*qx); r22 = 1 - 2*(qx*qx + qy*qy)
         printf "%s %.9f %.9f %.9f\n", $10, -(r00*tx + r10*ty + r20*tz), -(r01*tx + r11*ty + r21*tz),
                -(r02*tx + r12*ty + r22*tz)
         skip = 1; next }
       !/^#/ { skip = 0 }' "$1/images.txt" | LC_ALL=C sort
}

same_model() {
  local a=$1 b=$2 tol=${3:-1e-6}
  [ -f "$a/images.txt" ] || { echo "no model in $a" >&2; return 1; }
  [ -f "$b/images.txt" ] || { echo "no model in $b" >&2; return 1; }
  local na nb
  na=$(centres "$a" | awk '{print $1}' | md5sum)
  nb=$(centres "$b" | awk '{print $1}' | md5sum)
  [ "$na" = "$nb" ] || { echo "$a and $b register different images" >&2; return 1; }
  paste -d ' ' <(centres "$a") <(centres "$b") | awk -v tol="$tol" -v n="$(centres "$a" | wc -l)" '
    { for (k = 2; k <= 4; ++k) { d = $k - $(k + 4); if (d < 0) d = -d; if (d > max) max = d } }
    END { printf "same model: %d images, largest camera centre difference %.3g m\n", n, max
          exit max <= tol ? 0 : 1 }'
}

synth_block() {
  "$PSFM" synth-block --output "$1" --images 150 --points-per-image 250 --seed 3 >"$1.log" 2>&1
}

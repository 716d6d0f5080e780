#!/usr/bin/env bash
# psfm reconstruct --executor mpi under `mpirun -np 3` (rank 0 plans and merges, ranks 1-2 run
# the jobs) on a 150-image synthetic block gives the threaded run's model (same registered
# images, camera centres within 1e-6 m; same seed).
#   usage: mpi_test.sh PATH/TO/psfm
# Exit 77 (ctest: skipped) only when mpirun is missing or psfm was built without MPI.
set -euo pipefail
PSFM=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
SRC=$(cd "$(dirname "$0")/../.." && pwd)
source "$SRC/tests/tools/executor_common.sh"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/psfm_mpi.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
cd "$WORK"
fail() {
  echo "FAIL: $*" >&2
  for log in "$WORK"/*.log; do [ -f "$log" ] && { echo "--- $log" >&2; tail -8 "$log" >&2; }; done
  exit 1
}
command -v mpirun >/dev/null || { echo "SKIP: no mpirun (Debian: openmpi-bin)"; exit 77; }
# As root OpenMPI refuses to start without these; --oversubscribe: more ranks than cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
MPIRUN=(mpirun --allow-run-as-root --oversubscribe -np 3)

synth_block block || fail "synth-block"
REC=(reconstruct --database block/database.db --threads 2 --seed 7 --cluster-size 40)
start=$(date +%s.%N)
"$PSFM" "${REC[@]}" --output threads >threads.log 2>&1 || fail "threaded run"
threads_s=$(echo "$(date +%s.%N) - $start" | bc)
start=$(date +%s.%N)
set +e
"${MPIRUN[@]}" "$PSFM" "${REC[@]}" --output mpi --executor mpi >mpi.log 2>&1
rc=$?
set -e
mpi_s=$(echo "$(date +%s.%N) - $start" | bc)
if grep -q "built without MPI" mpi.log; then echo "SKIP: psfm was built without MPI"; exit 77; fi
[ $rc -eq 0 ] || fail "mpirun -np 3 psfm reconstruct --executor mpi (exit $rc)"
same_model threads/sparse mpi/sparse || fail "MPI model differs from the threaded one"
printf "threads %.1f s, mpirun -np 3 %.1f s\n" "$threads_s" "$mpi_s"
echo "mpi: PASS"

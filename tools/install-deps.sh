#!/usr/bin/env bash
# Installs every Debian 12 package psfm needs to build, test and run its demo.
# Idempotent; run as root (or with sudo) on a fresh Debian 12 machine.
#   tools/install-deps.sh          build + test + demo dependencies
#   tools/install-deps.sh --bench  also COLMAP 3.8 (benchmark peer), Chromium (report screenshots) and
#                                  FAISS (a candidate engine in bench/matcher_engines_bench.cc)
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  libeigen3-dev libceres-dev libsuitesparse-dev libgoogle-glog-dev libgflags-dev
  libopengv-dev libopencv-dev libflann-dev libopenblas-dev libhnswlib-dev liblz4-dev libsqlite3-dev sqlite3
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libjemalloc-dev libexiv2-dev libproj-dev libspectra-dev libtbb-dev ccache
  clang libclang-rt-14-dev libfuzzer-14-dev ninja-build lld
  slurmctld slurmd slurm-client munge openmpi-bin libopenmpi-dev bc
)
if [[ "${1:-}" == "--bench" ]]; then
  packages+=(colmap chromium time libfaiss-dev)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages already installed"
  exit 0
fi
SUDO=""
[[ $(id -u) -eq 0 ]] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

#!/usr/bin/env bash
# Installs the Debian packages hoclbf needs, only those missing. Run by build.sh (so by run.sh
# and test.sh); extra package names given as arguments are installed too (format.sh passes
# clang-format, .ci/run the CI-only tools). g++ brings the sanitizer runtimes (libasan,
# libubsan) the asan-ubsan preset links. OpenMPI is optional for the build (HOCLBF_MPI=AUTO)
# but listed, so `mpirun -np N hoclbf campaign` and its CTest test run wherever this ran.
set -euo pipefail
HOCLBF_PACKAGES=(
  cmake g++ make
  libeigen3-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-numpy python3-matplotlib python3-cvxopt
  libopenmpi-dev openmpi-bin
  "$@"
)
missing=()
for pkg in "${HOCLBF_PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
  echo "hoclbf: installing missing Debian packages: ${missing[*]}"
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi

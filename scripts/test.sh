#!/usr/bin/env bash
# The whole test suite: installs missing packages, builds (scripts/build.sh, so HOCLBF_WERROR=ON
# makes warnings errors), runs every CTest test. Arguments go to ctest (e.g. -LE slow).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HOCLBF_BUILD_DIR:-$root/build}"
HOCLBF_BUILD_DIR="$build" bash "$root/scripts/build.sh"
cd "$build"
ctest --output-on-failure -j "$(nproc)" "$@"

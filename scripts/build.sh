#!/usr/bin/env bash
# Configures and builds hoclbf with the `release` preset of CMakePresets.json (Release) into
# ${HOCLBF_BUILD_DIR:-build}. HOCLBF_WERROR=ON in the environment makes warnings errors (CI).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/deps.sh"
build="${HOCLBF_BUILD_DIR:-$root/build}"
cmake -S "$root" --preset release -B "$build" -DHOCLBF_WERROR="${HOCLBF_WERROR:-OFF}" >/dev/null
cmake --build "$build" -j "$(nproc)"

#!/usr/bin/env bash
# The main job: installs missing packages, builds, and runs the headline example,
# writing its results under results/.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HOCLBF_BUILD_DIR:-$root/build}"
HOCLBF_BUILD_DIR="$build" bash "$root/scripts/build.sh"
out="$root/results"
mkdir -p "$out"
"$build/bin/hoclbf" solve "$root/examples/problems/control_step.json" --output "$out/control_step.result.json"
echo "hoclbf: result written to $out/control_step.result.json"

#!/usr/bin/env bash
# The main job: installs missing packages, builds, and runs the headline — the paper's
# high-velocity 60° glide-slope landing with HOCLBF and with the base CLF-CBF controller,
# every rocket scenario in the comparison table, the base controller's feasibility map, and
# all figures, with the SCvx trajectory optimisation of the same start as a reference row. Everything lands in results/rocket/ (figures in results/rocket/figures/).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${HOCLBF_BUILD_DIR:-$root/build}"
HOCLBF_BUILD_DIR="$build" bash "$root/scripts/build.sh"
cd "$root"
out="results/rocket"
mkdir -p "$out"
# The SCvx trajectory from the same 60° start joins the table as the optimised reference.
"$build/bin/hoclbf" scvx scenarios/scvx_paper60.toml --out "$out/scvx_paper60" -q
/usr/bin/python3 tools/plot/scvx_compare_row.py "$out/scvx_paper60/summary.json" \
  rocket_high_velocity_60deg "$out/scvx_summary.json"
"$build/bin/hoclbf" compare --out "$out"
"$build/bin/hoclbf" sweep --out "$out"
/usr/bin/python3 tools/plot/plot_rocket.py "$out"
echo
cat "$out/comparison.md"
echo
echo "hoclbf: results in $out/, figures in $out/figures/"

#!/usr/bin/python3
"""Turns an `hoclbf scvx` summary.json into the scvx_summary.json row that `hoclbf compare`
appends to its table (docs/rocket.md §7). SCvx is an open-loop trajectory optimisation, so
only the quantities that mean the same thing for both are filled: time of flight, fuel and
the landing error of the dense re-integration; touchdown speed, margins and per-step times
are left null rather than compared across different definitions.

Usage: scvx_compare_row.py SCVX_SUMMARY.json SCENARIO_NAME OUT.json
"""
import json
import os
import sys


def main() -> int:
    if len(sys.argv) != 4:
        print(__doc__, file=sys.stderr)
        return 1
    src, scenario, out = sys.argv[1:]
    with open(src, encoding="utf-8") as f:
        s = json.load(f)
    for key in ("status", "t_f", "fuel", "reintegration"):
        if key not in s:
            print(f"{src}: missing field '{key}'", file=sys.stderr)
            return 1
    row = {
        "scenario": scenario,
        "controller": "scvx",
        "outcome": s["status"],
        "time_of_flight": s["t_f"],
        "fuel_used": s["fuel"],
        "landing_error": s["reintegration"].get("position_error"),
        "touchdown_speed": None,
        "min_glide_margin": None,
    }
    tmp = out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(row, f, indent=2)
    os.replace(tmp, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""CTest driver: `hoclbf run` a scenario, draw it with a plot script, check the PNG.

Usage: run_plot_test.py HOCLBF_BIN SCENARIO PLOT_SCRIPT OUT_DIR MIN_KB
Exit 77 (CTest SKIP_RETURN_CODE) when matplotlib is not installed.
"""
import os
import shutil
import subprocess
import sys


def main():
    hoclbf, scenario, script, out_dir, min_kb = sys.argv[1:6]
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        print("matplotlib is not installed: skipping")
        return 77
    shutil.rmtree(out_dir, ignore_errors=True)
    # 0 = goal reached, 3 = time limit (a scenario that ends at t_max, e.g. the cruise);
    # anything else (failed, unsafe, bad input) is an error here.
    rc = subprocess.run([hoclbf, "run", scenario, "--out", out_dir, "--quiet"]).returncode
    if rc not in (0, 3):
        raise SystemExit(f"hoclbf run {scenario} exited {rc}")
    csv = os.path.join(out_dir, "run.csv")
    png = os.path.join(out_dir, "plot.png")
    subprocess.run([sys.executable, script, csv, "-o", png], check=True)
    size = os.path.getsize(png)
    with open(png, "rb") as f:
        magic = f.read(8)
    if magic != b"\x89PNG\r\n\x1a\n":
        print(f"{png} is not a PNG file")
        return 1
    if size < float(min_kb) * 1024:
        print(f"{png} is only {size} bytes (< {min_kb} KB): the figure is empty")
        return 1
    print(f"{png}: {size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())

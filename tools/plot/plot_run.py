#!/usr/bin/python3
"""Every column group of a `hoclbf run` CSV against time, one panel per group.

Panels: state (x.*), input (u.*), CLF values (V.*), CBF values (h.*, with h = 0 marked),
CLF relaxations (delta.*), CLF rates (c.*), class-K coefficients (p.*), and the step time.
Control steps whose status is not ok are marked with red crosses on the state panel.

Usage: /usr/bin/python3 tools/plot/plot_run.py results/<name>/run.csv [-o run.png]
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_csv import RunCsv  # noqa: E402

PANELS = (
    ("x", "state"),
    ("u", "input"),
    ("V", "CLF value V"),
    ("h", "CBF value h"),
    ("delta", r"CLF relaxation $\delta$"),
    ("c", "CLF rate c"),
    ("p", "class-K coefficient p"),
)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", help="PNG to write (default: run.png next to csv)")
    args = ap.parse_args()
    run = RunCsv(args.csv)
    out = args.output or os.path.join(os.path.dirname(os.path.abspath(args.csv)), "run.png")
    t = run.t
    panels = [(p, title, run.group(p)) for p, title in PANELS if run.group(p)]
    panels.append(("step_us", "step time [us]", [("step_us", run.columns["step_us"])]))

    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 2.3 * len(panels)), sharex=True,
                             squeeze=False)
    failed = run.failed_steps()
    for ax, (prefix, title, cols) in zip(axes[:, 0], panels):
        for name, values in cols:
            ax.plot(t, values, lw=1.5, label=name)
        if prefix == "step_us":
            ax.set_yscale("log")  # preemption spikes would flatten the typical step time
        if prefix == "h":
            ax.axhline(0.0, color="r", lw=0.8, ls="--")
        if prefix == "x" and failed:
            for _, values in cols:
                ax.plot(t[failed], values[failed], "rx", ms=6)
            ax.plot([], [], "rx", label="failed step")
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
        if len(cols) <= 8:
            ax.legend(fontsize=8, loc="best")
    axes[-1, 0].set_xlabel("t")
    fig.suptitle(os.path.basename(os.path.dirname(os.path.abspath(args.csv))) or args.csv)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    fig.savefig(out, dpi=100)
    print(out)


if __name__ == "__main__":
    main()

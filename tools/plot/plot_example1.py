#!/usr/bin/python3
"""Figure 2 of the paper from a run of scenarios/example1.toml (docs/method.md §7).

Draws (a) the state trajectories with the closed form x0·e^{-10t}, (b) the input
trajectories with the closed form u = (2x + 2)^2 evaluated on the closed form, and (c) the
phase portrait of the UNFORCED system xdot = 10x^2 (element-wise in R^2, streamplot) with the
closed-loop trajectory over it.

Usage: /usr/bin/python3 tools/plot/plot_example1.py results/example1/run.csv [-o fig2.png]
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


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", help="run.csv written by `hoclbf run scenarios/example1.toml`")
    ap.add_argument("-o", "--output", help="PNG to write (default: figure2.png next to csv)")
    args = ap.parse_args()
    run = RunCsv(args.csv)
    out = args.output or os.path.join(os.path.dirname(os.path.abspath(args.csv)), "figure2.png")

    t = run.t
    states = run.group("x")
    inputs = run.group("u")
    if len(states) != 2 or len(inputs) != 2:
        sys.exit(f"{args.csv}: expected 2 states and 2 inputs (Example 1 in R^2), got "
                 f"{len(states)} and {len(inputs)}")

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    ax = axes[0]
    for (name, x), style in zip(states, ("-", "--")):
        ax.plot(t, x, style, lw=2, label=f"{name} (closed loop)")
        ax.plot(t, x[0] * np.exp(-10.0 * t), ":", color="k", lw=1)
    ax.plot([], [], ":", color="k", label=r"$x_0 e^{-10t}$")
    ax.set_xlabel("t")
    ax.set_ylabel("state")
    ax.set_title("(a) state trajectories")
    ax.legend()
    ax.grid(alpha=0.3)

    ax = axes[1]
    for (name, u), (_, x), style in zip(inputs, states, ("-", "--")):
        ax.plot(t, u, style, lw=2, label=f"{name} (closed loop)")
        ax.plot(t, (2.0 * x[0] * np.exp(-10.0 * t) + 2.0) ** 2, ":", color="k", lw=1)
    ax.plot([], [], ":", color="k", label=r"$(2x_0e^{-10t}+2)^2$")
    ax.set_xlabel("t")
    ax.set_ylabel("input")
    ax.set_title("(b) input trajectories")
    ax.legend()
    ax.grid(alpha=0.3)

    ax = axes[2]
    x1, x2 = states[0][1], states[1][1]
    lim = 1.5 * max(1.0, np.nanmax(np.abs(np.concatenate([x1, x2]))))
    g = np.linspace(-lim, lim, 41)
    X1, X2 = np.meshgrid(g, g)
    U, V = 10.0 * X1 ** 2, 10.0 * X2 ** 2  # unforced: xdot = 10 x^2 element-wise
    speed = np.hypot(U, V)
    ax.streamplot(X1, X2, U, V, color=np.log1p(speed), cmap="Blues", density=1.2,
                  linewidth=0.8, arrowsize=0.8)
    ax.plot(x1, x2, "r-", lw=2.5, label="closed loop")
    ax.plot(x1[0], x2[0], "ro", ms=7, label=r"$x_0$")
    ax.plot(0, 0, "k*", ms=10, label="origin")
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_aspect("equal")
    ax.set_xlabel(states[0][0])
    ax.set_ylabel(states[1][0])
    ax.set_title(r"(c) phase portrait of $\dot x = 10x^2$")
    ax.legend(loc="lower right")

    fig.suptitle(r"Example 1: $\dot x = 10x^2 - 5x\sqrt{u}$, $V = \|x\|^2$, $c = 20$")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(out)


if __name__ == "__main__":
    main()

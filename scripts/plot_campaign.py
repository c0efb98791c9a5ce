#!/usr/bin/python3
"""Figures of a campaign folder (docs/campaigns.md): reads DIR/campaign.csv, writes

    campaign_landing.png     landing points on the pad (safe / unsafe / failed), pad circle
    campaign_histograms.png  t_f and fuel of every finished run (safe and not)
    campaign_failures.png    counts per failure cause of the runs that are not safe
    campaign_margins.png     per safety function: min h over steps and sub-steps, per run
    campaign_sweep.png       with --sweep COLUMN: safe-landing rate (Wilson 95 % interval) per
                             value of that dispersed column (e.g. a gust intensity)

into DIR (or --out). Usage: /usr/bin/python3 scripts/plot_campaign.py results/NAME
                            [--pad-radius 0.5] [--sweep COLUMN]
"""
import argparse
import collections
import csv
import math
import os
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SAFE, UNSAFE, FAILED = "tab:green", "tab:orange", "tab:red"
# "lateral error 0.07 (<= 0.5)", "tilt 1.7 deg (<= 5)", "|omega| 0.107 (<= 0.1)"
THRESHOLD = re.compile(r"([A-Za-z|_ ]+?) (-?[0-9.e+-]+)(?: deg)? \(<= (-?[0-9.e+-]+)\)")


def num(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def category(row):
    if row["safe"] == "1":
        return "safe"
    return "unsafe" if row["outcome"] in ("landed", "converged", "landed_unsafe") else "failed"


def cause(row, margins):
    """A short failure cause of a run that is not safe."""
    violated = [name for name, cols in margins.items()
                if any(num(row[c]) < 0 or math.isnan(num(row[c])) for c in cols)]
    if row["outcome"] in ("landed", "converged"):
        return "violated " + ", ".join(violated)
    head = row["reason"].split(":", 1)[0].strip() or row["outcome"]
    missed = [m.group(1).strip().split(";")[-1].strip()
              for m in THRESHOLD.finditer(row["reason"]) if num(m.group(2)) > num(m.group(3))]
    label = head + (": " + ", ".join(missed) if missed else "")
    if row["first_failure_status"]:
        label += f" ({row['first_failure_status']} steps)"
    return label


def wilson(k, n, z=1.959963984540054):
    """Wilson score interval of k successes in n trials (the 95 % interval of summary.json)."""
    if n == 0:
        return math.nan, math.nan
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return centre - half, centre + half


def plot_sweep(rows, column, path):
    """Safe-landing rate per distinct value of `column`, with Wilson 95 % intervals."""
    if column not in rows[0]:
        raise SystemExit(f"--sweep {column}: not a column of campaign.csv")
    groups = collections.defaultdict(list)
    for r in rows:
        groups[num(r[column])].append(r["safe"] == "1")
    xs = sorted(groups)
    rate = [100.0 * sum(groups[x]) / len(groups[x]) for x in xs]
    lo, hi = zip(*(wilson(sum(groups[x]), len(groups[x])) for x in xs))
    fig, ax = plt.subplots(figsize=(6.5, 4))
    ax.errorbar(xs, rate, yerr=[[r - 100 * l for r, l in zip(rate, lo)],
                                [100 * h - r for r, h in zip(rate, hi)]],
                fmt="o-", capsize=3, color="tab:blue")
    for x, r, n in zip(xs, rate, (len(groups[x]) for x in xs)):
        ax.annotate(f"{r:.0f} % of {n}", (x, r), textcoords="offset points", xytext=(4, 6),
                    fontsize=7)
    ax.set_xlabel(column)
    ax.set_ylabel("safe landings [%] (Wilson 95 %)")
    ax.set_ylim(0, 105)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    for x, r, l, h, n in zip(xs, rate, lo, hi, (len(groups[x]) for x in xs)):
        print(f"{column} = {x:g}: safe {r:.1f} % of {n} (Wilson 95 % [{100 * l:.1f}, {100 * h:.1f}] %)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("dir", help="campaign folder holding campaign.csv")
    ap.add_argument("--out", help="folder for the PNGs (default: DIR)")
    ap.add_argument("--pad-radius", type=float, default=0.5,
                    help="landing pad radius drawn on the landing plot (default 0.5, "
                         "[model.landing] pad_radius of the shipped rocket scenarios)")
    ap.add_argument("--sweep", metavar="COLUMN",
                    help="also plot the safe-landing rate per value of this campaign.csv column")
    a = ap.parse_args()
    out = a.out or a.dir
    with open(os.path.join(a.dir, "campaign.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise SystemExit(f"{a.dir}/campaign.csv has no runs")
    names = [c[len("min_h_steps."):] for c in rows[0] if c.startswith("min_h_steps.")]
    margins = {n: ("min_h_steps." + n, "min_h_substeps." + n) for n in names}
    colour = {"safe": SAFE, "unsafe": UNSAFE, "failed": FAILED}
    written = []

    # Landing points: every run (left) and the pad (right).
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.5))
    marker = {"safe": "o", "unsafe": "^", "failed": "x"}
    pts = {cat: [(num(r["landing_x"]), num(r["landing_y"])) for r in rows
                 if category(r) == cat and not math.isnan(num(r["landing_x"]))]
           for cat in ("safe", "unsafe", "failed")}
    far = max([a.pad_radius * 1.5] + [max(abs(x), abs(y)) * 1.1 for v in pts.values()
                                      for x, y in v])
    for ax, lim, title in ((axes[0], far, "landing points"),
                           (axes[1], a.pad_radius * 1.6, "on the pad")):
        for cat in ("safe", "unsafe", "failed"):
            if pts[cat]:
                ax.scatter([p[0] for p in pts[cat]], [p[1] for p in pts[cat]], s=14,
                           c=colour[cat], marker=marker[cat], alpha=0.6,
                           label=f"{cat} ({len(pts[cat])})")
        ax.add_patch(plt.Circle((0, 0), a.pad_radius, fill=False, ls="--", color="k",
                                label=f"pad (r = {a.pad_radius:g})"))
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_xlabel("x − x_f at the end")
        ax.set_ylabel("y − y_f at the end")
        ax.set_title(title if any(pts.values()) else "no landing points (not a rocket campaign)")
    axes[0].legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "campaign_landing.png"), dpi=110)
    written.append("campaign_landing.png")
    plt.close(fig)

    # t_f and fuel histograms.
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, key, label in ((axes[0], "t_f", "t_f"), (axes[1], "fuel", "fuel used m(0) − m(t_f)")):
        data = {cat: [num(r[key]) for r in rows if category(r) == cat and not math.isnan(num(r[key]))]
                for cat in ("safe", "unsafe", "failed")}
        series = [(cat, v) for cat, v in data.items() if v]
        if series:
            ax.hist([v for _, v in series], bins=30, stacked=True,
                    color=[colour[c] for c, _ in series], label=[c for c, _ in series])
            ax.legend(fontsize=8)
        ax.set_xlabel(label)
        ax.set_ylabel("runs")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "campaign_histograms.png"), dpi=120)
    written.append("campaign_histograms.png")
    plt.close(fig)

    # Failure causes.
    counts = collections.Counter(cause(r, margins) for r in rows if r["safe"] != "1")
    fig, ax = plt.subplots(figsize=(9, 1.2 + 0.4 * max(1, len(counts))))
    if counts:
        labels, values = zip(*counts.most_common())
        ax.barh(range(len(labels)), values, color=FAILED)
        ax.set_yticks(range(len(labels)))
        ax.set_yticklabels(labels, fontsize=8)
        ax.invert_yaxis()
    ax.set_xlabel("runs")
    ax.set_title(f"why runs were not safe ({sum(counts.values())} of {len(rows)})")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "campaign_failures.png"), dpi=120)
    written.append("campaign_failures.png")
    plt.close(fig)

    # Margin distributions.
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(4 * max(1, len(names)), 3.5),
                             squeeze=False)
    for ax, n in zip(axes[0], names):
        v = [min(num(r[c]) for c in margins[n]) for r in rows]
        v = [x for x in v if math.isfinite(x)]
        if v:
            ax.hist(v, bins=30, color="tab:blue")
        ax.axvline(0.0, color="k", lw=1)
        ax.set_title(f"min h {n} ({len(v)} runs)", fontsize=9)
        ax.set_xlabel("min over steps and sub-steps")
    if not names:
        axes[0][0].set_title("no safety functions")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "campaign_margins.png"), dpi=120)
    written.append("campaign_margins.png")
    plt.close(fig)
    if a.sweep:
        plot_sweep(rows, a.sweep, os.path.join(out, "campaign_sweep.png"))
        written.append("campaign_sweep.png")
    print("wrote " + ", ".join(os.path.join(out, w) for w in written))


if __name__ == "__main__":
    main()

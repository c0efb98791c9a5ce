#!/usr/bin/python3
"""Trajectories of the three guidance laws (docs/rocket.md §3) on one start, with the SCvx
plan from the same start: side view (ρ, z) with the glide-slope cone and z over time.

Usage: /usr/bin/python3 tools/plot/guidance_laws.py OUT_DIR FIGURE.png [SCENARIO]
OUT_DIR is scripts/guidance_laws.py's output folder; SCENARIO defaults to
rocket_glide_slope_60deg.
"""
import csv, math, pathlib, sys
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt


def load(path):
    with open(path) as fh:
        rows = list(csv.DictReader(fh))
    def col(*names):
        for n in names:
            if n in rows[0]:
                return [float(r[n]) for r in rows]
        raise KeyError(names)
    x, y, z = col("x.r.x", "x.r_x"), col("x.r.y", "x.r_y"), col("x.r.z", "x.r_z")
    return col("t"), [math.hypot(a, b) for a, b in zip(x, y)], z


def main():
    out, fig_path = pathlib.Path(sys.argv[1]), sys.argv[2]
    sc = sys.argv[3] if len(sys.argv) > 3 else "rocket_glide_slope_60deg"
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    styles = {"velocity_field": "C0", "zem_zev": "C1", "scvx_plan": "C2"}
    for law, c in styles.items():
        t, rho, z = load(out / f"{sc}_{law}" / "run.csv")
        ax1.plot(rho, z, c, label=f"{law} (t_f {t[-1]:.2f})")
        ax2.plot(t, z, c, label=law)
    t, rho, z = load(out / f"scvx_{sc}" / "trajectory.csv")
    ax1.plot(rho, z, "0.5", ls="--", label=f"SCvx open loop (t_f {t[-1]:.2f})")
    ax2.plot(t, z, "0.5", ls="--", label="SCvx")
    gamma = math.radians(60.0)
    d = 0.2 / math.tan(gamma)  # apex below the pad: the 0.2 ground radius of docs/rocket.md §1
    zz = [0.0, max(z) + 1.0]
    ax1.plot([math.tan(gamma) * (v + d) for v in zz], zz, "k:", lw=1, label="glide slope")
    ax1.set_xlabel("horizontal distance ρ")
    ax1.set_ylabel("altitude z")
    ax1.set_xlim(left=0.0)
    ax1.legend(fontsize=8)
    ax2.set_xlabel("t")
    ax2.set_ylabel("z")
    ax2.legend(fontsize=8)
    fig.suptitle(f"{sc}: guidance laws and the SCvx plan")
    fig.tight_layout()
    fig.savefig(fig_path, dpi=120)


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Rocket landing figures from `hoclbf compare` + `hoclbf sweep` outputs (docs/rocket.md §7).

RESULTS_DIR holds one folder per run (run.csv + summary.json, named after the scenario) and
optionally feasibility_map.csv. Writes into RESULTS_DIR/figures (or --out):
  fig3_position.png      r_x, r_y, r_z vs t, HOCLBF vs base at 60 deg (red x: base infeasible),
                         with the SCvx optimised trajectory of the same start as reference
  fig4_trajectories.png  3-D trajectories of all three with the 60 deg glide-slope cone
  fig5_glide_slopes.png  the 90/75/60/45 deg runs in the (lateral distance, altitude) plane,
                         safe cone z >= rho cot(gamma) shaded
  run_<scenario>.png     per run: |T| and gimbal angle with limits, mass, tilt, |omega| and the roll torque,
                         CLF relaxations delta, CLF rates c, class-K coefficients p
  feasibility_map.png    the sweep: per fixed (p1~, p2~) feasible throughout? landed?
Missing inputs skip their figure (with a note on stderr).

The SCvx reference is the dense re-integration `trajectory.csv` (+ `summary.json`) that
`hoclbf scvx scenarios/scvx_paper60.toml --out RESULTS_DIR/scvx_paper60` writes (docs/scvx.md
§5; scripts/run.sh does exactly that). It is drawn only when it exists, converged and starts
where the 60 deg HOCLBF run starts; otherwise Figs 3-4 are drawn without it and a note on
stderr says why.

Usage: /usr/bin/python3 tools/plot/plot_rocket.py RESULTS_DIR [--out FIGDIR] [--scvx SCVX_DIR]
"""
import argparse
import csv
import json
import math
import os
import sys
import tomllib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import ListedColormap  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from run_csv import RunCsv  # noqa: E402

HOCLBF_60 = "rocket_high_velocity_60deg"
BASE_60 = "rocket_high_velocity_60deg_base"
GLIDE_RUNS = [("rocket_glide_slope_90deg", 90.0), ("rocket_glide_slope_75deg", 75.0),
              ("rocket_glide_slope_60deg", 60.0), ("rocket_glide_slope_45deg", 45.0)]
# Vehicle limits when the scenario file cannot be read (docs/rocket.md, scenarios/rocket_*).
DEFAULT_LIMITS = {"T_min": 0.3, "T_max": 5.0, "gimbal_max_deg": 20.0, "omega_max_deg": 60.0,
                  "m_dry": 1.0, "glide_slope_deg": 90.0, "roll_torque_max": 2e-3}


def note(msg):
    print("plot_rocket: " + msg, file=sys.stderr)


class Run:
    """One run folder: the CSV, the summary and the vehicle limits of its scenario file."""

    def __init__(self, folder):
        self.folder = folder
        self.csv = RunCsv(os.path.join(folder, "run.csv"))
        with open(os.path.join(folder, "summary.json")) as f:
            self.summary = json.load(f)
        self.name = self.summary["scenario"]["name"]
        self.mode = self.summary["scenario"].get("controller_mode") or "hoclbf"
        self.limits = dict(DEFAULT_LIMITS)
        path = self.summary["scenario"].get("file", "")
        try:
            with open(path, "rb") as f:
                model = tomllib.load(f).get("model", {})
            for k in self.limits:
                if k in model:
                    self.limits[k] = float(model[k])
        except OSError:
            note(f"{path}: not readable from here, using default vehicle limits for {self.name}")

    def col(self, name):
        return self.csv.columns[name]

    def position(self):
        return np.vstack([self.col("x.r.x"), self.col("x.r.y"), self.col("x.r.z")])

    def final_position(self):
        fs = self.summary["final_state"]
        return np.array([fs["r.x"], fs["r.y"], fs["r.z"]])

    def infeasible(self):
        return [i for i, s in enumerate(self.csv.columns["status"]) if s == "infeasible"]

    def label(self):
        return f"{'HOCLBF' if self.mode == 'hoclbf' else 'base CLF-CBF'} ({self.summary['outcome']})"


class ScvxReference:
    """The SCvx dense trajectory (docs/scvx.md §5: t, x.m, x.r_x, x.r_y, x.r_z, ...)."""

    LABEL = "SCvx (optimised)"
    # Thick, solid and grey: a smooth curve behind the two closed-loop runs, unlike either.
    STYLE = dict(color="0.2", lw=2.6, ls="-", alpha=0.45)

    def __init__(self, folder):
        self.folder = folder
        with open(os.path.join(folder, "summary.json")) as f:
            self.summary = json.load(f)
        with open(os.path.join(folder, "trajectory.csv"), newline="") as f:
            reader = csv.reader(f)
            header = next(reader)
            rows = np.array([[float(c) for c in r] for r in reader])
        col = {name: rows[:, j] for j, name in enumerate(header)}
        self.t = col["t"]
        self.r = np.vstack([col["x.r_x"], col["x.r_y"], col["x.r_z"]])
        self.v = np.vstack([col["x.v_x"], col["x.v_y"], col["x.v_z"]])

    def label(self):
        s = self.summary
        return f"{self.LABEL}, $t_f$ = {s['t_f']:.2f}, fuel {s['fuel']:.3f}"


def load_scvx(folder, runs):
    """The SCvx reference of the 60 deg start, or None (with the reason on stderr)."""
    traj = os.path.join(folder, "trajectory.csv")
    if not (os.path.isfile(traj) and os.path.isfile(os.path.join(folder, "summary.json"))):
        note(f"{traj} missing: Figs 3-4 without the SCvx reference "
             f"(run hoclbf scvx scenarios/scvx_paper60.toml --out {folder})")
        return None
    try:
        ref = ScvxReference(folder)
    except (OSError, ValueError, KeyError, StopIteration, json.JSONDecodeError) as e:
        note(f"{folder}: unreadable SCvx output ({e!r}): Figs 3-4 without the SCvx reference")
        return None
    status = ref.summary.get("status")
    if status != "converged":
        note(f"{folder}: SCvx status {status!r}, not converged: Figs 3-4 without the reference")
        return None
    # A reference from another start would be no reference at all.
    for name in (HOCLBF_60, BASE_60):
        if name in runs:
            r = runs[name]
            r0 = np.array([r.col(f"x.r.{k}")[0] for k in "xyz"])
            v0 = np.array([r.col(f"x.v.{k}")[0] for k in "xyz"])
            if not (np.allclose(r0, ref.r[:, 0], atol=1e-9) and
                    np.allclose(v0, ref.v[:, 0], atol=1e-9)):
                note(f"{folder}: SCvx starts at r {ref.r[:, 0]}, v {ref.v[:, 0]}, {name} at "
                     f"r {r0}, v {v0}: Figs 3-4 without the SCvx reference")
                return None
    return ref


def load_runs(results):
    runs = {}
    for entry in sorted(os.listdir(results)):
        folder = os.path.join(results, entry)
        if os.path.isfile(os.path.join(folder, "run.csv")) and \
                os.path.isfile(os.path.join(folder, "summary.json")):
            r = Run(folder)
            runs[r.name] = r
    return runs


def with_final(run, values, final):
    """Appends the end state (the run ends inside a sub-step, after the last logged step)."""
    return np.concatenate([values, [final]])


def fig3(runs, out, scvx=None):
    if HOCLBF_60 not in runs or BASE_60 not in runs:
        return note(f"fig3 needs {HOCLBF_60} and {BASE_60}")
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    if scvx is not None:
        for k, ax in enumerate(axes):
            ax.plot(scvx.t, scvx.r[k], label=scvx.label() if k == 0 else None, zorder=1,
                    **ScvxReference.STYLE)
    for name, style in ((HOCLBF_60, "-"), (BASE_60, "--")):
        r = runs[name]
        t = with_final(r, r.csv.t, r.summary["final_time"])
        p = r.position()
        pf = r.final_position()
        bad = r.infeasible()
        for k, ax in enumerate(axes):
            ax.plot(t, with_final(r, p[k], pf[k]), style, label=r.label())
            if bad:
                ax.plot(r.csv.t[bad], p[k][bad], "x", color="red", ms=5,
                        label="base infeasible step" if k == 0 else None)
    for k, ax in enumerate(axes):
        ax.set_ylabel(f"$r_{'xyz'[k]}$")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("t")
    nb = len(runs[BASE_60].infeasible())
    ref = ", SCvx reference" if scvx is not None else ""
    fig.suptitle(f"Fig 3: position, HOCLBF vs base at 60°{ref} (base infeasible steps: {nb})")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig3_position.png"), dpi=120)
    plt.close(fig)


def cone_surface(ax, gamma_deg, z_top):
    if gamma_deg >= 90.0:
        return
    z = np.linspace(0.0, z_top, 20)
    th = np.linspace(0.0, 2 * math.pi, 40)
    Z, TH = np.meshgrid(z, th)
    RHO = Z * math.tan(math.radians(gamma_deg))
    ax.plot_surface(RHO * np.cos(TH), RHO * np.sin(TH), Z, alpha=0.12, color="tab:green",
                    linewidth=0)


def fig4(runs, out, scvx=None):
    names = [n for n in (HOCLBF_60, BASE_60) if n in runs]
    if not names:
        return note(f"fig4 needs {HOCLBF_60} or {BASE_60}")
    fig = plt.figure(figsize=(8, 7))
    ax = fig.add_subplot(projection="3d")
    z_top = 0.0
    if scvx is not None:
        ax.plot(scvx.r[0], scvx.r[1], scvx.r[2], label=scvx.label(), zorder=1,
                **ScvxReference.STYLE)
        z_top = float(np.nanmax(scvx.r[2]))
    for name, style in zip(names, ("-", "--")):
        r = runs[name]
        p = r.position()
        pf = r.final_position()
        ax.plot(np.append(p[0], pf[0]), np.append(p[1], pf[1]), np.append(p[2], pf[2]),
                style, label=r.label())
        ax.scatter([p[0][0]], [p[1][0]], [p[2][0]], color="k", s=12)
        bad = r.infeasible()
        if bad:
            ax.scatter(p[0][bad], p[1][bad], p[2][bad], marker="x", color="red", s=12,
                       label="infeasible step")
        z_top = max(z_top, float(np.nanmax(p[2])))
    cone_surface(ax, runs[names[0]].limits["glide_slope_deg"], z_top)
    ax.scatter([0], [0], [0], marker="*", color="tab:red", s=60, label="landing site")
    ax.set_xlabel("$r_x$")
    ax.set_ylabel("$r_y$")
    ax.set_zlabel("$r_z$")
    ax.legend(fontsize=8)
    ax.set_title(f"Fig 4: 3-D trajectories, glide-slope cone "
                 f"{runs[names[0]].limits['glide_slope_deg']:.0f}° (green)")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig4_trajectories.png"), dpi=120)
    plt.close(fig)


def fig5(runs, out):
    have = [(n, g) for n, g in GLIDE_RUNS if n in runs]
    if not have:
        return note("fig5 needs the rocket_glide_slope_* runs")
    fig, axes = plt.subplots(1, len(have), figsize=(4 * len(have), 4.2), sharey=True)
    axes = np.atleast_1d(axes)
    for ax, (name, gamma) in zip(axes, have):
        r = runs[name]
        p = r.position()
        pf = r.final_position()
        rho = np.append(np.hypot(p[0], p[1]), math.hypot(pf[0], pf[1]))
        z = np.append(p[2], pf[2])
        rho_max = max(float(np.nanmax(rho)) * 1.1, 1.0)
        z_max = max(float(np.nanmax(z)) * 1.1, 1.0)
        if gamma < 90.0:
            # Safe set h = z^2 - cot^2(gamma) rho^2 >= 0, z >= 0: above the line z = rho cot(gamma).
            rr = np.linspace(0.0, rho_max, 50)
            ax.fill_between(rr, rr / math.tan(math.radians(gamma)), z_max, color="tab:green",
                            alpha=0.15, label="safe cone")
            ax.plot(rr, rr / math.tan(math.radians(gamma)), color="tab:green", lw=1)
        else:
            ax.fill_between([0, rho_max], 0, z_max, color="tab:green", alpha=0.15,
                            label="no constraint")
        ax.plot(rho, z, color="tab:blue", label=r.summary["outcome"])
        ax.plot(rho[0], z[0], "ko", ms=4)
        bad = r.infeasible()
        if bad:
            ax.plot(rho[bad], z[bad], "x", color="red", label="infeasible")
        ax.set_xlim(0, rho_max)
        ax.set_ylim(0, z_max)
        ax.set_xlabel(r"lateral distance $\rho = \|r_{xy}\|$")
        ax.set_title(f"γ = {gamma:.0f}°")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axes[0].set_ylabel("altitude $r_z$")
    fig.suptitle("Fig 5: HOCLBF landings for four glide-slope angles")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "fig5_glide_slopes.png"), dpi=120)
    plt.close(fig)


def run_panels(run, out):
    c = run.csv
    t = c.t
    L = run.limits
    T = np.vstack([run.col("u.T.x"), run.col("u.T.y"), run.col("u.T.z")])
    Tn = np.linalg.norm(T, axis=0)
    gimbal = np.degrees(np.arccos(np.clip(T[2] / np.maximum(Tn, 1e-300), -1.0, 1.0)))
    qw, qx, qy, qz = (run.col(f"x.q.{k}") for k in "wxyz")
    # Tilt = angle between body z and inertial z: cos = 1 - 2(qx^2 + qy^2) (scalar-first q).
    tilt = np.degrees(np.arccos(np.clip(1.0 - 2.0 * (qx ** 2 + qy ** 2), -1.0, 1.0)))
    w = np.linalg.norm(np.vstack([run.col(f"x.omega.{k}") for k in "xyz"]), axis=0)
    fig, axes = plt.subplots(4, 2, figsize=(11, 11), sharex=True)
    ax = axes[0, 0]
    ax.plot(t, Tn, label=r"$\|T\|$")
    ax.plot(t, T[2], lw=0.8, label="$T_z$")
    ax.axhline(L["T_max"], color="r", ls="--", lw=0.8, label=r"$T_{max}$")
    ax.axhline(L["T_min"], color="m", ls="--", lw=0.8, label=r"$T_{min}$ (on $T_z$)")
    ax.set_ylabel("thrust")
    ax.legend(fontsize=7)
    ax = axes[0, 1]
    ax.plot(t, gimbal)
    ax.axhline(L["gimbal_max_deg"], color="r", ls="--", lw=0.8, label=r"$\delta_{max}$")
    ax.set_ylabel("gimbal angle [deg]")
    ax.legend(fontsize=7)
    ax = axes[1, 0]
    ax.plot(t, run.col("x.m"))
    ax.axhline(L["m_dry"], color="r", ls="--", lw=0.8, label="$m_{dry}$")
    ax.set_ylabel("mass")
    ax.legend(fontsize=7)
    ax = axes[1, 1]
    ax.plot(t, tilt)
    ax.set_ylabel("tilt [deg]")
    ax = axes[2, 0]
    ax.plot(t, w)
    ax.axhline(math.radians(L["omega_max_deg"]), color="r", ls="--", lw=0.8,
               label=r"$\omega_{max}$")
    ax.set_ylabel(r"$\|\omega\|$ [rad/UT]")
    ax.legend(fontsize=7, loc="upper left")
    if "u.tau_roll" in c.columns:  # the roll torque on a second axis, with its limit
        tx = ax.twinx()
        tx.plot(t, run.col("u.tau_roll"), color="tab:purple", lw=0.8, label=r"$\tau_{roll}$")
        if "roll_torque_max" in L:
            for sign in (1.0, -1.0):
                tx.axhline(sign * L["roll_torque_max"], color="tab:purple", ls=":", lw=0.8)
        tx.set_ylabel(r"roll torque $\tau_{roll}$")
        tx.legend(fontsize=7, loc="upper right")
    for ax, prefix, label, logy in ((axes[2, 1], "delta", r"CLF relaxation $\delta$", True),
                                    (axes[3, 0], "c", "CLF rate c", False),
                                    (axes[3, 1], "p", r"class-K coefficient $\tilde p$", False)):
        for name, v in c.group(prefix):
            ax.plot(t, np.abs(v) if logy else v, lw=0.9, label=name)
        if logy:
            ax.set_yscale("symlog", linthresh=1e-6)
        ax.set_ylabel(label)
        ax.legend(fontsize=7, ncol=2)
    bad = [i for i, s in enumerate(c.columns["status"]) if s not in ("ok", "reduced_accuracy")]
    for ax in axes.flat:
        ax.grid(alpha=0.3)
        for i in bad:
            ax.axvline(t[i], color="red", alpha=0.15, lw=0.8)
    for ax in axes[-1]:
        ax.set_xlabel("t")
    fig.suptitle(f"{run.name}: {run.label()}" + (f", {len(bad)} failed steps (red)" if bad else ""))
    fig.tight_layout()
    fig.savefig(os.path.join(out, f"run_{run.name}.png"), dpi=110)
    plt.close(fig)


def feasibility_map(results, out):
    path = os.path.join(results, "feasibility_map.csv")
    if not os.path.isfile(path):
        return note(f"{path} missing: no feasibility map (run hoclbf sweep)")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    p1 = sorted({float(r["p1"]) for r in rows})
    p2 = sorted({float(r["p2"]) for r in rows})
    grid = np.full((len(p2), len(p1)), np.nan)
    for r in rows:
        i, j = p2.index(float(r["p2"])), p1.index(float(r["p1"]))
        grid[i, j] = (1 if r["feasible"] == "1" else 0) + (1 if r["landed"] == "1" else 0)
    cmap = ListedColormap(["tab:red", "gold", "tab:green"])
    fig, ax = plt.subplots(figsize=(7, 5.5))

    def edges(v):
        v = np.asarray(v)
        if len(v) == 1:
            return np.array([v[0] - 0.5, v[0] + 0.5])
        mid = 0.5 * (v[1:] + v[:-1])
        return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])

    ax.pcolormesh(edges(p1), edges(p2), grid, cmap=cmap, vmin=-0.5, vmax=2.5,
                  edgecolors="w", linewidth=0.5)
    # The real-negative-root boundary p1~^2 = 4 p2~ (method.md §3).
    pp = np.linspace(min(p1), max(p1), 100)
    ax.plot(pp, pp ** 2 / 4, "k--", lw=1, label=r"$\tilde p_1^2 = 4\tilde p_2$")
    ax.set_xlim(edges(p1)[0], edges(p1)[-1])
    ax.set_ylim(edges(p2)[0], edges(p2)[-1])
    from matplotlib.patches import Patch
    handles = [Patch(color="tab:red", label="infeasible at some step"),
               Patch(color="gold", label="feasible throughout, not landed"),
               Patch(color="tab:green", label="feasible throughout, landed")]
    handles.append(ax.get_lines()[0])
    ax.legend(handles=handles, fontsize=8, loc="upper left")
    ax.set_xlabel(r"fixed $\tilde p_1$")
    ax.set_ylabel(r"fixed $\tilde p_2$")
    nf = int(np.nansum(grid >= 1))
    ax.set_title(f"Base CLF-CBF feasibility over fixed glide-slope coefficients\n"
                 f"{nf} of {grid.size} cells feasible throughout")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "feasibility_map.png"), dpi=120)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", help="folder of hoclbf compare/sweep outputs")
    ap.add_argument("--out", help="figure folder (default RESULTS/figures)")
    ap.add_argument("--scvx", help="hoclbf scvx output of the 60 deg start, the reference "
                    "curve of Figs 3-4 (default RESULTS/scvx_paper60)")
    args = ap.parse_args()
    out = args.out or os.path.join(args.results, "figures")
    os.makedirs(out, exist_ok=True)
    runs = load_runs(args.results)
    if not runs:
        note(f"no run folders (run.csv + summary.json) under {args.results}")
    scvx = load_scvx(args.scvx or os.path.join(args.results, "scvx_paper60"), runs)
    fig3(runs, out, scvx)
    fig4(runs, out, scvx)
    fig5(runs, out)
    for r in runs.values():
        run_panels(r, out)
    feasibility_map(args.results, out)
    print(f"wrote {len(os.listdir(out))} figures to {out}")


if __name__ == "__main__":
    main()

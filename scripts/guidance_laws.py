#!/usr/bin/python3
"""The three guidance laws (velocity_field, zem_zev, scvx_plan) on the comparison table's
rocket scenarios, beside the SCvx solution from the same start (docs/rocket.md §3.3).

Usage: /usr/bin/python3 scripts/guidance_laws.py BUILD/bin/hoclbf OUT_DIR
Writes OUT_DIR/guidance_laws.md and .csv; the scenario variants and runs under OUT_DIR.
"""
import csv, json, math, pathlib, re, subprocess, sys

SCENARIOS = ["rocket_high_velocity_60deg", "rocket_high_velocity_60deg_base",
             "rocket_glide_slope_90deg", "rocket_glide_slope_75deg", "rocket_glide_slope_60deg",
             "rocket_glide_slope_45deg", "rocket_szmuk_70deg"]
ROOT = pathlib.Path(__file__).resolve().parent.parent
PLAN = (ROOT / "scenarios/rocket_glide_slope_60deg_scvx_plan.toml").read_text()
PLAN_BLOCK = PLAN[PLAN.index('law = "scvx_plan"'):PLAN.index("[controller.clf.position]")]


def variant(text, law):
    if law == "velocity_field":
        return text
    i = text.index("[controller.guidance]")
    j = text.index("\n[", i + 1) + 1
    block = 'law = "zem_zev"\n\n' if law == "zem_zev" else PLAN_BLOCK
    return text[:j] + block + text[j:]


def toml_value(text, table, key):
    t = text.index("[" + table + "]")
    end = text.find("\n[", t + 1)
    body = text[t:end if end > 0 else None]
    m = re.search(r"^" + re.escape(key) + r"\s*=\s*([^#\n]+)", body, re.M)
    return m.group(1).strip() if m else None


def scvx_file(text, name):
    v = {k: toml_value(text, "model", k) for k in
         ["T_min", "T_max", "gimbal_max_deg", "omega_max_deg", "glide_slope_deg", "roll_torque_max"]}
    ini = {k: toml_value(text, "initial", k) for k in ["m", "r", "v", "q", "omega"]}
    vf = toml_value(text, "controller.guidance", "v_f") or "[0.0, 0.0, -0.1]"
    lines = ["[scenario]", f'name = "{name}"', 'case = "paper60"', "[vehicle]"]
    lines += [f"{k} = {x}" for k, x in v.items() if x is not None]
    lines += ["[initial]", f"mass = {ini['m']}", f"position = {ini['r']}", f"velocity = {ini['v']}",
              f"attitude = {ini['q']}", f"rate = {ini['omega']}",
              "[target]", "position = [0.0, 0.0, 0.0]", f"velocity = {vf}",
              "attitude = [1.0, 0.0, 0.0, 0.0]", "rate = [0.0, 0.0, 0.0]"]
    return "\n".join(lines) + "\n"


def main():
    hoclbf, out = sys.argv[1], pathlib.Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for sc in SCENARIOS:
        text = (ROOT / "scenarios" / (sc + ".toml")).read_text()
        f = out / f"scvx_{sc}.toml"
        f.write_text(scvx_file(text, "scvx_" + sc))
        subprocess.run([hoclbf, "scvx", str(f), "--out", str(out / f"scvx_{sc}"), "-q", "--force"],
                       check=False)
        try:
            s = json.loads((out / f"scvx_{sc}" / "summary.json").read_text())
            rows.append({"scenario": sc, "law": "scvx (open loop)", "t_f": s["t_f"], "fuel": s["fuel"],
                         "status": s["status"], "overshoot": "", "infeasible": "", "safe": ""})
        except Exception as e:  # noqa: BLE001
            rows.append({"scenario": sc, "law": "scvx (open loop)", "status": f"no result ({e})"})
        for law in ["velocity_field", "zem_zev", "scvx_plan"]:
            f = out / f"{sc}_{law}.toml"
            f.write_text(variant(text, law).replace(f'name = "{sc}"', f'name = "{sc}_{law}"'))
            d = out / f"{sc}_{law}"
            subprocess.run([hoclbf, "run", str(f), "--out", str(d), "--quiet", "--force"], check=False)
            s = json.loads((d / "summary.json").read_text())
            rk = s["rocket"]
            # Lateral overshoot: how far the horizontal position passes the pad, measured
            # against the start's direction (max over the run of -r_xy . r_xy(0)/|r_xy(0)|).
            with open(d / "run.csv") as fh:
                rr = list(csv.DictReader(fh))
            x0, y0 = float(rr[0]["x.r.x"]), float(rr[0]["x.r.y"])
            n = math.hypot(x0, y0)
            over = max(0.0, max(-(float(r["x.r.x"]) * x0 + float(r["x.r.y"]) * y0) / n for r in rr)) if n > 0 else 0.0
            plan = s.get("plan", {})
            rows.append({"scenario": sc, "law": law, "t_f": s["final_time"],
                         "fuel": rk["fuel_used"], "status": s.get("outcome", ""), "overshoot": over,
                         "infeasible": s["status_counts"]["infeasible"],
                         "safe": len(s["violated"]) == 0,
                         "replan_median_s": plan.get("replan_wall_s_median", ""),
                         "replan_p99_s": plan.get("replan_wall_s_p99", ""),
                         "step_median_us": s["step_time_us"]["median"]})
            print(rows[-1], flush=True)
    keys = ["scenario", "law", "status", "t_f", "fuel", "overshoot", "infeasible", "safe",
            "replan_median_s", "replan_p99_s", "step_median_us"]
    with open(out / "guidance_laws.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    def fmt(v):
        return f"{v:.3g}" if isinstance(v, float) else str(v)
    md = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    md += ["| " + " | ".join(fmt(r.get(k, "")) for k in keys) + " |" for r in rows]
    (out / "guidance_laws.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))


if __name__ == "__main__":
    main()

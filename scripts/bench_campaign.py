#!/usr/bin/python3
"""Campaign throughput (docs/campaigns.md §Throughput): runs one campaign with 1 and 2 threads
and, when mpirun is there and the CLI has MPI, on 2 ranks of 1 thread; prints the median over
--repeat runs of runs/s, runs/s per core and the speed-ups.

    /usr/bin/python3 scripts/bench_campaign.py [--cli build/bin/hoclbf]
        [--campaign scenarios/campaign_dispersed.toml] [--runs 200] [--repeat 3]

The time is summary.json's execution.wall_time_s: from the command's start (after MPI_Init)
to the files written, so it includes the pre-check and the gathering of the rows.
"""
import argparse
import json
import shutil
import statistics
import subprocess
import tempfile


def once(cmd, out):
    shutil.rmtree(out, ignore_errors=True)
    subprocess.run(cmd + ["--out", out, "--keep-runs", "none", "--quiet"], check=True)
    with open(f"{out}/summary.json") as f:
        s = json.load(f)
    return s["runs_done"], s["execution"]["wall_time_s"], s["outcomes"].get("landed", 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--cli", default="build/bin/hoclbf")
    ap.add_argument("--campaign", default="scenarios/campaign_dispersed.toml")
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--mpirun", default=shutil.which("mpirun") or "")
    a = ap.parse_args()
    base = [a.cli, "campaign", a.campaign, "--runs", str(a.runs)]
    configs = [("1 thread", base + ["--threads", "1"], 1),
               ("2 threads", base + ["--threads", "2"], 2)]
    if a.mpirun:
        configs.append(("2 ranks", [a.mpirun, "--allow-run-as-root", "--oversubscribe", "-np",
                                    "2"] + base + ["--threads", "1"], 2))
    rates = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, cmd, cores in configs:
            samples = [once(cmd, f"{tmp}/out") for _ in range(a.repeat)]
            rate = statistics.median(done / wall for done, wall, _ in samples)
            landed = samples[0][2]
            rates[name] = rate
            print(f"{name:10s}: {rate:8.1f} runs/s, {rate / cores:8.1f} runs/s/core "
                  f"({a.runs} runs, {landed} landed; median of {a.repeat}: "
                  + ", ".join(f"{w:.2f} s" for _, w, _ in samples) + ")")
    print(f"speed-up 1 -> 2 threads: {rates['2 threads'] / rates['1 thread']:.2f}")
    if "2 ranks" in rates:
        print(f"speed-up 1 -> 2 ranks:   {rates['2 ranks'] / rates['1 thread']:.2f}")


if __name__ == "__main__":
    main()

#!/usr/bin/python3
"""Campaign throughput (docs/campaigns.md §Throughput): runs one campaign with 1 and 2 threads
and, when mpirun is there and the CLI has MPI, on 2 ranks of 1 thread; prints the median over
--repeat runs of runs/s, runs/s per core and the speed-ups (of the medians and of the best
repeats).

    /usr/bin/python3 scripts/bench_campaign.py [--cli build/bin/hoclbf]
        [--campaign scenarios/campaign_dispersed.toml] [--runs 200] [--repeat 3]

The time is summary.json's execution.wall_time_s: from the command's start (after MPI_Init)
to the files written, so it includes the pre-check and the gathering of the rows. "runs per
CPU-second" divides by the user + system time of the command and its children (mpirun's ranks
included): it is the per-core throughput even on a machine shared with other work, where
"cores busy" (CPU time / wall time) shows how much of the 2 cores the runs actually got.
"""
import argparse
import json
import resource
import shutil
import statistics
import subprocess
import tempfile


def cpu_seconds():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def once(cmd, out):
    shutil.rmtree(out, ignore_errors=True)
    cpu = cpu_seconds()
    subprocess.run(cmd + ["--out", out, "--keep-runs", "none", "--quiet"], check=True)
    cpu = cpu_seconds() - cpu
    with open(f"{out}/summary.json") as f:
        s = json.load(f)
    return s["runs_done"], s["execution"]["wall_time_s"], s["outcomes"].get("landed", 0), cpu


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
    rates, best = {}, {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, cmd, cores in configs:
            samples = [once(cmd, f"{tmp}/out") for _ in range(a.repeat)]
            rate = statistics.median(done / wall for done, wall, _, _ in samples)
            best[name] = max(done / wall for done, wall, _, _ in samples)
            per_cpu = statistics.median(done / cpu for done, _, _, cpu in samples)
            share = statistics.median(cpu / wall for _, wall, _, cpu in samples)
            landed = samples[0][2]
            rates[name] = rate
            print(f"{name:10s}: {rate:7.1f} runs/s wall, {rate / cores:7.1f} runs/s/core, "
                  f"{per_cpu:7.1f} runs per CPU-second, {share:4.2f} cores busy "
                  f"({a.runs} runs, {landed} landed; wall of each: "
                  + ", ".join(f"{w:.2f} s" for _, w, _, _ in samples) + ")")
    # Best repeats too: on a machine shared with other work they are the ones that had the
    # cores to themselves.
    for other in ("2 threads", "2 ranks"):
        if other in rates:
            print(f"speed-up 1 thread -> {other}: {rates[other] / rates['1 thread']:.2f} (medians), "
                  f"{best[other] / best['1 thread']:.2f} (best repeats)")


if __name__ == "__main__":
    main()

"""A million disks: wall time, peak memory and where the time goes, from 10^4 to 10^6 disks.

    python benchmarks/million_disks.py --json million.json --plot million.png
    python benchmarks/million_disks.py --sizes 10000,100000 --steps 200     # a quick look

The problem is `granwave bench`'s (granwave/dem/benchmark.py): a hexagonal (HCP) block of
Homalite disks, its outer ring held, compressed by 1e-5 of a diameter and shaken, so every
neighbour pair stays in contact while it loads, unloads and slides.  Each size and thread count
runs in a fresh process, so its peak resident set (Python, numpy and numba included) is its own.
The time of the timed steps (after 20 to warm up) is split between the contact kernel, the leapfrog update, neighbour-list
rebuilds and the rest (Python between kernels, pulses, recorders).
"""

import argparse
import json
import os
import subprocess
import sys
import time

CHILD = r"""
import json, resource, sys, time
from granwave.dem import benchmark as B, kernels as K, simulation as S

n, steps, threads, law = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
spent = {"contact kernel": 0.0, "leapfrog update": 0.0, "neighbour rebuilds": 0.0}

def timed(fn, key):
    def wrap(*a, **k):
        t0 = time.perf_counter()
        out = fn(*a, **k)
        spent[key] += time.perf_counter() - t0
        return out
    return wrap

K.disk_forces = timed(K.disk_forces, "contact kernel")
K.advance = timed(K.advance, "leapfrog update")
S.Simulation._rebuild = timed(S.Simulation._rebuild, "neighbour rebuilds")
S.set_threads(threads)
t0 = time.perf_counter()
B.build(1000, law).run(steps=5)                  # compile outside the timings
t_compile = time.perf_counter() - t0
t0 = time.perf_counter()
sim = B.build(n, law)
sim.run(steps=20)                                # warm up: first touch of every page
setup = time.perf_counter() - t0
for key in spent:
    spent[key] = 0.0
t0 = time.perf_counter()
sim.run(steps=steps)
wall = time.perf_counter() - t0
split = dict(spent, rest=wall - sum(spent.values()))
print(json.dumps({"n_disks": n, "threads": threads, "law": law, "steps": steps, "wall_s": wall,
                  "ms_per_step": 1e3 * wall / steps, "setup_s": setup, "compile_s": t_compile,
                  "particle_steps_per_s": n * steps / wall, "pairs": int(sim.ci.size),
                  "peak_rss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, "split_s": split}))
"""


def run_one(n, steps, threads, law):
    env = dict(os.environ, NUMBA_NUM_THREADS=str(max(threads, 1)))
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(steps), str(threads), law], env=env,
                         capture_output=True, text=True)
    if out.returncode:
        sys.exit(f"the run with {n} disks, {threads} thread(s) failed:\n{out.stderr.strip()}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for th in sorted({r["threads"] for r in rows}):
        sel = sorted((r for r in rows if r["threads"] == th), key=lambda r: r["n_disks"])
        n = np.array([r["n_disks"] for r in sel], float)
        ax1.loglog(n, [r["ms_per_step"] for r in sel], "o-", label=f"{th} thread(s)")
        ax2.loglog(n, [r["peak_rss_MB"] for r in sel], "o-", label=f"{th} thread(s)")
    n = np.array(sorted({r["n_disks"] for r in rows}), float)
    one = {r["n_disks"]: r["ms_per_step"] for r in rows if r["threads"] == min(x["threads"] for x in rows)}
    mid = n[len(n) // 2]                      # anchored mid-range: the smallest runs are the noisiest
    ax1.loglog(n, one[mid] * n / mid, "k:", label="linear in N")
    ax1.set(xlabel="disks", ylabel="wall time per step (ms)", title="time")
    ax2.axhline(1024, color="r", ls="--", label="1 GB")
    ax2.set(xlabel="disks", ylabel="peak resident memory (MB)", title="memory")
    for ax in (ax1, ax2):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="10000,30000,100000,300000,1000000", help="disk counts, comma separated")
    ap.add_argument("--steps", type=int, default=1000, help="time steps timed per run")
    ap.add_argument("--threads", default="1,2", help="thread counts, comma separated")
    ap.add_argument("--law", default="linear", choices=["linear", "hertz"])
    ap.add_argument("--json", default=None, help="write the rows here")
    ap.add_argument("--plot", default=None, help="write the log-log plot here (PNG)")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    threads = [int(t) for t in args.threads.split(",")]
    if min(sizes) < 100 or args.steps < 1 or min(threads) < 1:
        sys.exit("--sizes must be >= 100 disks, --steps and --threads >= 1")
    rows = []
    t0 = time.perf_counter()
    for n in sizes:
        for th in threads:
            r = run_one(n, args.steps, th, args.law)
            rows.append(r)
            split = ", ".join(f"{k} {100 * v / r['wall_s']:.0f} %" for k, v in r["split_s"].items())
            print(f"{n:>8} disks, {th} thread(s): {r['wall_s']:.2f} s for {args.steps} steps "
                  f"({r['ms_per_step']:.2f} ms/step, {r['particle_steps_per_s']:.3g} particle-steps/s), "
                  f"setup {r['setup_s']:.1f} s, peak {r['peak_rss_MB']:.0f} MB; {split}", flush=True)
    for n in sizes:
        by = {r["threads"]: r for r in rows if r["n_disks"] == n}
        if 1 in by and len(by) > 1:
            print(f"{n:>8} disks: " + ", ".join(f"{t} threads {by[1]['wall_s'] / by[t]['wall_s']:.2f}x"
                                                for t in sorted(by) if t != 1))
    print(f"{time.perf_counter() - t0:.0f} s in all")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    if args.plot:
        plot(rows, args.plot)


if __name__ == "__main__":
    main()

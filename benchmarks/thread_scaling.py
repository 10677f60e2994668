"""1 -> 2 threads on the dense packing, under each OpenMP wait policy, on a quiet and on a busy machine.

    python benchmarks/thread_scaling.py --disks 80000 --steps 1000 --repeat 3 --json threads.json
    python benchmarks/thread_scaling.py --disks 1000000 --steps 100 --repeat 2       # the 10^6 packing

Each run is a fresh process (the OpenMP runtime reads its settings once, at load), timing
``granwave.dem.benchmark.run_granwave`` (the packing of ``granwave bench``, linear law).  Policies:

* ``default``: what granwave sets unless the user does (``OMP_WAIT_POLICY=PASSIVE`` with a short spin,
  ``GOMP_SPINCOUNT=30000``; see ``granwave/__init__.py``);
* ``passive``: ``OMP_WAIT_POLICY=PASSIVE``, ``GOMP_SPINCOUNT=0`` (a waiting thread sleeps at once);
* ``active``: ``OMP_WAIT_POLICY=ACTIVE`` (libgomp spins; what a plain numba install does here).

``--busy`` repeats every run beside a process spinning on one core, as a shared machine has.
Prints particle-steps per second (median, min-max) on 1 thread, on 2, and with the count left to the
engine's tuner (``threads.Tuner``: all threads or one, whichever it times faster), and the 2-thread/1-thread
ratio of the medians.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

POLICIES = {"default": {},
            "passive": {"OMP_WAIT_POLICY": "PASSIVE", "GOMP_SPINCOUNT": "0"},
            "active": {"OMP_WAIT_POLICY": "ACTIVE"}}

CHILD = r"""
import json, sys
from granwave.dem import benchmark as B
t = int(sys.argv[3])
print(json.dumps(B.run_granwave(int(sys.argv[1]), int(sys.argv[2]), t if t > 0 else None, "linear")))
"""


def one(disks, steps, threads, policy):
    env = {k: v for k, v in os.environ.items() if k not in ("OMP_WAIT_POLICY", "GOMP_SPINCOUNT")}
    env |= POLICIES[policy] | ({"NUMBA_NUM_THREADS": "2"} if threads else {})      # 0: the tuner chooses
    out = subprocess.run([sys.executable, "-c", CHILD, str(disks), str(steps), str(threads)], env=env,
                         capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])["particle_steps_per_s"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--disks", type=int, default=80000)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--policies", default="default,passive,active")
    ap.add_argument("--busy", action="store_true", help="also run each beside a process spinning on one core")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    one(1000, 5, 1, "default")                   # compile into the cache outside the timings
    rows = []
    for busy in (False, True) if args.busy else (False,):
        spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
        try:
            for policy in args.policies.split(","):
                runs = {t: [one(args.disks, args.steps, t, policy) for _ in range(args.repeat)] for t in (1, 2, 0)}
                med = {t: statistics.median(v) for t, v in runs.items()}
                rows.append({"policy": policy, "busy": busy, "runs": runs, "ratio_2_over_1": med[2] / med[1]})
                print(f"{'busy' if busy else 'quiet'} {policy:8s} " + "  ".join(
                    f"{t or 'tuned'}{' thread(s)' if t else ''} {med[t]:.3g} ({min(v):.3g}-{max(v):.3g})"
                    for t, v in runs.items())
                    + f"  2/1 = {med[2] / med[1]:.2f}", flush=True)
        finally:
            if spinner:
                spinner.kill()
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"disks": args.disks, "steps": args.steps, "date": time.strftime("%Y-%m-%d"), "rows": rows}, f,
                      indent=1)


if __name__ == "__main__":
    main()

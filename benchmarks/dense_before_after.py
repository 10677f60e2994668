"""Another checkout's engine beside this one on `granwave bench`'s dense packing, interleaved.

    python benchmarks/dense_before_after.py OLD_SRC [--new NEW_SRC] [--disks 80000] [--steps 500]
                                            [--repeat 5] [--laws linear,hertz] [--threads 1,2]

OLD_SRC (and NEW_SRC, by default this checkout's) is the ``src`` folder of a granwave checkout.  Each
run is a fresh process at top priority (nice -20 where allowed), old and new one after the other, their
order swapped every repeat, so both are timed in the same minutes of a shared machine.  Each process
builds the packing (granwave/dem/benchmark.py), runs 20 steps to compile and warm up, then times
``--steps``; it prints particle-steps/s of each pair, their ratio and whether the two engines ended in
the same state, then the median and range per law and thread count.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parents[1]

CHILD = r"""
import json, sys, time
from granwave.dem import benchmark as B, simulation as S
n, steps, th, law = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
S.set_threads(th)
sim = B.build(n, law)
sim.run(steps=20)
t0 = time.perf_counter()
sim.run(steps=steps)
wall = time.perf_counter() - t0
print(json.dumps({"pss": n * steps / wall, "state": float(sim.state[:, :5].sum())}))
"""


def _top_priority() -> None:
    try:
        os.nice(-20)
    except OSError:         # not allowed: the run keeps its priority
        pass


def one(src: Path, n: int, steps: int, threads: int, law: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS=str(threads))
    out = subprocess.run([sys.executable, "-c", CHILD, str(n), str(steps), str(threads), law], env=env,
                         capture_output=True, text=True, preexec_fn=_top_priority)
    if out.returncode:
        sys.exit(f"{src}: {law}, {threads} thread(s) failed:\n{out.stderr.strip()}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", type=Path)
    ap.add_argument("--new", type=Path, default=HERE / "src", help="the src folder timed as new")
    ap.add_argument("--disks", type=int, default=80000)
    ap.add_argument("--steps", type=int, default=500)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--laws", default="linear,hertz")
    ap.add_argument("--threads", default="1,2")
    args = ap.parse_args()
    engines = {"old": args.old_src, "new": args.new}
    for law in args.laws.split(","):
        for th in (int(t) for t in args.threads.split(",")):
            pss = {"old": [], "new": []}
            for r in range(args.repeat):
                order = ("old", "new") if r % 2 == 0 else ("new", "old")
                got = {name: one(engines[name], args.disks, args.steps, th, law) for name in order}
                for name in got:
                    pss[name].append(got[name]["pss"])
                print(f"{law}, {th} thread(s), pair {r + 1}: old {got['old']['pss']:.3e}, new {got['new']['pss']:.3e}"
                      f" particle-steps/s, new/old {got['new']['pss'] / got['old']['pss']:.3f}, same end state: "
                      f"{got['old']['state'] == got['new']['state']}", flush=True)
            ratios = [b / a for a, b in zip(pss["old"], pss["new"])]
            med = {k: statistics.median(v) for k, v in pss.items()}
            print(f"{law}, {th} thread(s), {args.disks} disks: old {med['old']:.3g} ({min(pss['old']):.3g}-"
                  f"{max(pss['old']):.3g}), new {med['new']:.3g} ({min(pss['new']):.3g}-{max(pss['new']):.3g}); "
                  f"new/old {statistics.median(ratios):.2f} ({min(ratios):.2f}-{max(ratios):.2f})", flush=True)


if __name__ == "__main__":
    main()

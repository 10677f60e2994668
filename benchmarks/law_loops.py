"""What a law outside the presets pays for sharing one compiled loop: a preset run through both loops.

    python benchmarks/law_loops.py [--steps 20000] [--repeat 4]

The report's linear law and Hertz-Mindlin each have a loop compiled for them
(``granwave.dem.loop.FROZEN_LAWS``); every other combination of sub-models runs
the loop that reads its law's codes at run time, so it costs no compile of its
own.  Here the chain and the 10 x 11 HCP block (``granwave bench --case``) run
the linear law through its own loop and through the shared one, alternately,
with every contact recorded at every step and the energy every 10; printed:
microseconds a step, median and range, and the shared loop's cost as a ratio.
"""

from __future__ import annotations

import argparse
import statistics

from granwave import bench
from granwave.dem import loop as L


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=4)
    args = ap.parse_args()
    frozen = L.FROZEN_LAWS
    for case in ("chain", "hcp"):
        per = {"own loop": [], "shared loop": []}
        for _ in range(args.repeat):
            for mode in per:
                L.FROZEN_LAWS = frozen if mode == "own loop" else ()
                L._LOOPS.clear()
                per[mode].append(bench.granwave_case(case, args.steps, record=True) * 1e6)
        L.FROZEN_LAWS = frozen
        for mode, v in per.items():
            print(f"{case:5s} {mode:11s} median {statistics.median(v):6.2f} us a step "
                  f"({min(v):.2f}-{max(v):.2f})")
        print(f"{case:5s} shared / own: {statistics.median(per['shared loop']) / statistics.median(per['own loop']):.3f}")


if __name__ == "__main__":
    main()

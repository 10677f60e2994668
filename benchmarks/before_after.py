"""The engine of another checkout beside this one, on the small cases and the checkpoint cost.

    python benchmarks/before_after.py OLD_SRC [--steps 20000]

OLD_SRC is the ``src`` folder of another granwave checkout (e.g. a ``git worktree`` of an earlier
commit).  Each case runs in a fresh process per checkout, one after the other, so both are timed on
the same machine in the same minutes: microseconds a step of the case's scenario with every contact
recorded at every step (what the report's studies keep), after a warm-up that compiles.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parents[1]
CASES = HERE / "src" / "granwave" / "data" / "bench"

TIMER = """
import sys, time
from granwave.io import scenario as scn
sc, base = scn.load(sys.argv[1])
sim = scn.build_simulation(sc, base)
sim.record_contacts(stride=1)
sim.run(steps=200)
t0 = time.perf_counter()
sim.run(steps=int(sys.argv[2]))
print((time.perf_counter() - t0) / int(sys.argv[2]) * 1e6)
"""


def per_step(src: Path, case: Path, steps: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "2"))
    out = subprocess.run([sys.executable, "-c", TIMER, str(case), str(steps)], env=env, capture_output=True,
                         text=True, check=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", type=Path)
    ap.add_argument("--steps", type=int, default=20000)
    args = ap.parse_args()
    for case in sorted(CASES.glob("*.toml")):
        old = per_step(args.old_src, case, args.steps)
        new = per_step(HERE / "src", case, args.steps)
        print(f"{case.stem}: {old:.2f} us a step before, {new:.2f} after: {old / new:.1f}x")


if __name__ == "__main__":
    main()

"""The engine of another checkout beside this one, on the small cases, a step and a whole run.

    python benchmarks/before_after.py OLD_SRC [--steps 20000] [--runs 300] [--repeat 3]

OLD_SRC is the ``src`` folder of another granwave checkout (e.g. a ``git worktree`` of an earlier
commit).  Each case runs in a fresh process per checkout, the two taking turns ``--repeat`` times, so
both are timed on the same machine in the same minutes; the fastest of the turns is printed.
Per step: microseconds a step of the case's scenario with every contact recorded at every step (what
the report's studies keep), after a warm-up that compiles.  Per run: milliseconds for one whole
short run as a calibration or a fit makes thousands of them (build the simulation, 500 steps with
every contact recorded, the result, its contact forces read).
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

RUNS = """
import sys, time
from granwave.io import scenario as scn
sc, base = scn.load(sys.argv[1])

def one():
    sim = scn.build_simulation(sc, base)
    sim.record_contacts(stride=1)
    sim.run(steps=500)
    return sim.result().contact_normal.max()

one()
t0 = time.perf_counter()
for _ in range(int(sys.argv[2])):
    one()
print((time.perf_counter() - t0) / int(sys.argv[2]) * 1e3)
"""


def timed(script: str, src: Path, case: Path, count: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "2"))
    out = subprocess.run([sys.executable, "-c", script, str(case), str(count)], env=env, capture_output=True,
                         text=True, check=True)
    return float(out.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", type=Path)
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--runs", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    for case in sorted(CASES.glob("*.toml")):
        for script, count, unit, what in ((TIMER, args.steps, "us", "a step"), (RUNS, args.runs, "ms", "a run")):
            old, new = [], []
            for _ in range(args.repeat):
                old.append(timed(script, args.old_src, case, count))
                new.append(timed(script, HERE / "src", case, count))
            print(f"{case.stem}: {min(old):.2f} {unit} {what} before, {min(new):.2f} after: "
                  f"{min(old) / min(new):.2f}x (turns: before {', '.join(f'{v:.2f}' for v in old)}; "
                  f"after {', '.join(f'{v:.2f}' for v in new)})")


if __name__ == "__main__":
    main()

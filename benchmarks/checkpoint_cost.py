"""What one checkpoint costs as the record grows (the input that held fuzz run 6 in issue 14).

    python benchmarks/checkpoint_cost.py

A 3 x 3 HCP block of 1 um disks with two voids runs 133,374 steps at its default dt; each
checkpoint rewrites the whole record so far, so the cost grows with the step count and a run with
checkpoint_every = 9 spends almost all of its time writing checkpoints.
"""

import tempfile
import time
from pathlib import Path

from granwave.io import scenario as scn

SCENARIO = """
[assembly]
kind = "hcp"
rows = 3
cols = 3
diameter = "0.001 mm"
voids = [6, 6]
[run]
duration = "2.32692e-05 s"
checkpoint_every = 9
"""


def main():
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "s.toml"
        path.write_text(SCENARIO)
        sc, base = scn.load(path)
        sim = scn.build_simulation(sc, base)
        scn.attach_recorders(sim, sc)
        total = scn.n_steps(sim, sc)
        print(f"{total} steps of {sim.dt:.3g} s; checkpoint_every = {sc.run.checkpoint_every} asks for "
              f"{total // sc.run.checkpoint_every} checkpoints")
        done, run_s = 0, 0.0
        for target in (total // 13, total * 3 // 10, total):
            t = time.perf_counter()
            sim.run(steps=target - done)
            run_s += time.perf_counter() - t
            done = target
            t = time.perf_counter()
            sim.save_checkpoint(Path(d) / "c.npz")
            ck = time.perf_counter() - t
            print(f"step {done}: run so far {run_s:.2f} s; one checkpoint {ck:.3f} s, "
                  f"{(Path(d) / 'c.npz').stat().st_size / 1e6:.1f} MB")


if __name__ == "__main__":
    main()

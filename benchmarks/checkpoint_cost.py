"""What one checkpoint costs as the record grows (the input that held fuzz run 6 in issue 14).

    python benchmarks/checkpoint_cost.py

A 3 x 3 HCP block of 1 um disks with two voids runs 133,374 steps at its default dt with
checkpoint_every = 9.  At three points of the run it times the steady cost: 9 more steps, then one
checkpoint, as the run itself does.  Checkpoints are append-only (dem/checkpoint.py): the state file
plus a piece with the 9 steps' samples, so the cost stays flat as the record grows.  (Before, each
checkpoint rewrote the whole record: 0.65 s a checkpoint at step 133,374.)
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
        every = sc.run.checkpoint_every
        for target in (total // 13, total * 3 // 10, total - 2 * every):
            t = time.perf_counter()
            sim.run(steps=target - done)
            run_s += time.perf_counter() - t
            sim.save_checkpoint(Path(d) / "c.npz")            # everything so far, once
            costs = []
            for _ in range(2):                                 # then the steady cost, as the run pays it
                sim.run(steps=every)
                t = time.perf_counter()
                sim.save_checkpoint(Path(d) / "c.npz")
                costs.append(time.perf_counter() - t)
            done = target + 2 * every
            parts = sum(f.stat().st_size for f in (Path(d) / "c.npz.parts").glob("*.npz"))
            print(f"step {done}: run so far {run_s:.2f} s; one checkpoint after {every} steps {min(costs) * 1e3:.2f} ms; "
                  f"state {(Path(d) / 'c.npz').stat().st_size / 1e3:.1f} kB, pieces {parts / 1e6:.1f} MB in all")

if __name__ == "__main__":
    main()

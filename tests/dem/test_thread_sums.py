"""The step's energy totals on the parallel path: the same bits on any thread count."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, Wall, set_threads
from granwave.dem import threads


@pytest.mark.skipif(threads.available() < 2, reason="one thread allowed (NUMBA_NUM_THREADS=1): nothing to compare")
def test_the_energy_budget_has_the_same_bits_on_any_thread_count(monkeypatch):
    """Local damping, friction, the work of the loads and global damping are sums over stripes and wall
    chunks; numba splits a parallel kernel's sum among its threads, which moves its last bits with their
    count.  An HCP block on a floor and against a side wall, under a pulse, with global damping.  The sums do not
    depend on the law, so one law (linear) is run: a Hertz run would compile the threaded Hertz kernels for
    the suite and nothing else."""
    monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10)
    law = ContactLaw(normal_stiffness=6.4e6, normal_damping=32.0, friction=0.4, global_damping=0.5)
    runs = {}
    for n in (1, 2):
        a = asm.hcp(8, 9)
        floor = float((a.positions[:, 1] - a.radii).min())
        side = float((a.positions[:, 0] - a.radii).min())
        load = Loading(pulses=[Pulse(a.tags["charge"], 2000.0, 60e-6, direction=(0.3, -1.0))],
                       walls=[Wall((-0.5, floor), (0.5, floor)), Wall((side, -0.5), (side, 0.5))])
        set_threads(n)
        try:
            sim = Simulation(a, law, load, dt=1e-6, skin=1e-4)
            sim.record_energy(stride=1)
            sim.run(steps=400)
        finally:
            threads.set_threads(None)
        runs[n] = sim.result().energy
    for name in runs[1]:
        assert np.array_equal(runs[1][name], runs[2][name]), name

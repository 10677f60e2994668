"""The parallel path's kick and drift fused into the contact pass: the bits of two passes, on any thread count."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, Wall, set_threads
from granwave.dem import kernels as K
from granwave.dem import simulation as S
from granwave.dem import threads

LAWS = {"linear": ContactLaw(normal_stiffness=6.4e6, normal_damping=32.0, friction=0.4, global_damping=0.5),
        "hertz": ContactLaw(kind="hertz", tangential_stiffness_ratio=1.0, friction=0.4, global_damping=0.5)}


def walled_run(law, rows):
    """An HCP block in a floor and a side wall under a triangular and a tabulated pulse, with global damping, a
    skin small enough to rebuild the list many times, and every recorder at strides that leave most steps free
    of Python work.  Returns the simulation after 400 steps and how many times its list was rebuilt."""
    a = asm.hcp(rows, 9)
    floor = float((a.positions[:, 1] - a.radii).min())
    side = float((a.positions[:, 0] - a.radii).min())
    table = (np.array([0.0, 10e-6, 30e-6, 50e-6]), np.array([0.0, 400.0, 150.0, 0.0]))
    load = Loading(pulses=[Pulse(a.tags["charge"], 2000.0, 60e-6, direction=(0.3, -1.0)),
                           Pulse([int(a.ids[0])], 1.0, shape="table", table=table, direction=(1.0, 0.0))],
                   walls=[Wall((-0.5, floor), (0.5, floor)), Wall((side, -0.5), (side, 0.5))])
    sim = Simulation(a, law, load, dt=1e-6, skin=1e-4)
    rebuilds = [0]
    rebuild = sim._rebuild

    def counted():
        rebuilds[0] += 1
        rebuild()
    sim._rebuild = counted
    sim.record_contacts(stride=7)
    sim.record_disks(stride=3)
    sim.record_energy(stride=11)
    sim.run(steps=400)
    return sim, rebuilds[0]


def outputs(sim):
    r = sim.result()
    out = {"state": sim.state, "theta": sim.theta, "scalars": sim._sc, "ft_spring": sim.ft_spring,
           "ft_wall": sim.ft_wall, "peak": sim.peak, "wall_peak": sim.wall_peak}
    for name in ("contact_normal", "contact_tangential", "peak_normal", "peak_time", "wall_contact_normal",
                 "wall_contact_tangential", "disk_position", "disk_velocity", "disk_omega", "disk_rotation"):
        out[name] = getattr(r, name)
    out.update({f"energy {k}": v for k, v in r.energy.items()})
    return {k: np.array(v, copy=True) for k, v in out.items()}


@pytest.mark.parametrize("law, rows", [("linear", 8), ("hertz", 9)])     # 4 stripes, then 5: the last even
def test_the_fused_update_gives_the_two_passes_bits_on_any_thread_count(law, rows, monkeypatch):
    monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10)
    fused = [0]
    call = K.disk_forces_and_advance

    def counted(*args):
        fused[0] += 1
        return call(*args)
    monkeypatch.setattr(K, "disk_forces_and_advance", counted)
    # fused wherever no recorder or Hertz stability check (every 50 steps) falls on the step, nor the run's end
    strides = (3, 7, 11, 50) if LAWS[law].stiffens else (3, 7, 11)
    free = sum(all(s % k for k in strides) for s in range(1, 400))
    counts = [1, 2, None] if threads.available() >= 2 else [1]     # None: the engine's choice, timed by the tuner
    runs, calls = {}, {}
    for fuse in (False, True):
        monkeypatch.setattr(S, "FUSED_UPDATE", fuse)
        for n in counts:
            fused[0] = 0
            set_threads(n)
            try:
                sim, rebuilds = walled_run(LAWS[law], rows)
            finally:
                threads.set_threads(None)
            assert rebuilds >= 5, rebuilds
            runs[fuse, n] = outputs(sim)
            calls[fuse, n] = fused[0]
    base = runs[False, 1]
    for key, run in runs.items():
        for name in base:
            assert np.array_equal(run[name], base[name]), (key, name)
    assert calls == {(fuse, n): free if fuse else 0 for fuse, n in calls}

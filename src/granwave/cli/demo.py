"""`granwave demo`: an explosive pulse down an HCP block of Homalite disks (Papers B, C)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from granwave import assembly as asm
from granwave.analysis import waves
from granwave.dem import ContactLaw, Loading, Pulse, Simulation
from granwave.files import atomic_write
from granwave.io.results import write_outputs
from granwave.dem.supports import frame_walls

# the report's DEM parameters (Papers B and C)
KN = 6.4e6
CN = 32.0
PULSE = 60e-6
DT = 2e-6
PEAK = 1000.0


def primary_chains(a: asm.Assembly, charge: int) -> dict[str, list[int]]:
    """The two chains from the charge disk at 30 degrees either side of the vertical (disk ids)."""
    k = int(a.index_of([charge])[0])
    out = {}
    for name, sx in (("left", -1.0), ("right", 1.0)):
        idx = waves.follow_chain(a.positions, a.radii, k, (sx * 0.5, -np.sqrt(3) / 2))
        out[name] = [int(a.ids[i]) for i in idx]
    return out


def run_demo(out: Path, rows: int = 10, cols: int = 11, duration: float = 400e-6, progress=None) -> dict:
    a = asm.hcp(rows, cols)
    charge = a.tags["charge"][0]
    law = ContactLaw(normal_stiffness=KN, tangential_stiffness_ratio=1.0, normal_damping=CN, friction=0.5)
    loading = Loading(pulses=[Pulse([charge], PEAK, PULSE, shape="triangular")], walls=frame_walls(a))
    sim = Simulation(a, law, loading, dt=DT)
    sim.record_contacts(stride=1)
    sim.record_disks(stride=10)
    sim.record_energy(stride=10)
    sim.run(duration=duration, progress=progress)
    res = sim.result()
    chains = primary_chains(a, charge)
    report = {"input_peak_N": PEAK, "chains": {}}
    m = a.masses()[0]
    report["chain_theory_speed_m_per_s"] = float(2 * a.radii[0] * np.sqrt(KN / m))
    for name, ids in chains.items():
        pairs = waves.chain_contacts(ids)
        p0 = a.positions[a.index_of([ids[0]])[0]]
        report["chains"][name] = {
            "disks": ids, "contact_distance_m": [float(np.hypot(*(waves.contact_point(a, *q) - p0))) for q in pairs],
            "arrival_s": [waves.arrival_time(res.contact_time, res.history(*q)) for q in pairs],
            "normalized_peak": [res.peak(*q)[0] / PEAK for q in pairs]}
    speeds = waves.run_waves(res)
    head = speeds["headline"]
    report["wave_speed_m_per_s"] = head["speed_m_per_s"]
    report["wave_speed_method"] = f"{head['method']}: {head['fit']}"
    write_outputs(res, out, extra={"demo": report, "waves": speeds},
                  plot_pairs=waves.chain_contacts(chains["right"]))
    atomic_write(Path(out) / "waves.json", lambda p: p.write_text(json.dumps(speeds, indent=1)))
    return report

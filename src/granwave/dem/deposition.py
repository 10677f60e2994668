"""Random packings made by a physical process: gravity deposition with the engine itself.

This lives beside the engine, not in ``granwave.assembly``: geometry knows no engine.
"""

from __future__ import annotations

import numpy as np

from granwave import materials as mat
from granwave.assembly.core import Assembly
from granwave.assembly.lattices import DIAMETER, THICKNESS
from granwave.dem.contact import ContactLaw
from granwave.dem.loads import Loading, Wall
from granwave.dem.simulation import Simulation


def random_packing(n: int = 120, width: float = 10 * DIAMETER, diameter: float = DIAMETER,
                   polydispersity: float = 0.0, seed: int = 0, thickness: float = THICKNESS, material=None,
                   friction: float = 0.3) -> Assembly:
    """A random packing made by a physical process: gravity deposition into a box with the engine itself.

    Disks (diameters uniform in D(1 +- polydispersity/2)) start on a loose jittered
    grid above the box and fall under gravity with friction and damping until
    they are at rest (``Simulation.settle``); seeded and reproducible.  The charge is tagged on the
    highest disk near the centreline.
    """
    if n < 2:
        raise ValueError("random_packing: n >= 2")
    if not 0 <= polydispersity < 1:
        raise ValueError("random_packing: polydispersity must lie in [0, 1)")
    rng = np.random.default_rng(seed)
    dia = diameter * (1 + polydispersity * (rng.random(n) - 0.5))
    pitch = 1.2 * dia.max()
    per_row = max(1, int(width / pitch))
    r, c = np.divmod(np.arange(n), per_row)
    x = (c + 0.5) * pitch + rng.uniform(-0.08, 0.08, n) * pitch - per_row * pitch / 2
    y = (r + 0.5) * pitch + rng.uniform(-0.08, 0.08, n) * pitch
    material = material or mat.HOMALITE_100
    asm = Assembly.from_arrays(np.stack([x, y], 1), dia / 2, thickness, materials=[material])
    half = width / 2 + 0.5 * pitch
    top = y.max() + 2 * pitch
    walls = [Wall((-half, 0.0), (half, 0.0)), Wall((-half, 0.0), (-half, top)), Wall((half, 0.0), (half, top))]
    m = asm.masses().mean()
    kn = 6.4e6
    law = ContactLaw(normal_stiffness=kn, friction=friction, normal_damping=0.3 * 2 * np.sqrt(kn * m / 2))
    sim = Simulation(asm, law, Loading(walls=walls, gravity=(0.0, -9.81)))
    sim.set_velocity(asm.ids, rng.normal(0, 0.05, (n, 2)))
    sim.run(duration=1.2 * np.sqrt(2 * top / 9.81))     # free fall into the box
    sim.settle(tolerance=1e-8)                          # then come to rest under gravity
    pos = sim.pos[sim.rank]
    pos = pos - [0.0, pos[:, 1].max()]          # top at y = 0, like the lattices
    out = Assembly.from_arrays(pos, dia / 2, thickness, materials=[material])
    near = np.abs(pos[:, 0]) < 1.5 * diameter
    out.tags["charge"] = [int(np.argmax(np.where(near, pos[:, 1], -np.inf)))]
    return out

"""Benchmark: Paper G's 254 x 305 mm Homalite plate with 12.7 mm pitch holes, 150 us of explicit elastodynamics.

    python benchmarks/porous_plate.py [--diameter-mm 6.3] [--geometry A] [--size-mm 2] [--rim-mm R]

Times meshing (gmsh), assembly and the critical step (scikit-fem, scipy eigsh), and the
central-difference run (``granwave.elastodynamics.integrate.march``) with the 20 camera frames
recorded, in CPU seconds of this process.  ``--rim-mm``: the elements on the rims of the column
below the charge (default: the hole radius / 20, ``porous.mesh.rim_element_size``; the other holes'
``hole_element_size`` gives the coarse rims the plates had before).
"""

from __future__ import annotations

import argparse
import time

from granwave.porous import geometry as G
from granwave.porous import mesh as M
from granwave.porous import solver as S
from granwave.report.photoelastic import paper_g_camera_times


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--diameter-mm", type=float, default=6.3)
    ap.add_argument("--geometry", default="A")
    ap.add_argument("--size-mm", type=float, default=2.0)
    ap.add_argument("--rim-mm", type=float, default=None)
    args = ap.parse_args()
    plate = G.Plate(holes=G.HoleArray(args.geometry, 12.7e-3, args.diameter_mm * 1e-3))
    t0 = time.process_time()
    pm = M.build(plate, args.size_mm * 1e-3, rim_size=None if args.rim_mm is None else args.rim_mm * 1e-3)
    t1 = time.process_time()
    model = S.assemble(pm, plate)
    crit = model.dt_critical
    t2 = time.process_time()
    r = S.run(model, S.Charge(), 150e-6, frame_times=paper_g_camera_times(), every=100)
    t3 = time.process_time()
    steps = int(round(150e-6 / r.dt))
    print(f"plate 254 x 305 mm, geometry {args.geometry}, 12.7 mm pitch, {args.diameter_mm} mm holes "
          f"({100 * plate.porosity:.0f} %), {pm.holes.shape[0]} holes in the half model")
    print(f"half-model mesh: {pm.p.shape[1]} nodes, {pm.t.shape[1]} triangles, rims {pm.rim_size * 1e3:.3g} mm "
          f"(other holes {pm.hole_size * 1e3:.3g} mm); dt = {r.dt * 1e9:.1f} ns (critical {crit * 1e9:.1f}), "
          f"{steps} steps")
    print(f"CPU: mesh {t1 - t0:.1f} s, assembly + dt_crit {t2 - t1:.1f} s, 150 us run {t3 - t2:.1f} s, "
          f"total {t3 - t0:.1f} s")


if __name__ == "__main__":
    main()

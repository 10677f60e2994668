"""Benchmark: Paper G's 254 x 305 mm Homalite plate with 12.7 mm pitch holes, 150 us of explicit elastodynamics.

    python benchmarks/porous_plate.py [--diameter-mm 6.3] [--geometry A] [--size-mm 2]

Times meshing (gmsh), assembly and the critical step (scikit-fem, scipy eigsh), and the
central-difference run with the 20 camera frames recorded (goal: under 2 minutes on 2 cores).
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
    args = ap.parse_args()
    plate = G.Plate(holes=G.HoleArray(args.geometry, 12.7e-3, args.diameter_mm * 1e-3))
    t0 = time.perf_counter()
    pm = M.build(plate, args.size_mm * 1e-3)
    t1 = time.perf_counter()
    model = S.assemble(pm, plate)
    t2 = time.perf_counter()
    r = S.run(model, S.Charge(), 150e-6, frame_times=paper_g_camera_times())
    t3 = time.perf_counter()
    steps = r.probe_time.size - 1
    print(f"plate 254 x 305 mm, geometry {args.geometry}, 12.7 mm pitch, {args.diameter_mm} mm holes "
          f"({100 * plate.porosity:.0f} %), {pm.holes.shape[0]} holes in the half model")
    print(f"half-model mesh: {pm.mesh.p.shape[1]} nodes, {pm.mesh.t.shape[1]} triangles; dt = {r.dt * 1e9:.0f} ns, "
          f"{steps} steps")
    print(f"mesh {t1 - t0:.1f} s, assembly + dt_crit {t2 - t1:.1f} s, 150 us run {t3 - t2:.1f} s, "
          f"total {t3 - t0:.1f} s")


if __name__ == "__main__":
    main()

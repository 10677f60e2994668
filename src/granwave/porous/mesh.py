"""Triangle meshes of a plate with truly circular holes (gmsh, OpenCASCADE kernel).

The half plate x >= 0 is meshed (the plate, its holes and its load are symmetric
about theta = 0, see ``solver``); holes on x = 0 are cut in half.  Dry holes are
cut out (traction-free circles); water-filled holes are meshed as their own
surfaces, sharing nodes with the solid along the circle.  Elements are
``size`` in the plate and grade down to ``hole_size`` on the hole boundaries
(at most half the ligament and 1/16 of the circumference: two elements across the
narrowest ligament, enough for the leading front, whose wavelength is ~20 mm).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from skfem import MeshTri

from granwave.elastodynamics.bodies import gmsh_model, triangles
from granwave.porous.geometry import Plate


@dataclass
class PlateMesh:
    mesh: MeshTri
    fluid: np.ndarray          # bool per element: inside a (water-filled) hole
    holes: np.ndarray          # (n, 2) centres of the holes with x >= 0
    radius: float
    size: float
    hole_size: float


def hole_element_size(plate: Plate, size: float) -> float:
    if plate.holes is None:
        return size
    h = plate.holes
    return float(min(size, h.ligament / 2.0, np.pi * h.diameter / 16.0))


def build(plate: Plate, size: float = 2e-3, hole_size: float | None = None) -> PlateMesh:
    """Mesh the half plate [0, W/2] x [-H, 0] with ``size`` elements (linear triangles)."""
    if not (np.isfinite(size) and size > 0):
        raise ValueError(f"mesh size = {size!r}: give a positive element size in m, e.g. 2e-3")
    hs = hole_element_size(plate, size) if hole_size is None else float(hole_size)
    centres = plate.hole_centres()
    centres = centres[centres[:, 0] >= -1e-12]
    r = plate.holes.diameter / 2 if plate.holes is not None else 0.0
    with gmsh_model("plate") as gmsh:
        occ = gmsh.model.occ
        box = occ.addRectangle(0.0, -plate.height, 0.0, plate.width / 2, plate.height)
        cut = occ.addRectangle(-plate.width, -2 * plate.height, 0.0, plate.width, 3 * plate.height)
        disks = [(2, occ.addDisk(x, y, 0.0, r, r)) for x, y in centres]
        if disks:
            # the half disks on x = 0: cut away their left halves first
            disks = occ.cut(disks, [(2, cut)], removeObject=True, removeTool=True)[0]
            if plate.saturated:
                occ.fragment([(2, box)], disks)
            else:
                occ.cut([(2, box)], disks)
        else:
            occ.remove([(2, cut)])
        occ.synchronize()
        curves = [c for _, c in gmsh.model.getEntities(1)]
        circles = [c for c in curves if gmsh.model.getType(1, c) in ("Circle", "Ellipse")]
        f = gmsh.model.mesh.field
        if circles and hs < size:
            dist = f.add("Distance")
            f.setNumbers(dist, "CurvesList", circles)
            f.setNumber(dist, "Sampling", 40)
            thr = f.add("Threshold")
            f.setNumber(thr, "InField", dist)
            f.setNumber(thr, "SizeMin", hs)
            f.setNumber(thr, "SizeMax", size)
            f.setNumber(thr, "DistMin", 0.0)
            f.setNumber(thr, "DistMax", 4 * (size - hs) + plate.holes.ligament / 2)
            f.setAsBackgroundMesh(thr)
            gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", hs)
        gmsh.option.setNumber("Mesh.Algorithm", 5)
        gmsh.model.mesh.generate(2)
        p, t = triangles(gmsh)
    p, t = p.T, t.T
    a = p[t]
    mesh = MeshTri(p.T.copy(), t.T.copy())
    c = a.mean(axis=1)
    fluid = np.zeros(t.shape[0], bool)
    if plate.saturated and centres.size:
        fluid = cKDTree(centres).query(c)[0] < r
    return PlateMesh(mesh, fluid, centres, r, size, hs)

"""Triangle meshes of a plate with truly circular holes (gmsh, OpenCASCADE kernel), as an elastodynamics body.

The half plate x >= 0 is meshed (the plate, its holes and its load are symmetric
about theta = 0, see ``solver``); holes on x = 0 are cut in half.  Dry holes are
cut out (traction-free circles); water-filled holes are meshed as their own
surfaces, sharing nodes with the solid along the circle.  Elements are
``size`` in the plate and grade down to ``hole_size`` on the hole boundaries
(at most half the ligament and 1/16 of the circumference: two elements across the
narrowest ligament, enough for the leading front, whose wavelength is ~20 mm).
The rims of the column of holes below the charge, where Paper G reads its
fringe orders, grade further, to ``rim_size`` = a / 20 (a the hole radius) by
default: their rim fringe order is then within 1 % of the converged one
(tests/porous/test_rim_mesh.py, Kirsch's concentration).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from granwave.elastodynamics.bodies import Body, boundary_pairs, gmsh_model, triangles
from granwave.porous.geometry import Plate

RIM_PER_RADIUS = 20     # the column's rim elements: hole radius / 20


@dataclass
class PlateMesh:
    """The meshed half plate: ``body`` (counter-clockwise triangles; edges top, bottom, right, mirror (x = 0) and
    hole), the water's elements, the holes' centres with x >= 0, and the element sizes."""

    body: Body
    fluid: np.ndarray          # bool per element: inside a (water-filled) hole
    holes: np.ndarray          # (n, 2) centres of the holes with x >= 0
    radius: float
    size: float
    hole_size: float
    rim_size: float            # on the rims of the column below the charge (x = 0)

    @property
    def p(self) -> np.ndarray:
        return self.body.p

    @property
    def t(self) -> np.ndarray:
        return self.body.t


def hole_element_size(plate: Plate, size: float) -> float:
    if plate.holes is None:
        return size
    h = plate.holes
    return float(min(size, h.ligament / 2.0, np.pi * h.diameter / 16.0))


def rim_element_size(plate: Plate, size: float) -> float:
    """The column's rim elements by default: a / 20 (a the hole radius), and no coarser than the other holes'."""
    hs = hole_element_size(plate, size)
    return hs if plate.holes is None else float(min(hs, plate.holes.diameter / 2 / RIM_PER_RADIUS))


def _threshold(f, dist: int, fine: float, size: float, reach: float) -> int:
    thr = f.add("Threshold")
    f.setNumber(thr, "InField", dist)
    f.setNumber(thr, "SizeMin", fine)
    f.setNumber(thr, "SizeMax", size)
    f.setNumber(thr, "DistMin", 0.0)
    f.setNumber(thr, "DistMax", reach)
    return thr


def build(plate: Plate, size: float = 2e-3, hole_size: float | None = None,
          rim_size: float | None = None) -> PlateMesh:
    """Mesh the half plate [0, W/2] x [-H, 0] with ``size`` elements (linear triangles), ``hole_size`` at the holes
    and ``rim_size`` on the rims of the column below the charge (defaults: :func:`hole_element_size`,
    :func:`rim_element_size`)."""
    for name, v in (("mesh size", size), ("hole_size", hole_size), ("rim_size", rim_size)):
        if v is not None and not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r}: give a positive element size in m, e.g. 2e-3")
    hs = hole_element_size(plate, size) if hole_size is None else float(hole_size)
    rs = rim_element_size(plate, size) if rim_size is None else float(rim_size)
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
        # the column's half circles start on x = 0; every other hole is at least half a ligament off it
        column = [c for c in circles if gmsh.model.getBoundingBox(1, c)[0] < 0.1 * plate.holes.ligament]
        f = gmsh.model.mesh.field
        fields = []
        for group, fine, coarser in ((circles, hs, size), (column, rs, min(hs, size))):
            if group and fine < coarser:
                dist = f.add("Distance")
                f.setNumbers(dist, "CurvesList", group)
                f.setNumber(dist, "Sampling", max(40, int(np.pi * r / fine)))
                fields.append(_threshold(f, dist, fine, size, 4 * (size - fine) + plate.holes.ligament / 2))
        if fields:
            low = fields[0]
            if len(fields) > 1:
                low = f.add("Min")
                f.setNumbers(low, "FieldsList", fields)
            f.setAsBackgroundMesh(low)
            gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", min(hs, rs) if circles else size)
        gmsh.option.setNumber("Mesh.Algorithm", 5)
        gmsh.model.mesh.generate(2)
        p, t = triangles(gmsh)
    fluid = np.zeros(t.shape[1], bool)
    if plate.saturated and centres.size:
        fluid = cKDTree(centres).query(p[:, t].mean(axis=1).T)[0] < r
    body = Body("plate", p, t, plate.material, plate.thickness, "block", (0.0, -plate.height),
                (plate.width / 2, plate.height))
    pairs = boundary_pairs(t)
    mid = p[:, pairs].mean(axis=1)
    tol = 1e-9 * max(plate.width, plate.height)
    sides = {"top": np.abs(mid[1]) < tol, "bottom": np.abs(mid[1] + plate.height) < tol,
             "right": np.abs(mid[0] - plate.width / 2) < tol, "mirror": np.abs(mid[0]) < tol}
    for name, on in sides.items():
        body.edges[name] = pairs[:, on]
    body.edges["hole"] = pairs[:, ~np.any(list(sides.values()), axis=0)]
    return PlateMesh(body, fluid, centres, r, size, hs, rs if plate.holes is not None else size)

"""Bodies meshed by gmsh in linear triangles: disks, blocks (a finite half-plane), and size fields at contacts.

Each body keeps its own node numbering; :mod:`granwave.elastodynamics.model`
stacks them.  Points named in ``refine_at`` (contacts, charge patches) become
mesh nodes and the elements grade from ``fine`` there to ``size`` over
``reach`` (a gmsh Distance + Threshold field), so a contact of half-width b
sees elements of b/10 or less while the body stays coarse elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwave.materials import Material


@dataclass
class Body:
    """One meshed elastic body: nodes ``p`` (2, n) in m, counter-clockwise triangles ``t`` (3, nel)."""

    name: str
    p: np.ndarray
    t: np.ndarray
    material: Material
    thickness: float
    shape: str                                     # "disk" or "block"
    centre: tuple[float, float] = (0.0, 0.0)       # disk: its centre; block: its lower-left corner
    size: tuple[float, float] = (0.0, 0.0)         # disk: (radius, hole radius); block: (width, height)
    edges: dict = field(default_factory=dict)      # name -> (2, nf) boundary node pairs (local numbering)

    def contains(self, points, tol: float = 1e-9) -> np.ndarray:
        """Whether each point (n, 2) lies in the body (on its boundary counts)."""
        q = np.atleast_2d(np.asarray(points, float))
        if self.shape == "disk":
            r = np.hypot(q[:, 0] - self.centre[0], q[:, 1] - self.centre[1])
            inside = (r <= self.size[0] + tol) & (r >= self.size[1] - tol)
            if self.edges.get("mirror") is not None and self.edges["mirror"].size:
                inside &= q[:, 0] >= self.centre[0] - tol
            return inside
        x0, y0 = self.centre
        w, h = self.size
        return (q[:, 0] >= x0 - tol) & (q[:, 0] <= x0 + w + tol) & (q[:, 1] >= y0 - tol) & (q[:, 1] <= y0 + h + tol)


def _positive(name: str, value: float, unit: str = "m"):
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: give a positive size in {unit}")


def boundary_pairs(t: np.ndarray) -> np.ndarray:
    """(2, nf) node pairs of the boundary edges, each ordered so the body lies on its left (outward normal right)."""
    e = np.concatenate([t[[0, 1]], t[[1, 2]], t[[2, 0]]], axis=1)     # CCW edges of every triangle
    key = np.sort(e, axis=0)
    _, inv, count = np.unique(key, axis=1, return_inverse=True, return_counts=True)
    return e[:, count[inv.ravel()] == 1]


def _mesh(build, size: float, fine: float, refine_at, reach: float) -> tuple[np.ndarray, np.ndarray]:
    """Run ``build(geo)`` (which returns the point tags to refine at) and mesh with the size field."""
    import gmsh

    started = gmsh.isInitialized()
    if not started:
        gmsh.initialize(readConfigFiles=False)
    gmsh.option.setNumber("General.Terminal", 0)
    try:
        gmsh.model.add("body")
        tags = build(gmsh.model.geo, refine_at)
        gmsh.model.geo.synchronize()
        if tags and fine < size:
            f = gmsh.model.mesh.field
            dist = f.add("Distance")
            f.setNumbers(dist, "PointsList", tags)
            thr = f.add("Threshold")
            f.setNumber(thr, "InField", dist)
            f.setNumber(thr, "SizeMin", fine)
            f.setNumber(thr, "SizeMax", size)
            f.setNumber(thr, "DistMin", reach / 4)
            f.setNumber(thr, "DistMax", reach)
            f.setAsBackgroundMesh(thr)
            gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
            gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", min(fine, size))
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.generate(2)
        return triangles(gmsh)
    finally:
        gmsh.model.remove()
        if not started:
            gmsh.finalize()


def triangles(gmsh) -> tuple[np.ndarray, np.ndarray]:
    """The current gmsh model's linear triangles as (p (2, n), t (3, nel)), unused nodes dropped, counter-clockwise."""
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    _, _, conn = gmsh.model.mesh.getElements(2)
    if len(conn) != 1:
        raise RuntimeError("gmsh: expected linear triangles only")
    index = np.zeros(int(tags.max()) + 1, np.int64)
    index[tags.astype(np.int64)] = np.arange(tags.size)
    t = index[np.asarray(conn[0], np.int64).reshape(-1, 3)]
    p = xyz.reshape(-1, 3)[:, :2]
    used = np.unique(t)
    renum = np.full(p.shape[0], -1)
    renum[used] = np.arange(used.size)
    p, t = p[used], renum[t]
    a = p[t]
    e1, e2 = a[:, 1] - a[:, 0], a[:, 2] - a[:, 0]
    cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    t[cw] = t[cw][:, [0, 2, 1]]
    return p.T.copy(), t.T.copy()


def _arcs(geo, cx: float, cy: float, r: float, angles, mirror: bool):
    """Circle (its right half when ``mirror``) through points at ``angles`` (rad): (arcs, ring points, the points
    at ``angles``, centre point).  Arcs span at most pi/2 (gmsh's arcs must be shorter than pi)."""
    if mirror:
        lo, base = -np.pi / 2, np.linspace(-np.pi / 2, np.pi / 2, 5)
    else:
        lo, base = 0.0, np.linspace(0.0, 2 * np.pi, 5)[:-1]
    want = np.round(np.mod(np.asarray(angles, float) - lo, 2 * np.pi) + lo, 12)
    want = want[want <= lo + (np.pi if mirror else 2 * np.pi) + 1e-12]
    ang = np.unique(np.concatenate([np.round(base, 12), want]))
    c = geo.addPoint(cx, cy, 0)
    pts = [geo.addPoint(cx + r * np.cos(a), cy + r * np.sin(a), 0) for a in ang]
    ring = pts if mirror else pts + [pts[0]]
    curves = [geo.addCircleArc(a, c, b) for a, b in zip(ring[:-1], ring[1:])]
    tag = dict(zip(ang.tolist(), pts))
    return curves, pts, [tag[a] for a in want.tolist()], c


def disk(name: str, centre, radius: float, material: Material, thickness: float, size: float,
         fine: float | None = None, contacts=(), reach: float | None = None, hole_radius: float = 0.0,
         mirror: bool = False) -> Body:
    """A disk of ``radius`` centred at ``centre``, with nodes at the polar ``contacts`` angles (rad) and elements
    ``fine`` there; ``hole_radius`` > 0 cuts a central borehole (a centre charge); ``mirror``: only x >= centre x."""
    _positive("radius", radius)
    _positive("thickness", thickness)
    _positive("size", size)
    fine = size if fine is None else fine
    _positive("fine", fine)
    if not 0 <= hole_radius < radius:
        raise ValueError(f"hole_radius = {hole_radius!r}: give 0 <= hole_radius < radius = {radius} m")
    cx, cy = map(float, centre)
    reach = 0.3 * radius if reach is None else reach

    def build(geo, angles):
        curves, ends, marked, c = _arcs(geo, cx, cy, radius, angles, mirror)
        if mirror and hole_radius:
            inner, ie, _, _ = _arcs(geo, cx, cy, hole_radius, (), True)
            loops = [geo.addCurveLoop(curves + [geo.addLine(ends[-1], ie[-1])] + [-k for k in inner[::-1]]
                                      + [geo.addLine(ie[0], ends[0])])]
        elif mirror:
            loops = [geo.addCurveLoop(curves + [geo.addLine(ends[-1], c), geo.addLine(c, ends[0])])]
        else:
            loops = [geo.addCurveLoop(curves)]
            if hole_radius:
                loops.append(geo.addCurveLoop(_arcs(geo, cx, cy, hole_radius, (), False)[0]))
        geo.addPlaneSurface(loops)
        return marked

    p, t = _mesh(build, size, fine, contacts, reach)
    body = Body(name, p, t, material, thickness, "disk", (cx, cy), (float(radius), float(hole_radius)))
    pairs = boundary_pairs(t)
    mid = p[:, pairs].mean(axis=1)
    on_mirror = (np.abs(mid[0] - cx) < 1e-9 * radius) if mirror else np.zeros(pairs.shape[1], bool)
    body.edges["mirror"] = pairs[:, on_mirror]
    rr = np.hypot(mid[0] - cx, mid[1] - cy)
    body.edges["rim"] = pairs[:, (rr > (radius + hole_radius) / 2) & ~on_mirror]
    body.edges["hole"] = pairs[:, (rr <= (radius + hole_radius) / 2) & (rr > 0.5 * hole_radius) & ~on_mirror]
    return body


def block(name: str, corner, width: float, height: float, material: Material, thickness: float, size: float,
          fine: float | None = None, marks=(), reach: float | None = None) -> Body:
    """A rectangle [x0, x0 + width] x [y0, y0 + height] with nodes at the x positions ``marks`` on its top edge and
    elements ``fine`` there: the finite piece of a half-plane (absorb its other edges with dashpots)."""
    for n, v in (("width", width), ("height", height), ("thickness", thickness), ("size", size)):
        _positive(n, v)
    fine = size if fine is None else fine
    _positive("fine", fine)
    x0, y0 = map(float, corner)
    reach = 0.3 * width if reach is None else reach
    marks = np.asarray(marks, float)
    if np.any((marks < x0) | (marks > x0 + width)):
        raise ValueError(f"marks = {marks.tolist()}: the top-edge marks must lie within x0 <= x <= x0 + width")

    def build(geo, xs):
        top = sorted(set(float(x) for x in xs) | {x0, x0 + width}, reverse=True)
        pts = [geo.addPoint(x0, y0, 0), geo.addPoint(x0 + width, y0, 0)]
        on_top = [geo.addPoint(x, y0 + height, 0) for x in top]
        pts += on_top
        lines = [geo.addLine(a, b) for a, b in zip(pts, pts[1:] + pts[:1])]
        geo.addPlaneSurface([geo.addCurveLoop(lines)])
        return [tag for x, tag in zip(top, on_top) if np.any(np.isclose(x, xs, rtol=0, atol=1e-12))]

    p, t = _mesh(build, size, fine, marks, reach)
    body = Body(name, p, t, material, thickness, "block", (x0, y0), (float(width), float(height)))
    pairs = boundary_pairs(t)
    mid = p[:, pairs].mean(axis=1)
    tol = 1e-9 * max(width, height)
    for edge, on in (("bottom", np.abs(mid[1] - y0) < tol), ("top", np.abs(mid[1] - y0 - height) < tol),
                     ("left", np.abs(mid[0] - x0) < tol), ("right", np.abs(mid[0] - x0 - width) < tol)):
        body.edges[edge] = pairs[:, on]
    return body


def chain(n: int, diameter: float, material: Material, thickness: float, size: float, fine: float,
          reach: float | None = None) -> list[Body]:
    """``n`` touching disks in a vertical column, disk 0 on top (centre at the origin), each meshed ``fine`` at its
    contacts and at its top (the loaded point of disk 0)."""
    if int(n) != n or n < 1:
        raise ValueError(f"n = {n!r}: give a whole number of disks >= 1")
    r = diameter / 2
    return [disk(f"disk{i}", (0.0, -i * diameter), r, material, thickness, size, fine,
                 contacts=(np.pi / 2, -np.pi / 2), reach=reach) for i in range(int(n))]

"""Loads on the bodies' boundaries and their pulses in time.

A load is a nodal force vector at unit amplitude (N) times a pulse's
amplitude a(t) (dimensionless, peak 1 unless a table gives newtons).
Tractions are lumped onto the nodes of each boundary edge (half the edge's
force to each end: exact for a uniform traction on linear elements).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave.elastodynamics.model import Model

SHAPES = ("sin2", "half-sine", "triangular", "table")


@dataclass(frozen=True)
class Pulse:
    """a(t) over 0 < t < duration: sin^2(pi t / T), sin(pi t / T), a triangle peaking at ``rise`` (default T/2),
    or a ``table`` (times s, values) interpolated linearly and zero outside it."""

    shape: str = "sin2"
    duration: float = 10e-6
    rise: float | None = None
    table: tuple | None = None

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"pulse.shape = {self.shape!r}: use one of {', '.join(SHAPES)}")
        if self.shape == "table":
            if self.table is None or len(self.table) != 2 or len(self.table[0]) != len(self.table[1]) \
                    or len(self.table[0]) < 2 or np.any(np.diff(self.table[0]) <= 0):
                raise ValueError("pulse.table: give (times, values) of equal length >= 2 with increasing times in s")
        elif not (np.isfinite(self.duration) and self.duration > 0):
            raise ValueError(f"pulse.duration = {self.duration!r}: give a positive duration in s")
        if self.rise is not None and not (0 < self.rise < self.duration):
            raise ValueError(f"pulse.rise = {self.rise!r}: give 0 < rise < duration = {self.duration} s")

    @property
    def length(self) -> float:
        """The time after which a(t) = 0."""
        return float(self.table[0][-1]) if self.shape == "table" else self.duration

    def __call__(self, t):
        t = np.asarray(t, float)
        if self.shape == "table":
            return np.interp(t, *map(np.asarray, self.table), left=0.0, right=0.0)
        on = (t > 0) & (t < self.duration)
        x = np.clip(t / self.duration, 0.0, 1.0)
        if self.shape == "sin2":
            a = np.sin(np.pi * x) ** 2
        elif self.shape == "half-sine":
            a = np.sin(np.pi * x)
        else:
            r = 0.5 if self.rise is None else self.rise / self.duration
            a = np.where(x < r, x / r, (1 - x) / (1 - r))
        return np.where(on, a, 0.0)

    def wavelength(self, speed: float) -> float:
        """The pulse's length in space at ``speed`` (m), the wave a mesh must resolve: speed x duration (a table:
        speed x twice its shortest interval)."""
        if self.shape == "table":
            return float(speed * 2 * np.min(np.diff(np.asarray(self.table[0], float))))
        return float(speed * self.duration)


@dataclass
class Load:
    """Nodal forces ``vector`` (N at amplitude 1) switched by ``pulse``; ``dofs`` the loaded dofs."""

    vector: np.ndarray
    pulse: Pulse

    def __post_init__(self):
        self.dofs = np.flatnonzero(self.vector)
        self.values = self.vector[self.dofs]


def _edge_force(model: Model, pairs: np.ndarray, traction) -> np.ndarray:
    """Lumped nodal forces of a traction (2, nf) in Pa on boundary edges (times the body's thickness)."""
    f = np.zeros(model.n_dofs)
    length = np.hypot(*(model.p[:, pairs[1]] - model.p[:, pairs[0]]))
    h = _thickness_of_nodes(model, pairs[0])
    w = 0.5 * length * h * np.broadcast_to(traction, (2, pairs.shape[1]))
    for end in (0, 1):
        np.add.at(f, 2 * pairs[end], w[0])
        np.add.at(f, 2 * pairs[end] + 1, w[1])
    return f


def _thickness_of_nodes(model: Model, nodes: np.ndarray) -> np.ndarray:
    body = np.searchsorted(model.first_node, nodes, side="right") - 1
    return np.array([model.bodies[b].thickness for b in range(len(model.bodies))])[body]


def outward_normals(model: Model, pairs: np.ndarray) -> np.ndarray:
    """(2, nf) unit outward normals of boundary edges whose body lies on their left."""
    d = model.p[:, pairs[1]] - model.p[:, pairs[0]]
    return np.stack([d[1], -d[0]]) / np.hypot(*d)


def _select(model: Model, body: str, edge: str, keep) -> np.ndarray:
    pairs = model.edge(body, edge)
    mid = model.p[:, pairs].mean(axis=1)
    return pairs[:, keep(mid)]


def _patch(model: Model, body: str, centre, width: float, edge: str, direction: str):
    """(unit-pressure nodal forces, their mean direction) on the part of ``edge`` within ``width``/2 of ``centre``."""
    if not (np.isfinite(width) and width > 0):
        raise ValueError(f"width = {width!r}: give a positive patch width in m")
    if direction not in ("normal", "tangential"):
        raise ValueError(f"direction = {direction!r}: use 'normal' or 'tangential'")
    c = np.asarray(centre, float).reshape(2, 1)
    pairs = _select(model, body, edge, lambda mid: np.hypot(*(mid - c)) < width / 2)
    if pairs.shape[1] == 0:
        raise ValueError(f"width = {width!r} m: no boundary element of {body}.{edge} lies within width/2 of "
                         f"{np.ravel(c).tolist()}; widen the patch or refine the mesh there")
    n = outward_normals(model, pairs)
    t = -n if direction == "normal" else np.stack([-n[1], n[0]])
    return _edge_force(model, pairs, t), t.mean(axis=1) / np.hypot(*t.mean(axis=1))


def edge_patch(model: Model, body: str, centre, width: float, force: float, pulse: Pulse,
               edge: str = "rim", direction: str = "normal") -> Load:
    """A uniform pressure on the part of ``edge`` within ``width``/2 of ``centre`` (a top charge) whose resultant
    is ``force`` N at peak: "normal" pushes into the body, "tangential" shears along the edge (counter-clockwise)."""
    if not np.isfinite(force):
        raise ValueError(f"force = {force!r}: give a finite force in N")
    f, along = _patch(model, body, centre, width, edge, direction)
    return Load(f * force / np.sum(along * f.reshape(-1, 2).sum(axis=0)), pulse)


def edge_pressure(model: Model, body: str, centre, width: float, pressure: float, pulse: Pulse,
                  edge: str = "rim", direction: str = "normal") -> Load:
    """``pressure`` Pa at peak on the boundary elements of ``edge`` whose midpoints lie within ``width``/2 of
    ``centre`` (the elements whole: the resultant is ``pressure`` x their length x thickness): "normal" pushes
    into the body, "tangential" shears along the edge (counter-clockwise; a negative pressure the other way)."""
    if not np.isfinite(pressure):
        raise ValueError(f"pressure = {pressure!r}: give a finite pressure in Pa")
    return Load(pressure * _patch(model, body, centre, width, edge, direction)[0], pulse)


def borehole(model: Model, body: str, pressure: float, pulse: Pulse) -> Load:
    """A pressure ``pressure`` Pa at peak on a disk's borehole wall (a centre charge; Paper H)."""
    if not (np.isfinite(pressure) and pressure > 0):
        raise ValueError(f"pressure = {pressure!r}: give a positive borehole pressure in Pa")
    pairs = model.edge(body, "hole")
    if pairs.shape[1] == 0:
        raise ValueError(f"body {body!r} has no borehole: give it a hole_radius > 0")
    return Load(_edge_force(model, pairs, -pressure * outward_normals(model, pairs)), pulse)


def edge_traction(model: Model, body: str, edge: str, traction, pulse: Pulse) -> Load:
    """A traction (tx, ty) Pa at peak on a whole named edge: uniform (a plane wave from a block's edge), or a
    field ``traction(x, y) -> (tx, ty)`` taken at each boundary element's midpoint (a known stress field's)."""
    pairs = model.edge(body, edge)
    if callable(traction):
        mid = model.p[:, pairs].mean(axis=1)
        tr = np.broadcast_to(np.asarray(traction(mid[0], mid[1]), float), (2, pairs.shape[1]))
    else:
        tr = np.asarray(traction, float).reshape(2, 1)
    if not np.all(np.isfinite(tr)):
        raise ValueError(f"traction = {traction!r}: give two finite components in Pa")
    return Load(_edge_force(model, pairs, tr), pulse)

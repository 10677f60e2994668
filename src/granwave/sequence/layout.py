"""Where the assembly lies in the frames: the first frame's detected disks, or a scenario file checked against them.

Pixels are (column, row), rows growing downwards; the model is in metres, y up.  A :class:`Placement` maps one
to the other: pixel (col, row)'s centre is at x = x0 + (col + 0.5) / px_per_m, y = y0 - (row + 0.5) / px_per_m
(the convention of ``photoelastic.camera`` and ``photoelastic.inversion``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from granwave.assembly.core import Assembly
from granwave.materials import Material
from granwave.photoelastic.detect import Disks

TOUCH = 0.15          # rims closer than this share of the radius are a contact
DETECTED_GAP = 0.3    # ... and, between detected rims (a pixel or two inside the true ones), this share
MATCH = 0.25          # a scenario's disk farther than this share of its radius from a detected one does not match


@dataclass(frozen=True)
class Placement:
    """The map between the frames' pixels and the model's metres (module docstring)."""

    px_per_m: float
    x0: float = 0.0
    y0: float = 0.0

    def to_px(self, xy) -> np.ndarray:
        xy = np.asarray(xy, float).reshape(-1, 2)
        return np.column_stack([(xy[:, 0] - self.x0) * self.px_per_m - 0.5, (self.y0 - xy[:, 1]) * self.px_per_m - 0.5])

    def to_m(self, px) -> np.ndarray:
        px = np.asarray(px, float).reshape(-1, 2)
        return np.column_stack([self.x0 + (px[:, 0] + 0.5) / self.px_per_m, self.y0 - (px[:, 1] + 0.5) / self.px_per_m])


def touching(positions, radii, tol: float = TOUCH) -> np.ndarray:
    """Pairs (i < j) whose rims lie within ``tol`` of the smaller radius of each other."""
    pos, r = np.asarray(positions, float), np.asarray(radii, float)
    if pos.shape[0] < 2:
        return np.zeros((0, 2), int)
    pairs = cKDTree(pos).query_pairs(2 * r.max() * (1 + tol), output_type="ndarray")
    gap = np.hypot(*(pos[pairs[:, 1]] - pos[pairs[:, 0]]).T) - r[pairs[:, 0]] - r[pairs[:, 1]]
    return pairs[np.abs(gap) <= tol * np.minimum(r[pairs[:, 0]], r[pairs[:, 1]])]


def from_disks(disks: Disks, px_per_m: float, thickness: float, material: Material, charge: int | None = None,
               equal: float = 0.05) -> tuple[Assembly, Placement]:
    """The assembly seen in a frame: the detected disks, in metres, each touching pair made to touch exactly.

    Detected centres and radii err by a fraction of a pixel, the radii of a blurred photograph by a pixel or
    more; an overlap of 0.1 px of a Homalite disk at K_n = 6.4e6 N/m would be a prestress of hundreds of
    newtons, and a gap of as much a contact that opens.  So radii within ``equal`` of their median are taken as
    one radius (a monodisperse packing): half the median centre distance of the pairs whose detected rims come
    within :data:`DETECTED_GAP` of a radius, or the median radius where none do; then the centres are moved,
    least squares, the least they must for touching pairs to touch.  Disk ids run in reading
    order (top row first, left to right).  ``charge``: the id of the disk the charge sits on (default: the top
    one), tagged ``"charge"``.
    """
    place = Placement(float(px_per_m))
    # ids in reading order, row by row from the top (rows a radius apart), left to right: not the detector's
    order = np.lexsort((disks.centres[:, 0], np.round(disks.centres[:, 1] / np.median(disks.radii))))
    pos = place.to_m(disks.centres[order])
    r = np.asarray(disks.radii, float)[order] / px_per_m
    med = float(np.median(r))
    same = np.abs(r / med - 1) <= equal
    pairs = touching(pos, r, DETECTED_GAP)
    both = same[pairs[:, 0]] & same[pairs[:, 1]] if pairs.size else np.zeros(0, bool)
    if both.any():
        # touching equal disks: half their centres' distance is the radius, truer than the rims' edges (which a
        # blurred photograph draws a pixel inside)
        med = 0.5 * float(np.median(np.hypot(*(pos[pairs[both, 1]] - pos[pairs[both, 0]]).T)))
    r = np.where(same, med, r)
    if pairs.size:
        def fun(x):
            p = x.reshape(-1, 2)
            d = np.hypot(*(p[pairs[:, 1]] - p[pairs[:, 0]]).T) - r[pairs[:, 0]] - r[pairs[:, 1]]
            return np.concatenate([1e6 * d / med, (p - pos).ravel() / med])      # touching: a hard penalty
        pos = least_squares(fun, pos.ravel(), xtol=1e-14, ftol=1e-14, gtol=1e-14).x.reshape(-1, 2)
    a = Assembly.from_arrays(pos, r, thickness, materials=[material])
    a.tags["charge"] = [int(a.ids[int(np.argmax(pos[:, 1])) if charge is None else int(charge)])]
    return a, place


def match(assembly: Assembly, disks: Disks, px_per_m: float, tol: float = MATCH) -> Placement:
    """The placement of a scenario's assembly in the frame: the shift that lays its disks on the detected ones
    (pixel scale given), refused in one line -- saying by how much -- where a disk of either has no partner
    within ``tol`` of its radius, or the radii differ by more."""
    if disks.n != assembly.n:
        raise ValueError(f"assembly: the scenario has {assembly.n} disks but the first frame shows {disks.n}; give "
                         "the scenario of the assembly photographed (or check --radius)")
    flip = np.column_stack([assembly.positions[:, 0], -assembly.positions[:, 1]]) * px_per_m
    shift = np.median(disks.centres, axis=0) - np.median(flip, axis=0)
    for _ in range(3):           # the shift, then the pairs, then the shift again (median: one disk astray
        dist, near = cKDTree(disks.centres).query(flip + shift)          # does not drag the others)
        shift = np.median(disks.centres[near] - flip, axis=0)
    dist, near = cKDTree(disks.centres).query(flip + shift)
    r_px = assembly.radii * px_per_m
    worst = int(np.argmax(dist / r_px))
    if dist[worst] > tol * r_px[worst] or np.unique(near).size != assembly.n:
        raise ValueError(f"assembly: disk {assembly.ids[worst]} of the scenario lies {dist[worst]:.1f} px "
                         f"({dist[worst] / r_px[worst]:.0%} of its radius) from the nearest disk detected in the "
                         "first frame; check --pixel-size and the scenario's positions")
    dr = np.abs(disks.radii[near] - r_px)
    k = int(np.argmax(dr / r_px))
    if dr[k] > tol * r_px[k]:
        raise ValueError(f"assembly: disk {assembly.ids[k]} of the scenario has radius {r_px[k]:.1f} px but the "
                         f"disk detected there {disks.radii[near[k]]:.1f} px ({dr[k] / r_px[k]:.0%} apart); check "
                         "--pixel-size and the scenario's diameters")
    # col = (x - x0) ppm - 0.5 = x ppm + shift_c  ->  x0 = -(shift_c + 0.5) / ppm; likewise y0
    return Placement(float(px_per_m), -(shift[0] + 0.5) / px_per_m, (shift[1] + 0.5) / px_per_m)


def disks_in_frame(assembly: Assembly, place: Placement) -> Disks:
    """The assembly's disks in pixels (for the inversion)."""
    return Disks(place.to_px(assembly.positions), assembly.radii * place.px_per_m, np.ones(assembly.n))

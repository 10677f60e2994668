"""Frames and side supports of the experiments: rigid steel walls touching the assembly's disks."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from granwave.assembly.core import Assembly
from granwave.dem.loads import Wall


def frame_walls(assembly: Assembly, material: str = "steel", bottom: bool = True) -> list[Wall]:
    """Walls along both sides (and the bottom) of the assembly, touching its outer disks."""
    p, r = assembly.positions, assembly.radii
    x0, x1 = (p[:, 0] - r).min(), (p[:, 0] + r).max()
    y0, y1 = (p[:, 1] - r).min(), (p[:, 1] + r).max()
    h = y1 - y0
    walls = [Wall((x0, y0), (x0, y1 + h), material), Wall((x1, y0), (x1, y1 + h), material)]
    if bottom:
        walls.insert(0, Wall((x0, y0), (x1, y0), material))
    return walls


def side_supports(assembly: Assembly, chain: list[int], material: str = "steel") -> list[Wall]:
    """The loading frame's side supports along a straight chain of disks (Papers E, F).

    Two walls parallel to the chain, one each side, touching every disk of it with
    zero overlap and running from its first disk to its last.  A wall stops where
    it would cut or touch a disk that is not in the chain (the other branch at a
    junction), and a disk radius short of every contact that is not between two
    disks of the chain, so it never passes through a contact point: no real frame
    could hold a disk there.  Each wall is the longest clear stretch, its ends
    found as exact chords of those circles.
    """
    k = assembly.index_of(chain)
    if len(k) < 2:
        raise ValueError("side_supports: a chain needs at least two disks")
    c, r = assembly.positions[k], assembly.radii[k]
    u = c[-1] - c[0]
    u /= np.hypot(*u)
    normal = np.array([-u[1], u[0]])
    off = (c - c[0]) @ normal
    if np.abs(off).max() > 1e-9 * r.max() or np.ptp(r) > 1e-12:
        raise ValueError("side_supports: the chain's disks must be equal and in one straight line")
    rad = r[0]
    others = np.setdiff1d(np.arange(assembly.n), k)
    centres, reach = assembly.positions[others], assembly.radii[others] * (1 + 1e-9)   # a tangent disk blocks too
    points = _contact_points(assembly, set(k.tolist()))
    length = (c[-1] - c[0]) @ u
    walls = []
    for side in (-1.0, 1.0):
        o = c[0] + side * rad * normal
        blocked = [_chord(centres, reach, o, u, normal), _chord(points, np.full(len(points), rad), o, u, normal)]
        lo, hi = np.concatenate([b[0] for b in blocked]), np.concatenate([b[1] for b in blocked])
        s0, s1 = _longest_clear(-rad, length + rad, lo, hi)
        if s1 - s0 > 1e-9 * rad:
            walls.append(Wall(tuple(o + s0 * u), tuple(o + s1 * u), material))
    return walls


def _contact_points(a: Assembly, chain: set[int]) -> np.ndarray:
    """Contact points of the assembly's touching pairs, those between two disks of ``chain`` left out."""
    tree = cKDTree(a.positions)
    pairs = tree.query_pairs(2 * a.radii.max() * (1 + 1e-6), output_type="ndarray").reshape(-1, 2)
    i, j = pairs.T
    touch = np.hypot(*(a.positions[j] - a.positions[i]).T) <= (a.radii[i] + a.radii[j]) * (1 + 1e-6)
    keep = touch & ~np.array([x in chain and y in chain for x, y in pairs], bool)
    i, j = i[keep], j[keep]
    w = (a.radii[i] / (a.radii[i] + a.radii[j]))[:, None]
    return a.positions[i] + w * (a.positions[j] - a.positions[i])


def _chord(centres, radius, origin, u, normal):
    """The stretch (lo, hi) of the line origin + s u inside each circle (centre, radius) that it cuts."""
    rel = np.asarray(centres, float).reshape(-1, 2) - origin
    along, across = rel @ u, rel @ normal
    cut = np.abs(across) < radius
    half = np.sqrt(radius[cut] ** 2 - across[cut] ** 2)
    return along[cut] - half, along[cut] + half


def _longest_clear(s0: float, s1: float, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """The longest part of [s0, s1] outside every open interval (lo, hi)."""
    best, start = (s0, s0), s0
    for a, b in sorted(zip(lo, hi)):
        if a > start:
            end = min(a, s1)
            if end - start > best[1] - best[0]:
                best = (start, end)
        start = max(start, b)
        if start >= s1:
            break
    if s1 - start > best[1] - best[0]:
        best = (start, s1)
    return best

"""Frames and side supports of the experiments: rigid steel walls touching the assembly's disks."""

from __future__ import annotations

import numpy as np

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


def side_supports(assembly: Assembly, chain: list[int], material: str = "steel", samples: int = 400) -> list[Wall]:
    """The loading frame's side supports along a straight chain of disks (Papers E, F).

    Two walls parallel to the chain, one each side, touching every disk of it with
    zero overlap and running from its first disk to its last.  Where a wall would
    cut into a disk that is not in the chain (the other branch at a junction), it
    is trimmed back, so it only ever touches the chain it supports; each wall is
    the longest clear stretch.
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
    others = np.setdiff1d(np.arange(assembly.n), k)
    s = np.linspace(-r[0], (c[-1] - c[0]) @ u + r[-1], samples)
    walls = []
    for side in (-1.0, 1.0):
        line = c[0] + np.outer(s, u) + side * r[0] * normal
        clear = np.ones(samples, bool)
        if others.size:
            gap = np.hypot(*(line[:, None, :] - assembly.positions[others][None]).transpose(2, 0, 1))
            clear = np.all(gap >= assembly.radii[others][None] * (1 + 1e-9), axis=1)
        runs = np.flatnonzero(np.diff(np.concatenate([[0], clear.astype(int), [0]])))
        starts, stops = runs[::2], runs[1::2] - 1
        if starts.size == 0:
            continue
        best = int(np.argmax(stops - starts))
        if stops[best] > starts[best]:
            walls.append(Wall(tuple(line[starts[best]]), tuple(line[stops[best]]), material))
    return walls

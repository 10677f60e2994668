"""Frames and side supports of the experiments: rigid steel walls touching the assembly's outer disks."""

from __future__ import annotations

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

"""Regular packings of the report (Papers B-F): chain, square ("BCC"), hexagonal close packing.

Every builder puts the top row at y = 0 with rows going down (-y), centres the
assembly on x = 0, uses the report's disks by default (Homalite 100, 25.4 mm
diameter, 6.35 mm thick) and tags the disk the charge sits on as ``"charge"``.
Neighbouring disks touch with zero overlap.
"""

from __future__ import annotations

import numpy as np

from granwave import materials as mat
from granwave.assembly.core import Assembly

DIAMETER = 25.4e-3
THICKNESS = 6.35e-3


def _build(pos, diameter, thickness, material, charge):
    a = Assembly.from_arrays(pos, diameter / 2, thickness, materials=[material or mat.HOMALITE_100])
    a.tags["charge"] = [int(charge)]
    return a


def chain(n: int = 10, diameter: float = DIAMETER, thickness: float = THICKNESS, material=None) -> Assembly:
    """A single vertical chain of ``n`` disks (geometry 1a); disk 0 on top carries the charge."""
    if n < 2:
        raise ValueError(f"chain: n = {n} disks; a chain needs at least 2")
    pos = np.stack([np.zeros(n), -diameter * np.arange(n)], axis=1)
    return _build(pos, diameter, thickness, material, 0)


def square(rows: int = 8, cols: int = 7, diameter: float = DIAMETER, thickness: float = THICKNESS,
           material=None) -> Assembly:
    """Square array, disks touching at right angles (the report's "body-centred cubic")."""
    if rows < 1 or cols < 1:
        raise ValueError("square: rows and cols must be >= 1")
    x = (np.arange(cols) - (cols - 1) / 2) * diameter
    y = -np.arange(rows) * diameter
    xx, yy = np.meshgrid(x, y)
    pos = np.stack([xx.ravel(), yy.ravel()], axis=1)
    return _build(pos, diameter, thickness, material, cols // 2)


def hcp(rows: int = 8, cols: int = 9, diameter: float = DIAMETER, thickness: float = THICKNESS,
        material=None) -> Assembly:
    """Hexagonal close packing in horizontal rows; the top row has ``cols`` disks, the next ``cols - 1``.

    Rows alternate between ``cols`` and ``cols - 1`` disks so the block has
    straight sides, as the experiments' frames hold it.  The charge sits on the
    top-centre disk (``cols`` odd keeps it on the centreline); its two primary
    chains run down at 30 degrees either side of the vertical.
    """
    if rows < 1 or cols < 2:
        raise ValueError("hcp: rows >= 1 and cols >= 2")
    pos = []
    for r in range(rows):
        k = cols if r % 2 == 0 else cols - 1
        x = (np.arange(k) - (k - 1) / 2) * diameter
        pos.extend((xi, -r * diameter * np.sqrt(3) / 2) for xi in x)
    return _build(np.array(pos), diameter, thickness, material, cols // 2)

"""The report's other assemblies: geometry 1b, HHCP (geometry 1e), Y-shaped branch chains.

Figures 1 of Papers D and E, which drew geometries 1b and 1e, are missing from the
text; the readings below fit every sentence the papers give about them.
"""

from __future__ import annotations

import numpy as np

from granwave.assembly.core import Assembly
from granwave.assembly.lattices import DIAMETER, THICKNESS, _build

SQ3 = np.sqrt(3.0)


def geometry_1b(cells: int = 4, diameter: float = DIAMETER, thickness: float = THICKNESS, material=None) -> Assembly:
    """Geometry 1b (Paper E): a vertical column of rhombic cells, every disk touching three others.

    Each cell is four disks, X on top, Y and Z side by side below it (touching X
    at 30 degrees either side of the vertical and each other), and W below them;
    W touches the next cell's X vertically.  So the charge contact (point 1) is on
    top of X, points 2 and 3 are X-Y and X-Z, points 4 and 5 are Y-W and Z-W (not
    in line with 2 and 3), and point 6 is W on the next X: from point 1 to point 6
    is (1 + sqrt 3) D = 2.73 D vertically, as the paper states.  The top X is tagged
    ``charge``; tags ``point1``..``point6`` hold the disk pairs of the first cell
    (point 1 is the charge on X).
    """
    if cells < 1:
        raise ValueError("geometry_1b: cells >= 1")
    d = diameter
    h = d * SQ3 / 2
    pos = []
    y = 0.0
    for _ in range(cells):
        pos += [(0.0, y), (-d / 2, y - h), (d / 2, y - h), (0.0, y - 2 * h)]
        y -= 2 * h + d
    a = _build(np.array(pos), d, thickness, material, 0)
    a.tags.update({"point2": [0, 1], "point3": [0, 2], "point4": [1, 3], "point5": [2, 3],
                   "point6": [3, 4] if cells > 1 else []})
    return a


def hhcp(rows: int = 8, cols: int = 9, diameter: float = DIAMETER, thickness: float = THICKNESS,
         material=None) -> Assembly:
    """Half hexagonal close packing, geometry 1e (Papers D, E): coordination 4 and 5.

    Horizontal rows of touching disks (the horizontal chains, along which the
    paper measured 1000 m/s, a straight chain's speed).  Successive rows stack
    alternately hexagonally (offset D/2, 2 contacts) and square (aligned, 1
    contact), rows shifting in the pattern A B B A A B B ...  Interior disks touch
    2 + 2 + 1 = 5 others; where the half-shifted rows are a disk shorter, the end
    disks touch 4.  Pairs of rows joined hexagonally are the "cells" of the
    vertical column under the charge.
    """
    if rows < 1 or cols < 2:
        raise ValueError("hhcp: rows >= 1 and cols >= 2")
    d = diameter
    pos = []
    y = 0.0
    for r in range(rows):
        shifted = (r % 4) in (1, 2)
        k = cols - 1 if shifted else cols
        x = (np.arange(k) - (k - 1) / 2) * d
        pos.extend((xi, y) for xi in x)
        # interface below row r: hexagonal after rows 0, 2, 4 ... (A->B, B->A), square after 1, 3 ...
        y -= d * SQ3 / 2 if r % 2 == 0 else d
    return _build(np.array(pos), d, thickness, material, cols // 2)


def branch_chain(theta1: float, theta2: float, n_stem: int = 5, n_branch: int = 6, diameter: float = DIAMETER,
                 thickness: float = THICKNESS, material=None) -> Assembly:
    """A Y-shaped chain (Paper F, Fig. 4): a vertical stem, then two straight branches.

    The stem runs down from the charge disk to the junction disk J; branch 1
    leaves J at ``theta1`` degrees to the left of the stem's direction, branch 2
    at ``theta2`` to the right (0 = straight on, 90 = at right angles).  The
    branch angle is the angle between the incoming and the outgoing branch
    vectors.  Tags: ``junction``, ``stem`` (the contact into J: P1), ``branch1``
    (first contact of branch 1: P3), ``branch2`` (first contact of branch 2: P2),
    and the disk lists ``stem_disks``, ``branch1_disks``, ``branch2_disks``.
    """
    for name, th in (("theta1", theta1), ("theta2", theta2)):
        if not 0 <= th <= 90:
            raise ValueError(f"branch_chain: {name} = {th} degrees must lie in [0, 90]")
    if theta1 + theta2 < 60 - 1e-9:
        raise ValueError(f"branch_chain: theta1 + theta2 = {theta1 + theta2} degrees < 60: the first disks of the "
                         "two branches would overlap (equal disks on one junction need 60 degrees between them)")
    d = diameter
    pos = [(0.0, -k * d) for k in range(n_stem)]
    j = n_stem - 1
    ids = {"stem_disks": list(range(n_stem))}
    for name, th, side in (("branch1_disks", theta1, -1.0), ("branch2_disks", theta2, 1.0)):
        t = np.radians(th)
        u = np.array([side * np.sin(t), -np.cos(t)])
        start = len(pos)
        pos += [tuple(np.array(pos[j]) + (k + 1) * d * u) for k in range(n_branch)]
        ids[name] = [j] + list(range(start, start + n_branch))
    a = _build(np.array(pos), d, thickness, material, 0)
    a.tags.update(ids)
    a.tags.update({"junction": [j], "stem": [j - 1, j], "branch1": ids["branch1_disks"][:2],
                   "branch2": ids["branch2_disks"][:2]})
    return a

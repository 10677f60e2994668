"""Voids (disks removed) and inclusions (disks of another material) anywhere in an assembly (Paper C)."""

from __future__ import annotations

import numpy as np

from granwave import materials as mat
from granwave.assembly.core import Assembly
from granwave.materials import Material


def centreline(a: Assembly, below: int = 1, count: int = 1, spacing: int = 1, tol: float = 0.25) -> list[int]:
    """Ids of disks on the vertical centreline x = 0: ``count`` of them, starting ``below`` disks under
    the top, every ``spacing`` centreline disks (Paper C's single void / series down the centreline)."""
    on = np.nonzero(np.abs(a.positions[:, 0]) < tol * a.radii.min())[0]
    order = on[np.argsort(-a.positions[on, 1])]
    picks = order[below::spacing][:count]
    if len(picks) < count:
        raise ValueError(f"centreline: only {len(picks)} centreline disks available below row {below}")
    return [int(a.ids[k]) for k in picks]


def with_voids(a: Assembly, disks) -> Assembly:
    """The assembly with the given disk ids removed."""
    idx = set(a.index_of(disks).tolist())
    keep = np.array([k for k in range(a.n) if k not in idx])
    out = Assembly(a.positions[keep], a.radii[keep], a.thickness[keep], a.material[keep], list(a.materials),
                   a.ids[keep], {})
    for name, ids in a.tags.items():
        if any(int(i) in {int(a.ids[k]) for k in idx} for i in ids):
            continue
        out.tags[name] = list(ids)
    return out


def with_inclusions(a: Assembly, disks, material: Material = mat.STEEL) -> Assembly:
    """The assembly with the given disks made of ``material`` (steel by default)."""
    mats = list(a.materials)
    if material not in mats:
        mats.append(material)
    m = a.material.copy()
    m[a.index_of(disks)] = mats.index(material)
    return Assembly(a.positions.copy(), a.radii.copy(), a.thickness.copy(), m, mats, a.ids.copy(), dict(a.tags))

"""The disk assembly: where the disks are, how big, of what."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from granwave import materials as mat
from granwave.materials import Material

# no packing reaches this far from its origin (m); beyond it a coordinate is a typo, and the cell grid overflows
MAX_COORDINATE = 1e6


@dataclass
class Assembly:
    """A 2D assembly of disks (SI units).

    ``material`` holds an index into ``materials`` per disk; ``ids`` are the user's
    disk ids, kept in every output.  ``thickness`` is per disk.
    """

    positions: np.ndarray
    radii: np.ndarray
    thickness: np.ndarray
    material: np.ndarray
    materials: list[Material]
    ids: np.ndarray
    tags: dict[str, list[int]] = field(default_factory=dict)

    def __post_init__(self):
        self.positions = np.ascontiguousarray(self.positions, float).reshape(-1, 2)
        n = self.positions.shape[0]
        self.radii = np.broadcast_to(np.asarray(self.radii, float), (n,)).copy()
        self.thickness = np.broadcast_to(np.asarray(self.thickness, float), (n,)).copy()
        self.material = np.broadcast_to(np.asarray(self.material, np.int64), (n,)).copy()
        self.ids = np.asarray(self.ids, np.int64).reshape(-1)
        if n == 0:
            raise ValueError("the assembly has no disks")
        if self.ids.shape != (n,):
            raise ValueError(f"assembly: {self.ids.size} ids for {n} disks")
        if np.unique(self.ids).size != n:
            raise ValueError("assembly: disk ids must be unique")
        if not np.all(np.isfinite(self.positions)):
            raise ValueError("assembly: disk positions must be finite numbers (m)")
        if np.any(~(self.radii > 0)):
            bad = self.ids[~(self.radii > 0)][0]
            raise ValueError(f"assembly: disk {bad} has radius <= 0; radii are in m and must be positive")
        if np.any(~(self.thickness > 0)):
            raise ValueError("assembly: thickness must be > 0 (m)")
        if self.material.min() < 0 or self.material.max() >= len(self.materials):
            raise ValueError("assembly: a disk's material index is outside the materials list")

    @property
    def n(self) -> int:
        return self.positions.shape[0]

    def index_of(self, disk_ids) -> np.ndarray:
        """Positions in the arrays of the given disk ids (clear error if one is unknown)."""
        want = np.atleast_1d(np.asarray(disk_ids)).astype(np.int64).ravel()
        order = np.argsort(self.ids, kind="stable")
        k = order[np.minimum(np.searchsorted(self.ids, want, sorter=order), self.n - 1)]
        unknown = self.ids[k] != want
        if unknown.any():
            raise ValueError(f"disk id {want[unknown][0]} is not in the assembly "
                             f"(ids run {self.ids.min()}..{self.ids.max()})")
        return k.astype(np.int64)

    def masses(self) -> np.ndarray:
        dens = np.array([m.density for m in self.materials])[self.material]
        return dens * np.pi * self.radii ** 2 * self.thickness

    def inertias(self) -> np.ndarray:
        return 0.5 * self.masses() * self.radii ** 2

    @classmethod
    def from_arrays(cls, positions, radii, thickness=6.35e-3, materials=None, material=0, ids=None):
        positions = np.asarray(positions, float).reshape(-1, 2)
        materials = materials or [mat.HOMALITE_100]
        ids = np.arange(positions.shape[0]) if ids is None else ids
        return cls(positions, radii, thickness, material, list(materials), ids)

    @classmethod
    def from_csv(cls, path: str | Path, thickness: float = 6.35e-3, materials: dict[str, Material] | None = None,
                 default_material: str = "homalite100") -> "Assembly":
        """Read columns ``id,x_m,y_m,radius_m`` and optionally ``material`` (a name), one disk a row; a file that is
        not such a CSV, a row with more (or fewer) values than the header, or a position or radius that no
        packing has is refused naming the line."""
        from granwave.files import read_csv

        where = f"assembly CSV {str(path)!r}"
        header, rows = read_csv(path, "assembly CSV", need=("id", "x_m", "y_m", "radius_m"), error=ValueError)
        if not rows:
            raise ValueError(f"{where} has no disks: give one row id,x_m,y_m,radius_m per disk")
        known = dict(mat.LIBRARY)
        known.update(materials or {})
        names: list[str] = []
        index = []
        pos, rad, ids = [], [], []
        for line, cells in rows:
            row = dict(zip(header, cells))
            try:
                ids.append(int(row["id"]))
                x, y, r = float(row["x_m"]), float(row["y_m"]), float(row["radius_m"])
            except ValueError:
                raise ValueError(f"{where}, line {line}: id must be an integer and x_m, y_m, radius_m numbers in "
                                 "metres") from None
            if not (abs(x) <= MAX_COORDINATE and abs(y) <= MAX_COORDINATE and 0 < r <= MAX_COORDINATE):
                raise ValueError(f"{where}, line {line}: x_m = {row['x_m']}, y_m = {row['y_m']}, radius_m = "
                                 f"{row['radius_m']}: give finite positions within {MAX_COORDINATE:.0e} m and a "
                                 "radius > 0 (metres)")
            pos.append((x, y))
            rad.append(r)
            name = (row.get("material") or default_material).strip().lower()
            if name not in known:
                raise ValueError(f"{where}, line {line}: unknown material {name!r}; "
                                 f"known: {', '.join(sorted(known))}")
            if name not in names:
                names.append(name)
            index.append(names.index(name))
        return cls(np.array(pos), np.array(rad), thickness, np.array(index), [known[n] for n in names], np.array(ids))

    def to_csv(self, path: str | Path) -> None:
        with Path(path).open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["id", "x_m", "y_m", "radius_m", "material"])
            for k in range(self.n):
                w.writerow([int(self.ids[k]), repr(float(self.positions[k, 0])), repr(float(self.positions[k, 1])),
                            repr(float(self.radii[k])), self.materials[self.material[k]].name])

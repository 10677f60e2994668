"""Loads and supports: explosive force pulses, static loads, rigid walls."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SHAPES = ("triangular", "half-sine", "table")


@dataclass
class Pulse:
    """A force pulse F(t) = peak * shape(t - start) along ``direction`` on each disk in ``disks``.

    ``disks`` holds the assembly's disk ids.  The triangular pulse (Papers B, C:
    60 us) rises linearly to its peak at ``rise`` (default: half the duration)
    and falls back to zero at ``duration``.  ``table`` is a pair of arrays
    (time s, force N); ``peak`` then scales it (1 keeps the table's newtons).
    """

    disks: list[int]
    peak: float
    duration: float = 60e-6
    direction: tuple[float, float] = (0.0, -1.0)
    shape: str = "triangular"
    rise: float | None = None
    start: float = 0.0
    table: tuple[np.ndarray, np.ndarray] | None = None

    def __post_init__(self):
        if self.shape not in SHAPES:
            raise ValueError(f"load.shape = {self.shape!r}: use one of {', '.join(SHAPES)}")
        if not np.isfinite(self.peak):
            raise ValueError("load.peak must be a finite force in N")
        d = np.asarray(self.direction, float)
        norm = np.hypot(*d)
        if d.shape != (2,) or not norm > 0:
            raise ValueError(f"load.direction = {self.direction!r}: give a non-zero 2D vector, e.g. [0, -1]")
        self.direction = tuple(d / norm)
        if self.shape == "table":
            if self.table is None:
                raise ValueError("load.shape = 'table' needs load.table (a CSV with columns time_s,force_N)")
            t, f = (np.asarray(a, float) for a in self.table)
            if t.ndim != 1 or t.shape != f.shape or t.size < 2 or np.any(np.diff(t) <= 0):
                raise ValueError("load.table: times must increase and match the forces one to one (>= 2 rows)")
            self.table = (t, f)
            self.duration = float(t[-1] - t[0])
        elif not self.duration > 0:
            raise ValueError(f"load.duration = {self.duration!r} must be > 0 (e.g. '60 us')")
        if self.rise is not None and not (0 < self.rise < self.duration):
            raise ValueError(f"load.rise = {self.rise!r} must lie strictly between 0 and the duration")
        if not self.disks:
            raise ValueError("load.disks is empty: name the disk ids the charge acts on")

    @classmethod
    def from_csv(cls, path: str | Path, disks: list[int], **kw) -> "Pulse":
        try:
            data = np.genfromtxt(path, delimiter=",", names=True)
            table = (np.asarray(data["time_s"]), np.asarray(data["force_N"]))
        except (OSError, ValueError) as exc:
            raise ValueError(f"load.table {str(path)!r}: cannot read a CSV with columns time_s,force_N ({exc})") from None
        kw.setdefault("peak", 1.0)
        return cls(disks=disks, shape="table", table=table, **kw)

    def amplitude(self, t: float) -> float:
        s = t - self.start
        if self.shape == "table":
            tt, ff = self.table
            return self.peak * float(np.interp(s + tt[0], tt, ff, left=0.0, right=0.0))
        if s <= 0.0 or s >= self.duration:
            return 0.0
        if self.shape == "half-sine":
            return self.peak * np.sin(np.pi * s / self.duration)
        rise = self.duration / 2 if self.rise is None else self.rise
        return self.peak * (s / rise if s < rise else (self.duration - s) / (self.duration - rise))

    @property
    def max_force(self) -> float:
        if self.shape == "table":
            return abs(self.peak) * float(np.max(np.abs(self.table[1])))
        return abs(self.peak)


@dataclass
class StaticLoad:
    """A constant force (N) on each disk in ``disks`` (ids): prestress, confinement."""

    disks: list[int]
    force: tuple[float, float]


@dataclass
class Wall:
    """A rigid straight wall segment from ``a`` to ``b`` (m) of a material name."""

    a: tuple[float, float]
    b: tuple[float, float]
    material: str = "steel"

    def __post_init__(self):
        if np.allclose(self.a, self.b):
            raise ValueError(f"wall from {self.a} to {self.b} has zero length: give two distinct end points")


@dataclass
class Loading:
    """Everything that acts on the assembly from outside."""

    pulses: list[Pulse] = field(default_factory=list)
    static: list[StaticLoad] = field(default_factory=list)
    walls: list[Wall] = field(default_factory=list)
    gravity: tuple[float, float] = (0.0, 0.0)
    fixed: list[int] = field(default_factory=list)

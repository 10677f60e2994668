"""Paper G's porous plates: hole arrays, their porosity, the report's Tables 1-4 and a check of them.

Coordinates: x across the plate, y up; the charge sits at the origin on the top
edge and the plate fills y <= 0.  The angle theta of Paper G is measured from
the downward vertical below the charge (theta = 0: "directly below the charge").

Geometry A (Paper G, Fig. 2) is a square array of pitch p; geometry B, "the
hexagonal arrangement", is taken as the triangular lattice whose nearest holes
are p apart, in rows across the plate (rows p*sqrt(3)/2 apart, every other row
shifted by p/2).  Both have a column of holes straight below the charge, since
Paper G normalises the fringe orders "with respect to ... the first hole directly
below the explosive charge".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwave.materials import HOMALITE_100, Material

GEOMETRIES = ("A", "B")
MIN_LIGAMENT = 0.25e-3      # the narrowest ligament of the tables (6.0 mm holes at 6.3 mm pitch) is 0.3 mm


def porosity(geometry: str, pitch: float, diameter: float) -> float:
    """Area fraction of holes.

    A (Paper G, "% porosity" equation): pi (d/2)^2 / p^2, one hole per p x p cell.
    B (derived here): one hole per rhombic cell of area p^2 sqrt(3)/2, so
    pi d^2 / (2 sqrt(3) p^2) = 2/sqrt(3) times the A value at the same d and p.
    """
    cell = {"A": pitch ** 2, "B": pitch ** 2 * np.sqrt(3.0) / 2.0}
    if geometry not in cell:
        raise ValueError(f"geometry = {geometry!r}: use 'A' (square array) or 'B' (hexagonal array)")
    return float(np.pi * diameter ** 2 / 4.0 / cell[geometry])


def diameter_for(geometry: str, pitch: float, eta: float) -> float:
    """The hole diameter that gives porosity ``eta`` (inverse of :func:`porosity`)."""
    return float(np.sqrt(eta / porosity(geometry, pitch, 1.0)))


@dataclass(frozen=True)
class HoleArray:
    """A periodic array of circular holes filling a rectangular porous zone."""

    geometry: str
    pitch: float
    diameter: float

    def __post_init__(self):
        if self.geometry not in GEOMETRIES:
            raise ValueError(f"holes.geometry = {self.geometry!r}: use 'A' (square array) or 'B' (hexagonal array)")
        for name, v in (("holes.pitch", self.pitch), ("holes.diameter", self.diameter)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r}: give a positive length, e.g. '12.7 mm'")
        lig = self.pitch - self.diameter
        if lig < MIN_LIGAMENT:
            what = "overlap" if lig < 0 else ("touch" if lig == 0 else "leave a ligament too thin to mesh or machine")
            raise ValueError(
                f"holes.diameter = {self.diameter * 1e3:.4g} mm with holes.pitch = {self.pitch * 1e3:.4g} mm: the holes "
                f"{what} (ligament {lig * 1e3:.3g} mm, nearest holes are one pitch apart in both geometries); "
                f"make the diameter at most {(self.pitch - MIN_LIGAMENT) * 1e3:.4g} mm or the pitch larger")

    @property
    def porosity(self) -> float:
        return porosity(self.geometry, self.pitch, self.diameter)

    @property
    def ligament(self) -> float:
        return self.pitch - self.diameter

    @property
    def row_spacing(self) -> float:
        return self.pitch if self.geometry == "A" else self.pitch * np.sqrt(3.0) / 2.0

    def centres(self, x_max: float, y_top: float, y_bottom: float) -> np.ndarray:
        """Hole centres (n, 2) with |x| <= x_max and y_bottom <= y <= y_top, a column at x = 0, first row at y_top.

        Holes are kept whole: a centre is kept only if its hole lies inside the zone.
        """
        r = self.diameter / 2.0
        rows = np.arange(0, int(np.floor((y_top - y_bottom - 2 * r) / self.row_spacing + 1e-9)) + 1)
        out = []
        for k in rows:
            shift = 0.5 * self.pitch if (self.geometry == "B" and k % 2) else 0.0
            n = int(np.floor((x_max - r) / self.pitch + 1))
            xs = np.arange(-n, n + 1) * self.pitch + shift
            xs = xs[np.abs(xs) + r <= x_max + 1e-12]
            out += [(x, y_top - r - k * self.row_spacing) for x in xs]
        return np.array(out, float).reshape(-1, 2)


@dataclass(frozen=True)
class Plate:
    """A Homalite plate loaded at the origin on its top edge, with an optional porous zone below the charge.

    Paper G: 254 mm x 305 mm x 6.4 mm.  Fig. 1 (the model's geometry) is not in
    the text, so the porous zone is granwave's choice: ``zone_width`` x
    ``zone_depth`` centred below the charge, starting ``zone_top`` below the edge,
    so that the front crosses unflawed plate, the zone, and unflawed plate
    again as in Fig. 3 (points X and Y).
    """

    width: float = 254e-3
    height: float = 305e-3
    thickness: float = 6.4e-3
    holes: HoleArray | None = None
    saturated: bool = False
    zone_top: float = 25.4e-3
    zone_width: float = 152.4e-3
    zone_depth: float = 152.4e-3
    material: Material = field(default_factory=lambda: homalite_plate())

    def __post_init__(self):
        for name in ("width", "height", "thickness", "zone_width", "zone_depth"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"plate.{name} = {v!r}: give a positive length, e.g. '254 mm'")
        if not (np.isfinite(self.zone_top) and self.zone_top >= 0):
            raise ValueError(f"plate.zone_top = {self.zone_top!r}: give a depth >= 0 below the loaded edge")
        if self.holes is not None and (self.zone_width > self.width or self.zone_top + self.zone_depth > self.height):
            raise ValueError("plate.zone_width / zone_top + zone_depth: the porous zone must lie inside the plate; "
                             "make it smaller or the plate larger")
        if self.saturated and self.holes is None:
            raise ValueError("plate.saturated = true needs holes: add a [holes] table or set saturated = false")
        if self.holes is not None and self.hole_centres().shape[0] == 0:
            raise ValueError(f"holes.diameter = {self.holes.diameter * 1e3:.4g} mm does not fit in the porous zone; "
                             "make the holes smaller or the zone larger")

    def hole_centres(self) -> np.ndarray:
        if self.holes is None:
            return np.zeros((0, 2))
        return self.holes.centres(self.zone_width / 2, -self.zone_top, -self.zone_top - self.zone_depth)

    @property
    def porosity(self) -> float:
        return 0.0 if self.holes is None else self.holes.porosity


# ---------------------------------------------------------------- the plate's material
P_SPEED = 2140.0      # Paper G, "Results and discussion": unflawed-plate longitudinal speed (m/s)
S_SPEED = 1220.0      # Paper G: unflawed-plate shear speed (m/s)


def homalite_plate(p_speed: float = P_SPEED, s_speed: float = S_SPEED, density: float | None = None) -> Material:
    """Homalite 100 with the plane-stress moduli that give Paper G's plate speeds exactly.

    Plane stress: c_p^2 = E / (rho (1 - nu^2)), c_s^2 = E / (2 rho (1 + nu)), so
    nu = 1 - 2 (c_s/c_p)^2 and E = 2 rho c_s^2 (1 + nu).  The density is that of
    granwave's Homalite 100 (Dally & Riley, Experimental Stress Analysis); the
    fringe value (21.9 kN/m) is Paper F's.  2140 / 1220 m/s give nu = 0.350 and
    E = 4.82 GPa, against Paper F's E = 4.8 GPa, nu = 0.35.
    """
    rho = HOMALITE_100.density if density is None else density
    if not (p_speed > 0 and s_speed > 0 and p_speed > s_speed * np.sqrt(2.0)):
        raise ValueError(f"p_speed = {p_speed!r}, s_speed = {s_speed!r}: need c_p > sqrt(2) c_s > 0 "
                         "for a plane-stress plate with nu > 0")
    nu = 1.0 - 2.0 * (s_speed / p_speed) ** 2
    e = 2.0 * rho * s_speed ** 2 * (1.0 + nu)
    return Material("homalite100 plate", e, nu, rho, HOMALITE_100.fringe_value,
                    source="c_p, c_s: Paper G; rho: Dally & Riley; f_sigma: Paper F")


WATER_BULK_MODULUS = 2.2e9      # water at 20 C (Kaye & Laby), c = 1483 m/s
WATER_DENSITY = 998.0


# ---------------------------------------------------------------- the report's tables
# (geometry, pitch mm, diameter mm, stated porosity %, saturated); Paper G, Tables 1-3, as printed
TABLES = {
    "Table 1": [("A", 6.4, 3.2, 20, False), ("A", 6.4, 4.8, 44, False), ("A", 6.4, 5.6, 60, False),
                ("A", 12.7, 6.8, 70, False), ("A", 12.7, 3.2, 5, False), ("A", 12.7, 6.3, 20, False),
                ("A", 12.7, 9.5, 46, False), ("A", 12.7, 11.1, 60, False), ("A", 12.7, 11.9, 70, False),
                ("A", 25.4, 9.5, 11, False), ("A", 25.4, 12.7, 20, False), ("A", 25.4, 19.8, 48, False),
                ("A", 25.4, 23.8, 70, False)],
    "Table 2": [("A", 6.3, 3.2, 20, True), ("A", 6.3, 4.8, 44, True), ("A", 6.3, 5.6, 60, True),
                ("A", 6.3, 6.0, 70, True), ("A", 12.7, 6.8, 22, True), ("A", 12.7, 9.5, 46, True),
                ("A", 12.7, 10.5, 54, True), ("A", 12.7, 11.9, 70, True), ("A", 25.4, 9.5, 11, True),
                ("A", 25.4, 12.7, 20, True), ("A", 25.4, 19.8, 48, True), ("A", 25.4, 23.8, 70, True)],
    "Table 3": [("B", 12.7, 6.3, 20, False), ("B", 12.7, 9.5, 46, False), ("B", 12.7, 11.1, 60, False),
                ("B", 12.7, 11.9, 70, False), ("B", 25.4, 9.5, 11, False), ("B", 25.4, 12.7, 20, False),
                ("B", 25.4, 19.8, 48, False), ("B", 25.4, 23.8, 70, False)],
}
# Paper G, Table 4: (geometry, pitch mm, saturated, porosity %, k 1/mm)
TABLE4 = [("A", 25.4, False, 11, 0.007), ("A", 25.4, False, 20, 0.014), ("A", 25.4, True, 11, 0.028),
          ("A", 25.4, True, 20, 0.038), ("A", 12.7, False, 11, 0.070), ("A", 12.7, False, 20, 0.107),
          ("A", 12.7, True, 11, 0.088), ("A", 12.7, True, 20, 0.134), ("B", 25.4, False, 11, 0.022),
          ("B", 25.4, False, 20, 0.040), ("B", 12.7, False, 20, 0.078), ("B", 12.7, False, 46, 0.130)]
TEXT_PITCHES_A = (6.25, 12.7, 25.4)     # Paper G, "Experimental procedure": "6.25mm, 12.7mm and 25.4mm"
ROUNDING = 2.5                           # percentage points a printed porosity may differ by rounding the drills


def table_row(geometry: str, pitch_mm: float, eta_pct: float, saturated: bool):
    """The Tables 1-3 row nearest the asked porosity at that geometry, pitch and saturation (None if none)."""
    rows = [r for t in TABLES.values() for r in t
            if r[0] == geometry and abs(r[1] - pitch_mm) < 0.2 and r[4] == saturated]
    if not rows:
        return None
    return min(rows, key=lambda r: abs(r[3] - eta_pct))


def data_check() -> list[dict]:
    """Every inconsistency of Paper G's Tables 1-4 and its text, one dict per finding (listed, not corrected).

    Each finding: ``where``, ``what``, and ``used`` (what granwave does with it).
    """
    out = []
    for name, rows in TABLES.items():
        for k, (g, p, d, eta, sat) in enumerate(rows, 1):
            a = 100 * porosity("A", p * 1e-3, d * 1e-3)
            b = 100 * porosity("B", p * 1e-3, d * 1e-3)
            if abs(a - eta) > ROUNDING:
                out.append(dict(where=f"{name}, row {k}", what=(
                    f"pitch {p} mm, hole {d} mm is {a:.1f} % porous by the report's own formula, not the {eta} % "
                    "printed" + ("; the other tables' 70 % rows at 6.3-6.4 mm pitch use 6.0 mm holes, and the "
                                 "12.7 mm pitch already has its 70 % row (11.9 mm)" if name == "Table 1" and eta == 70
                                 else "")),
                    used="left out of the runs" if abs(a - eta) > 10 else "run with the printed diameter"))
            if g == "B" and abs(a - eta) <= ROUNDING:
                out.append(dict(where=f"{name}, row {k}", what=(
                    f"the printed {eta} % is the square-array (geometry A) formula; a hexagonal array of pitch {p} mm "
                    f"with {d} mm holes is {b:.1f} % porous"),
                    used="run with the printed diameter; porosity reported as the hexagonal value"))
    out.append(dict(where="Paper G text vs Tables 1-2", what=(
        "the text gives geometry A pitches of 6.25, 12.7 and 25.4 mm; Table 1 prints the smallest as 6.4 mm and "
        "Table 2 as 6.3 mm"), used="6.4 mm (Table 1); the reproduction runs that pitch dry only"))
    out.append(dict(where="Paper G text, 'Results and discussion'", what=(
        "five models at 12.7 mm pitch 'from zero to seventy percent', but Table 1 lists six rows at 12.7 mm "
        "(one of them the inconsistent row 4)"), used="the five consistent rows"))
    for g, p, sat, eta, k in TABLE4:
        row = table_row(g, p, eta, sat)
        if row is None or abs(row[3] - eta) > ROUNDING:
            near = "none" if row is None else f"nearest is {row[3]} % ({row[2]} mm holes)"
            d = diameter_for(g, p * 1e-3, eta / 100) * 1e3
            out.append(dict(where="Table 4 vs Tables 1-3", what=(
                f"Table 4 has a {eta} % {'saturated' if sat else 'unsaturated'} geometry-{g} plate at {p} mm pitch "
                f"(k = {k}/mm) that Tables 1-3 lack ({near}); {eta} % at that pitch needs {d:.2f} mm holes"),
                used=f"run with {d:.2f} mm holes"))
        elif row[3] != eta:
            out.append(dict(where="Table 4 vs Tables 1-3", what=(
                f"Table 4's {eta} % {'saturated' if sat else 'unsaturated'} geometry-{g} plate at {p} mm pitch is "
                f"printed as {row[3]} % ({row[2]} mm holes) in the tables"), used=f"run with {row[2]} mm holes"))
    ks = {(g, p, sat, eta): k for g, p, sat, eta, k in TABLE4}
    for (g, p, sat, eta), k in ks.items():
        if g == "B" and ("A", p, sat, eta) in ks and k < ks[("A", p, sat, eta)]:
            out.append(dict(where="Table 4 vs Paper G text, 'Attenuation'", what=(
                f"the text has higher attenuation in B than in A, but at {p} mm pitch and {eta} % Table 4 gives "
                f"B {k}/mm < A {ks[('A', p, sat, eta)]}/mm"), used="both kept; the ordering checks count it"))
    out.append(dict(where="Paper G text (Fig. 8) vs Table 1", what=(
        "the angle study quotes 9.6, 10.9 and 11.7 mm holes at 12.7 mm pitch; Table 1 has 9.5, 11.1 and 11.9 mm"),
        used="the Table 1 diameters"))
    out.append(dict(where="Paper G, 'Analysis' vs 'Attenuation'", what=(
        "the analysis plots N_max y^(1/2) on a semilog scale, the attenuation section N_max y^(-1/2); only the "
        "first separates k from the y^(-1/2) spreading of N_max = N0 exp(-k y)/sqrt(y)"),
        used="ln(N_max sqrt(y)) against y"))
    out.append(dict(where="Paper G, 'Experimental procedure'", what=(
        "the plate is 6.4 mm thick here, 6.35 mm (1/4 in) in Papers C-H"), used="6.4 mm"))
    return out

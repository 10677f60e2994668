"""Tables of Paper D's peak contact load transfer coefficients C_j(theta1, theta2, theta3) = P_o / P_i (eq. 2).

Angles in degrees, C dimensionless.  A table holds tabulated points; ``coefficient``
answers any point from them in this order:

1. C_j = 0 where theta_j >= 90 (Paper D, line 792: such a contact does not transmit).
   Any other angle >= 90 is read as 90, an absent contact (line 772).
2. A tabulated point, or the image of one under Paper D's two symmetry rules
   (line 794): C1(t1, t2, 90) = C2(t2, t1, 90) and C1(t1, 0, t3) = C3(t3, 0, t1),
   applied in both directions and repeatedly.  A tabulated value wins over an image.
3. Lagrange interpolation ("our Lagrangian interpolation method", line 802), one
   angle at a time: try theta1, theta2, theta3 in turn; along that angle collect the
   tabulated angles at which the rest of the point is known -- exactly, or,
   recursively, by interpolating the remaining angles the same way -- and fit the
   quadratic through 3 of them: the nearest on each side of the query, then the
   next nearest (a straight line where only those 2 exist).  Where the other two
   angles match a tabulated curve this is 3-point Lagrange along that curve, as in
   the worked example (C1 at theta1 = 65 from theta1 = 60, 70, 80); otherwise it is
   a tensor product of such 1-D interpolations.
4. No extrapolation: an angle outside the span of the tabulated angles along every
   usable curve gives a ValueError naming the angle and the tabulated range.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import barycentric_interpolate

from granwave.files import atomic_write, read_text

COLUMNS = ("j", "theta1_deg", "theta2_deg", "theta3_deg", "C")
_KEY_DIGITS = 9  # angles equal to 1e-9 degree are the same tabulated angle


def lagrange(x, xs, ys):
    """Lagrange polynomial through (xs, ys) evaluated at x (barycentric form; scalar or array)."""
    xs = np.asarray(xs, float)
    ys = np.asarray(ys, float)
    if xs.ndim != 1 or xs.shape != ys.shape or xs.size < 1:
        raise ValueError(f"lagrange: need equally long 1-D node lists, got {xs.shape} and {ys.shape}")
    if np.unique(xs).size != xs.size:
        raise ValueError(f"lagrange: the nodes {xs.tolist()} repeat a value; Lagrange needs distinct nodes")
    out = barycentric_interpolate(xs, ys, np.asarray(x, float))
    return float(out) if np.ndim(out) == 0 else out


def _key(j, t1, t2, t3) -> tuple:
    return (int(j), round(float(t1), _KEY_DIGITS), round(float(t2), _KEY_DIGITS), round(float(t3), _KEY_DIGITS))


def _images(key: tuple) -> list[tuple]:
    """Points Paper D's symmetry rules (line 794) equate with ``key``, one step."""
    j, t1, t2, t3 = key
    out = []
    if t3 == 90.0 and j in (1, 2):  # C1(t1, t2, 90) = C2(t2, t1, 90): mirror swapping contacts 1 and 2
        out.append((3 - j, t2, t1, 90.0))
    if t2 == 0.0 and j in (1, 3):  # C1(t1, 0, t3) = C3(t3, 0, t1): mirror swapping contacts 1 and 3
        out.append((4 - j, t3, 0.0, t1))
    return out


def _orbit(key: tuple) -> set[tuple]:
    """All points the symmetry rules link to ``key`` (including itself)."""
    seen, todo = {key}, [key]
    while todo:
        for k in _images(todo.pop()):
            if k not in seen:
                seen.add(k)
                todo.append(k)
    return seen


@dataclass
class CoefficientTable:
    """Tabulated transfer coefficients: points (j, theta1, theta2, theta3, C), degrees; plus metadata.

    ``source`` says where the numbers come from; ``parameters`` holds free-form
    metadata (material, disk size ...), kept as text in CSV files.
    """

    points: list[tuple[int, float, float, float, float]]
    source: str = ""
    parameters: dict[str, str] = field(default_factory=dict)
    _known: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        pts, seen = [], {}
        for n, p in enumerate(self.points):
            try:
                j, t1, t2, t3, c = p[0], *(float(v) for v in p[1:5])
            except (TypeError, ValueError):
                j = None
            if len(p) != 5 or j is None:
                raise ValueError(f"CoefficientTable: point {n} = {p!r}; give (j, theta1, theta2, theta3, C) as numbers")
            if j not in (1, 2, 3):
                raise ValueError(f"CoefficientTable: point {n} has j = {j!r}; j is 1, 2 or 3")
            for name, t in (("theta1", t1), ("theta2", t2), ("theta3", t3)):
                if not 0.0 <= t <= 90.0:
                    raise ValueError(f"CoefficientTable: point {n} has {name} = {t!r}; angles lie in [0, 90] degrees")
            if not (np.isfinite(c) and c >= 0):
                raise ValueError(f"CoefficientTable: point {n} has C = {c!r}; C is a finite ratio >= 0")
            k = _key(j, t1, t2, t3)
            if k in seen and seen[k] != c:
                raise ValueError(f"CoefficientTable: C{k[0]}{k[1:]} is given twice, as {seen[k]} and {c}")
            if k not in seen:
                seen[k] = c
                pts.append((k[0], t1, t2, t3, c))
        self.points = sorted(pts)
        # tabulated values first, symmetry images only where nothing is tabulated
        self._known = dict(seen)
        for k, c in seen.items():
            for img in _orbit(k):
                self._known.setdefault(img, c)

    def coefficient(self, j, t1, t2, t3):
        """C_j(t1, t2, t3) (degrees), broadcast over arrays; float for scalar input (scheme: module docstring)."""
        jj, a1, a2, a3 = np.broadcast_arrays(np.asarray(j), np.asarray(t1, float), np.asarray(t2, float),
                                             np.asarray(t3, float))
        out = np.empty(jj.shape)
        cache: dict[tuple, float] = {}
        for idx in np.ndindex(jj.shape):
            q = (jj[idx], a1[idx], a2[idx], a3[idx])
            if q not in cache:
                cache[q] = self._one(*q)
            out[idx] = cache[q]
        return float(out) if out.ndim == 0 else out

    def _one(self, j, t1, t2, t3) -> float:
        if j not in (1, 2, 3):
            raise ValueError(f"coefficient: j = {j!r}; Paper D's contacts are 1, 2 and 3")
        for name, t in (("theta1", t1), ("theta2", t2), ("theta3", t3)):
            if not t >= 0:  # also catches NaN
                raise ValueError(f"coefficient: {name} = {t!r} degrees; contact angles are |phi| >= 0")
        q = _key(j, *np.minimum((t1, t2, t3), 90.0))
        if q[int(j)] >= 90.0:
            return 0.0
        value = self._interp(q, (1, 2, 3))
        if value is None:
            raise ValueError(self._out_of_range(q))
        return value

    def _interp(self, q: tuple, free: tuple[int, ...]) -> float | None:
        """C at key ``q`` with the angles in ``free`` (1-3) interpolable and the others fixed; None if impossible."""
        if q in self._known:
            return self._known[q]
        fixed = [a for a in (1, 2, 3) if a not in free]
        for axis in free:
            rest = tuple(a for a in free if a != axis)
            line = sorted({k[axis] for k in self._known if k[0] == q[0] and all(k[a] == q[a] for a in fixed)})
            nodes = {}
            for v in line:
                c = self._interp(q[:axis] + (v,) + q[axis + 1:], rest)
                if c is not None:
                    nodes[v] = c
            x = q[axis]
            below = [v for v in nodes if v < x]
            above = [v for v in nodes if v > x]
            if not below or not above:
                continue  # no extrapolation along this angle
            # the nearest on each side, then the next nearest: 3 nodes that bracket x
            stencil = [max(below), min(above)]
            others = sorted((v for v in nodes if v not in stencil), key=lambda v: abs(v - x))
            stencil += others[:1]
            return lagrange(x, stencil, [nodes[v] for v in stencil])
        return None

    def _out_of_range(self, q: tuple) -> str:
        """Why ``q`` cannot be interpolated: what is tabulated along each of its angles."""
        j = q[0]
        along = []
        for a in (1, 2, 3):
            others = [b for b in (1, 2, 3) if b != a]
            line = sorted({k[a] for k in self._known if k[0] == j and all(k[b] == q[b] for b in others)})
            at = ", ".join(f"theta{b} = {q[b]:g}" for b in others)
            span = f"{line[0]:g}..{line[-1]:g} degrees" if line else "nothing"
            along.append(f"along theta{a} (at {at}) the table holds {span}")
        return (f"coefficient: C{j}({q[1]:g}, {q[2]:g}, {q[3]:g}) cannot be interpolated, and is not "
                f"extrapolated: {'; '.join(along)}; tabulate points on both sides of it along one angle")


@dataclass(frozen=True)
class StatedCoefficient:
    """A coefficient Paper D states, with where it says so."""

    j: int
    theta1: float
    theta2: float
    theta3: float
    value: float
    source: str


# Line numbers are those of the report text (/work/shared/seed, Paper D).
STATED = (
    StatedCoefficient(2, 90, 0, 90, 0.97, "Paper D line 812: single chain, Fig. 4 curve 1"),
    StatedCoefficient(1, 60, 0, 60, 0.28, "Paper D line 820: HCP, Figs. 5 and 6"),
    StatedCoefficient(2, 60, 0, 60, 0.75, "Paper D line 820: HCP, Figs. 5 and 6"),
    StatedCoefficient(1, 60, 0, 65, 0.273, "Paper D line 802: read off Fig. 5, curve 4"),
    StatedCoefficient(2, 60, 0, 65, 0.775, "Paper D line 802: Fig. 6, curve 3"),
    StatedCoefficient(1, 60, 0, 60, 0.28, "Paper D line 802: worked example's interpolation point"),
    StatedCoefficient(1, 70, 0, 60, 0.294, "Paper D line 802: worked example's interpolation point"),
    StatedCoefficient(1, 80, 0, 60, 0.32, "Paper D line 802: worked example's interpolation point"),
)


def stated_table() -> CoefficientTable:
    """The coefficients Paper D states (``STATED``) as a table; C1(60, 0, 60) = 0.28, stated twice, kept once."""
    return CoefficientTable([(s.j, s.theta1, s.theta2, s.theta3, s.value) for s in STATED],
                            source="Paper D (1989), coefficients stated in the text",
                            parameters={"material": "Homalite 100", "diameter_m": "0.0254", "thickness_m": "0.00635"})


def consistency_check(table: CoefficientTable) -> list[str]:
    """Contradictions in a table's data, one sentence each (empty when none).

    * a point whose symmetric partner (Paper D line 794) is tabulated with another value;
    * C > 0 tabulated at theta_j >= 90 (Paper D line 792: C_j is identically zero there);
    * Paper D's worked example (line 802) equates C1(60, 0, 65), read off Fig. 5 as 0.273,
      with C1(65, 0, 60), interpolated as 0.286.  For every tabulated C1 or C3 with
      theta2 = 0 and theta1 != theta3, the same coefficient with theta1 and theta3
      swapped is computed and, where it differs, both are reported.  That swap is
      not one of the paper's symmetry rules: by C1(t1, 0, t3) = C3(t3, 0, t1) the
      interpolated number is C3(60, 0, 65), so the text's "C2 can not be obtained
      directly" most likely means C3.
    """
    notes = []
    tab = {_key(*p[:4]): p[4] for p in table.points}
    for k, c in tab.items():
        for img in sorted(_orbit(k) - {k}):
            if img in tab and img > k and not np.isclose(tab[img], c, rtol=0, atol=1e-12):
                notes.append(f"C{k[0]}({k[1]:g}, {k[2]:g}, {k[3]:g}) = {c:g} but its symmetric partner "
                             f"C{img[0]}({img[1]:g}, {img[2]:g}, {img[3]:g}) = {tab[img]:g} (Paper D line 794 "
                             f"makes them equal; difference {tab[img] - c:+.3g})")
        if k[k[0]] >= 90.0 and c != 0.0:
            notes.append(f"C{k[0]}({k[1]:g}, {k[2]:g}, {k[3]:g}) = {c:g} but theta{k[0]} >= 90 degrees, where "
                         "Paper D (line 792) has C identically zero")
    for k, c in tab.items():
        j, t1, t2, t3 = k
        if j not in (1, 3) or t2 != 0.0 or t1 == t3:
            continue
        try:
            swapped = table.coefficient(j, t3, 0.0, t1)
        except ValueError:
            continue  # nothing tabulated to compare with
        if not np.isclose(swapped, c, rtol=0, atol=5e-4):
            swapped = round(swapped, 6)  # 0.2855, not 0.28549999...
            notes.append(f"C{j}({t1:g}, 0, {t3:g}) = {c:g} as tabulated, but C{j}({t3:g}, 0, {t1:g}) = "
                         f"{swapped:g} by symmetry and interpolation (difference {swapped - c:+.4g}); Paper D "
                         f"(line 802) calls the two equal, yet its rules give C{j}({t3:g}, 0, {t1:g}) = "
                         f"C{4 - j}({t1:g}, 0, {t3:g}), another coefficient")
    return notes


def write_csv(table: CoefficientTable, path: str | Path) -> None:
    """Write ``# source:`` and ``# key: value`` metadata lines, then columns j,theta1_deg,theta2_deg,theta3_deg,C."""
    def write(p):
        with p.open("w", newline="", encoding="utf-8") as fh:
            for key, value in {"source": table.source, **table.parameters}.items():
                fh.write(f"# {key}: {value}\n")
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(COLUMNS)
            for j, t1, t2, t3, c in table.points:
                w.writerow([j, repr(t1), repr(t2), repr(t3), repr(c)])  # repr: floats read back exactly
    atomic_write(Path(path), write)


def read_csv(path: str | Path) -> CoefficientTable:
    """Read a table written by ``write_csv`` (or by hand); ValueError naming file, line and column on bad input.

    Lines starting with '#' are metadata when they read ``# key: value`` (``source``
    becomes the table's source, other keys its parameters) and comments otherwise;
    blank lines are skipped.  The first other line is the header.
    """
    path = Path(path)
    where = f"coefficient CSV {str(path)!r}"
    lines = read_text(path, "coefficient CSV").splitlines()
    meta, header, rows = {}, None, []
    for n, line in enumerate(lines, start=1):
        if line.lstrip().startswith("#"):
            key, sep, value = line.lstrip()[1:].partition(":")
            if sep and key.strip():
                meta[key.strip()] = value.strip()
        elif line.strip():
            fields = [f.strip() for f in next(csv.reader([line]))]
            if header is None:
                header = (n, fields)
            else:
                rows.append((n, fields))
    if header is None:
        raise ValueError(f"{where}: no header line; the first line that is not '#' metadata must be "
                         f"{','.join(COLUMNS)}")
    hline, names = header
    for col in COLUMNS:
        if col not in names:
            raise ValueError(f"{where}, line {hline} (header): column {col!r} is missing; the header must hold "
                             f"{','.join(COLUMNS)}")
    extra = [c for c in names if c not in COLUMNS]
    if extra or len(names) != len(COLUMNS):
        raise ValueError(f"{where}, line {hline} (header): unexpected or repeated columns {extra or names}; "
                         f"write exactly {','.join(COLUMNS)}")
    if not rows:
        raise ValueError(f"{where}: no data rows after the header on line {hline}")
    points, first = [], {}
    for n, fields in rows:
        if len(fields) != len(names):
            raise ValueError(f"{where}, line {n}: {len(fields)} values for the {len(names)} columns "
                             f"{','.join(names)}; column {names[min(len(fields), len(names) - 1)]!r} is where "
                             "it goes wrong")
        row = dict(zip(names, fields))
        points.append(_parse_row(where, n, row))
        k = _key(*points[-1][:4])
        if k in first:
            raise ValueError(f"{where}, line {n}: C{k[0]}({k[1]:g}, {k[2]:g}, {k[3]:g}) repeats line {first[k]}; "
                             "give each point once")
        first[k] = n
    source = meta.pop("source", "")
    return CoefficientTable(points, source=source, parameters=meta)


def _parse_row(where: str, n: int, row: dict[str, str]) -> tuple[int, float, float, float, float]:
    """One data row; the messages name line ``n`` and the column at fault."""
    text = row["j"]
    if text not in ("1", "2", "3"):
        raise ValueError(f"{where}, line {n}, column 'j': {text!r}; write the contact number 1, 2 or 3")
    vals = []
    for col in COLUMNS[1:]:
        text = row[col]
        try:
            v = float(text)
        except ValueError:
            v = None
        if v is None or not np.isfinite(v):
            what = "an angle in degrees, 0 to 90" if col != "C" else "a ratio >= 0, e.g. 0.28"
            raise ValueError(f"{where}, line {n}, column {col!r}: {text!r} is not a finite number; write {what}")
        if col != "C" and not 0.0 <= v <= 90.0:
            raise ValueError(f"{where}, line {n}, column {col!r}: {v:g} degrees is outside [0, 90]; contact "
                             "angles are |phi| <= 90 (90 = absent contact)")
        if col == "C" and v < 0:
            raise ValueError(f"{where}, line {n}, column 'C': {v:g} is negative; C = P_o / P_i is >= 0")
        vals.append(v)
    return (int(row["j"]), *vals)

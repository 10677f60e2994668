"""Brazilian (tensile splitting) tests of the marble disks, Paper I eq. 5 and Tables A-C, with their data checks.

sigma_t = 2 P_max / (pi D T) (Paper I, eq. 5) for a disk of diameter D and
thickness T split by the diametral load P_max.  Tables A-C ship as CSV in
``granwave/data/rock`` (transcribed from the report's text, source line noted per
row).  :func:`data_checks` returns what does not add up, as sentences:

* Table A's printed averages of marbles A and B are not the mean of their own
  four entries;
* the Results text quotes other values than the table (marble A: 1145);
* "N/m^2" is implausible: a strength of ~1000 N/m^2 means the disk splits under
  a load of the order of its own weight;
* the text's "fraction of the virgin strength" statements about Tables B and C
  imply virgin strengths that disagree with each other and with Table A.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from granwave.files import read_text
from granwave.rock.calcite import CALCITE

DIAMETER = 31.75e-3    # Paper I: 1.25 in disks
THICKNESS = 12.7e-3    # 0.5 in
G = 9.80665

# the text's statements about Tables B and C as (table, key, disk, fraction of the virgin strength, line, words)
TEXT_FRACTIONS = [
    ("B", 1, 1, 0.40, 1922, "after the first shock the first disk falls to almost 40% of its virgin value"),
    ("B", 2, 2, 0.90, 1924, "the second disk drops by only 10% after the first two stress waves"),
    ("B", 5, 2, 0.72, 1924, "after the fourth loading wave the second disk falls to 72% of its virgin value"),
    ("C", 15, 2, 0.95, 1926, "15 mg: the second disk falls to 95% of its virgin value"),
    ("C", 20, 2, 0.90, 1926, "20 mg: the second disk falls to 90%"),
    ("C", 50, 2, 0.55, 1926, "50 mg: the second disk drops to 55%"),
]
LIMITING_STRENGTH = (650.0, 1926)      # "approaches a limiting value of 650 N/m^2"
SECOND_LOADING_DROP = (0.10, 1922)     # "additional drop of 10 percent" of disk 1 at the second loading


class TableError(ValueError):
    """A malformed table; the message names the row and the column."""


def tensile_strength(p_max, diameter: float = DIAMETER, thickness: float = THICKNESS):
    """sigma_t = 2 P_max / (pi D T), Pa (Paper I, eq. 5)."""
    if not (diameter > 0 and thickness > 0):
        raise ValueError(f"tensile_strength: diameter {diameter!r} and thickness {thickness!r} must be > 0 (m)")
    p = np.asarray(p_max, float)
    if np.any(p < 0) or not np.all(np.isfinite(p)):
        raise ValueError("tensile_strength: P_max must be a finite load >= 0 (N)")
    return 2 * p / (np.pi * diameter * thickness)


def failure_load(strength, diameter: float = DIAMETER, thickness: float = THICKNESS):
    """P_max (N) that eq. 5 gives for a strength (Pa): its inverse."""
    return np.asarray(strength, float) * np.pi * diameter * thickness / 2


@dataclass
class Table:
    columns: list[str]
    rows: list[dict]          # values: float, nan for "fractured", str for text columns
    path: str


def read_table(path: Path | str, text_columns=("grade",)) -> Table:
    """A CSV table with '#' comments; 'fractured' reads as nan; a bad cell raises TableError naming row and column."""
    p = Path(path)
    text = read_text(p, "Brazilian-test CSV", error=TableError)
    lines = [(n, s) for n, s in enumerate(text.splitlines(), start=1) if s.strip() and not s.lstrip().startswith("#")]
    if not lines:
        raise TableError(f"{p}: no header row")
    header = [h.strip() for h in next(csv.reader(io.StringIO(lines[0][1])))]
    rows = []
    for n, s in lines[1:]:
        cells = [c.strip() for c in next(csv.reader(io.StringIO(s)))]
        if len(cells) != len(header):
            raise TableError(f"{p}, line {n}: {len(cells)} values for {len(header)} columns ({', '.join(header)})")
        row = {}
        for name, cell in zip(header, cells):
            if name in text_columns:
                row[name] = cell
            elif cell.lower() == "fractured":
                row[name] = float("nan")
            else:
                try:
                    row[name] = float(cell)
                except ValueError:
                    raise TableError(f"{p}, line {n}, column {name!r}: {cell!r} is not a number "
                                     "(or 'fractured'); fix the cell") from None
                if not np.isfinite(row[name]) or row[name] < 0:
                    raise TableError(f"{p}, line {n}, column {name!r}: {cell!r} must be a finite number >= 0")
        rows.append(row)
    return Table(header, rows, str(p))


def shipped(name: str) -> Path:
    """Path of a dataset shipped in granwave/data/rock."""
    return Path(str(resources.files("granwave").joinpath(f"data/rock/{name}")))


def table_a() -> Table:
    return read_table(shipped("table_a_virgin_strength.csv"))


def table_b() -> Table:
    return read_table(shipped("table_b_repeated_loading.csv"))


def table_c() -> Table:
    return read_table(shipped("table_c_charge.csv"))


def test_columns(t: Table) -> list[str]:
    cols = [c for c in t.columns if c.startswith("test_")]
    if not cols:
        raise TableError(f"{t.path}: no test_1, test_2, ... columns of single-test strengths")
    return cols


def averages(t: Table) -> dict[str, dict[str, float]]:
    """Per grade: mean, sample standard deviation and coefficient of variation of the tests, and the printed average."""
    out = {}
    for r in t.rows:
        v = np.array([r[c] for c in test_columns(t)])
        v = v[np.isfinite(v)]
        mean, sd = float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else float("nan")
        out[r.get("grade", str(len(out)))] = {"mean": mean, "std": sd, "cv": sd / mean, "n": int(v.size),
                                              "printed_average": r.get("printed_average", float("nan"))}
    return out


def check_table_a(t: Table, tolerance: float = 1.0) -> list[str]:
    """Printed averages against the mean of each row, the text's quoted values, and the units."""
    notes = []
    for grade, a in averages(t).items():
        row = next(r for r in t.rows if r.get("grade") == grade)
        line = int(row.get("source_line", 0))
        if abs(a["mean"] - a["printed_average"]) > tolerance:
            notes.append(f"Table A, marble {grade} (line {line}): the printed average {a['printed_average']:g} is not "
                         f"the mean of its four entries, {a['mean']:g}")
        tv = row.get("text_value", float("nan"))
        if np.isfinite(tv) and abs(tv - a["printed_average"]) > 5 and abs(tv - a["mean"]) > 5:
            notes.append(f"marble {grade}: the Results text (line 1916) quotes {tv:g}, neither the printed average "
                         f"{a['printed_average']:g} nor the mean {a['mean']:g}")
    notes.append(units_note(t))
    return notes


def units_note(t: Table) -> str:
    """Why "N/m^2" cannot be the unit: eq. 5 turns it into a failure load of the order of the disk's own weight."""
    mean = np.mean([a["mean"] for a in averages(t).values()])
    load = float(failure_load(mean))
    weight = CALCITE.density * np.pi * (DIAMETER / 2) ** 2 * THICKNESS * G
    psi = 6894.757
    return (f"units: read as N/m^2, the mean strength {mean:.0f} N/m^2 means the disks split under "
            f"P_max = {load:.2f} N by eq. 5, {load / weight:.1f} times the disk's own weight ({weight:.2f} N); "
            f"a marble disk is some thousand times stronger. Read as psi the same numbers are "
            f"{mean * psi / 1e6:.1f} MPa (P_max = {failure_load(mean * psi) / 1e3:.1f} kN), as N/cm^2 "
            f"{mean * 1e4 / 1e6:.1f} MPa; the text does not say which")


def _lookup(table: str, key: float, disk: int) -> float:
    if table == "B":
        return next(r["residual_strength"] for r in table_b().rows if r["loadings"] == key and r["disk"] == disk)
    return next(r[f"disk_{disk}"] for r in table_c().rows if r["charge_mg"] == key)


def implied_virgin_strengths() -> list[dict]:
    """The virgin strength each of the text's "falls to x %" statements implies (table value / fraction)."""
    out = []
    for table, key, disk, frac, line, words in TEXT_FRACTIONS:
        v = _lookup(table, key, disk)
        out.append({"statement": words, "line": line, "table": table, "value": v, "fraction": frac,
                    "implied_virgin": v / frac})
    return out


def residual_series() -> dict[str, dict]:
    """Tables B and C as series: residual strength of disks 1 and 2 against loadings, and against the charge."""
    b = table_b().rows
    c = table_c().rows
    return {"loadings": {f"disk {d}": ([r["loadings"] for r in b if r["disk"] == d],
                                       [r["residual_strength"] for r in b if r["disk"] == d]) for d in (1, 2)},
            "charge": {f"disk {d}": ([r["charge_mg"] for r in c], [r[f"disk_{d}"] for r in c]) for d in (1, 2)}}


def check_tables_bc(table_a_means: dict[str, float]) -> list[str]:
    """The text's statements about Tables B and C against the tables, and against Table A's grades."""
    notes = []
    implied = implied_virgin_strengths()
    vals = np.array([i["implied_virgin"] for i in implied])
    notes.append("Tables B-C: the text's percentages imply virgin strengths from "
                 f"{vals.min():.0f} to {vals.max():.0f} N/m^2 ("
                 + "; ".join(f"line {i['line']}: {i['value']:g} / {i['fraction']:.0%} = {i['implied_virgin']:.0f}"
                             for i in implied)
                 + "); the text does not name the grade, and no single virgin strength fits them: Table A's means are "
                 + ", ".join(f"{g} {m:.0f}" for g, m in table_a_means.items()))
    s = residual_series()["loadings"]["disk 1"][1]
    drop = 1 - s[1] / s[0]
    if abs(drop - SECOND_LOADING_DROP[0]) > 0.05:
        notes.append(f"Table B: the text (line {SECOND_LOADING_DROP[1]}) has disk 1 lose another 10% at the second "
                     f"loading; the table has {s[0]:g} then {s[1]:g} ({drop:.0%})")
    limit = [v for v in s if np.isfinite(v)]
    listed = ", ".join(f"{v:g}" for v in limit)
    notes.append(f"Table B: disk 1's residual strengths {listed} (mean {np.mean(limit):.0f}) "
                 f"against the text's limiting value {LIMITING_STRENGTH[0]:g} (line {LIMITING_STRENGTH[1]})")
    return notes


def data_checks() -> list[str]:
    """Every data check on the shipped Tables A-C (the module docstring lists them)."""
    a = table_a()
    return check_table_a(a) + check_tables_bc({g: v["mean"] for g, v in averages(a).items()})

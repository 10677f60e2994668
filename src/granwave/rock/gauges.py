"""Strain-gauge records of a pulse down a chain of disks: arrival, peak, speed, attenuation, duration (Paper I).

The file format (CSV, one row per sample):

    # granwave gauge record
    # position: 0 mm, 31.75 mm, 95.25 mm, 190.5 mm     <- one per gauge column, pint units (or SI metres)
    # height: 7 mm                                       <- optional: gauge height above its contact
    # strain_unit: microstrain                           <- optional: 1 (default) or microstrain
    time_us,g1,g2,g3,g4                                  <- a time column (time_s, time_ms or time_us), then gauges
    0.0,0.1,-0.3,0.2,0.0
    ...

``position`` is each gauge's distance along the chain from a common origin (the
front's position).  Any other ``# key: value`` line is kept as metadata.

Measurements (the report's, Paper I "Results and discussions"): each record is
smoothed (Savitzky-Golay) and its pulse polarity found; the peak is the refined
maximum of |strain| (:func:`granwave.analysis.waves.arrival_time`), the arrival the
last crossing of a threshold before the peak -- a fraction of the peak, raised for
all gauges alike until it clears ``noise_factor`` times the noise (scaled median
absolute deviation from the smoothed record) on every gauge, so noise never
triggers it and the weaker pulses are not read later than the strong ones.  The wave speed is the least-squares line of
position against peak time (scipy.stats.linregress, with its standard error); the
attenuation is the normalized peak strain against distance; the pulse duration the
time above the threshold (:func:`granwave.analysis.waves.pulse_duration`); the
wavelength speed x duration.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import signal, stats

from granwave import units
from granwave.analysis import waves
from granwave.files import atomic_write, read_text

STRAIN_UNITS = {"1": 1.0, "strain": 1.0, "microstrain": 1e-6, "ustrain": 1e-6, "ue": 1e-6}
TIME_COLUMNS = {"time_s": "s", "time_ms": "ms", "time_us": "us"}


class RecordError(ValueError):
    """A malformed gauge record; the message names the line, the column and the fix."""


MIN_HEIGHT = 1e-6     # m: below it the Hertz gauge's solve for the load underflows (a grid is millimetres)


@dataclass
class GaugeRecord:
    """Strain histories (SI) of gauges at known positions along the path."""

    time: np.ndarray                  # (n,) s
    strain: np.ndarray                # (n, gauges), dimensionless
    positions: np.ndarray             # (gauges,) m
    names: list[str]
    height: float | None = None       # gauge height above its contact, m
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.time = np.asarray(self.time, float)
        self.strain = np.asarray(self.strain, float).reshape(self.time.size, -1)
        self.positions = np.asarray(self.positions, float)
        if self.strain.shape[1] != self.positions.size or len(self.names) != self.positions.size:
            raise RecordError(f"gauge record: {self.strain.shape[1]} strain columns, {self.positions.size} positions "
                              f"and {len(self.names)} names; give one position per gauge column")
        if self.time.size < 8 or np.any(np.diff(self.time) <= 0):
            raise RecordError("gauge record: the time column must hold at least 8 strictly increasing samples")


def _metadata(lines: list[tuple[int, str]]) -> dict[str, tuple[int, str]]:
    meta = {}
    for number, line in lines:
        body = line.lstrip("#").strip()
        if ":" in body:
            key, value = body.split(":", 1)
            meta[key.strip().lower()] = (number, value.strip())
    return meta


def read_csv(path: Path | str) -> GaugeRecord:
    """Read a gauge record (format in the module docstring); a malformed file raises RecordError naming the line
    and the column."""
    path = Path(path)
    text = read_text(path, "gauge CSV", error=RecordError)
    numbered = list(enumerate(text.splitlines(), start=1))
    comments = [(n, s) for n, s in numbered if s.lstrip().startswith("#")]
    rows = [(n, s) for n, s in numbered if s.strip() and not s.lstrip().startswith("#")]
    meta = _metadata(comments)
    if not rows:
        raise RecordError(f"{path}: no header row; the first non-comment line must be e.g. 'time_us,g1,g2'")
    head_line, head = rows[0]
    header = [h.strip() for h in next(csv.reader(io.StringIO(head)))]
    tcol = header[0].lower()
    if tcol not in TIME_COLUMNS:
        raise RecordError(f"{path}, line {head_line}, column 1: {header[0]!r} is not a time column; "
                          f"name it one of {', '.join(TIME_COLUMNS)}")
    names = header[1:]
    if not names:
        raise RecordError(f"{path}, line {head_line}: no gauge columns after {header[0]!r}; add one column per gauge")
    if "position" not in meta and "position_m" not in meta:
        raise RecordError(f"{path}: no gauge positions; add a line '# position: 0 mm, 31.75 mm, ...' "
                          f"with one distance per gauge column ({len(names)})")
    key = "position" if "position" in meta else "position_m"
    pos_line, pos_text = meta[key]
    parts = [p.strip() for p in pos_text.split(",")]
    if len(parts) != len(names):
        raise RecordError(f"{path}, line {pos_line}: {len(parts)} positions for {len(names)} gauge columns "
                          f"({', '.join(names)}); give one per column")
    positions = []
    for k, p in enumerate(parts):
        try:
            positions.append(units.to_si(float(p) if _is_number(p) else p, "m", field=f"position of {names[k]}"))
        except ValueError as e:
            raise RecordError(f"{path}, line {pos_line}: {e}") from None
    scale = 1.0
    if "strain_unit" in meta:
        n, u = meta["strain_unit"]
        if u.lower() not in STRAIN_UNITS:
            raise RecordError(f"{path}, line {n}: strain_unit {u!r} is not known; use one of {', '.join(STRAIN_UNITS)}")
        scale = STRAIN_UNITS[u.lower()]
    height = None
    if "height" in meta:
        n, h = meta["height"]
        try:
            height = units.to_si(float(h) if _is_number(h) else h, "m", field="height")
        except ValueError as e:
            raise RecordError(f"{path}, line {n}: {e}") from None
        if not height >= MIN_HEIGHT:
            raise RecordError(f"{path}, line {n}: height {h!r}: a gauge sits at least 1 um above its contact; "
                              "give its height, e.g. 7 mm")
    data = np.empty((len(rows) - 1, len(header)))
    for r, (n, line) in enumerate(rows[1:]):
        cells = next(csv.reader(io.StringIO(line)))
        if len(cells) != len(header):
            raise RecordError(f"{path}, line {n}: {len(cells)} values for {len(header)} columns "
                              f"({', '.join(header)}); every row needs one value per column")
        for c, cell in enumerate(cells):
            try:
                v = float(cell)
            except ValueError:
                v = np.nan
            if not np.isfinite(v):
                raise RecordError(f"{path}, line {n}, column {header[c]!r}: {cell.strip()!r} is not a finite "
                                  "number; fix or delete the row")
            data[r, c] = v
    t = data[:, 0] * units.to_si(f"1 {TIME_COLUMNS[tcol]}", "s")
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        raise RecordError(f"{path}, line {rows[bad[0] + 2][0]}, column {header[0]!r}: time does not increase; "
                          "sort the rows by time and remove duplicates")
    extra = {k: v for k, (_, v) in meta.items() if k not in ("position", "position_m", "strain_unit", "height")}
    return GaugeRecord(t, data[:, 1:] * scale, np.array(positions), names, height, extra)


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def write_csv(rec: GaugeRecord, path: Path | str, comment: str = "", digits: int = 6) -> Path:
    """Write a record in the format of :func:`read_csv` (time in us, strain in microstrain)."""
    path = Path(path)
    lines = ["# granwave gauge record"] + [f"# {c}" for c in comment.splitlines() if c]
    lines.append("# position: " + ", ".join(f"{1e3 * p:.{digits}g} mm" for p in rec.positions))
    if rec.height is not None:
        lines.append(f"# height: {1e3 * rec.height:.{digits}g} mm")
    lines += [f"# {k}: {v}" for k, v in rec.meta.items()]
    lines.append("# strain_unit: microstrain")
    lines.append(",".join(["time_us"] + rec.names))
    for t, row in zip(rec.time, rec.strain):
        lines.append(",".join([f"{1e6 * t:.{digits}g}"] + [f"{1e6 * s:.{digits}g}" for s in row]))
    atomic_write(path, lambda p: p.write_text("\n".join(lines) + "\n"))
    return path


@dataclass
class GaugeReading:
    """One gauge: peak |strain| (with its sign), time of the peak, arrival, pulse duration, noise level."""

    peak: float
    polarity: int
    peak_time: float
    arrival: float
    duration: float
    noise: float


@dataclass
class Analysis:
    """A whole record: per-gauge readings, the speed line with its standard error, attenuation, wavelength."""

    readings: list[GaugeReading]
    positions: np.ndarray
    speed: float
    speed_error: float
    intercept: float
    front: str
    normalized_peaks: np.ndarray
    attenuation: float               # fractional drop of the peak over the gauges' span (exponential fit)
    duration: float
    wavelength: float


def _smooth(y: np.ndarray, window: int) -> np.ndarray:
    w = min(window, y.size)
    w -= 1 - w % 2                      # savgol needs an odd window no longer than the record
    return signal.savgol_filter(y, w, 3) if w >= 5 else y


def read_gauge(t: np.ndarray, eps: np.ndarray, fraction: float = 0.1, noise_factor: float = 5.0,
               window: int = 9) -> GaugeReading:
    """Peak, arrival and duration of one gauge's pulse, robust to noise (module docstring).

    The baseline is the median of the record (the pulse must fill less than half
    of it); the noise the scaled median absolute deviation of the record from its
    smoothed self, which the pulse hardly moves.
    """
    raw = np.asarray(eps, float)
    y = _smooth(raw, window)
    noise = float(1.4826 * np.median(np.abs(raw - y - np.median(raw - y))))
    y = y - np.median(y)
    polarity = 1 if y.max() >= -y.min() else -1
    f = polarity * y
    peak_t = waves.arrival_time(t, f)
    k = int(np.argmax(f))
    peak = float(f[k])
    if not peak > noise_factor * noise:
        raise RecordError(f"gauge: its peak {peak:.3g} is within {noise_factor:g} x the noise ({noise:.3g}); "
                          "no pulse to read on this gauge")
    level = max(fraction * peak, noise_factor * noise)
    below = np.nonzero(f[:k + 1] < level)[0]
    j = int(below[-1]) if below.size else 0
    arrival = float(t[j] + (level - f[j]) / (f[j + 1] - f[j]) * (t[j + 1] - t[j])) if below.size else float(t[0])
    after = np.nonzero(f[k:] < level)[0]
    end = k + int(after[0]) if after.size else f.size - 1
    # the duration: the part above the threshold that holds the peak (later noise and reflections cut off)
    duration = waves.pulse_duration(t[j:end + 1], np.clip(f[j:end + 1], 0, None), level / peak)
    return GaugeReading(polarity * peak, polarity, peak_t, arrival, float(duration), noise)


def analyse(rec: GaugeRecord, front: str = "peak", fraction: float = 0.1, noise_factor: float = 5.0,
            window: int = 9) -> Analysis:
    """The report's measurements on a record (Paper I): speed by least squares of position against the front's
    time (``front`` = "peak", the report's "from the peaks of the strain profile", or "arrival"), with its
    standard error; normalized peak strain against distance; mean pulse duration; wavelength = speed x duration.

    With two gauges the line is exact and its error is taken from the sampling
    interval (each time known to +-dt/sqrt(12)).
    """
    if front not in ("peak", "arrival"):
        raise ValueError(f"analyse: front = {front!r}; use 'peak' or 'arrival'")
    if rec.positions.size < 2:
        raise RecordError("gauge record: need at least two gauges to measure a speed")
    def read_all(frac):
        out = []
        for g, name in enumerate(rec.names):
            try:
                out.append(read_gauge(rec.time, rec.strain[:, g], frac, noise_factor, window))
            except RecordError as e:
                raise RecordError(f"gauge {name!r}: {str(e).removeprefix('gauge: ')}") from None
        return out
    first = read_all(fraction)
    # one threshold fraction for every gauge, high enough for the noisiest: a fraction that differed from gauge
    # to gauge would shift the arrivals of the weaker pulses and bias the speed
    common = max([fraction] + [noise_factor * r.noise / abs(r.peak) for r in first])
    readings = read_all(common) if common > fraction else first
    times = np.array([r.peak_time if front == "peak" else r.arrival for r in readings])
    x = rec.positions
    if np.ptp(times) <= 0:
        raise RecordError("gauge record: every gauge peaks at the same time; no speed can be fitted")
    fit = stats.linregress(times, x)
    err = fit.stderr
    if x.size == 2:
        dt = float(np.median(np.diff(rec.time)))
        err = abs(fit.slope) * np.sqrt(2) * dt / np.sqrt(12) / abs(times[1] - times[0])
    peaks = np.abs([r.peak for r in readings])
    order = np.argsort(x)
    norm = peaks / peaks[order[0]]
    drop = waves.peak_attenuation(x, peaks, over=float(np.ptp(x)))
    duration = float(np.mean([r.duration for r in readings]))
    return Analysis(readings, x, float(fit.slope), float(err), float(fit.intercept), front, norm,
                    drop, duration, float(fit.slope * duration))


def plot(rec: GaugeRecord, an: Analysis) -> dict:
    """Strain against time per gauge (peaks and arrivals marked) and position against time with the fitted line.

    Returns {"strain": Figure, "front": Figure}, made without pyplot (no backend chosen, nothing left open)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3.6), dpi=110)
    ax = fig.subplots()
    for g, (name, r) in enumerate(zip(rec.names, an.readings)):
        line, = ax.plot(1e6 * rec.time, 1e6 * rec.strain[:, g], lw=0.8,
                        label=f"{name} ({1e3 * rec.positions[g]:.4g} mm)")
        ax.plot([1e6 * r.peak_time], [1e6 * r.peak], "v", color=line.get_color())
        ax.axvline(1e6 * r.arrival, color=line.get_color(), lw=0.5, ls=":")
    ax.set_xlabel("time (us)")
    ax.set_ylabel("strain (microstrain)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    strain = fig
    times = np.array([r.peak_time if an.front == "peak" else r.arrival for r in an.readings])
    fig = Figure(figsize=(5, 3.6), dpi=110)
    ax = fig.subplots()
    ax.plot(1e6 * times, 1e3 * an.positions, "o", label=f"{an.front} of each gauge")
    tt = np.linspace(times.min(), times.max(), 2)
    ax.plot(1e6 * tt, 1e3 * (an.speed * tt + an.intercept), "-",
            label=f"least squares: {an.speed:.0f} +- {an.speed_error:.0f} m/s")
    ax.set_xlabel("time (us)")
    ax.set_ylabel("front position (mm)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return {"strain": strain, "front": fig}

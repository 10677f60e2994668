"""The report's wave measurements, usable on any contact-force histories (simulated or measured).

Wave-front arrival, wave speed by a least-squares line of position vs time,
pulse duration, wavelength = speed x duration, attenuation of peak load along a
path (Papers B, C, E); and the same measurements on a whole simulation result:
speed along a chain of disks, speed of the first-arrival front along a direction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from granwave.analysis.fabric import coordination
from granwave.results import parabolic_peak_time

if TYPE_CHECKING:
    from granwave.assembly.core import Assembly
    from granwave.results import SimulationResult


def arrival_time(t: np.ndarray, force: np.ndarray, fraction: float | None = None) -> float:
    """Arrival of the pulse at a contact; nan if it never loads.

    ``fraction = None`` (default): the time of the peak, refined by a parabola
    through the three samples around it -- the peak of a dispersing pulse
    travels at the chain's long-wave speed.  A fraction in (0, 1]: the first
    time the force reaches that fraction of its own peak (the leading front,
    which runs ahead as the pulse spreads), linearly interpolated.
    """
    t = np.asarray(t, float)
    f = np.asarray(force, float)
    peak = f.max(initial=0.0)
    if not peak > 0:
        return float("nan")
    if fraction is None:
        return parabolic_peak_time(t, f)
    level = fraction * peak
    k = int(np.argmax(f >= level))
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - f[k - 1]) / (f[k] - f[k - 1]) * (t[k] - t[k - 1]))


def pulse_duration(t: np.ndarray, force: np.ndarray, fraction: float = 0.05) -> float:
    """Time the force stays above ``fraction`` of its peak (first rise to last fall), interpolated."""
    t = np.asarray(t, float)
    f = np.asarray(force, float)
    peak = f.max(initial=0.0)
    if not peak > 0:
        return float("nan")
    rise = arrival_time(t, f, fraction)
    rev = arrival_time(-t[::-1], f[::-1], fraction)  # the last fall, seen backwards in time
    return float(-rev - rise)


@dataclass
class SpeedFit:
    """A least-squares line position = speed * time + intercept."""

    speed: float
    intercept: float
    residual_rms: float
    n: int
    speed_std: float = float("nan")   # standard error of the speed (nan with two points)


def wave_speed(distance: np.ndarray, arrival: np.ndarray) -> SpeedFit:
    """Wave speed from arrival times at known distances along the path (least-squares line)."""
    d = np.asarray(distance, float)
    t = np.asarray(arrival, float)
    ok = np.isfinite(d) & np.isfinite(t)
    if ok.sum() < 2:
        raise ValueError("wave_speed: need arrival times at two or more distinct points")
    A = np.stack([t[ok], np.ones(ok.sum())], axis=1)
    coef, *_ = np.linalg.lstsq(A, d[ok], rcond=None)
    res = d[ok] - A @ coef
    n = int(ok.sum())
    spread = np.sum((t[ok] - t[ok].mean()) ** 2)
    if not spread > 0:
        raise ValueError("wave_speed: the arrival times are all equal; no speed can be fitted")
    std = float(np.sqrt(np.sum(res ** 2) / (n - 2) / spread)) if n > 2 else float("nan")
    return SpeedFit(float(coef[0]), float(coef[1]), float(np.sqrt(np.mean(res ** 2))), n, std)


def peak_attenuation(distance: np.ndarray, peaks: np.ndarray, over: float) -> float:
    """Fractional drop of the peak load over a travel ``over`` (m) along a path, from an exponential fit.

    Fits ln P = ln P0 - k x by least squares and returns 1 - exp(-k * over).
    """
    d = np.asarray(distance, float)
    p = np.asarray(peaks, float)
    ok = p > 0
    if ok.sum() < 2:
        raise ValueError("peak_attenuation: need positive peaks at two or more points")
    k = -np.polyfit(d[ok], np.log(p[ok]), 1)[0]
    return float(1.0 - np.exp(-k * over))


def follow_chain(positions: np.ndarray, radii: np.ndarray, start: int, direction, tol: float = 0.05) -> list[int]:
    """Indices of disks along a straight chain from ``start`` in ``direction``.

    Each step takes the neighbour whose centre lies within ``tol`` (fraction of
    the contact distance) of the point one contact distance along the direction.
    """
    u = np.asarray(direction, float)
    u = u / np.hypot(*u)
    chain = [int(start)]
    while True:
        i = chain[-1]
        d = radii[i] + radii
        target = positions[i] + d[:, None] * u[None, :]
        miss = np.hypot(*(positions - target).T) / d
        miss[chain] = np.inf
        j = int(np.argmin(miss))
        if miss[j] > tol:
            return chain
        chain.append(j)


def chain_contacts(chain: list[int]) -> list[tuple[int, int]]:
    """Consecutive pairs of a chain."""
    return list(zip(chain[:-1], chain[1:]))


def load_paths(res, charge: int, input_peak: float, threshold: float = 0.1, straight: float = 15.0) -> dict:
    """Load-transfer paths (Paper E): primary chains from the charge disk, secondary chains off them.

    A contact belongs to a path when its peak load is at least ``threshold`` of
    ``input_peak``.  A chain goes on while the next loaded contact turns by less
    than ``straight`` degrees.  Primary chains start at the charge disk's loaded
    contacts; secondary chains start at the other loaded contacts of the disks of
    the primary chains.  Chains are lists of disk ids.
    """
    a = res.assembly
    loaded: dict[int, set[int]] = {}
    for (x, y), f in zip(res.peak_pairs, res.peak_normal):
        if f >= threshold * input_peak:
            loaded.setdefault(int(x), set()).add(int(y))
            loaded.setdefault(int(y), set()).add(int(x))
    pos = {int(i): a.positions[k] for k, i in enumerate(a.ids)}

    def follow(start, nxt):
        chain = [start, nxt]
        while True:
            u = pos[chain[-1]] - pos[chain[-2]]
            best, turn = None, straight
            for c in loaded.get(chain[-1], ()):
                if c in chain:
                    continue
                w = pos[c] - pos[chain[-1]]
                ang = np.degrees(np.arccos(np.clip(u @ w / (np.hypot(*u) * np.hypot(*w)), -1, 1)))
                if ang < turn:
                    best, turn = c, ang
            if best is None:
                return chain
            chain.append(best)

    primary = [follow(charge, n) for n in sorted(loaded.get(charge, ()))]
    used = {frozenset(p) for ch in primary for p in zip(ch[:-1], ch[1:])}
    secondary = []
    for ch in primary:
        for d in ch[1:]:
            for n in sorted(loaded.get(d, ())):
                if frozenset((d, n)) in used:
                    continue
                s = follow(d, n)
                secondary.append(s)
                used |= {frozenset(p) for p in zip(s[:-1], s[1:])}
    return {"primary": primary, "secondary": secondary}


# ----------------------------------------------------------------- measurements on a result


def peaks_of(res: SimulationResult, pairs) -> np.ndarray:
    return np.array([res.peak(int(x), int(y))[0] for x, y in pairs])


def contact_point(a: Assembly, i: int, j: int) -> np.ndarray:
    pi, pj = a.positions[a.index_of([i, j])]
    ri, rj = a.radii[a.index_of([i, j])]
    return pi + (pj - pi) * ri / (ri + rj)


def path_fit(res: SimulationResult, chain: list[int], fraction=None, skip: int = 1, stop: int = 1) -> SpeedFit:
    """Wave speed along a chain of disk ids: least-squares line of contact distance vs arrival, with its error."""
    a = res.assembly
    pairs = chain_contacts(chain)[skip:len(chain) - 1 - stop]
    if not pairs:
        raise ValueError(f"path_fit: the chain {chain} has too few contacts after skipping {skip} and {stop}")
    p0 = contact_point(a, *pairs[0])
    dist = [float(np.hypot(*(contact_point(a, x, y) - p0))) for x, y in pairs]
    arr = [arrival_time(res.contact_time, res.history(x, y), fraction) for x, y in pairs]
    return wave_speed(dist, arr)


def path_speed(res: SimulationResult, chain: list[int], fraction=None, skip: int = 1, stop: int = 1) -> float:
    """Wave speed along a chain of disk ids (the speed of :func:`path_fit`)."""
    return path_fit(res, chain, fraction, skip, stop).speed


def front_speed(res: SimulationResult, direction=(0.0, -1.0), min_peak: float = 0.02, bin_width: float | None = None,
                fraction=0.5, origin=None, max_distance: float | None = None) -> float:
    """The speed of :func:`front_fit`."""
    return front_fit(res, direction, min_peak, bin_width, fraction, origin, max_distance).speed


def front_fit(res: SimulationResult, direction=(0.0, -1.0), min_peak: float = 0.02, bin_width: float | None = None,
              fraction=0.5, origin=None, max_distance: float | None = None) -> SpeedFit:
    """Speed of the wave front along a direction (the report's "average velocity in the vertical direction").

    Contacts loaded above ``min_peak`` of the largest peak are binned by the
    distance of their contact point along ``direction``; arrival is the half-peak
    point of the rising front (in 2D the peak itself is blurred by waves arriving
    along several paths); the earliest arrival in
    each bin marks the front, and a least-squares line through (distance, time)
    gives the speed, fitted through the first-arrival envelope.
    """
    a = res.assembly
    bin_width = 0.5 * a.radii.mean() if bin_width is None else bin_width
    u = np.asarray(direction, float) / np.hypot(*direction)
    top = res.contact_normal.max(axis=0)
    keep = np.nonzero(top >= min_peak * top.max())[0]
    pts = np.array([contact_point(a, *res.contact_pairs[k]) for k in keep])
    o = pts[np.argmin(pts @ u)] if origin is None else np.asarray(origin, float)
    s = (pts - o) @ u
    t = np.array([arrival_time(res.contact_time, res.contact_normal[:, k], fraction) for k in keep])
    ok = np.isfinite(t) & ((s <= max_distance) if max_distance else True)
    bins = np.round(s[ok] / bin_width).astype(int)
    dist, arr = [], []
    for b in np.unique(bins):
        m = bins == b
        kk = np.argmin(t[ok][m])
        dist.append(s[ok][m][kk])
        arr.append(t[ok][m][kk])
    # the front is the first-arrival envelope: drop bins reached later than some deeper bin
    # (contacts loaded sideways, such as those between disks of one row)
    dist, arr = np.array(dist), np.array(arr)
    later = np.minimum.accumulate(arr[::-1])[::-1]
    front = arr <= later + 1e-12
    return wave_speed(dist[front], arr[front])


def _fit_dict(fit: SpeedFit) -> dict:
    """A fit for JSON: an error that cannot be estimated (two points) is null, not NaN."""
    std = fit.speed_std if np.isfinite(fit.speed_std) else None
    return {"speed_m_per_s": fit.speed, "speed_std_m_per_s": std, "points": fit.n, "residual_rms_m": fit.residual_rms}


FREE_END = 2     # the automatic path fit leaves out the contacts within this many disks of a free end


def free_end_trim(res: SimulationResult, chain: list[int]) -> tuple[int, int]:
    """How many contacts the automatic path fit leaves out at the start and at the end of ``chain``:
    :data:`FREE_END` where that end's disk touches nothing but the path (no other disk, no wall), else none.

    A pulse reflecting off a free end speeds up the last arrivals (the intervals between
    them shrink), and one still forming at a loaded free end is slow, so a fit through
    them is biased.
    """
    a = res.assembly
    count = coordination(a)
    walls = [] if res.loading is None else res.loading.walls
    k = a.index_of([chain[0], chain[-1]])

    def free(i):
        on_wall = any(_to_segment(a.positions[i], w.a, w.b) <= a.radii[i] * (1 + 1e-6) for w in walls)
        return count[i] <= 1 and not on_wall
    return (FREE_END if free(k[0]) else 0), (FREE_END if free(k[1]) else 0)


def _to_segment(p, a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    u = b - a
    t = np.clip((p - a) @ u / (u @ u), 0.0, 1.0)
    return float(np.hypot(*(p - a - t * u)))


def run_waves(res: SimulationResult) -> dict:
    """Wave speeds of a run along its loaded paths, for `granwave run` (waves.json), and its one headline speed.

    For each pulse: the primary load paths from its first disk (:func:`load_paths`,
    contacts loaded to 10 % of the pulse's peak, turning by less than 15 degrees), each
    with the speed by peak arrival and by the half-peak front (least squares, with the
    standard error of the slope) over its contacts, those within two disks of a free
    end left out (:func:`free_end_trim`); and the half-peak front along the pulse's
    direction over the whole assembly (:func:`front_fit`).  A path with fewer than
    three contacts to fit gets no speed.  ``headline``: the peak arrival along the
    path of the first pulse with the most contacts fitted, with its method and range.
    """
    out = []
    best = None
    for k, pulse in enumerate([] if res.loading is None else res.loading.pulses):
        charge = int(pulse.disks[0])
        entry = {"load": k, "disk": charge, "direction": [float(v) for v in pulse.direction], "paths": []}
        for chain in load_paths(res, charge, pulse.max_force)["primary"]:
            path = {"disks": chain}
            skip, stop = free_end_trim(res, chain)
            fitted = len(chain) - 1 - skip - stop
            if fitted >= 3 and all(_recorded(res, p) for p in chain_contacts(chain)):
                path["contacts_fitted"] = [skip, len(chain) - 2 - stop]
                if skip or stop:
                    path["left_out"] = (f"{skip + stop} contacts within {FREE_END} disks of a free end "
                                        f"({skip} at the start, {stop} at the end): the pulse is still forming at "
                                        "the loaded end, and reflects off a free end, so neither spacing is the "
                                        "steady one")
                for name, fraction in (("peak_arrival", None), ("half_peak_front", 0.5)):
                    try:
                        path[name] = _fit_dict(path_fit(res, chain, fraction, skip=skip, stop=stop))
                    except ValueError as exc:
                        path[name] = {"error": str(exc)}
                if k == 0 and "speed_m_per_s" in path["peak_arrival"] and (best is None or fitted > best[0]):
                    best = (fitted, path)
            else:
                path["note"] = "fewer than three contacts to fit (free-end contacts left out): no speed"
            entry["paths"].append(path)
        if res.contact_pairs.shape[0] and res.contact_time.size:
            try:
                entry["front"] = _fit_dict(front_fit(res, pulse.direction))
            except ValueError as exc:
                entry["front"] = {"error": str(exc)}
        out.append(entry)
    headline = None
    if best is not None:
        path = best[1]
        first, last = path["contacts_fitted"]
        headline = {**path["peak_arrival"], "method": "peak arrival", "disks": path["disks"],
                    "contacts_fitted": path["contacts_fitted"],
                    "fit": f"least squares of contact distance vs peak time, contacts {first} to {last} of "
                           f"{len(path['disks']) - 1} along disks {path['disks'][0]}-{path['disks'][-1]} (0: the "
                           "loaded disk's)" + (f"; {path['left_out']}" if "left_out" in path else "")}
    return {"method": "least-squares line of contact distance vs arrival; peak arrival refined by a parabola, "
                      "front at half the contact's own peak", "headline": headline, "loads": out}


def _recorded(res: SimulationResult, pair) -> bool:
    return any({int(a), int(b)} == {int(pair[0]), int(pair[1])} for a, b in res.contact_pairs)


def drop_over(res: SimulationResult, chain: list[int], start: int, contacts: int) -> float:
    """Fractional drop of the peak load from contact ``start`` of a chain to ``contacts`` contacts further."""
    pairs = chain_contacts(chain)
    p = peaks_of(res, [pairs[start], pairs[start + contacts]])
    return float(1 - p[1] / p[0])

"""The report's granular experiments run with one set of DEM parameters, and the report's measurements.

Every geometry uses the same :class:`DemParameters` (Papers B, C: "the model
parameters were chosen to produce the best match to the calibration data, and
these values were then retained"); only the assembly and its supports change.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave import assembly as asm
from granwave.analysis import fabric, waves
from granwave.assembly.core import Assembly
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, StaticLoad, dynamic_stiffness
from granwave.dem.simulation import SimulationResult
from granwave.materials import HOMALITE_100

D = asm.lattices.DIAMETER


@dataclass(frozen=True)
class DemParameters:
    """One parameter set for every geometry.  Defaults: the report's (Papers B, C).

    The report set K_n = K_t = 6.4e6 N/m, C_n = 32 N s/m, and reproduced its
    experiments with the tangential force switched off; we keep K_t = K_n with
    Coulomb friction 0.5 (our choice) so tangential loads can be measured.  Steel
    contacts follow eq. 2.10 with the alpha that gives the Homalite pair K_n.
    """

    normal_stiffness: float = 6.4e6
    normal_damping: float = 32.0
    tangential_stiffness_ratio: float = 1.0
    friction: float = 0.5
    pulse_duration: float = 60e-6
    peak: float = 1000.0
    dt: float = 2e-6

    @property
    def alpha(self) -> float:
        e = HOMALITE_100.youngs_modulus
        return self.normal_stiffness / dynamic_stiffness(e, e, asm.lattices.THICKNESS, alpha=1.0)

    def contact_law(self) -> ContactLaw:
        return ContactLaw(alpha=self.alpha, tangential_stiffness_ratio=self.tangential_stiffness_ratio,
                          friction=self.friction, normal_damping=self.normal_damping)


def run(a: Assembly, p: DemParameters, duration: float = 500e-6, walls=None, static=(), settle: bool = False,
        charge=None, direction=(0.0, -1.0), peak: float | None = None, fixed=()) -> SimulationResult:
    """An explosive pulse (triangular, ``p.pulse_duration``) on the charge disk; all contacts recorded."""
    charge = a.tags["charge"] if charge is None else charge
    loading = Loading(pulses=[Pulse(list(charge), p.peak if peak is None else peak, p.pulse_duration,
                                    direction=direction)],
                      walls=list(walls or []), static=list(static), fixed=list(fixed))
    sim = Simulation(a, p.contact_law(), loading, dt=p.dt)
    if settle:
        sim.settle(tolerance=1e-9)
    sim.record_contacts(stride=1)
    sim.run(duration=duration)
    return sim.result()


# ----------------------------------------------------------------- measurements on any result


def peaks_of(res: SimulationResult, pairs) -> np.ndarray:
    return np.array([res.peak(int(x), int(y))[0] for x, y in pairs])


def contact_point(a: Assembly, i: int, j: int) -> np.ndarray:
    pi, pj = a.positions[a.index_of([i, j])]
    ri, rj = a.radii[a.index_of([i, j])]
    return pi + (pj - pi) * ri / (ri + rj)


def path_speed(res: SimulationResult, chain: list[int], fraction=None, skip: int = 1, stop: int = 1) -> float:
    """Wave speed along a chain of disk ids: least-squares line of contact distance vs arrival."""
    a = res.assembly
    pairs = waves.chain_contacts(chain)[skip:len(chain) - 1 - stop]
    p0 = contact_point(a, *pairs[0])
    dist = [float(np.hypot(*(contact_point(a, x, y) - p0))) for x, y in pairs]
    arr = [waves.arrival_time(res.contact_time, res.history(x, y), fraction) for x, y in pairs]
    return waves.wave_speed(dist, arr).speed


def front_speed(res: SimulationResult, direction=(0.0, -1.0), min_peak: float = 0.02, bin_width: float = 0.25 * D,
                fraction=0.5, origin=None, max_distance: float | None = None) -> float:
    """Speed of the wave front along a direction (the report's "average velocity in the vertical direction").

    Contacts loaded above ``min_peak`` of the largest peak are binned by the
    distance of their contact point along ``direction``; arrival is the half-peak
    point of the rising front (in 2D the peak itself is blurred by waves arriving
    along several paths); the earliest arrival in
    each bin marks the front, and a least-squares line through (distance, time)
    gives the speed, fitted through the first-arrival envelope.
    """
    a = res.assembly
    u = np.asarray(direction, float) / np.hypot(*direction)
    top = res.contact_normal.max(axis=0)
    keep = np.nonzero(top >= min_peak * top.max())[0]
    pts = np.array([contact_point(a, *res.contact_pairs[k]) for k in keep])
    o = pts[np.argmin(pts @ u)] if origin is None else np.asarray(origin, float)
    s = (pts - o) @ u
    t = np.array([waves.arrival_time(res.contact_time, res.contact_normal[:, k], fraction) for k in keep])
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
    return waves.wave_speed(dist[front], arr[front]).speed


def drop_over(res: SimulationResult, chain: list[int], start: int, contacts: int) -> float:
    """Fractional drop of the peak load from contact ``start`` of a chain to ``contacts`` contacts further."""
    pairs = waves.chain_contacts(chain)
    p = peaks_of(res, [pairs[start], pairs[start + contacts]])
    return float(1 - p[1] / p[0])


# ----------------------------------------------------------------- single chain (geometry 1a)


def chain_run(p: DemParameters, n: int = 16) -> tuple[SimulationResult, list[int]]:
    a = asm.chain(n)
    return run(a, p, duration=n * D / 700.0 + 3 * p.pulse_duration, walls=asm.frame_walls(a, bottom=False)), \
        list(range(n))


def chain_measures(res: SimulationResult, chain: list[int]) -> dict[str, float]:
    """Wave speed, pulse duration, wavelength, 5D drop from the second disk, transfer coefficient, initial speed."""
    pairs = waves.chain_contacts(chain)
    peaks = peaks_of(res, pairs)
    mid = pairs[len(pairs) // 2]
    duration = waves.pulse_duration(res.contact_time, res.history(*mid))
    speed = path_speed(res, chain, skip=1, stop=2)
    first = [k for k, (x, y) in enumerate(pairs) if (k + 1) * D <= 4 * 0.0254 + 1e-9]
    initial = path_speed(res, chain[:len(first) + 2], skip=0, stop=0)
    ratios = peaks[2:-2] / peaks[1:-3]
    return {"speed": speed, "initial_speed": initial, "pulse_duration": duration, "wavelength": speed * duration,
            "drop_5D": float(1 - peaks[6] / peaks[1]), "transfer_coefficient": float(np.exp(np.log(ratios).mean()))}


# ----------------------------------------------------------------- geometry 1b


def geometry_1b_measures(p: DemParameters, point1_peak: float = 1300.0) -> dict:
    """Input scaled so the peak at contact point 1 (the charge on disk X) is ``point1_peak``."""
    a = asm.geometry_1b(5)
    res = run(a, p, peak=point1_peak, walls=asm.frame_walls(a, bottom=False), duration=700e-6)
    p6 = res.peak(*a.tags["point6"])[0]
    return {"speed_vertical": front_speed(res), "peak_1": point1_peak, "peak_6": p6, "drop_1_to_6": 1 - p6 / point1_peak,
            "peak_2_3": float(np.mean(peaks_of(res, [a.tags["point2"], a.tags["point3"]]))),
            "peak_4_5": float(np.mean(peaks_of(res, [a.tags["point4"], a.tags["point5"]])))}


# ----------------------------------------------------------------- square ("BCC") packing


def square_column(p: DemParameters) -> dict:
    """Loaded on top of a column: the largest off-column peak relative to the column's."""
    a = asm.square(8, 7)
    res = run(a, p, walls=asm.frame_walls(a))
    col = np.abs(a.positions[:, 0]) < 1e-9
    on = np.array([col[a.index_of([x])[0]] and col[a.index_of([y])[0]] for x, y in res.peak_pairs])
    return {"off_column_ratio": float(res.peak_normal[~on].max(initial=0) / res.peak_normal[on].max()),
            "column_speed": path_speed(res, [int(i) for i in a.ids[col][np.argsort(-a.positions[col, 1])]],
                                       skip=1, stop=2)}


def square_prestress(p: DemParameters, prestress: float = 250.0) -> dict:
    """Charge at the centre of a square block, with and without a biaxial prestress (Paper E, Fig. 16).

    The block sits on rigid walls at the left and the bottom; the right column and
    the top row are pushed in with ``prestress`` per disk, so every row and every
    column carries it.  Speed: along the column below the charge.
    """
    a = asm.square(9, 9)
    x, y = a.positions[:, 0], a.positions[:, 1]
    centre = int(a.ids[np.argmin(np.hypot(x, y - y.min() / 2))])
    below = [int(i) for i in a.ids[(np.abs(x - x[a.index_of([centre])[0]]) < 1e-9) &
                                   (y <= y[a.index_of([centre])[0]] + 1e-9)][::1]]
    below = sorted(below, key=lambda i: -y[a.index_of([i])[0]])
    from granwave.dem import Wall
    r = a.radii[0]
    walls = [Wall((x.min() - r, y.min() - r), (x.max() + r, y.min() - r)),
             Wall((x.min() - r, y.min() - r), (x.min() - r, y.max() + r))]
    out = {}
    for name, load in (("free", 0.0), ("prestressed", prestress)):
        static = []
        if load:
            static = [StaticLoad([int(i) for i in a.ids[x > x.max() - 1e-9]], (-load, 0.0)),
                      StaticLoad([int(i) for i in a.ids[y > y.max() - 1e-9]], (0.0, -load))]
        res = run(a, p, walls=walls, static=static, settle=bool(load), charge=[centre], duration=400e-6)
        out[name] = path_speed(res, below, skip=0, stop=1)
    out["speedup"] = out["prestressed"] / out["free"] - 1
    return out


# ----------------------------------------------------------------- HCP


def hcp_run(p: DemParameters, a: Assembly | None = None) -> SimulationResult:
    a = asm.hcp(10, 11) if a is None else a
    return run(a, p, walls=asm.frame_walls(a))


def primary_chain(a: Assembly, side: float) -> list[int]:
    k = int(a.index_of(a.tags["charge"])[0])
    idx = waves.follow_chain(a.positions, a.radii, k, (side * 0.5, -np.sqrt(3) / 2))
    return [int(a.ids[i]) for i in idx]


def hcp_measures(res: SimulationResult, p: DemParameters) -> dict:
    a = res.assembly
    chains = [primary_chain(a, s) for s in (-1.0, 1.0)]
    out = {"speed_vertical": front_speed(res),
           "speed_leading_front": float(np.mean([path_speed(res, c, fraction=0.5, skip=0, stop=1) for c in chains])),
           "primary_drop_5D": float(np.mean([drop_over(res, c, 0, 5) for c in chains]))}
    # transfer coefficients of disks on the right primary chain (Paper D: C2 straight on, C1 at 60 degrees)
    c = chains[1]
    c1, c2 = [], []
    for k in range(1, 4):
        prev, disk, nxt = c[k - 1], c[k], c[k + 1]
        pin = res.peak(prev, disk)[0]
        c2.append(res.peak(disk, nxt)[0] / pin)
        angles = fabric.contact_angles(a, disk, prev)
        side = [o for o, ang in angles.items() if abs(ang - 60) < 1]
        c1.append(np.mean([res.peak(disk, o)[0] for o in side]) / pin)
    out["C1"], out["C2"] = float(np.mean(c1)), float(np.mean(c2))
    # tangential loads along the primary chains
    prim = {tuple(sorted(q)) for ch in chains for q in waves.chain_contacts(ch)}
    cols = [k for k, q in enumerate(res.contact_pairs) if tuple(sorted(map(int, q))) in prim]
    out["primary_tangential_ratio"] = float(np.abs(res.contact_tangential[:, cols]).max()
                                            / res.contact_normal[:, cols].max())
    # disk A (second disk of the right chain): contacts whose normals make an acute angle with the input
    prev, disk = c[1], c[2]
    pin = res.peak(prev, disk)[0]
    back = [o for o, ang in fabric.contact_angles(a, disk, prev).items() if ang > 90 + 1]
    out["acute_ratio"] = float(max(res.peak(disk, o)[0] for o in back) / pin)
    # inside vs outside the triangle bounded by the primary chains
    top = a.positions[a.index_of(a.tags["charge"])[0]]
    inside, outside = [], []
    for (x, y), f in zip(res.peak_pairs, res.peak_normal):
        if (int(x), int(y)) in prim:
            continue                      # the bounding chains belong to neither side
        q = contact_point(a, x, y) - top
        depth = -q[1]
        edge = depth * np.tan(np.radians(30))
        if depth <= 0.5 * D or abs(abs(q[0]) - edge) < 0.25 * D:
            continue
        (inside if abs(q[0]) < edge else outside).append(f)
    out["inside_outside_ratio"] = float(np.mean(inside) / np.mean(outside))
    return out


# ----------------------------------------------------------------- HHCP (geometry 1e)


def hhcp_measures(p: DemParameters) -> dict:
    a = asm.hhcp(9, 11)
    res = run(a, p, walls=asm.frame_walls(a), duration=600e-6)
    # horizontal chains: the most loaded of the upper rows, outward from the centre column (half-peak arrival)
    y = a.positions[:, 1]
    best, best_load = None, -1.0
    for row_y in np.unique(np.round(y, 9))[::-1][:4]:
        row = np.nonzero(np.abs(y - row_y) < 1e-9)[0]
        row = row[np.argsort(a.positions[row, 0])]
        right = [int(a.ids[k]) for k in row if a.positions[k, 0] >= -1e-9]
        load = peaks_of(res, waves.chain_contacts(right)).sum()
        if load > best_load:
            best, best_load = right, load
    return {"speed_vertical": front_speed(res), "speed_horizontal": path_speed(res, best, fraction=0.5, skip=0, stop=0),
            "row": best}


# ----------------------------------------------------------------- branch chains (Paper F)


def branch_measures(p: DemParameters, theta1: float, theta2: float) -> dict:
    a = asm.branch_chain(theta1, theta2)
    res = run(a, p, duration=600e-6)
    p1 = res.peak(*a.tags["stem"])[0]
    h2 = res.history(*a.tags["branch2"])
    return {"P2/P1": res.peak(*a.tags["branch2"])[0] / p1, "P3/P1": res.peak(*a.tags["branch1"])[0] / p1,
            "duration_2": waves.pulse_duration(res.contact_time, h2) if h2.max() > 0 else float("nan")}


# ----------------------------------------------------------------- voids and inclusions (Paper C)


def defect_measures(p: DemParameters) -> dict:
    """HCP with a centreline void or a steel inclusion two rows down, beside the intact block."""
    base = asm.hcp(10, 11)
    target = asm.centreline(base, below=1, count=1)[0]      # the centreline disk in row 2
    runs = {"intact": base, "void": asm.with_voids(base, [target]), "inclusion": asm.with_inclusions(base, [target])}
    res = {k: hcp_run(p, v) for k, v in runs.items()}
    k = int(base.index_of([target])[0])
    pos = base.positions
    near = [int(base.ids[j]) for j in np.nonzero(np.hypot(*(pos - pos[k]).T) < 1.01 * D)[0] if j != k]
    upper = [j for j in near if pos[base.index_of([j])[0], 1] > pos[k, 1] + 1e-9]
    lower = [j for j in near if pos[base.index_of([j])[0], 1] < pos[k, 1] - 1e-9]
    below = asm.centreline(base, below=2, count=1)[0]       # the next centreline disk, path A-B
    kb = int(base.index_of([below])[0])
    around_b = [int(base.ids[j]) for j in np.nonzero(np.hypot(*(pos - pos[kb]).T) < 1.01 * D)[0]
                if j != kb and pos[j, 1] > pos[kb, 1] + 1e-9]
    out = {}
    for name, r in res.items():
        up = [r.peak(target, j)[0] for j in upper]      # zero for the void: no disk there
        lo = [r.peak(target, j)[0] for j in lower]
        b = [r.peak(below, j)[0] for j in around_b]
        out[name] = {"upper": float(np.sum(up)), "lower": float(np.sum(lo)), "below": float(np.sum(b))}
    return out

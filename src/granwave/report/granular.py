"""The report's granular experiments (Papers B-F): set-ups, parameter sets, measurements, figures.

Every geometry is run with one :class:`DemParameters`; only the assembly and its
supports change, as in the report ("these values were then retained").  Two sets
stand side by side:

* ``REPORT`` -- exactly the printed set (Paper B p. 482, Paper C p. 609):
  K_n = K_t = 6.4e6 N/m, C_n = 32 N s/m, tangential contact loading zero, no
  global damping, a triangular 60 us pulse, dt = 2 us;
* ``calibrated`` -- granwave's own fit of K_n and C_n on the chain
  (:func:`calibrated`), everything else as printed.

and the modelling choices the text leaves open are variants of ``REPORT``
(:data:`SENSITIVITY`).  Speeds are read the way the report's figure was made:
a figure of its DEM (the chain it calibrated K_n on) by peak arrival, the
measure that calibration implies; a figure read off photographs by the fringe
front of the high-speed camera's frames (:func:`fringe_speeds`), at the charge's
load the text states (:data:`REPORT_LOAD`).  The other measures stand beside.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from granwave import assembly as asm
from granwave.analysis import calibration, fabric, waves
from granwave.assembly.core import Assembly
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, StaticLoad, Wall, dynamic_stiffness
from granwave.dem.deposition import random_packing
from granwave.results import SimulationResult
from granwave.dem.supports import frame_walls, side_supports
from granwave.materials import HOMALITE_100
from granwave.report.consistency import chain_hybrid_errors
from granwave.report.families import FAMILIES, groups
from granwave.report.photoelastic import frame_interval, fringe_speed, fringe_speeds
from granwave.report.reproduce import Part, asked, measured_values
from granwave.transfer import calibration as transfer_calibration

D = asm.lattices.DIAMETER
R = D / 2
INCH = 0.0254

@dataclass(frozen=True)
class DemParameters:
    """One parameter set and one set of modelling choices for every geometry.  Defaults: the report's."""

    normal_stiffness: float = 6.4e6
    tangential_stiffness: float = 6.4e6
    normal_damping: float = 32.0
    tangential_loading: bool = False      # "tangential contact loading was set to zero"
    friction: float = 0.5                 # used only with tangential loading (the report prints none)
    global_damping: float = 0.0           # "global damping was not included"
    kind: str = "linear"                  # or "hertz" (a variant: the report's law is linear)
    pulse_shape: str = "triangular"
    pulse_duration: float = 60e-6
    peak: float = 1000.0
    dt: float = 2e-6
    supports: bool = True                 # the loading frame's side supports (chain, 1b, branches)
    junction_support: bool = False        # the Y-chains' stem supports hold the junction disk too (a variant)
    large_blocks: bool = False            # blocks of more disks than granwave's default reading

    @property
    def alpha(self) -> float:
        """The alpha of eq. 2.10 that gives the Homalite pair this K_n; steel pairs and walls follow eq. 2.10 with
        it (Paper C: "retaining the same value of alpha")."""
        e = HOMALITE_100.youngs_modulus
        return self.normal_stiffness / dynamic_stiffness(e, e, asm.lattices.THICKNESS, alpha=1.0)

    def virtual_test(self) -> transfer_calibration.VirtualTest:
        """Paper D's isolated models loaded and run with this set."""
        return transfer_calibration.VirtualTest(self.contact_law(), self.peak, self.pulse_duration,
                                                self.pulse_shape, self.dt)

    def contact_law(self) -> ContactLaw:
        ratio = self.tangential_stiffness / self.normal_stiffness if self.tangential_loading else 0.0
        return ContactLaw(kind=self.kind, alpha=self.alpha, tangential_stiffness_ratio=ratio, friction=self.friction,
                          normal_damping=self.normal_damping, global_damping=self.global_damping)


REPORT = DemParameters()
ALPHA = 0.27               # Paper C p. 609: "K_n = K_t = 6.4e6 N/m (alpha = 0.27)"

# the modelling choices the text leaves open, each one flipped from the report's set
SENSITIVITY = {
    "tangential on": replace(REPORT, tangential_loading=True),
    "supports off": replace(REPORT, supports=False),
    "junction held": replace(REPORT, junction_support=True),
    "large blocks": replace(REPORT, large_blocks=True),
    "Hertz contacts": replace(REPORT, kind="hertz"),
}
# which families each choice can change (the others keep the report set's value)
AFFECTS = {"tangential on": None, "supports off": {f.name for f in FAMILIES if f.supports},
           "junction held": {"branch"}, "large blocks": {f.name for f in FAMILIES if f.large_blocks},
           "Hertz contacts": None}


def run(a: Assembly, p: DemParameters, duration: float = 500e-6, walls=None, static=(), settle: bool = False,
        pulses=None, peak: float | None = None, fixed=()) -> SimulationResult:
    """The explosive pulse (``p.pulse_shape``, ``p.pulse_duration``) down on the charge disk; all contacts recorded.

    ``pulses``: (disk ids, direction) pairs to load instead of the charge disk.
    """
    pulses = pulses or [(a.tags["charge"], (0.0, -1.0))]
    amp = p.peak if peak is None else peak
    loading = Loading(pulses=[Pulse(list(d), amp, p.pulse_duration, direction=u, shape=p.pulse_shape)
                              for d, u in pulses], walls=list(walls or []), static=list(static), fixed=list(fixed))
    sim = Simulation(a, p.contact_law(), loading, dt=p.dt)
    if settle:
        sim.settle(tolerance=1e-9)
    sim.record_contacts(stride=1)
    sim.run(duration=duration)
    return sim.result()


# ----------------------------------------------------------------- speeds as the report read them


# Paper E: the peak at contact point 1 of geometry 1b, the charge on the top disk; the only charge load the text
# states, so the photographs' fringe fronts are read as if every charge gave it
REPORT_LOAD = 1300.0
LOADS = (1000.0, REPORT_LOAD, 5000.0)       # the fringe front at the report's load and two around it
FRINGE = f"fringe front, {REPORT_LOAD / 1e3:.3g} kN"


def fringe_at_loads(res: SimulationResult, **kw) -> dict[str, float]:
    """The fringe-front speed as if the charge's peak were each of :data:`LOADS` (see :func:`fringe_speeds`)."""
    return {f"fringe front, {q / 1e3:.3g} kN": v for q, v in fringe_speeds(res, LOADS, **kw).items()}


def speed_measures(res: SimulationResult, fringe: dict, chain=None, direction=(0.0, -1.0), skip: int = 1,
                   stop: int = 2) -> dict[str, float]:
    """The speed every way: the fringe fronts of ``fringe``, the half-peak force front and the peak arrival (along
    ``chain``'s contacts from ``skip`` to ``stop`` short of its end if given, else the front along ``direction``)."""
    if chain is not None:
        half = waves.path_speed(res, chain, fraction=0.5, skip=skip, stop=stop)
        peak = waves.path_speed(res, chain, skip=skip, stop=stop)
    else:
        half = waves.front_speed(res, direction)
        peak = waves.front_speed(res, direction, fraction=None)
    return {**fringe, "half-peak front": half, "peak arrival": peak}


def support_ratio(res: SimulationResult, input_peak: float) -> float:
    """Largest peak load on a support wall over the input peak (0 with no wall contact)."""
    return float(res.wall_peak_normal.max(initial=0.0) / input_peak)


# ----------------------------------------------------------------- single chain (geometry 1a)


def chain_run(p: DemParameters, n: int = 16) -> tuple[SimulationResult, list[int]]:
    a = asm.chain(n)
    walls = side_supports(a, list(range(n))) if p.supports else []
    return run(a, p, duration=n * D / 700.0 + 3 * p.pulse_duration, walls=walls), list(range(n))


def chain_drops(res: SimulationResult, chain: list[int]) -> dict[str, float]:
    """The 5 D drop under the two readings of "starting from the second disc" (Paper E)."""
    pk = waves.peaks_of(res, waves.chain_contacts(chain))
    return {"entry of disc 2": float(1 - pk[5] / pk[0]), "exit of disc 2": float(1 - pk[6] / pk[1])}


FOUR = round(4 * INCH / D)        # Paper E's "initial four inches": the first four contacts


def steady_speed(res: SimulationResult, chain: list[int]) -> float:
    """The chain's DEM speed beyond the first four inches (Paper E) by peak arrival, two disks short of its free
    end: the measure the report's calibration of K_n on this chain implies."""
    return waves.path_speed(res, chain, skip=FOUR, stop=2)


def chain_measures(res: SimulationResult, chain: list[int], p: DemParameters) -> dict:
    """Speeds (first four inches and after), pulse duration, wavelength, 5D drop, transfer coefficient, supports.

    The pulse duration is read at the second contact: Paper E's "typical duration of the pulse at the contact"
    is read off its Fig. 9, the first contacts from the second disc; the middle contact's is beside it.
    """
    pairs = waves.chain_contacts(chain)
    peaks = waves.peaks_of(res, pairs)
    duration = waves.pulse_duration(res.contact_time, res.history(*pairs[1]))
    middle = waves.pulse_duration(res.contact_time, res.history(*pairs[len(pairs) // 2]))
    drops = chain_drops(res, chain)
    speeds = speed_measures(res, fringe_at_loads(res, window=(4 * INCH, len(chain) * D - 2 * D)), chain,
                            skip=FOUR, stop=2)
    initial = speed_measures(res, fringe_at_loads(res, window=(0.0, 4 * INCH)), chain, skip=0,
                             stop=len(chain) - 1 - FOUR)
    speed = speeds["peak arrival"]
    return {"peak arrival": speed, "pulse_duration": duration, "pulse_duration_middle": middle,
            "drop_5D": drops["exit of disc 2"], "drops": drops, "support_ratio": support_ratio(res, p.peak),
            "transfer_coefficient": float(np.exp(np.log(peaks[2:-2] / peaks[1:-3]).mean())),
            "speed": speed, "speeds": speeds, "initial_speed": initial[FRINGE], "initial_speeds": initial,
            "wavelength": speed * duration}


def calibrated(target_speed: float, target_drop: float, n: int = 16):
    """granwave's own fit of (K_n, C_n) on the chain: the peak-arrival speed beyond four inches
    (:func:`steady_speed`) and the 5D drop from the second disc.  Returns (parameters, calibration)."""
    def measure(kn, cn):
        res, chain = chain_run(replace(REPORT, normal_stiffness=kn, tangential_stiffness=kn, normal_damping=cn), n)
        return steady_speed(res, chain), chain_drops(res, chain)["exit of disc 2"]

    cal = calibration.calibrate(measure, target_speed, target_drop, start=(REPORT.normal_stiffness, 5.0))
    return replace(REPORT, normal_stiffness=cal.normal_stiffness, tangential_stiffness=cal.normal_stiffness,
                   normal_damping=cal.normal_damping), cal


# ----------------------------------------------------------------- geometry 1b


def geometry_1b_measures(p: DemParameters, point1_peak: float) -> dict:
    """Input scaled so the peak at contact point 1 (the charge on disk X) is ``point1_peak``; side supports."""
    a = asm.geometry_1b(5)
    res = run(a, p, peak=point1_peak, walls=frame_walls(a, bottom=False) if p.supports else [], duration=700e-6)
    p6 = res.peak(*a.tags["point6"])[0]
    depth = -a.positions[:, 1].min()
    speeds = speed_measures(res, fringe_at_loads(res, window=(D, depth - D)))
    return {"speed_vertical": speeds[FRINGE], "speeds": speeds, "peak_6": p6,
            "drop_1_to_6": 1 - p6 / point1_peak, "support_ratio": support_ratio(res, point1_peak),
            "peak_2_3": float(np.mean(waves.peaks_of(res, [a.tags["point2"], a.tags["point3"]]))),
            "peak_4_5": float(np.mean(waves.peaks_of(res, [a.tags["point4"], a.tags["point5"]])))}


# ----------------------------------------------------------------- square ("BCC") packing


def off_chain_ratio(res: SimulationResult, on_chain, increment: bool = False) -> float:
    """Largest peak off the given chains over the largest on them (``on_chain(x_index, y_index) -> bool``).

    ``increment``: peaks of the change since t = 0 (under a prestress every contact carries its static load).
    """
    a = res.assembly
    if increment:
        pairs, peaks = res.contact_pairs, (res.contact_normal - res.contact_normal[0]).max(axis=0)
    else:
        pairs, peaks = res.peak_pairs, res.peak_normal
    on = np.array([on_chain(*a.index_of([x, y])) for x, y in pairs])
    return float(peaks[~on].max(initial=0) / peaks[on].max())


def square_column(p: DemParameters) -> dict:
    """Loaded on top of a column: the largest off-column peak relative to the column's."""
    a = asm.square(12, 11) if p.large_blocks else asm.square(8, 7)
    res = run(a, p, walls=frame_walls(a))
    col = np.abs(a.positions[:, 0]) < 1e-9
    return {"off_column_ratio": off_chain_ratio(res, lambda i, j: col[i] and col[j])}


def centre_charge(a: Assembly) -> tuple[int, list]:
    """The centre disk and the charge's pulses on its four neighbours, outward along the two normal chains."""
    x, y = a.positions.T
    c = int(np.argmin(np.hypot(x - x.mean(), y - y.mean())))
    pulses = []
    for u in ((0, -1), (0, 1), (1, 0), (-1, 0)):
        k = np.nonzero(np.hypot(*(a.positions - a.positions[c] - np.multiply(u, 2 * a.radii[c])).T) < 1e-9)[0]
        pulses.append(([int(a.ids[k[0]])], (float(u[0]), float(u[1]))))
    return c, pulses


def square_centre(p: DemParameters, prestress: float = 250.0) -> dict:
    """The charge at the centre of a square block in the biaxial frame (Paper E, Fig. 16), free and prestressed.

    The block sits against rigid walls at the left and the bottom; the right
    column and the top row are pushed in with ``prestress`` per disk, so every row
    and column carries it.  The charge drives the centre disk's four neighbours
    outward.  Speed: the fringe front down the column below the charge.
    """
    a = asm.square(13, 13) if p.large_blocks else asm.square(9, 9)
    x, y = a.positions.T
    c, pulses = centre_charge(a)
    walls = [Wall((x.min() - R, y.min() - R), (x.max() + R, y.min() - R)),
             Wall((x.min() - R, y.min() - R), (x.min() - R, y.max() + R))]
    row = np.abs(y - y[c]) < 1e-9
    col = np.abs(x - x[c]) < 1e-9
    origin = a.positions[c] - [0.0, R]
    out = {}
    for name, load in (("free", 0.0), ("prestressed", prestress)):
        static = []
        if load:
            static = [StaticLoad([int(i) for i in a.ids[x > x.max() - 1e-9]], (-load, 0.0)),
                      StaticLoad([int(i) for i in a.ids[y > y.max() - 1e-9]], (0.0, -load))]
        res = run(a, p, walls=walls, static=static, settle=bool(load), pulses=pulses, duration=300e-6)
        out[name] = fringe_speed(res, origin=origin, window=(D, y[c] - y.min() - D), increment=bool(load))
        if load:
            out["off_chain_ratio"] = off_chain_ratio(res, lambda i, j: (row[i] and row[j]) or (col[i] and col[j]),
                                                     increment=True)
    out["speedup"] = out["prestressed"] / out["free"] - 1
    out["prestress"] = prestress
    return out


# ----------------------------------------------------------------- HCP


def hcp_block(p: DemParameters) -> Assembly:
    return asm.hcp(14, 15) if p.large_blocks else asm.hcp(10, 11)


def hcp_run(p: DemParameters, a: Assembly | None = None) -> SimulationResult:
    a = hcp_block(p) if a is None else a
    return run(a, p, walls=frame_walls(a))


def primary_chain(a: Assembly, side: float) -> list[int]:
    k = int(a.index_of(a.tags["charge"])[0])
    idx = waves.follow_chain(a.positions, a.radii, k, (side * 0.5, -np.sqrt(3) / 2))
    return [int(a.ids[i]) for i in idx]


def inside_outside_ratio(res: SimulationResult, chains) -> float:
    """Mean peak inside / outside the triangle bounded by the primary chains (chains themselves excluded)."""
    a = res.assembly
    prim = {tuple(sorted(q)) for ch in chains for q in waves.chain_contacts(ch)}
    top = a.positions[a.index_of(a.tags["charge"])[0]]
    inside, outside = [], []
    for (x, y), f in zip(res.peak_pairs, res.peak_normal):
        if (int(x), int(y)) in prim:
            continue
        q = waves.contact_point(a, x, y) - top
        depth = -q[1]
        edge = depth * np.tan(np.radians(30))
        if depth <= 0.5 * D or abs(abs(q[0]) - edge) < 0.25 * D:
            continue
        (inside if abs(q[0]) < edge else outside).append(f)
    return float(np.mean(inside) / np.mean(outside))


def tangential_ratio(res: SimulationResult, chains) -> float:
    """Largest |F_t| over the largest F_n on the contacts of the given chains (Paper E: close to zero)."""
    prim = {tuple(sorted(q)) for ch in chains for q in waves.chain_contacts(ch)}
    cols = [k for k, q in enumerate(res.contact_pairs) if tuple(sorted(map(int, q))) in prim]
    return float(np.abs(res.contact_tangential[:, cols]).max() / res.contact_normal[:, cols].max())


def acute_ratio(res: SimulationResult, chain: list[int]) -> float:
    """Disk A (the second disk below the charge on a primary chain): largest peak across its contacts pointing back
    (branch angle > 90 degrees) over its entry peak (Paper E: no load crosses them)."""
    a = res.assembly
    prev, disk = chain[1], chain[2]
    back = [o for o, ang in fabric.contact_angles(a, disk, prev).items() if ang > 90 + 1]
    return float(max(res.peak(disk, o)[0] for o in back) / res.peak(prev, disk)[0])


def hcp_measures(res: SimulationResult) -> dict:
    a = res.assembly
    chains = [primary_chain(a, s) for s in (-1.0, 1.0)]
    depth = -a.positions[:, 1].min()
    speeds = speed_measures(res, fringe_at_loads(res, window=(D, depth - D)))
    u = (0.5, -np.sqrt(3) / 2)
    charge = a.positions[a.index_of(a.tags["charge"])[0]]
    # the front stalls at the chain's last contact (the frame's walls are not drawn): stop a disk short of it
    lead = fringe_at_loads(res, direction=u, origin=charge, window=(D, (len(chains[1]) - 2) * D), band=R)
    lead |= {"half-peak front": float(np.mean([waves.path_speed(res, c, fraction=0.5, skip=0, stop=1)
                                               for c in chains])),
             "peak arrival": float(np.mean([waves.path_speed(res, c, skip=0, stop=1) for c in chains]))}
    out = {"speed_vertical": speeds[FRINGE], "speeds": speeds, "speed_leading_front": lead[FRINGE],
           "lead_speeds": lead, "primary_drop_5D": float(np.mean([waves.drop_over(res, c, 0, 5) for c in chains]))}
    # transfer coefficients of disks on the right primary chain (Paper D: C2 straight on, C1 at 60 degrees)
    c = chains[1]
    c1, c2 = [], []
    for k in range(1, 4):
        prev, disk, nxt = c[k - 1], c[k], c[k + 1]
        pin = res.peak(prev, disk)[0]
        c2.append(res.peak(disk, nxt)[0] / pin)
        side = [o for o, ang in fabric.contact_angles(a, disk, prev).items() if abs(ang - 60) < 1]
        c1.append(np.mean([res.peak(disk, o)[0] for o in side]) / pin)
    out["C1 in block"], out["C2 in block"] = float(np.mean(c1)), float(np.mean(c2))
    out["primary_tangential_ratio"] = tangential_ratio(res, chains)
    out["acute_ratio"] = acute_ratio(res, c)
    out["inside_outside_ratio"] = inside_outside_ratio(res, chains)
    return out


# ----------------------------------------------------------------- HHCP (geometry 1e)


def hhcp_measures(p: DemParameters) -> dict:
    a = asm.hhcp(13, 15) if p.large_blocks else asm.hhcp(9, 11)
    res = run(a, p, walls=frame_walls(a), duration=600e-6)
    y = a.positions[:, 1]
    best, best_load = None, -1.0
    for row_y in np.unique(np.round(y, 9))[::-1][:4]:       # the most loaded of the upper rows, outward
        row = np.nonzero(np.abs(y - row_y) < 1e-9)[0]
        row = row[np.argsort(a.positions[row, 0])]
        right = [int(a.ids[k]) for k in row if a.positions[k, 0] >= -1e-9]
        load = waves.peaks_of(res, waves.chain_contacts(right)).sum()
        if load > best_load:
            best, best_load = right, load
    depth = -y.min()
    speeds = speed_measures(res, fringe_at_loads(res, window=(D, depth - D)))
    k0 = a.index_of([best[0]])[0]
    half_width = a.positions[:, 0].max() - a.positions[k0, 0]
    fh = fringe_at_loads(res, direction=(1.0, 0.0), origin=a.positions[k0], window=(D, half_width - D), band=R)
    horizontal = speed_measures(res, fh, best, skip=0, stop=0)
    return {"speed_vertical": speeds[FRINGE], "speeds": speeds, "speed_horizontal": horizontal[FRINGE],
            "horizontal_speeds": horizontal}


# ----------------------------------------------------------------- branch chains (Paper F)


def branch_supports(a: Assembly, junction: bool = False) -> list[Wall]:
    """Side supports along the stem and along each branch from its first disk past the junction (Paper F).

    The junction disk is held sideways only with ``junction`` (a variant): between
    the branches a frame can touch it only where no contact is near, and at a
    90-degree branch nowhere on that side.  Supports that ran on to the junction
    from the branches would meet in the crotch between them and wedge it.
    """
    stem = a.tags["stem_disks"] if junction else a.tags["stem_disks"][:-1]
    return side_supports(a, stem) + [w for name in ("branch1_disks", "branch2_disks")
                                     for w in side_supports(a, a.tags[name][1:])]


def branch_measures(p: DemParameters, theta1: float, theta2: float) -> dict:
    a = asm.branch_chain(theta1, theta2)
    res = run(a, p, duration=600e-6, walls=branch_supports(a, p.junction_support) if p.supports else [])
    p1 = res.peak(*a.tags["stem"])[0]
    h2 = res.history(*a.tags["branch2"])
    return {"P2/P1": res.peak(*a.tags["branch2"])[0] / p1, "P3/P1": res.peak(*a.tags["branch1"])[0] / p1,
            "duration_2": waves.pulse_duration(res.contact_time, h2) if h2.max() > 0 else float("nan"),
            "support_ratio": support_ratio(res, p1)}


def falls_with_theta2(grid: dict, angles) -> bool:
    """P2/P1 strictly falls as theta2 rises, for every theta1 (Paper F, Fig. 11)."""
    return all(bool(np.all(np.diff([grid[(t1, t2)]["P2/P1"] for t2 in angles if (t1, t2) in grid]) < 0))
               for t1 in angles)


def rises_with_theta1(grid: dict, angles) -> list[bool]:
    """For each theta2: P2/P1 does not fall as theta1 rises (Paper F: higher theta1, less attenuation)."""
    return [bool(np.all(np.diff([grid[(t1, t2)]["P2/P1"] for t1 in angles if (t1, t2) in grid]) >= 0))
            for t2 in angles]


# ----------------------------------------------------------------- voids and inclusions (Paper C)


def neighbours(a: Assembly, disk: int) -> list[int]:
    k = int(a.index_of([disk])[0])
    d = np.hypot(*(a.positions - a.positions[k]).T)
    return [int(a.ids[j]) for j in np.nonzero(d < (a.radii + a.radii[k]) * 1.01)[0] if j != k]


def defect_measures(p: DemParameters, count: int = 1, sites=None) -> dict:
    """HCP with ``count`` centreline voids or steel inclusions from row 3 down (Paper C Figs. 8-11).

    Per case: its run (``result``), the summed peaks on the upper and lower contacts of the first defect
    site, the summed peaks entering the centreline disk below the last centreline
    site (path A-B), and the mean peak of the contacts of the disks around the
    sites.  ``sites``: other disk ids for the defects (path A-B stays on the centreline).
    """
    base = hcp_block(p)
    sites = asm.centreline(base, below=1, count=count) if sites is None else list(sites)
    below = asm.centreline(base, below=1 + count, count=1)[0]
    cases = {"intact": base, "void": asm.with_voids(base, sites), "inclusion": asm.with_inclusions(base, sites)}
    pos = base.positions
    y = {int(i): pos[k, 1] for k, i in enumerate(base.ids)}
    first = sites[0]
    upper = [j for j in neighbours(base, first) if y[j] > y[first] + 1e-9]
    lower = [j for j in neighbours(base, first) if y[j] < y[first] - 1e-9]
    into_b = [j for j in neighbours(base, below) if y[j] > y[below] + 1e-9]
    ring = [(s, j) for s in sites for j in neighbours(base, s) if j not in sites]
    out = {}
    for name, a in cases.items():
        r = hcp_run(p, a)
        out[name] = {"result": r, "upper": float(sum(r.peak(first, j)[0] for j in upper)),
                     "lower": float(sum(r.peak(first, j)[0] for j in lower)),
                     "below": float(sum(r.peak(below, j)[0] for j in into_b)),
                     # next to a site: the mean peak of the ring disks' own contacts, not those with a site
                     "near": float(np.mean([r.peak(j, k)[0] for _, j in ring for k in neighbours(base, j)
                                            if k not in sites]))}
    return out


# ----------------------------------------------------------------- random packing (Paper B, Fig. 5)


def random_block(p: DemParameters) -> Assembly:
    """A deposit of one-inch disks, 20 % polydisperse (the report's random medium; its make is not described)."""
    return copy.deepcopy(_deposit(240 if p.large_blocks else 120))


@lru_cache(maxsize=2)
def _deposit(n: int) -> Assembly:
    """The deposit does not depend on the parameter set under test: settled once per size, not once per set."""
    return random_packing(n, width=10 * D, polydispersity=0.2, seed=0)


def random_measures(p: DemParameters) -> dict:
    a = random_block(p)
    res = run(a, p, walls=frame_walls(a))
    fn = res.contact_normal.max(axis=0)
    loaded = fn > 0.05 * fn.max()
    ratio = float(np.max(np.abs(res.contact_tangential[:, loaded]).max(axis=0) / fn[loaded]))
    depth = -a.positions[:, 1].min()
    return {"tangential_ratio": ratio, "speed_vertical": fringe_speed(res, window=(D, depth - D)), "result": res}


# ----------------------------------------------------------------- the reproduction

# the experiments in the order they run, one progress step each (voids and inclusions share their runs)
GROUPS = groups()
BRANCH_ANGLES = (30, 45, 60, 75, 90)
MISSING = ("the measured per-contact loads are drawn in the report's figures, which the text does not hold; "
           "granwave's per-contact DEM peaks are in the figures of this report")
SPEED_MEASURE = (f"a speed read off photographs: the first visible fringe (half-order isochromatic, Homalite f = "
                 f"{HOMALITE_100.fringe_value / 1e3:.3g} kN/m, h = {asm.lattices.THICKNESS * 1e3:.3g} mm) with the "
                 f"charge at the report's {REPORT_LOAD / 1e3:.3g} kN (Paper E, geometry 1b's point 1), in synthetic "
                 f"camera frames every {frame_interval() * 1e6:.2g} us (the report's interframe time), least squares "
                 "of front vs time")
PEAK_MEASURE = ("a speed of the report's DEM: peak arrival (least squares of contact distance vs the parabola-refined "
                "time of each contact's peak), the measure its calibration of K_n on the chain implies")


# why a granular figure can disagree where its row does not say: (class, what the text leaves open or the model lacks)
GEOM_1B = "geometry 1b's cells: the text does not draw them; granwave reads a column of rhombic four-disk cells"
CAUSES = {
    "geom1b.wave_speed_vertical": ("set-up", GEOM_1B),
    "geom1b.peak_contact_6": ("set-up", GEOM_1B),
    "geom1b.drop_1_to_6": ("set-up", GEOM_1B),
    "bcc.prestress_speedup": ("physics missing", "stiffening under prestress: a linear contact law's stiffness does "
                              "not grow with the load (the Hertz variant's does)"),
    "hcp.wave_speed_vertical": ("measure", "which front the photographs' 'average velocity in the vertical "
                                "direction' follows, and at what load: see the speeds beside it"),
    "hcp.wave_speed_leading_front": ("measure", "which front the photographs follow, and at what load: see the "
                                     "speeds beside it"),
    "hcp.primary_chain_drop_5D": ("measure", "where the 5 D along a primary chain starts: the text does not say"),
    "hcp.transfer_C1": ("set-up", "the isolated models' chains and input: the text gives neither their lengths nor "
                        "the load history of the charge"),
    "hcp.transfer_C2": ("set-up", "the isolated models' chains and input, as for C1"),
    "chain.transfer_coefficient": ("set-up", "the isolated model's chains and input, as for hcp.transfer_C1"),
    "hcp.no_transfer_acute": ("measure", "how the photographs told transfer through disk A from loads that its "
                              "other neighbours put on the same contacts: the DEM's peaks hold both"),
    "hcp.intense_region_between_primary_chains": ("measure", "which contacts count as inside the triangle, and how "
                                                  "much higher is 'considerably': the text gives neither"),
    "hhcp.wave_speed_vertical": ("set-up", "geometry 1e: the text does not draw it; granwave stacks rows "
                                 "alternately hexagonally and square"),
    "hhcp.wave_speed_horizontal": ("set-up", "geometry 1e, as for its vertical speed"),
    "branch.transfer_falls_with_angle": ("set-up", "how the Y-chains were held: the text says only that the side "
                                         "supports carried nothing"),
    "branch.higher_theta1_less_attenuation": ("set-up", "how the Y-chains were held, as for the fall with angle"),
    "branch.duration_ratio_15_to_75": ("set-up", "how the Y-chains were held, as for the fall with angle"),
    "inclusion.attenuates_more_than_void": ("measure", "path A-B is drawn in Paper C's Fig. 7, which the text does "
                                            "not hold; granwave reads it into the centreline disk below"),
    "inclusion.blocks_column": ("measure", "how much reflection counts as blocking: the text gives no figure"),
    "voids.series_attenuates_centreline": ("measure", "path A-B, as for inclusion.attenuates_more_than_void"),
    "voids.elevated_near_void": ("measure", "which contacts are 'near' the void: the text does not say"),
}


def _steps(families) -> int:
    return sum(1 for g in GROUPS if families is None or set(g) & set(families))


def figures_of(p: DemParameters, families=None, tick=None, reference=None, ids=None) -> tuple[dict[str, dict], dict]:
    """Every granular figure under one parameter set; ``families`` limits which experiments run, ``ids`` (None:
    all) which of a family's experiments run where it has several (BCC: the column, the centre charge).

    Returns (the rows by id, what the figures draw of the experiments that ran: runs, and the branch grid).
    """
    tick = tick or (lambda: None)
    ref = reference or measured_values()
    out: dict[str, dict] = {}
    results: dict = {}
    want = (lambda f: families is None or f in families)
    tangential = "with tangential loading off, as in the report's set, no contact carries tangential load"

    if want("chain"):
        res, chain = chain_run(p)
        results["chain"] = (res, chain)
        m = chain_measures(res, chain, p)
        fit = ("the report chose its Kn and Cn to match its chain calibration experiments (Papers B, C), so this "
               "figure tests that fit, not a prediction")
        out["chain.wave_speed_steady"] = dict(computed=m["speed"], status="calibration_target", reason=fit,
                                              measure=PEAK_MEASURE + f"; contacts {FOUR + 1} to "
                                              f"{len(chain) - 3} (beyond four inches, two disks short of the free end)",
                                              speeds=m["speeds"])
        steady_fringe = m["speeds"][FRINGE]
        out["chain.wave_speed_initial"] = dict(
            computed=m["initial_speed"], measure=SPEED_MEASURE + ", front within the first four inches",
            speeds=m["initial_speeds"],
            reason=f"Paper E puts the fast start down to the first disks' stronger compression, but this linear "
                   f"law's fringe front slows too, from {m['initial_speed']:.0f} to {steady_fringe:.0f} m/s: the "
                   "low-amplitude front of a dispersive chain runs ahead of the pulse and falls back, with no "
                   "stiffening at all; the Hertz variant stiffens with load as well",
            if_disagrees=("physics missing", "the stiffening of the first, most compressed contacts (Paper E's own "
                          "cause): a linear contact law has none"))
        out["chain.pulse_duration"] = dict(
            computed=m["pulse_duration"], measure_value={"middle contact": m["pulse_duration_middle"]},
            measure="time above 5 % of the peak at the second contact (Paper E's 'typical duration of the pulse at "
                    "the contact', read off its Fig. 9 of the first contacts); the middle contact's beside it",
            reason=f"the DEM input is the report's {p.pulse_duration * 1e6:.3g} us triangle; dispersion spreads it "
                   "down the chain",
            if_disagrees=("set-up", "the charge's pulse: the text gives the DEM's 60 us triangle, not the "
                          "explosive's own load history"))
        out["chain.wavelength"] = dict(computed=m["wavelength"], measure="steady speed (peak arrival) x pulse "
                                       "duration at the second contact",
                                       if_disagrees=("set-up", "the charge's pulse, as for chain.pulse_duration"))
        d = m["drops"]
        bare = chain_drops(*chain_run(replace(p, normal_damping=0.0)))
        drop_reason = (f"{fit}. This set drops {d['entry of disc 2']:.2f} (from the entry of disc 2) or "
                       f"{d['exit of disc 2']:.2f} (from its exit) over 5 D; with no damping at all the chain "
                       f"already drops {bare['entry of disc 2']:.2f} or {bare['exit of disc 2']:.2f}, by dispersion "
                       "of the pulse alone")
        if "chain.peak_drop_5D" in ref and "chain.transfer_coefficient" in ref:
            c, q = ref["chain.transfer_coefficient"], ref["chain.peak_drop_5D"]
            e = chain_hybrid_errors(c, q)
            drop_reason += (f"; the {q:.2f} (Paper E's photographs) and the {c:.2f} per disc (Paper D's isolated "
                            f"disks) agree with each other: a hybrid at {c:.2f} per disc against a chain losing "
                            f"{q:.0%} over 5 D errs {e.min():.1%} to {e.max():.1%} over the first six contacts, a "
                            f"mean of {e.mean():.1%}, Paper D's own 5 %. What misses the photographs is the printed "
                            "C_n read as a dashpot on the relative normal velocity (a drop of "
                            f"{d['exit of disc 2']:.2f})")
        out["chain.peak_drop_5D"] = dict(computed=m["drop_5D"], status="calibration_target",
                                         measure="1 - P(6,7)/P(1,2): 5 D of travel from the exit of disc 2",
                                         measure_value={**d, "undamped, entry": bare["entry of disc 2"],
                                                        "undamped, exit": bare["exit of disc 2"]},
                                         reason=drop_reason)
        if asked(ids, "chain.transfer_coefficient"):
            out["chain.transfer_coefficient"] = dict(
                computed=transfer_calibration.measure(p.virtual_test(), 90, 0, 90)[2],
                measure_value={"inside the chain (variant)": m["transfer_coefficient"]},
                measure="C2(90, 0, 90) of Paper D's isolated two-contact model (Fig. 4, where the text takes it "
                        "from); the geometric mean of P(n+1)/P(n) down the 16-disk chain beside it")
        out["chain.dem_calibration_speed"] = dict(
            computed=m["speed"], status="calibration_target", same_figure_as="chain.wave_speed_steady",
            measure="the DEM chain speed (the same figure as chain.wave_speed_steady); the report's 'calibrated "
                    "parameters' are its own printed set, which it fitted to its calibration chain",
            reason="the report states this figure, and its DEM's agreement with it, for its HCP assemblies (Paper C)",
            speeds=m["speeds"])
        out["chain.no_load_at_supports"] = dict(
            computed=bool(m["support_ratio"] < 0.05), measure_value=m["support_ratio"],
            measure="largest side-support peak / input peak (< 0.05)", kind="holds by construction",
            why="a chain loaded along its axis presses no central contact sideways, so this holds for any "
                "parameters; an off-axis charge breaks it (tested)")
        tick()

    if want("geom1b"):
        g = geometry_1b_measures(p, ref["geom1b.peak_contact_1"])
        reading = "geometry 1b read as a column of rhombic four-disk cells (see granwave.assembly.geometry_1b)"
        out["geom1b.wave_speed_vertical"] = dict(computed=g["speed_vertical"], measure=SPEED_MEASURE + ", vertical",
                                                 reason=reading, speeds=g["speeds"])
        out["geom1b.peak_contact_1"] = dict(computed=None, status="input",
                                            reason="the charge is not known, so the input is scaled to make contact "
                                                   "1 carry the measured load: it sets the scale of the other "
                                                   "geometry-1b figures and cannot be predicted")
        out["geom1b.peak_contact_6"] = dict(computed=g["peak_6"], measure="peak at point 6 with point 1 at the "
                                            "measured load", measure_value={"points 2, 3": g["peak_2_3"],
                                                                            "points 4, 5": g["peak_4_5"]})
        out["geom1b.drop_1_to_6"] = dict(computed=g["drop_1_to_6"], measure="1 - P6/P1",
                                         same_figure_as="geom1b.peak_contact_6")
        out["geom1b.no_load_at_supports"] = dict(computed=bool(g["support_ratio"] < 0.05),
                                                 measure="largest side-support peak / input peak (< 0.05)",
                                                 measure_value=g["support_ratio"])
        tick()

    if want("bcc"):
        if asked(ids, "bcc.single_column_only"):
            s = square_column(p)
            out["bcc.single_column_only"] = dict(
                computed=bool(s["off_column_ratio"] < 0.05), measure_value=s["off_column_ratio"],
                measure="largest off-column peak / largest column peak (< 0.05)", kind="holds by construction",
                why="a column loaded along its axis in a square lattice presses no contact sideways, so this holds "
                    "for any parameters (by symmetry); an off-axis charge breaks it (tested)")
        if asked(ids, "bcc.prestress_speedup", "bcc.centre_charge_two_normal_chains"):
            c = square_centre(p)
            out["bcc.prestress_speedup"] = dict(
                computed=c["speedup"], measure_value={"free": c["free"], "prestressed": c["prestressed"]},
                measure=f"fringe-front speed down the column below a centre charge, {c['prestress']:.0f} N biaxial "
                        "prestress vs none",
                reason="a linear law's speed does not depend on the prestress except through contacts opening "
                       "behind the pulse; the Hertz variant stiffens under it")
            out["bcc.centre_charge_two_normal_chains"] = dict(
                computed=bool(c["off_chain_ratio"] < 0.05), measure_value=c["off_chain_ratio"],
                measure="prestressed, centre charge: largest peak off the row and column through the charge / "
                        "largest on them (< 0.05)", note_if_false="friction couples the prestressed rows and columns",
                **({} if p.tangential_loading else dict(
                    kind="holds by construction", why="with tangential loading off, as in the report's set, no "
                    "contact of the square lattice off the two normal chains is pressed: it holds for any "
                    "parameters by symmetry")))
        tick()

    if want("hcp"):
        results["hcp"] = hcp_run(p)
        h = hcp_measures(results["hcp"])
        out["hcp.wave_speed_vertical"] = dict(computed=h["speed_vertical"], measure=SPEED_MEASURE + ", vertical",
                                              speeds=h["speeds"])
        out["hcp.wave_speed_leading_front"] = dict(computed=h["speed_leading_front"],
                                                   measure=SPEED_MEASURE + ", along a primary chain (30 degrees)",
                                                   speeds=h["lead_speeds"])
        out["hcp.primary_chain_drop_5D"] = dict(computed=h["primary_drop_5D"],
                                                measure="1 - P6/P1 along the primary chains from the charge")
        iso = transfer_calibration.measure(p.virtual_test(), 60, 0, 60) \
            if asked(ids, "hcp.transfer_C1", "hcp.transfer_C2") else {1: None, 2: None}
        out["hcp.transfer_C1"] = dict(
            computed=iso[1], measure_value={"inside the block (variant)": h["C1 in block"]},
            measure="C1(60, 0, 60) of Paper D's isolated four-contact model (the text takes it 'from Figs. 5 and "
                    "6'); beside it the block's DEM peak at the 60-degree contacts / entry peak, the first three "
                    "disks below the charge on a primary chain (superposition mixes them)")
        out["hcp.transfer_C2"] = dict(
            computed=iso[2], measure_value={"inside the block (variant)": h["C2 in block"]},
            measure="C2(60, 0, 60) of Paper D's isolated four-contact model; beside it the block's straight-on "
                    "ratio on the same disks")
        out["hcp.primary_tangential_small"] = dict(
            computed=bool(h["primary_tangential_ratio"] < 0.1), measure_value=h["primary_tangential_ratio"],
            measure="max |Ft| / max Fn on the primary chains (< 0.1)",
            if_disagrees=("set-up", "with tangential loading on and free rotation the primary-chain contacts carry "
                          "tangential load in the DEM"),
            **({} if p.tangential_loading else dict(kind="holds by construction", why=tangential)))
        out["hcp.no_transfer_acute"] = dict(
            computed=bool(h["acute_ratio"] < 0.1), measure_value=h["acute_ratio"],
            measure="largest peak across disk A's contacts that point backwards (branch angle > 90) / its entry "
                    "peak (< 0.1)",
            note_if_false="the backward contacts of disk A are loaded by its other neighbours (superposition), "
                          "not by transfer through A")
        out["hcp.intense_region_between_primary_chains"] = dict(
            computed=bool(h["inside_outside_ratio"] > 1.3), measure_value=h["inside_outside_ratio"],
            measure="mean peak inside / outside the triangle bounded by the primary chains, chains excluded (> 1.3)",
            note_if_false="the DEM spreads more load outside the primary chains than the photographs show")
        out["hcp.dem_vs_experiment_mean_difference"] = dict(computed=None, reason=MISSING)
        tick()

    if want("hhcp"):
        hh = hhcp_measures(p)
        reading = "geometry 1e read as rows stacked alternately hexagonally and square (see granwave.assembly.hhcp)"
        out["hhcp.wave_speed_vertical"] = dict(computed=hh["speed_vertical"], measure=SPEED_MEASURE + ", vertical",
                                               reason=reading, speeds=hh["speeds"])
        out["hhcp.wave_speed_horizontal"] = dict(computed=hh["speed_horizontal"],
                                                 measure=SPEED_MEASURE + ", horizontal from the most loaded upper row",
                                                 reason=reading, speeds=hh["horizontal_speeds"])
        tick()

    if want("branch"):
        grid = {(t1, t2): branch_measures(p, t1, t2) for t1 in BRANCH_ANGLES for t2 in BRANCH_ANGLES
                if t1 + t2 >= 60}
        table = {str(t1): [round(grid[(t1, t2)]["P2/P1"], 3) for t2 in BRANCH_ANGLES if (t1, t2) in grid]
                 for t1 in BRANCH_ANGLES}
        side = ("" if p.supports else "without side supports the junction disk is pushed sideways by the "
                "inclined branch's reaction; ")
        out["branch.transfer_falls_with_angle"] = dict(
            computed=falls_with_theta2(grid, BRANCH_ANGLES), measure_value=table,
            measure="P2/P1 strictly falls as theta2 goes 30..90, for every theta1 30..90",
            note_if_false=side + "see the sensitivity table")
        z = grid[(90, 30)]["P3/P1"]
        out["branch.zero_at_90"] = dict(computed=bool(z < 0.05), measure="P3/P1 for theta1 = 90, theta2 = 30 (< 0.05)",
                                        measure_value=z, note_if_false=side + "see the sensitivity table")
        rises = rises_with_theta1(grid, BRANCH_ANGLES)
        out["branch.higher_theta1_less_attenuation"] = dict(
            computed=bool(all(rises)), measure="for each theta2, P2/P1 does not fall as theta1 rises 30..90",
            measure_value=rises, note_if_false=side + "see the sensitivity table")
        d15 = branch_measures(p, 60, 15)["duration_2"]
        out["branch.duration_ratio_15_to_75"] = dict(computed=grid[(60, 75)]["duration_2"] / d15,
                                                     measure="contact-load duration on branch 2, theta2 = 75 vs 15, "
                                                             "theta1 = 60")
        worst = max(g["support_ratio"] for g in grid.values())
        out["branch.no_load_at_supports"] = dict(
            computed=bool(worst < 0.05), measure_value=worst,
            measure="largest side-support peak / stem peak P1 over the whole angle grid (< 0.05)",
            **(dict(if_disagrees=("set-up", "the junction held sideways: the inclined branch's reaction pushes "
                                  "it into its supports")) if p.junction_support else dict(
                kind="holds by construction", why="the supports touch only disks that move along their own "
                "chains, since no frame can hold the junction where its branches leave (see "
                "branch.zero_at_90 for what that leaves unbalanced)")))
        results["branch_grid"] = grid
        tick()

    if want("voids") or want("inclusion"):
        one = defect_measures(p, 1)
        three = defect_measures(p, 3)
        for n, m in ((1, one), (3, three)):
            for name, family in (("void", "voids"), ("inclusion", "inclusion")):
                if want(family):        # the figures of the families asked
                    results[f"hcp_{n}_{name}"] = m[name]["result"]
        out["voids.dem_vs_experiment_mean_difference"] = dict(computed=None, reason=MISSING)
        out["inclusion.dem_vs_experiment_mean_difference"] = dict(computed=None, reason=MISSING)
        up, lo = blocking_ratios(one)
        out["inclusion.blocks_column"] = dict(
            computed=blocks(up, lo), measure_value=[up, lo],
            measure="steel disk on the centreline, row 3: its upper contacts' peaks vs the intact block (> 1.2: "
                    "reflection) and its lower contacts' (< 1: little transmitted)")
        out["inclusion.attenuates_more_than_void"] = dict(
            computed=attenuates_more(one["inclusion"], one["void"]),
            measure="summed peaks entering the next centreline disk below the defect (path A-B), inclusion vs "
                    "void, N", measure_value=[one["inclusion"]["below"], one["void"]["below"]])
        up3, lo3 = blocking_ratios(three)
        out["inclusion.series_blocks_column"] = dict(
            computed=blocks(up3, lo3), measure_value=[up3, lo3],
            measure="three steel disks on the centreline, rows 3, 5, 7: the first's upper and lower contacts vs "
                    "the intact block (> 1.2 and < 1)")
        att = three["void"]["below"] / three["intact"]["below"]
        out["voids.series_attenuates_centreline"] = dict(
            computed=bool(att < 1.0), measure_value=att,
            measure="three centreline voids, rows 3, 5, 7: summed peaks entering the centreline disk below the "
                    "series / intact (< 1)")
        near = [one["void"]["near"] / one["intact"]["near"], three["void"]["near"] / three["intact"]["near"]]
        out["voids.elevated_near_void"] = dict(
            computed=bool(near[0] > 1.0), measure_value={"one void": near[0], "three voids": near[1]},
            measure="mean peak of the contacts among the disks around a centreline void (row 3, Paper C Fig. 8) / "
                    "the same contacts intact (> 1); the series of three beside it",
            note_if_false="the DEM sends the load around the void through contacts farther out")
        tick()

    if want("random"):
        rnd = random_measures(p)
        out["random.tangential_loads_noticeable"] = dict(
            computed=bool(rnd["tangential_ratio"] > 0.1), measure_value=rnd["tangential_ratio"],
            measure="largest |Ft| / Fn peak over the loaded contacts (> 5 % of the largest peak) of a 20 % "
                    "polydisperse deposit (> 0.1)",
            if_disagrees=("set-up", "the deposit and its friction: the text describes neither how the random "
                          "packing was made nor a friction coefficient (granwave's is 0.5)"))
        out["random.tangential_loads_noticeable"]["measure_value"] = {
            "tangential ratio": rnd["tangential_ratio"], "fringe-front speed down the deposit": rnd["speed_vertical"]}
        results["random"] = rnd["result"]
        tick()
    for key, cause in CAUSES.items():
        if key in out:
            out[key].setdefault("if_disagrees", cause)
    return out, results


def attenuates_more(case: dict, other: dict) -> bool:
    """Along path A-B (into the centreline disk below the defect) ``case`` lets less load through than ``other``."""
    return bool(case["below"] < other["below"])


def blocking_ratios(m: dict) -> tuple[float, float]:
    """Peaks on the first inclusion's upper and lower contacts over the intact block's (of ``defect_measures``)."""
    return m["inclusion"]["upper"] / m["intact"]["upper"], m["inclusion"]["lower"] / m["intact"]["lower"]


def blocks(upper_ratio: float, lower_ratio: float) -> bool:
    """An inclusion blocks the column: a reflection above it (> 1.2 x intact) and less transmitted below (< 1)."""
    return bool(upper_ratio > 1.2 and lower_ratio < 1.0)


def parameter_table(p: DemParameters) -> dict:
    """The numbers of a parameter set that the report prints, for the human report."""
    return {"K_n": p.normal_stiffness, "K_t": p.tangential_stiffness, "C_n": p.normal_damping,
            "tangential loading": "on" if p.tangential_loading else "off", "global damping": p.global_damping,
            "pulse": f"{p.pulse_shape} {p.pulse_duration * 1e6:.3g} us", "dt": p.dt}


def _within(families, affects):
    if families is None:
        return affects
    return set(families) if affects is None else set(families) & set(affects)


# the figures granwave's calibration on the chain is fitted to: asking one asks for the calibrated set
FITTED_TO = ("chain.wave_speed_steady", "chain.peak_drop_5D")
# asking for the DEM's calibration asks for the frames set too: K_n and C_n from the chain's frames (report.frames)
@dataclass
class GranularFigures:
    """What the granular figures draw: the chain calibration (None when it did not run) and, per parameter set,
    the runs by experiment (results, and the branch grid)."""

    calibration: object
    report: dict
    calibrated: dict


def reproduce(progress=None, reference=None, ids=None, frames: bool = False) -> Part:
    """Every granular figure under the report's set (``computed``), granwave's calibrated set and each
    modelling choice flipped from the report's (``variants``, ``sensitivity``).

    ``ids``: only the experiments of these ids (None: every one).  Every row's value is the report
    set's, so the calibration on the chain runs only for every id or for an id it is fitted to
    (:data:`FITTED_TO`); without it the rows carry no calibrated value, and the part's notes say so.
    """
    families = None if ids is None else {i.split(".")[0] for i in ids}
    dem = families is None or any(set(g) & families for g in GROUPS)
    calibrate = dem and (ids is None or bool(ids & set(FITTED_TO)))
    total = (1 + int(calibrate)) * _steps(families) + int(calibrate) + \
        sum(_steps(_within(families, AFFECTS[k])) for k in SENSITIVITY) + _steps(_within(families, {"chain"}))
    done = [0]

    def tick():
        done[0] += 1
        if progress:
            progress(done[0], total)

    reference = reference or measured_values()
    base, results = figures_of(REPORT, families, tick=tick, reference=reference, ids=ids)
    cal, cal_results = None, {}
    sets = {}
    notes = []
    if calibrate:
        if ids is not None:
            notes.append(f"the calibrated set is fitted to {' and '.join(sorted(ids & set(FITTED_TO)))}: ran its "
                         "calibration on the chain, and the experiments asked under it")
        cal_p, cal = calibrated(*(reference[i] for i in FITTED_TO))
        tick()
        sets["calibrated"], cal_results = figures_of(cal_p, families, tick=tick, reference=reference, ids=ids)
    elif dem:
        notes.append(f"the calibrated set was not run (its calibration on the chain runs for {' or '.join(FITTED_TO)}, "
                     "or with no --only): the rows carry the report set and its sensitivity variants")
    for name, q in SENSITIVITY.items():
        sets[name] = figures_of(q, _within(families, AFFECTS[name]), tick=tick, reference=reference, ids=ids)[0]
    from granwave.report.contact import continuum      # K_n, C_n fitted on two elastic disks (finite elements)
    cont_p = continuum() if dem and _within(families, {"chain"}) else None
    if cont_p is not None:
        sets["continuum"] = figures_of(cont_p, _within(families, {"chain"}), tick=tick, reference=reference,
                                       ids=ids)[0]
    e = HOMALITE_100.youngs_modulus
    k = dynamic_stiffness(e, e, asm.lattices.THICKNESS, ALPHA)
    base["homalite.dynamic_stiffness"] = dict(computed=k, measure=f"eq. 2.10 with the printed alpha = {ALPHA}, "
                                              f"E = {e / 1e9:.3g} "
                                              f"GPa, h = {asm.lattices.THICKNESS * 1e3:.3g} mm")
    hz = sets["Hertz contacts"]
    if not dem:                 # no DEM experiment asked: no variants, no figures
        return Part(base)
    if "chain.wave_speed_initial" in hz:
        base["chain.wave_speed_initial"]["reason"] += (
            f". With Hertz contacts the front goes from {hz['chain.wave_speed_initial']['computed']:.0f} to "
            f"{hz['chain.wave_speed_steady']['computed']:.0f} m/s")
    printed = {}
    rnd = "random.tangential_loads_noticeable"
    if rnd in base and rnd in sets["tangential on"]:
        # identically false under the printed frictionless set: the claim can be tested only with tangential loads
        printed[rnd] = base[rnd]["computed"]
        on = sets["tangential on"][rnd]
        base[rnd].update(computed=on["computed"], measure="scored on the 'tangential on' variant (the printed set "
                         "is frictionless, where the ratio is identically 0): " + base[rnd]["measure"],
                         measure_value={"tangential on": on["measure_value"], "report set": base[rnd]["measure_value"]})
    for key, row in base.items():
        row.setdefault("status", "computed" if row.get("computed") is not None else "not_reproduced")
        row["variants"] = {"report": printed.get(key, row.get("computed"))}
        if calibrate:
            row["variants"]["calibrated"] = sets["calibrated"].get(key, {}).get("computed")
        if cont_p is not None and key in sets["continuum"]:
            row["variants"]["continuum"] = sets["continuum"][key].get("computed")
        row["sensitivity"] = {name: sets[name][key].get("computed") if key in sets[name] else None
                              for name in SENSITIVITY}
    parameter_sets = {"report": parameter_table(REPORT)}
    if calibrate:
        parameter_sets["calibrated"] = parameter_table(cal_p)
    if cont_p is not None:
        parameter_sets["continuum"] = parameter_table(cont_p)
    if frames:                  # issue 27's frames set: only when asked (about half a minute)
        from granwave.report import frames as frames_set
        parameter_sets["frames"], note = frames_set.parameter_set(
            lambda kn, cn: parameter_table(replace(REPORT, normal_stiffness=kn, tangential_stiffness=kn,
                                                   normal_damping=cn)))
        notes.append(note)
    return Part(base, GranularFigures(cal, results, cal_results), figures, parameter_sets, notes)


def figures(info: GranularFigures, folder) -> list:
    """The granular figures of the experiments that ran: calibration, chain histories, peaks on the HCP, defect
    and random blocks, branches."""
    from pathlib import Path

    from granwave.analysis import figures as F
    from granwave.io.figures import save
    from granwave.io.results import plot_histories

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    report, cal = info.report, info.calibrated
    paths = []
    if info.calibration is not None:
        res, chain = cal["chain"]
        pk = waves.peaks_of(res, waves.chain_contacts(chain)) / REPORT.peak
        paths += save({"calibration.png": calibration.plot(info.calibration, peaks=pk)}, folder)
    if "chain" in report:
        res, chain = report["chain"]
        paths.append(folder / "chain_contact_loads.png")
        plot_histories(res, paths[-1], pairs=list(zip(chain[:6], chain[1:7])))
    drawn = {}
    if "hcp" in report:
        drawn["hcp_peaks.png"] = F.peaks_on_assembly(report["hcp"], REPORT.peak,
                                                     title="HCP: peak load / input (DEM, report set)")
    for count in (1, 3):
        for name in ("void", "inclusion"):
            if f"hcp_{count}_{name}" in report:
                drawn[f"hcp_{count}_{name}_peaks.png"] = F.peaks_on_assembly(
                    report[f"hcp_{count}_{name}"], REPORT.peak, title=f"HCP with {count} centreline {name}"
                    f"{'s' if count > 1 else ''}: peak load / input (DEM, report set)")
    if "random" in report:
        drawn["random_peaks.png"] = F.peaks_on_assembly(report["random"], REPORT.peak,
                                                        title="random deposit: peak load / input (DEM, report set)")
    if "branch_grid" in report:
        drawn["branch_angle.png"] = F.branch_curves(report["branch_grid"])
    if "branch_grid" in cal:
        drawn["branch_angle_calibrated.png"] = F.branch_curves(cal["branch_grid"])
    return paths + save(drawn, folder)

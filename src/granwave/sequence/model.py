"""The DEM as a function of the free parameters, sampled at the frame times.

Parameters (SI; each fitted in its own coordinate, :data:`PARAMETERS`):

* contact law, linear (Paper B eqs. 5, 7, 8): ``kn`` (N/m), ``cn`` (N s/m), ``kt_ratio`` (K_t / K_n), ``mu``;
  or Hertz (``contact_models.HertzMaterial``): ``modulus`` (the contact's Young's modulus, Pa), with ``cn``,
  ``kt_ratio``, ``mu``;
* the pulse (``dem.loads.Pulse``, Papers B, C): ``peak`` (N), ``duration`` (s), ``rise`` (the share of the
  duration at which a triangular pulse peaks) and its shape family (:data:`FAMILIES`), on the charge disk or on
  the disks a named wall touches;
* ``t0``: the time of the pulse's start on the frames' clock (s).

The engine is imported inside the functions that run it, so reading frames loads no numba.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from granwave.assembly.core import Assembly
from granwave.dem.loads import Loading, Pulse, Wall
from granwave.sequence.layout import touching

FAMILIES = ("triangular", "half-sine")


@dataclass(frozen=True)
class Parameter:
    """How one parameter is fitted: ``log`` (a positive scale; x = ln(value / scale)) or linear
    (x = value / scale), within bounds ``lo``..``hi`` of the value."""

    unit: str
    log: bool
    scale: float
    lo: float
    hi: float
    floor: float = 0.0           # a linear parameter's size below which it counts as zero (its uncertainty's yardstick)

    def to_x(self, v: float) -> float:
        return float(np.log(v / self.scale)) if self.log else float(v / self.scale)

    def to_value(self, x: float) -> float:
        return float(self.scale * np.exp(x)) if self.log else float(x * self.scale)

    def relative(self, value: float, sigma_x: float) -> float:
        """The uncertainty sigma_x of the coordinate as a share of the value (or of ``floor``, if larger)."""
        if self.log:
            return float(sigma_x)
        return float(sigma_x * self.scale / max(abs(value), self.floor))


PARAMETERS = {
    "kn": Parameter("N/m", True, 1e6, 1e4, 1e10),
    "modulus": Parameter("Pa", True, 1e9, 1e6, 1e12),
    "cn": Parameter("N*s/m", False, 10.0, 0.0, 1e4, 1.0),
    "kt_ratio": Parameter("", False, 1.0, 0.0, 10.0, 0.05),
    "mu": Parameter("", False, 1.0, 0.0, 5.0, 0.05),
    "peak": Parameter("N", True, 1e3, 1e-3, 1e8),
    "duration": Parameter("s", True, 1e-5, 1e-7, 1.0),
    "rise": Parameter("", False, 1.0, 0.02, 0.98, 0.02),
    "t0": Parameter("s", False, 1e-5, -1.0, 1.0, 1e-6),
}
LAW_PARAMETERS = {"linear": ("kn", "cn", "kt_ratio", "mu"), "hertz": ("modulus", "cn", "kt_ratio", "mu")}
PULSE_PARAMETERS = ("peak", "duration", "rise", "t0")
DEFAULTS = {"kn": 6.4e6, "modulus": 4.8e9, "cn": 32.0, "kt_ratio": 0.0, "mu": 0.5, "peak": 1000.0,
            "duration": 60e-6, "rise": 0.5, "t0": 0.0}          # the report's set (Paper B p. 482)


@dataclass(frozen=True)
class Spec:
    """What is fitted: the law (``linear`` or ``hertz``), the ``free`` parameters, the values of all
    (``values``: the start of the free ones, the value of the fixed), the pulse's shape family, and where it
    acts: ``load_on`` (disk ids) along ``direction``."""

    law: str = "linear"
    free: tuple[str, ...] = ("kn", "cn", "peak")
    values: dict = field(default_factory=dict)
    shape: str = "triangular"
    load_on: tuple[int, ...] = ()
    direction: tuple[float, float] = (0.0, -1.0)

    def __post_init__(self):
        if self.law not in LAW_PARAMETERS:
            raise ValueError(f"--law {self.law!r}: use linear or hertz")
        if self.shape not in FAMILIES:
            raise ValueError(f"--shape {self.shape!r}: use {' or '.join(FAMILIES)} (or auto, to fit both)")
        allowed = LAW_PARAMETERS[self.law] + PULSE_PARAMETERS
        for name in self.free:
            if name not in allowed:
                raise ValueError(f"--free {name!r}: the {self.law} law's free parameters are "
                                 f"{', '.join(allowed)}")
        if len(set(self.free)) != len(self.free):
            raise ValueError("--free names a parameter twice; name each once")
        if not self.free:
            raise ValueError("--free: name at least one parameter to fit")
        vals = dict(DEFAULTS) | dict(self.values)
        for name, v in vals.items():
            p = PARAMETERS.get(name)
            if p is None:
                raise ValueError(f"parameter {name!r} is not known; known: {', '.join(PARAMETERS)}")
            if not (np.isfinite(v) and p.lo <= v <= p.hi) or (p.log and not v > 0):
                raise ValueError(f"--start {name}={v!r}: give a value in [{p.lo:g}, {p.hi:g}] {p.unit}")
        if "rise" in self.free and self.shape != "triangular":
            raise ValueError("--free rise: only the triangular pulse has a rise; drop rise or use --shape triangular")
        object.__setattr__(self, "values", vals)

    def x0(self) -> np.ndarray:
        return np.array([PARAMETERS[n].to_x(self.values[n]) for n in self.free])

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lo = [PARAMETERS[n].to_x(max(PARAMETERS[n].lo, 1e-300)) if PARAMETERS[n].log else PARAMETERS[n].to_x(
            PARAMETERS[n].lo) for n in self.free]
        hi = [PARAMETERS[n].to_x(PARAMETERS[n].hi) for n in self.free]
        return np.array(lo), np.array(hi)

    def at(self, x) -> dict:
        """All parameter values with the free ones at coordinates ``x``."""
        out = dict(self.values)
        for n, xi in zip(self.free, np.asarray(x, float)):
            out[n] = PARAMETERS[n].to_value(xi)
        return out

    def with_values(self, values: dict) -> "Spec":
        return replace(self, values=dict(self.values) | dict(values))


@dataclass(frozen=True)
class ContactRef:
    """A contact the frames can show: disks ``i`` and ``j`` (assembly indices), or, where ``j`` < 0, disk ``i``
    with wall ``-1 - j``; ``kind`` is ``disk``, ``wall`` or ``load`` (the pulse's point on disk ``i``)."""

    kind: str
    i: int
    j: int
    angle_i: float               # direction of the contact seen from disk i (radians, y up)
    angle_j: float = np.nan


def _to_wall(pos: np.ndarray, wall: Wall) -> np.ndarray:
    """(n, 2) vectors from the disk centres ``pos`` to their nearest points of the wall segment."""
    a, b = np.asarray(wall.a, float), np.asarray(wall.b, float)
    t = np.clip(((pos - a) @ (b - a)) / ((b - a) @ (b - a)), 0, 1)
    return a + t[:, None] * (b - a) - pos


def _on_wall(d: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The disks whose rim is at the wall, within 15 % of their radius."""
    return np.flatnonzero(np.abs(np.hypot(*d.T) - r) <= 0.15 * r)


def contacts_of(assembly: Assembly, loading: Loading) -> list[ContactRef]:
    """The assembly's touching pairs, its disks against the walls, and every pulse's point of action."""
    pos, r = assembly.positions, assembly.radii
    out = []
    for i, j in touching(pos, r):
        d = pos[j] - pos[i]
        out.append(ContactRef("disk", int(i), int(j), float(np.arctan2(d[1], d[0])), float(np.arctan2(-d[1], -d[0]))))
    for w, wall in enumerate(loading.walls):
        d = _to_wall(pos, wall)
        for i in _on_wall(d, r):
            out.append(ContactRef("wall", int(i), -1 - w, float(np.arctan2(d[i, 1], d[i, 0]))))
    for p in loading.pulses:
        u = np.asarray(p.direction, float)
        for i in assembly.index_of(p.disks):
            out.append(ContactRef("load", int(i), -1 - len(loading.walls), float(np.arctan2(-u[1], -u[0]))))
    return out


def wall_named(assembly: Assembly, walls: list[Wall], name: str) -> tuple[list[int], tuple[float, float]]:
    """The disks touching wall ``name`` (its index in the scenario's [[wall]] list) and its inward normal: where
    a pulse on that wall enters the assembly."""
    if not walls:
        raise ValueError(f"--load-on wall:{name}: the scenario has no walls; load a disk (a tag or ids) instead")
    try:
        w = walls[int(name)]
    except (ValueError, IndexError):
        raise ValueError(f"--load-on wall:{name}: the scenario has {len(walls)} walls; name one by its index "
                         f"0..{len(walls) - 1}") from None
    d = -_to_wall(assembly.positions, w)          # from the wall to the centres: inward
    on = _on_wall(d, assembly.radii)
    if not on.size:
        raise ValueError(f"--load-on wall:{name}: no disk touches wall {name}; name the wall the charge acts through")
    n = d[on].mean(axis=0)
    return [int(assembly.ids[i]) for i in on], tuple(n / np.hypot(*n))


class Model:
    """The DEM of one assembly under the spec's pulse, run for the frames: ``forces(values)`` gives every
    contact's normal force (N) at the frame times (:func:`contacts_of`, the pulse's own force included)."""

    def __init__(self, assembly: Assembly, spec: Spec, times, walls=(), fixed=(), dt: float | None = None):
        self.assembly = assembly
        self.spec = spec
        self.times = np.asarray(times, float)
        self.walls = list(walls)
        self.fixed = list(fixed)
        if not spec.load_on:
            raise ValueError("load: name the disks the pulse acts on (the charge disk, or --load-on)")
        self.contacts = contacts_of(assembly, self.loading(spec.values))
        self.runs = 0
        self.dt = dt if dt is not None else self._dt(spec.values)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The spec's bounds, a pulse kept at least ten of this model's steps long (the engine refuses a pulse
        it would step over)."""
        lo, hi = self.spec.bounds()
        if "duration" in self.spec.free:
            i = self.spec.free.index("duration")
            lo[i] = max(lo[i], PARAMETERS["duration"].to_x(10 * self.dt))
        return lo, hi

    def law(self, v: dict):
        from granwave.dem import ContactLaw

        common = dict(normal_damping=v["cn"], tangential_stiffness_ratio=v["kt_ratio"], friction=v["mu"])
        if self.spec.law == "hertz":
            m = self.assembly.materials[self.assembly.material[0]]
            return ContactLaw(kind="hertz", normal="hertz/material", youngs_modulus=v["modulus"],
                              poisson_ratio=m.poisson_ratio, **common)
        return ContactLaw(kind="linear", normal_stiffness=v["kn"], **common)

    def loading(self, v: dict, start: float = 0.0) -> Loading:
        rise = v["rise"] * v["duration"] if self.spec.shape == "triangular" else None
        pulse = Pulse(list(self.spec.load_on), v["peak"], v["duration"], direction=self.spec.direction,
                      shape=self.spec.shape, rise=rise, start=v["t0"] - start)
        return Loading(pulses=[pulse], walls=self.walls, fixed=self.fixed)

    def _dt(self, v: dict) -> float:
        """A fifth of the critical step at ten times the start's stiffness: one step for every evaluation of a
        fit (a step that changed with the parameters would put its own jumps into the finite differences)."""
        from granwave.dem import Simulation

        stiff = dict(v) | {"kn": 10 * v["kn"], "modulus": 10 * v["modulus"]}
        sim = Simulation(self.assembly, self.law(stiff), self.loading(v), dt=None)
        return 0.2 * sim.dt_critical

    def run(self, v: dict):
        """The DEM run of these values from the earlier of the pulse's start and the first frame to the last
        frame; returns (result, the clock offset: frame time = run time + offset)."""
        from granwave.dem import Simulation, UnstableTimeStep

        start = min(v["t0"], 0.0, float(self.times[0]))
        try:
            sim = Simulation(self.assembly, self.law(v), self.loading(v, start), dt=self.dt)
        except UnstableTimeStep:          # a fit went ten times stiffer than its start: a step for these values
            self.dt = self._dt(v)
            sim = Simulation(self.assembly, self.law(v), self.loading(v, start), dt=self.dt)
        sim.record_contacts(stride=1)
        sim.record_disks(stride=max(1, int(round(1e-6 / self.dt))))
        sim.run(duration=float(self.times[-1] - start) + 2 * self.dt)
        self.runs += 1
        return sim.result(), start

    def forces(self, v: dict, times=None, result=None) -> np.ndarray:
        """(frame, contact) normal forces at ``times`` (default: the frames')."""
        res, start = self.run(v) if result is None else result
        return sample(res, start, self.assembly, self.contacts, self.loading(v, start),
                      self.times if times is None else np.asarray(times, float))


def sample(res, start: float, assembly: Assembly, contacts: list[ContactRef], loading: Loading, times) -> np.ndarray:
    """(time, contact) normal forces of a result at frame ``times``, interpolated between its samples (a contact
    not recorded carries none; a pulse's force is its amplitude)."""
    t = np.asarray(times, float) - start
    rt = res.contact_time
    ids = assembly.ids
    where = {tuple(p): k for k, p in enumerate(np.asarray(res.contact_pairs).tolist())}
    walls = {tuple(p): k for k, p in enumerate(np.asarray(res.wall_contact_pairs).tolist())}
    out = np.zeros((t.size, len(contacts)))
    for c, ref in enumerate(contacts):
        if ref.kind == "load":
            out[:, c] = [sum(p.amplitude(s) for p in loading.pulses) for s in t]
            continue
        if ref.kind == "disk":
            a, b = int(ids[ref.i]), int(ids[ref.j])
            k = where.get((a, b), where.get((b, a)))
            hist = None if k is None else res.contact_normal[:, k]
        else:
            k = walls.get((int(ids[ref.i]), -1 - ref.j))
            hist = None if k is None else res.wall_contact_normal[:, k]
        if hist is not None:
            out[:, c] = np.interp(t, rt, np.maximum(hist, 0.0))
    return out

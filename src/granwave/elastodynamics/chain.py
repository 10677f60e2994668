"""A column of elastic disks in contact under the report's pulse, and the DEM contact laws fitted to it.

The report's chain (Papers B, C, E): 25.4 mm Homalite 100 disks, 6.35 mm
thick, a 60 us triangular pulse down on the top disk.  Here each disk is a
plane-stress body, meshed finely at its contacts; the pulse is a pressure on a
patch at the top disk's top (its resultant the pulse's force).  Each contact's
force history F(t) and the approach delta(t) of the two disks' centres of mass
give the DEM's laws by least squares (:func:`fit_linear`, :func:`fit_hertz`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave.elastodynamics import boundaries, bodies, contact, integrate, loads, model
from granwave.materials import HOMALITE_100, Material

DIAMETER = 25.4e-3
THICKNESS = 6.35e-3


def run_chain(n: int = 5, t_end: float = 200e-6, peak: float = 1000.0, duration: float = 60e-6,
              shape: str = "triangular", size: float = 2e-3, fine: float = 0.25e-3, patch: float = 2e-3,
              diameter: float = DIAMETER, thickness: float = THICKNESS, material: Material = HOMALITE_100,
              friction: float = 0.0, frame_times=(), probe_points=None, every: int = 5,
              dt: float | None = None) -> integrate.Run:
    """March a chain of ``n`` disks (disk0 on top, centre (0, 0); disk i at (0, -i D)) under a ``peak`` N pulse.

    Contacts are named "disk{i}/disk{i+1}"; histories every ``every`` steps; ``frame_times`` (s) keep the
    displacements for :meth:`Run.stress_at`.  Elements: ``size`` in the disks, ``fine`` at the contacts and the
    charge patch (``patch`` m wide).
    """
    if not (np.isfinite(peak) and peak > 0):
        raise ValueError(f"peak = {peak!r}: give a positive peak force in N")
    bs = bodies.chain(n, diameter, material, thickness, size, fine)
    m = model.assemble(bs)
    load = loads.edge_patch(m, "disk0", (0.0, diameter / 2), patch, peak, loads.Pulse(shape, duration))
    pairs = [contact.Pair(f"disk{i}", f"disk{i + 1}", friction=friction, reach=0.15 * diameter)
             for i in range(int(n) - 1)]
    return integrate.march(m, boundaries.supports(m), [load], t_end, pairs, dt=dt, frame_times=frame_times,
                           probe_points=probe_points, every=every)


def approach(run: integrate.Run, upper: str, lower: str) -> np.ndarray:
    """delta(t) (m): how much the centres of mass of ``upper`` and ``lower`` (above it) have come together."""
    return run.body_motion[lower][:, 1] - run.body_motion[upper][:, 1]


@dataclass(frozen=True)
class LawFit:
    """A DEM law fitted to a contact's history: F = K delta + C delta' (linear) or F = K delta^1.5 (Hertz variant)."""

    kind: str
    stiffness: float            # N/m (linear) or N/m^1.5 (Hertz)
    damping: float              # N s/m (linear; 0 for the Hertz variant)
    rms: float                  # N, the fit's RMS residual over the contact's loaded samples
    peak: float                 # N, the contact's peak force


def _loaded(force: np.ndarray, floor: float = 0.02) -> np.ndarray:
    return force > floor * force.max()


def fit_linear(time: np.ndarray, force: np.ndarray, delta: np.ndarray) -> LawFit:
    """K_n and C_n of the DEM's linear law (Paper C eq. 2.8) by least squares on the samples carrying force."""
    if force.max() <= 0:
        raise ValueError("force: the contact never carried a force; run longer or load harder")
    rate = np.gradient(delta, time)
    on = _loaded(force)
    a = np.stack([delta[on], rate[on]], axis=1)
    (k, c), *_ = np.linalg.lstsq(a, force[on], rcond=None)
    res = force[on] - a @ (k, c)
    return LawFit("linear", float(k), float(c), float(np.sqrt(np.mean(res ** 2))), float(force.max()))


def fit_hertz(time: np.ndarray, force: np.ndarray, delta: np.ndarray) -> LawFit:
    """K of F = K delta^1.5 (the DEM's Hertz variant) by least squares on the samples carrying force."""
    if force.max() <= 0:
        raise ValueError("force: the contact never carried a force; run longer or load harder")
    on = _loaded(force) & (delta > 0)
    x = delta[on] ** 1.5
    k = float(x @ force[on] / (x @ x))
    return LawFit("hertz", k, 0.0, float(np.sqrt(np.mean((force[on] - k * x) ** 2))), float(force.max()))


def contact_duration(time: np.ndarray, force: np.ndarray, floor: float = 0.02) -> float:
    """The time the force stays above ``floor`` x its peak (s), from its first to its last such sample."""
    on = np.flatnonzero(force > floor * force.max())
    return float(time[on[-1]] - time[on[0]]) if on.size else 0.0


def peak_arrivals(run: integrate.Run) -> tuple[np.ndarray, np.ndarray]:
    """(peak force N, its time s) of each contact, down the chain."""
    names = list(run.contact)
    f = np.array([run.contact[k]["normal"].max() for k in names])
    t = np.array([run.time[run.contact[k]["normal"].argmax()] for k in names])
    return f, t


def wave_speed(run: integrate.Run, diameter: float = DIAMETER) -> float:
    """The chain's speed by peak arrival: one diameter per contact, least squares over the contacts (m/s)."""
    _, t = peak_arrivals(run)
    if t.size < 2:
        raise ValueError("run: a wave speed needs a chain of at least 3 disks (2 contacts)")
    return float(diameter / np.polyfit(np.arange(t.size), t, 1)[0])

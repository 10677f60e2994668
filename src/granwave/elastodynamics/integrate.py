"""Central differences with dashpots and contact: the march of the bodies from rest.

    v_{n+1/2} = [(M - dt C / 2) v_{n-1/2} + dt (f_n - K u_n)] / (M + dt C / 2)
    u*_{n+1} = u_n + dt v_{n+1/2},  then the contact correction (``contact.correct``)

C the diagonal dashpots (exact for them: their force is taken at the mean of
the two half-step velocities).  The energy E_{n+1/2} = 1/2 v_{n+1/2} M v_{n+1/2}
+ 1/2 u_n K u_{n+1} is what the scheme conserves exactly without loads,
dashpots and contact; the run books the work of the loads and of the contact
forces and the dashpots' loss beside it, so E = W_loads + W_contact - D to
round-off, and W_contact is the contact's (small) loss.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwave.elastodynamics import contact as ct
from granwave.elastodynamics import probes
from granwave.elastodynamics.boundaries import Supports
from granwave.elastodynamics.model import SAFETY, Model


@dataclass
class Run:
    """A march: contact histories per pair, displacements at the frame times, probe stress histories, energies."""

    model: Model
    supports: Supports
    dt: float
    time: np.ndarray                                   # s, every ``every`` steps
    contact: dict = field(default_factory=dict)        # pair name -> {"normal", "tangential", "length"} (N, N, m)
    frame_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    frame_u: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    frame_pressure: list = field(default_factory=list)  # per frame: pair name -> (positions (2, k) m, pressure Pa)
    probe_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    probe_stress: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3)))   # (time, point, sxx/syy/sxy) Pa
    probe_displacement: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 2)))  # (time, point, ux/uy) m
    energy: dict = field(default_factory=dict)         # "total", "work", "contact_work", "dashpots" (J) at ``time``
    body_motion: dict = field(default_factory=dict)    # body name -> centre-of-mass displacement (time, 2) m
    peak: np.ndarray = field(default_factory=lambda: np.zeros(0))   # running maximum of march's ``watch(u)``

    def frame_index(self, times) -> np.ndarray:
        t = np.atleast_1d(np.asarray(times, float))
        if self.frame_times.size == 0:
            raise ValueError("times: this run kept no frames; pass frame_times to march()")
        i = np.abs(t[:, None] - self.frame_times[None, :]).argmin(axis=1)
        far = np.abs(self.frame_times[i] - t) > 0.5 * self.dt * (1 + 1e-9)
        if np.any(far):
            raise ValueError(f"times: {t[far][0] * 1e6:.4g} us is not a kept frame; keep it by passing it in "
                             f"frame_times (kept: {np.round(self.frame_times * 1e6, 3).tolist()} us)")
        return i

    def stress_at(self, points, times) -> np.ndarray:
        """Recovered stress (len(times), len(points), 3): sxx, syy, sxy in Pa at points (x, y) m and kept frame
        times s (compression negative)."""
        ops = probes.stress_operator(self.model, points)
        u = self.frame_u[self.frame_index(times)]
        return np.stack([(op @ u.T).T for op in ops], axis=-1)

    def element_stress(self, times) -> np.ndarray:
        """Element stresses (len(times), 3, n_elements) in Pa at kept frame times."""
        return np.stack([self.model.stress(self.frame_u[i]) for i in self.frame_index(times)])


class Diverged(ValueError):
    """The motion left double precision (``time``: when it was seen, s): the loads are too large for the run."""

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time


def _dot(a: np.ndarray, b: np.ndarray) -> float:
    """a . b without BLAS: a threaded BLAS waits on its threads at every step on a loaded machine."""
    return float(np.einsum("i,i->", a, b))


def pair_name(pair: ct.Pair) -> str:
    return f"{pair.slave}/{pair.master}"


def check_step(model: Model, supports: Supports, dt: float | None) -> float:
    crit = model.critical_step(supports.free)
    if dt is None:
        return SAFETY * crit
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: give a positive time step in s, or None for {SAFETY} x the critical step")
    if dt > crit:
        raise ValueError(f"dt = {dt:.4g} s exceeds the critical time step {crit:.4g} s of this mesh: "
                         f"use dt <= {crit:.4g} s")
    return float(dt)


def march(model: Model, supports: Supports, loads, t_end: float, pairs=(), dt: float | None = None,
          frame_times=(), probe_points=None, every: int = 1, progress=None, watch=None, watch_every: int = 1) -> Run:
    """March from rest to ``t_end`` s under ``loads`` with contact ``pairs``; histories every ``every`` steps.

    ``watch(u)``: an array computed from the displacements (fringe orders on some elements, say) whose running
    maximum is kept in ``Run.peak``, sampled every ``watch_every`` steps from step 0.  ``progress(done, total)`` is
    called every 500 steps.  A motion that leaves double precision raises :class:`Diverged` in one line."""
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r}: give a positive duration in s")
    for name, n in (("every", every), ("watch_every", watch_every)):
        if int(n) != n or n < 1:
            raise ValueError(f"{name} = {n!r}: give a whole number of steps >= 1")
    dt = check_step(model, supports, dt)
    steps = int(np.ceil(t_end / dt))
    frame_times = np.asarray(frame_times, float)
    if np.any((frame_times < 0) | (frame_times > steps * dt)):
        raise ValueError(f"frame_times: keep them within 0 .. t_end = {t_end} s")
    frame_steps = np.rint(frame_times / dt).astype(int)
    surfaces = [ct.surface(model, p) for p in pairs]
    names = [pair_name(p) for p in pairs]
    ops = probes.stress_operator(model, probe_points) if probe_points is not None else None
    uops = probes.displacement_operator(model, probe_points) if probe_points is not None else None
    m, c, free = model.mass, supports.damping, supports.free
    minv = np.where(free, 1.0 / m, 0.0)
    lo = np.where(free, (m - 0.5 * dt * c) / (m + 0.5 * dt * c), 0.0)
    hi = np.where(free, dt / (m + 0.5 * dt * c), 0.0)
    K = model.K
    n = model.n_dofs
    X = model.p
    u = np.zeros(n)
    v = np.zeros(n)
    u_prev = np.zeros(n)
    bodies = [(b.name, slice(2 * model.first_node[i], 2 * model.first_node[i + 1])) for i, b in enumerate(model.bodies)]
    n_rec = steps // every + 1
    hist = {nm: np.zeros((n_rec, 3)) for nm in names}
    energy = {k: np.zeros(n_rec) for k in ("total", "work", "contact_work", "dashpots")}
    motion = {nm: np.zeros((n_rec, 2)) for nm, _ in bodies}
    probe = np.zeros((n_rec, 0 if ops is None else ops[0].shape[0], 3))
    probe_u = np.zeros((n_rec, probe.shape[1], 2))
    frame_u = np.zeros((frame_times.size, n))
    frame_p: list = [None] * frame_times.size
    work = cwork = loss = 0.0
    last = [ct.NONE for _ in surfaces]
    sdofs = [s.dofs for s in surfaces]
    Xs = [X[:, s.nodes] for s in surfaces]
    ku = K @ u
    damped = bool(np.any(c))
    peak = None if watch is None else np.array(watch(u), float)
    with np.errstate(over="ignore", invalid="ignore"):      # an overflow is caught below, in one line
        for k in range(steps + 1):
            t = k * dt
            for j in np.flatnonzero(frame_steps == k):
                frame_u[j] = u
                frame_p[j] = {nm: ct.pressure(s, st, X + u.reshape(-1, 2).T)
                              for nm, s, st in zip(names, surfaces, last)}
            f = np.zeros(n)
            for ld in loads:
                f[ld.dofs] += ld.pulse(t) * ld.values
            v_new = lo * v + hi * (f - ku)
            if damped:
                damp = c * 0.5 * (v + v_new)               # the dashpots' force at step n (before the contact)
            du = dt * v_new
            u_new = u + du
            if surfaces:
                fc = np.zeros(n)
            for i, (s, dofs) in enumerate(zip(surfaces, sdofs)):
                st, corr = ct.correct(s, (Xs[i] + u_new[dofs].reshape(-1, 2).T), du[dofs], minv[dofs], dt)
                last[i] = st
                if corr is not None:
                    u_new[dofs] += corr
                    v_new[dofs] += corr / dt
                    fc[dofs] += m[dofs] * corr / (dt * dt)
            half = 0.5 * (u_new - u_prev)
            work += _dot(f, half)
            # without contact or dashpots their books stay 0.0: their dot products are skipped, not changed
            if surfaces:
                cwork += _dot(fc, half)
            if damped:
                loss += dt * _dot(damp, 0.5 * (v + v_new))
            ku_new = K @ u_new
            if peak is not None and k % watch_every == 0 and k:
                np.maximum(peak, watch(u), out=peak)
            if k % every == 0:
                r = k // every
                for nm, s, st in zip(names, surfaces, last):
                    hist[nm][r] = ct.summary(s, st)
                energy["total"][r] = 0.5 * _dot(v_new, m * v_new) + 0.5 * _dot(u, ku_new)
                energy["work"][r], energy["contact_work"][r], energy["dashpots"][r] = work, cwork, loss
                for nm, sl in bodies:
                    mm = m[sl].reshape(-1, 2)
                    motion[nm][r] = (mm * u[sl].reshape(-1, 2)).sum(axis=0) / mm.sum(axis=0)
                if ops is not None:
                    probe[r] = np.stack([op @ u for op in ops], axis=-1)
                    probe_u[r] = np.stack([op @ u for op in uops], axis=-1)
            if k % 500 == 0:
                if not np.all(np.isfinite(u_new)):
                    raise _diverged(t, dt)
                if progress:
                    progress(k, steps)
            u_prev, u, v, ku = u, u_new, v_new, ku_new
    if not np.all(np.isfinite(u)):
        raise _diverged(steps * dt, dt)
    time = np.arange(n_rec) * every * dt
    contact = {nm: {"normal": h[:, 0], "tangential": h[:, 1], "length": h[:, 2]} for nm, h in hist.items()}
    return Run(model, supports, dt, time, contact, frame_steps * dt, frame_u, frame_p,
               np.zeros((0, 2)) if probe_points is None else np.atleast_2d(np.asarray(probe_points, float)),
               probe, probe_u, energy, motion, np.zeros(0) if peak is None else peak)


def _diverged(t: float, dt: float) -> Diverged:
    return Diverged(f"the bodies' motion left double precision by t = {t * 1e6:.4g} us with dt = {dt:.4g} s: "
                    "give smaller loads", t)

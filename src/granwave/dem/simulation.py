"""The distinct element simulation: one object holding the state, with loads and recorders attached."""

from __future__ import annotations

import time

import numba
import numpy as np

from granwave.assembly.core import Assembly
from granwave.dem import kernels as K
from granwave.dem import loop as L
from granwave.dem import threads
from granwave.dem.recorders import (ContactRecorder, DiskRecorder, EnergyRecorder, PeakRecorder, Recorder,
                                     WallContactRecorder)
from granwave.dem.contact import ContactLaw
from granwave.dem.loads import Loading
from granwave.errors import GranwaveError
from granwave.materials import get as get_material
from granwave.results import SimulationResult


class UnstableTimeStep(GranwaveError):
    """The requested time step exceeds the critical one."""


class Overflow(GranwaveError):
    """The motion left double precision: loads or stiffnesses of no real experiment."""


MAX_INITIAL_OVERLAP = 0.01      # initial overlap allowed, as a fraction of the smaller radius
CHECKPOINT_FORMAT = 1           # version of the npz checkpoint layout


def set_threads(n: int) -> None:
    """Number of threads the kernels use (results do not depend on it); overrides the choice by size."""
    threads.set_threads(n)


def _peak_table(m: int) -> np.ndarray:
    """(peak normal force, time of peak) of m contacts, stored by column so the kernel reads each contiguously."""
    return np.zeros((2, m)).T


class Simulation:
    """Explicit DEM of a 2D disk assembly (Paper B; Paper C section 2).

    >>> sim = Simulation(assembly, ContactLaw(normal_stiffness=6.4e6, normal_damping=32), loading, dt=2e-6)
    >>> sim.record_contacts(stride=1); sim.run(duration=300e-6); result = sim.result()
    """

    def __init__(self, assembly: Assembly, contact: ContactLaw, loading: Loading | None = None,
                 dt: float | None = None, skin: float | None = None, safety: float = 0.5):
        self.assembly = assembly
        self.contact = contact
        self.loading = loading or Loading()
        a = assembly
        self._sc = np.zeros(L.N_SCALARS)     # time, travel, work of loads, dissipation, first-step flag
        self._ic = np.zeros(L.N_INTS, np.int64)
        self._sc[L.S_FIRST] = 1.0
        self.global_damping = float(contact.global_damping)
        self.peak_rec = PeakRecorder()
        self._tuner = None          # threads.Tuner of the parallel path, made at its first step
        self.recorders: list[Recorder] = []
        # spatial sort (cells of one diameter, row-major) for cache locality
        cell = 2.0 * a.radii.max()
        cxy = np.floor((a.positions - a.positions.min(axis=0)) / cell).astype(np.int64)
        key = cxy[:, 1] * (cxy[:, 0].max() + 1) + cxy[:, 0]
        self.order = np.argsort(key, kind="stable")           # internal -> user index
        self.rank = np.empty_like(self.order)
        self.rank[self.order] = np.arange(a.n)                  # user index -> internal
        o = self.order
        # one cache line per disk: x, y, vx, vy, spin, R, 1/m, 1/I; pos, vel and omega are views of it
        self.state = np.zeros((a.n, 8))
        self._state_flat = self.state.reshape(-1)       # the kernels' view
        self.pos = self.state[:, 0:2]
        self.vel = self.state[:, 2:4]
        self.omega = self.state[:, 4]
        self.pos[:] = a.positions[o]
        self.state[:, 5] = a.radii[o]
        self.radius = np.ascontiguousarray(a.radii[o])
        self.ids = a.ids[o]
        materials = list(a.materials)
        wall_mat = []
        for w in self.loading.walls:
            names = [m.name for m in materials]
            if w.material not in names:
                materials.append(get_material(w.material))
                names.append(w.material)
            wall_mat.append(names.index(w.material))
        self.materials = materials
        self.material = np.ascontiguousarray(a.material[o])
        self.one_material = K.one_material(self.material)
        thick = np.array([a.thickness[a.material == m].min() if np.any(a.material == m) else a.thickness.min()
                          for m in range(len(materials))])
        self.pair_params = contact.pair_table(materials, thick)
        self.law = contact.law_code
        self._ic[L.I_LAW:L.I_LAW + 3] = self.law
        with np.errstate(over="ignore"):       # refused just below
            mass = a.masses()[o]
            inertia = a.inertias()[o]
        bad = ~(np.isfinite(mass) & (mass > 0) & np.isfinite(inertia))   # positions: checked by Assembly
        if np.any(bad):
            k = int(np.argmax(bad))       # radii of 1e300 m square to an infinite mass
            raise GranwaveError(
                f"assembly: disk {self.ids[k]} (radius {self.radius[k]:.4g} m at {self.pos[k].tolist()} m) has "
                f"mass {mass[k]:.4g} kg, not a finite positive number; give the diameter and thickness in "
                "metres of a real disk, e.g. diameter = '12.7 mm'", "assembly")
        self.mass = mass
        fixed = np.zeros(a.n, bool)
        if self.loading.fixed:
            fixed[self.rank[a.index_of(self.loading.fixed)]] = True
        self.fixed = fixed
        self.inv_mass = np.where(fixed, 0.0, 1.0 / mass)
        self.inv_inertia = np.where(fixed, 0.0, 1.0 / inertia)
        self.state[:, 6] = self.inv_mass
        self.state[:, 7] = self.inv_inertia
        self.theta = np.zeros(a.n)
        self._vel_full, self._omega_full = np.zeros((a.n, 2)), np.zeros(a.n)   # the loop's scratch
        # external loads: static part plus the pulses, rewritten each step
        g = np.asarray(self.loading.gravity, float)
        self.fext_static = np.where(fixed[:, None], 0.0, mass[:, None] * g[None, :])
        for s in self.loading.static:
            idx = self.rank[a.index_of(s.disks)]
            self.fext_static[idx] += np.asarray(s.force, float)
        self.pulse_idx = [self.rank[a.index_of(p.disks)] for p in self.loading.pulses]
        self._pulses = self._pulse_arrays(self.loading.pulses, self.pulse_idx)
        self.fext = self.fext_static.copy()
        self.has_ext = bool(self.loading.pulses) or bool(np.any(self.fext_static))
        # walls
        nw = len(self.loading.walls)
        self.wall_a = np.array([w.a for w in self.loading.walls], float).reshape(nw, 2)
        self.wall_b = np.array([w.b for w in self.loading.walls], float).reshape(nw, 2)
        self.wall_mat = np.array(wall_mat, np.int64)
        self.skin = 0.25 * self.radius.min() if skin is None else float(skin)
        if not self.skin > 0:
            raise GranwaveError(f"skin = {skin!r} must be > 0 (m)", "skin")
        self.cell_size = 2.0 * self.radius.max() + self.skin
        self._empty_pairs()
        # a small assembly's first list on one thread, as its loop: no parallel region to wait on
        with threads.using(threads.threads_for(self.pos.shape[0])):
            self._rebuild()
        self._check_physics()
        self.dt_critical = self.critical_time_step()
        if dt is None:
            if not np.isfinite(self.dt_critical):
                raise GranwaveError("dt: nothing bounds the time step of this assembly (every disk is fixed, or no "
                                    "contact is stiff), so there is no critical step to take a fraction of; give dt, "
                                    "e.g. '1 us'", "dt")
            dt = safety * self.dt_critical
        if not (np.isfinite(dt) and dt > 0):
            raise GranwaveError(f"dt = {dt!r} must be a positive time step in s", "dt")
        if dt > self.dt_critical:
            raise UnstableTimeStep(
                f"dt = {dt:.4g} s is unstable: the critical time step of this assembly is "
                f"{self.dt_critical:.4g} s (stiffest contact, lightest disk); use dt <= {self.dt_critical:.4g} s", "dt")
        self.dt = float(dt)
        self._check_pulses()
        self._mid = False                  # a step half done: the loop left it for a list rebuild
        self._checkpoints = (0, {})       # pieces written, and each recorder's samples in them
        self._evaluate(0.0)

    # ------------------------------------------------------------- neighbour list
    def _empty_pairs(self):
        n = self.pos.shape[0]
        self.row_ptr = np.zeros(n + 1, np.int64)
        self.ci = np.zeros(0, np.int32)
        self.cj = np.zeros(0, np.int32)
        self.ft_spring = np.zeros(0)
        self.peak = _peak_table(0)

    def _rebuild(self):
        row_ptr, ci, cj = K.build_pairs(self.state, self.radius, self.skin, self.cell_size)
        m = ci.shape[0]
        ft = np.zeros((1, m))
        peak = _peak_table(m)
        matched = np.zeros(self.ci.shape[0], np.bool_)
        K.merge_history(self.row_ptr, self.cj, self.ft_spring.reshape(1, -1), row_ptr, cj, ft, matched)
        matched[:] = False
        K.merge_history(self.row_ptr, self.cj, self.peak.T, row_ptr, cj, peak.T, matched)
        if self.ci.size:
            for k in np.nonzero(~matched & (self.peak[:, 0] > 0))[0]:
                self.peak_rec.retire(self.pair_key(self.ci[k], self.cj[k]), self.peak[k])
        self.row_ptr, self.ci, self.cj = row_ptr, ci, cj
        self.ft_spring = ft.reshape(-1)
        self.peak = peak
        self.force = np.zeros((self.pos.shape[0], 4))    # Fx, Fy, torque, pad: a disk in 32 bytes
        self.pair_keys = ci.astype(np.int64) * self.pos.shape[0] + cj
        self.stripe = int((cj - ci).max()) + 1 if m else max(1, self.pos.shape[0])
        self.travel = 0.0          # bound on any disk's displacement since this rebuild
        cand_d, cand_w = K.wall_candidates(self.state, self.radius, self.wall_a, self.wall_b, self.skin)
        old = getattr(self, "wall_state", None)
        hist = np.zeros(cand_d.size)
        wpeak = np.zeros((cand_d.size, 2))
        if old is not None:
            lookup = {(d, w): k for k, (d, w) in enumerate(zip(old[0], old[1]))}
            for k, key in enumerate(zip(cand_d, cand_w)):
                if key in lookup:
                    k_old = lookup.pop(key)
                    hist[k] = self.ft_wall[k_old]
                    wpeak[k] = self.wall_peak[k_old]
            for (d, w), k in lookup.items():          # wall contacts that left the list keep their peak
                if self.wall_peak[k, 0] > 0:
                    self.peak_rec.retire((int(self.ids[d]), int(w)), self.wall_peak[k], wall=True)
        self.wall_state = (cand_d, cand_w)
        self.ft_wall = hist
        self.wall_peak = wpeak
        self.wforce = np.zeros((cand_d.size, 2))
        self.wtorque = np.zeros(cand_d.size)
        self.wall_force_disk = np.zeros_like(self.pos)
        self.wall_torque_disk = np.zeros(self.pos.shape[0])
        contacts = self.recorder(ContactRecorder)
        if contacts is not None:
            self._contact_slots(contacts)

    def _check_physics(self):
        """Refuse what no run can mean: disks overlapping at the start, walls through disks, K_n = 0."""
        ids = self.ids
        if self.ci.size:
            d = self.pos[self.cj] - self.pos[self.ci]
            ri, rj = self.radius[self.ci], self.radius[self.cj]
            rel = (ri + rj - np.hypot(d[:, 0], d[:, 1])) / np.minimum(ri, rj)
            k = int(np.argmax(rel))
            if rel[k] > MAX_INITIAL_OVERLAP:
                ov = rel[k] * min(ri[k], rj[k])
                raise GranwaveError(
                    f"assembly: disks {ids[self.ci[k]]} and {ids[self.cj[k]]} overlap by {ov * 1e3:.4g} mm "
                    f"({rel[k]:.1%} of the smaller radius) at the start, the worst pair of "
                    f"{int(np.sum(rel > MAX_INITIAL_OVERLAP))}; the engine allows {MAX_INITIAL_OVERLAP:.0%}: "
                    "move the disks apart or make them smaller", "assembly")
        cand_d, cand_w = self.wall_state
        if cand_d.size:
            a, b = self.wall_a[cand_w], self.wall_b[cand_w]
            c = self.pos[cand_d]
            ab = b - a
            s = np.clip(np.sum((c - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
            gap = np.hypot(*(c - a - s[:, None] * ab).T)
            r = self.radius[cand_d]
            rel = (r - gap) / r
            k = int(np.argmax(rel))
            if rel[k] > MAX_INITIAL_OVERLAP:
                w = int(cand_w[k])
                raise GranwaveError(
                    f"wall {w} (from {self.wall_a[w].tolist()} to {self.wall_b[w].tolist()} m) cuts through disk "
                    f"{ids[cand_d[k]]} by {(r[k] - gap[k]) * 1e3:.4g} mm ({rel[k]:.1%} of its radius; the engine "
                    f"allows {MAX_INITIAL_OVERLAP:.0%}): move the wall out to touch the disks, not cross them",
                    "walls")
        if not self.contact.stiffens and (self.ci.size or cand_d.size):
            kn = self.pair_params[..., K.P_KN][self._pair_mask()]
            if not np.all(kn > 0):
                raise ValueError(f"contact.normal_stiffness = {kn.min():.4g} N/m: contacts need K_n > 0 (the disks "
                                 "would pass through each other); give a positive stiffness, e.g. '6.4e6 N/m', "
                                 "or alpha > 0")
        if self.contact.damping_model.mass_dependent and self.wall_a.shape[0]:
            # at a wall m* is the disk's mass, which the wall kernel takes as rho h pi R^2 of its material's h
            m = self.pair_params[self.material, self.material, K.P_RHOH] * np.pi * self.radius ** 2
            k = int(np.argmax(np.abs(m - self.mass) / self.mass))
            if abs(m[k] - self.mass[k]) > 1e-9 * self.mass[k]:
                raise GranwaveError(f"contact.damping = {self.contact.damping!r} scales with the disks' mass, which "
                                    f"at walls needs one thickness per material; disk {ids[k]} is not as thin as "
                                    "the others of its material: give it a material of its own, or damping "
                                    "'velocity'", field="contact.damping")

    def _check_pulses(self):
        """A pulse shorter than two time steps is never applied as written: refuse it."""
        for k, p in enumerate(self.loading.pulses):
            if p.duration < 2 * self.dt:
                raise GranwaveError(f"pulses[{k}].duration = {p.duration:.4g} s spans fewer than two time steps of "
                                    f"dt = {self.dt:.4g} s, so the run would miss the pulse; give a longer pulse "
                                    f"or dt <= {p.duration / 10:.3g} s", f"pulses[{k}].duration", ("dt",))

    def set_time_step(self, dt: float) -> None:
        """Change the time step (e.g. so that a whole number of steps ends at a duration); refused above critical."""
        if not (np.isfinite(dt) and 0 < dt <= self.dt_critical * (1 + 1e-12)):
            raise UnstableTimeStep(f"dt = {dt!r} s: give 0 < dt <= {self.dt_critical:.4g} s (critical)", "dt")
        self.dt = float(dt)
        self._check_pulses()

    def pair_key(self, i, j) -> tuple[int, int]:
        return tuple(sorted((int(self.ids[i]), int(self.ids[j]))))

    # ------------------------------------------------------------- stability
    def critical_time_step(self) -> float:
        """Critical leapfrog step 2/omega_max * (sqrt(1+z^2) - z).

        omega_max is Gershgorin's bound over the contacts within the skin, and at
        least the stiffest contact on the lightest free disk; z is the largest
        normal damping ratio.  Each sub-model gives its stiffness or damping rate
        at the overlap the largest load would make on one contact (Hertz
        stiffens with it).
        """
        free = ~self.fixed
        if not np.any(free):
            return np.inf
        p = self.pair_params
        normal, damping, tangential = self.contact.models
        fref = max([pl.max_force for pl in self.loading.pulses] + [np.abs(self.fext_static).sum(), 1e-12])
        rmin = self.radius.min() / 2
        dref = np.maximum(normal.overlap_at(p, rmin, fref), self.max_overlap())
        kn_all = normal.stiffness(p, rmin, dref)
        kt_all = tangential.stiffness(p, rmin, dref)
        m_min = self.mass[free].min()
        used = self._pair_mask()
        omega = np.sqrt(max(2 * kn_all[used].max(), 6 * kt_all[used].max()) / m_min)
        if self.ci.size:
            omega = max(omega, K.gershgorin_omega_max(self.state, self.radius, self.inv_mass, self.inv_inertia,
                                                      self.ci, self.cj, self.material,
                                                      np.ascontiguousarray(kn_all, float),
                                                      np.ascontiguousarray(kt_all, float)))
        if omega == 0:
            return np.inf
        rate = damping.rate(p, m_min, np.sqrt(rmin * dref), normal.secant(p, rmin, dref))
        zeta = np.broadcast_to(rate, used.shape)[used].max() / omega
        dt = 2.0 / omega / (np.hypot(1.0, zeta) + zeta)     # = 2/omega (sqrt(1+z^2) - z), without overflow
        cg = self.global_damping
        if cg > 0:
            # explicit global damping on the spin, dw = -2 Cg dt / m w, is stable for Cg dt < m
            dt = min(dt, m_min / cg)
        return dt

    def _pair_mask(self) -> np.ndarray:
        """Material pairs that can meet: disk materials among themselves and with the walls' materials."""
        n = len(self.materials)
        disk = np.zeros(n, bool)
        disk[np.unique(self.material)] = True
        wall = np.zeros(n, bool)
        wall[np.unique(self.wall_mat)] = True
        return (disk[:, None] & disk[None, :]) | (disk[:, None] & wall[None, :]) | (wall[:, None] & disk[None, :])

    # ------------------------------------------------------------- stepping
    def max_overlap(self) -> float:
        return float(K.max_overlap(self.state, self.radius, self.ci, self.cj))

    def set_velocity(self, disks, velocity, spin=None):
        """Give disks (ids) an initial velocity (m/s, shape (2,) or (n, 2)) and spin (rad/s)."""
        idx = self.rank[self.assembly.index_of(disks)]
        self.vel[idx] = velocity
        if spin is not None:
            self.omega[idx] = spin
        self._evaluate(0.0)

    def contact_forces(self, pairs_internal=None):
        """(Fn, Ft) of the listed pairs (internal index arrays ci, cj) at the last evaluation."""
        ci, cj = (self.ci, self.cj) if pairs_internal is None else pairs_internal
        keys = ci.astype(np.int64) * self.pos.shape[0] + cj
        k = np.searchsorted(self.pair_keys, keys)
        k = np.minimum(k, max(self.pair_keys.size - 1, 0))
        kidx = np.where(self.pair_keys[k] == keys, k, -1) if self.pair_keys.size else np.full(keys.size, -1)
        fn = np.zeros(ci.size)
        ft = np.zeros(ci.size)
        with threads.using(threads.threads_for(self.pos.shape[0])):
            K.pair_forces(self.state, self.material, ci.astype(np.int64), cj.astype(np.int64), kidx,
                          self.pair_params, self.law, self.ft_spring, fn, ft)
        return fn, ft

    # ------------------------------------------------------------- scalar state (in the loop's arrays)
    time = property(lambda self: float(self._sc[L.S_TIME]))
    step_count = property(lambda self: int(self._ic[L.I_STEP]))
    work_loads = property(lambda self: float(self._sc[L.S_WORK]))

    @property
    def travel(self) -> float:
        """Bound on any disk's displacement since the last list rebuild."""
        return float(self._sc[L.S_TRAVEL])

    @travel.setter
    def travel(self, value: float) -> None:
        self._sc[L.S_TRAVEL] = value

    @property
    def dissipated(self) -> dict[str, float]:
        """Energy lost so far to local damping, friction slip and global damping (J)."""
        sc = self._sc
        return {"local_damping": float(sc[L.S_LOCAL]), "friction": float(sc[L.S_FRICTION]),
                "global_damping": float(sc[L.S_GLOBAL])}

    def _reset_clock(self) -> None:
        self._sc[:] = 0.0
        self._sc[L.S_FIRST] = 1.0
        self._ic[L.I_STEP] = 0

    # ------------------------------------------------------------- loads
    @staticmethod
    def _pulse_arrays(pulses, pulse_idx):
        """The pulses as the loop's arrays: kind, (peak, duration, rise, start), direction, tables, disks."""
        kinds = {"triangular": L.TRIANGULAR, "half-sine": L.HALF_SINE, "table": L.TABLE}
        kind = np.array([kinds[p.shape] for p in pulses], np.int64)
        val = np.array([(p.peak, p.duration, p.duration / 2 if p.rise is None else p.rise, p.start)
                        for p in pulses], float).reshape(-1, 4)
        direction = np.array([p.direction for p in pulses], float).reshape(-1, 2)
        tabs = [p.table if p.table is not None else (np.zeros(0), np.zeros(0)) for p in pulses]
        tab_ptr = np.concatenate([[0], np.cumsum([t.size for t, _ in tabs])]).astype(np.int64)
        tab_t = np.concatenate([np.zeros(0)] + [np.asarray(t, float) for t, _ in tabs])
        tab_f = np.concatenate([np.zeros(0)] + [np.asarray(f, float) for _, f in tabs])
        disk_ptr = np.concatenate([[0], np.cumsum([i.size for i in pulse_idx])]).astype(np.int64)
        disks = np.concatenate([np.zeros(0, np.int64)] + [np.asarray(i, np.int64) for i in pulse_idx])
        return kind, val, direction, tab_ptr, tab_t, tab_f, disk_ptr, disks, np.zeros((disks.size, 2))

    def _apply_pulses(self, t: float) -> None:
        if self.loading.pulses:
            L.apply_pulses(t, self.fext_static, self.fext, *self._pulses[:8])

    # ------------------------------------------------------------- forces
    def _evaluate(self, dt):
        """Forces at the current state (the loop does this each step; here for the start and after edits), by
        the kernels the run will use."""
        sc = self._sc
        if not threads.parallel_path(self.pos.shape[0]):
            args, _ = self._loop_args(0)
            L.loop_kernel(self.law, self.one_material)(1, True, True, dt, self.global_damping, self.skin,
                                                                   sc, self._ic, *args)
            return
        dd, df = K.disk_forces(self._state_flat, self.material, self.row_ptr, self.ci, self.cj, self.stripe,
                               self.pair_params, self.law, dt, self.ft_spring, self.peak[:, 0], self.peak[:, 1],
                               self.time, self.force.reshape(-1), self.one_material)
        if self.wall_state[0].size:
            wd, wf = K.wall_forces(self.pos, self.vel, self.omega, self.radius, self.material, self.wall_a,
                                   self.wall_b, self.wall_mat, self.wall_state[0], self.wall_state[1],
                                   self.pair_params, self.law, dt, self.ft_wall, self.wforce, self.wtorque,
                                   self.wall_peak, self.time, L.WALL_CHUNKS)
            K.scatter_wall(self.wall_state[0], self.wforce, self.wtorque, self.wall_force_disk,
                           self.wall_torque_disk)
            dd += wd
            df += wf
        sc[L.S_LOCAL] += dd
        sc[L.S_FRICTION] += df

    def full_step_velocities(self):
        """Velocities at the force time: v_n = v_(n-1/2) + dt/2 a_n (for recorders and energy)."""
        v, w = np.empty_like(self.vel), np.empty_like(self.omega)
        h = 0.0 if self._sc[L.S_FIRST] else 0.5 * self.dt
        L.full_step_velocities(self.state, self.force, self.fext, self.wall_state[0].size > 0, self.wall_force_disk,
                               self.wall_torque_disk, self.global_damping, h, v, w)
        return v, w

    def elastic_energy(self) -> float:
        e = K.elastic_energy(self.law, self.pos, self.radius, self.material, self.row_ptr, self.cj,
                             self.ft_spring, self.pair_params)
        if self.wall_state[0].size:
            e += K.wall_elastic_energy(self.law, self.pos, self.radius, self.material, self.wall_a, self.wall_b,
                                       self.wall_mat, self.wall_state[0], self.wall_state[1], self.ft_wall,
                                       self.pair_params)
        return e

    # ------------------------------------------------------------- stepping
    def step(self):
        """Advance one time step (the same path as a long run, so the same bits)."""
        self._advance(1)

    def run(self, duration: float | None = None, steps: int | None = None, progress=None, every: int = 200,
            callback=None):
        """Run for ``duration`` seconds or ``steps`` steps.

        ``progress(done, total)`` is called every ``every`` steps.  Steps run inside one compiled call
        between those, unless ``callback(sim)`` is given: it is called after every step.
        """
        if (duration is None) == (steps is None):
            raise GranwaveError("run: give exactly one of duration (s) or steps", "duration")
        if steps is None:
            if not (np.isfinite(duration) and duration > 0):
                raise GranwaveError(f"run duration = {duration!r} must be a positive time in s", "duration")
            steps = int(round(duration / self.dt))
        every = max(int(every), 1)
        done = 0
        while done < steps:
            n = 1 if callback is not None else steps - done
            if progress is not None:
                n = min(n, every - done % every)
            self._advance(n)
            done += n
            if callback is not None:
                callback(self)
            if progress is not None and (done % every == 0 or done == steps):
                progress(done, steps)
        return self

    def _advance(self, steps: int) -> None:
        """``steps`` whole steps through the compiled loop, leaving it for rebuilds, Python recorders and the
        Hertz stability check."""
        n = self.pos.shape[0]
        if threads.parallel_path(n):
            if self._tuner is None:
                self._tuner = threads.tuner()
            left = steps
            while left > 0:
                k, count = self._tuner.plan(left)
                t0 = time.perf_counter()
                with threads.using(count):
                    for _ in range(k):
                        self._step_threaded()
                self._tuner.record(count, k, time.perf_counter() - t0)
                left -= k
            return
        kernel = L.loop_kernel(self.law, self.one_material)
        left = steps
        while left > 0:
            m = left
            if self.contact.stiffens:
                m = min(m, 50 - self.step_count % 50)       # Hertz contacts stiffen as they load: check dt
            python = [r for r in self.recorders if r.slot is None]
            for r in python:
                m = min(m, r.stride - self.step_count % r.stride)
            args, sync = self._loop_args(m)
            done, status = kernel(m, self._mid, False, self.dt, self.global_damping, self.skin, self._sc, self._ic,
                                  *args)
            sync()
            if status == L.OVERFLOW:
                self._overflowed()
            if status == L.REBUILD:
                with threads.using(1):
                    self._rebuild()
                self._mid = True
                left -= done
                continue
            self._mid = False
            left -= done
            for r in python:
                if self.step_count % r.stride == 0:
                    r.sample(self)
            if self.contact.stiffens and self.step_count % 50 == 0:
                self._check_running_dt()

    def _step_threaded(self) -> None:
        """One step through the parallel kernels, from Python: on a large assembly a step's work dwarfs the
        calls, and the kernels' stripes keep the bits the same on any number of threads."""
        sc, dt = self._sc, self.dt
        prev = [self.fext[idx] for idx in self.pulse_idx]     # fancy indexing copies
        vmax2, work, dglob = K.advance(self._state_flat, self.theta, self.force.reshape(-1), self.stripe,
                                       self.wall_state[0].size > 0, self.wall_force_disk, self.wall_torque_disk,
                                       self.has_ext, self.fext, self.global_damping, dt, 0.5 if sc[L.S_FIRST] else 1.0)
        sc[L.S_FIRST] = 0.0
        sc[L.S_WORK] += work
        sc[L.S_GLOBAL] += dglob
        self._ic[L.I_STEP] += 1
        sc[L.S_TIME] = self._ic[L.I_STEP] * dt
        if not vmax2 < np.inf:
            self._overflowed()
        sc[L.S_TRAVEL] += np.sqrt(vmax2) * dt
        if sc[L.S_TRAVEL] > 0.5 * self.skin:
            self._rebuild()
        self._apply_pulses(self.time)
        for idx, p in zip(self.pulse_idx, prev):    # trapezoidal work of the pulses, as in the loop
            sc[L.S_WORK] += 0.5 * dt * float(np.sum((self.fext[idx] - p) * self.vel[idx]))
        self._evaluate(dt)
        step = self.step_count
        for r in self.recorders:
            if step % r.stride == 0:
                r.sample(self)
        if self.contact.stiffens and step % 50 == 0:
            self._check_running_dt()

    def _loop_args(self, m: int):
        """The loop's arrays after the scalars, with recorder buffers reserved for ``m`` steps; and a function
        that takes the samples back."""
        first = self.step_count + (0 if self._mid else 1)

        def due(stride):       # samples at steps first .. first + m - 1
            return (first + m - 1) // stride - (first - 1) // stride

        contacts, walls = self.recorder(ContactRecorder), self.recorder(WallContactRecorder)
        disks, energy = self.recorder(DiskRecorder), self.recorder(EnergyRecorder)
        nw = self.wall_state[0].size
        if contacts is not None:
            k = due(contacts.stride)
            rows = contacts.rows
            c_args = (contacts.stride, contacts.i, contacts.j, self._rec_kidx, rows["time"].reserve(k),
                      rows["normal"].reserve(k), rows["tangential"].reserve(k))
            self._ic[L.I_NCONTACT] = n0 = contacts.count
        else:
            k = n0 = 0
            c_args = (0, self._none_i, self._none_i, self._none_i, self._none_f, self._none_f2, self._none_f2)
            self._ic[L.I_NCONTACT] = 0
        wall_block = np.zeros((k if walls is not None else 0, nw, 4))
        if disks is not None:
            kd = due(disks.stride)
            r = disks.rows
            d_args = (disks.stride, disks.idx, r["time"].reserve(kd), r["pos"].reserve(kd), r["vel"].reserve(kd),
                      r["omega"].reserve(kd), r["theta"].reserve(kd))
            self._ic[L.I_NDISK] = disks.count
        else:
            d_args = (0, self._none_i, self._none_f, self._none_f3, self._none_f3, self._none_f2, self._none_f2)
        if energy is not None:
            e_args = (energy.stride, energy.rows["energy"].reserve(due(energy.stride)))
            self._ic[L.I_NENERGY] = energy.count
        else:
            e_args = (0, self._none_f2)
        args = (self.state, self.theta, self.force, self.material, self.mass, self.fixed, self.row_ptr, self.ci,
                self.cj, self.stripe, self.pair_params, self.ft_spring, self.peak[:, 0], self.peak[:, 1], self.wall_a,
                self.wall_b, self.wall_mat, self.wall_state[0], self.wall_state[1], self.ft_wall, self.wforce, self.wtorque,
                self.wall_peak, self.wall_force_disk, self.wall_torque_disk, self.has_ext, self.fext,
                self.fext_static, *self._pulses, *c_args, walls is not None, wall_block, *d_args, *e_args,
                self._vel_full, self._omega_full)

        def sync():
            if contacts is not None:
                n1 = int(self._ic[L.I_NCONTACT])
                for key in ("time", "normal", "tangential"):
                    contacts.rows[key].n = n1
                if walls is not None:
                    walls.add_block(self, wall_block[:n1 - n0])
            if disks is not None:
                for rr in disks.rows.values():
                    rr.n = int(self._ic[L.I_NDISK])
            if energy is not None:
                energy.rows["energy"].n = int(self._ic[L.I_NENERGY])
        return args, sync

    _none_i = np.zeros(0, np.int64)
    _none_f = np.zeros(0)
    _none_f2 = np.zeros((0, 0))
    _none_f3 = np.zeros((0, 0, 2))

    def _overflowed(self):
        names = [f"pulses[{k}].peak" for k in range(len(self.loading.pulses))]
        loads = ", ".join(f"{n} = {p.max_force:.4g} N" for n, p in zip(names, self.loading.pulses))
        raise Overflow(
            f"at t = {self.time:.4g} s a disk's speed overflowed double precision: "
            f"the loads ({loads or 'none'}) or contact constants are beyond what it can "
            "follow on these disks; give the loads and stiffnesses of a real experiment", "pulses", tuple(names))

    def _check_running_dt(self):
        crit = self.critical_time_step()
        if self.dt > crit:
            raise UnstableTimeStep(f"at t = {self.time:.4g} s the Hertz contacts have stiffened: dt = {self.dt:.4g} s "
                                   f"now exceeds the critical step {crit:.4g} s; rerun with dt <= {crit:.4g} s", "dt")

    def settle(self, damping_ratio: float = 1.0, tolerance: float = 1e-6, max_steps: int = 200000):
        """Static equilibrium under the static loads and gravity before the pulse (e.g. a prestress).

        Runs with critical global damping until the kinetic energy falls below
        ``tolerance`` times the work done, then resets time, peaks and budgets so the
        pulse starts from the prestressed state at t = 0.
        """
        m_mean = self.mass[~self.fixed].mean()
        kn = self.pair_params[..., K.P_KN][self._pair_mask()].max()
        saved = self.global_damping, self._pulses, self.recorders
        # critical damping of one contact, kept within the explicit limit Cg dt < m / 2
        self.global_damping = min(damping_ratio * 2 * np.sqrt(kn * m_mean), 0.5 * self.mass[~self.fixed].min() / self.dt)
        self._pulses = self._pulse_arrays([], [])
        self.recorders = []
        self.fext[:] = self.fext_static
        converged = False
        try:
            for _ in range(0, max_steps, 50):
                self._advance(50)
                ke = 0.5 * np.sum(self.mass[:, None] * self.vel ** 2)
                if ke <= tolerance * max(self.work_loads, 1e-300):
                    converged = True
                    break
        finally:
            self.global_damping, self._pulses, self.recorders = saved
        if not converged:
            raise GranwaveError(f"settle: no static equilibrium within {max_steps} steps; check the supports (a free "
                                "body under load cannot settle) or raise max_steps", "settle")
        self.vel[:] = 0.0
        self.omega[:] = 0.0
        self._reset_clock()
        self.peak[:] = 0.0
        self.wall_peak[:] = 0.0
        self.peak_rec.clear()
        self.prestress_energy = self.elastic_energy()
        self._apply_pulses(0.0)
        self._evaluate(0.0)
        self._sc[L.S_LOCAL] = self._sc[L.S_FRICTION] = 0.0
        for r in self.recorders:
            r.clear()
            r.sample(self)
        return self

    # ------------------------------------------------------------- recorders
    def recorder(self, kind: type):
        """The attached recorder of a kind, or None."""
        return next((r for r in self.recorders if type(r) is kind), None)

    def attach(self, rec: Recorder) -> Recorder:
        """Attach a recorder (one of a kind: a new one replaces the old) and take its first sample now."""
        self.recorders = [r for r in self.recorders if type(r) is not type(rec)] + [rec]
        rec.bind(self)
        if isinstance(rec, ContactRecorder):
            self._contact_slots(rec)
        rec.sample(self)
        return rec

    def _contact_slots(self, rec: ContactRecorder) -> None:
        """Each recorded pair's place in the current neighbour list (-1 where it is not listed)."""
        keys = rec.i * self.pos.shape[0] + rec.j
        k = np.minimum(np.searchsorted(self.pair_keys, keys), max(self.pair_keys.size - 1, 0))
        self._rec_kidx = (np.where(self.pair_keys[k] == keys, k, -1) if self.pair_keys.size
                          else np.full(keys.size, -1)).astype(np.int64)

    def record_contacts(self, pairs=None, stride: int = 1, walls: bool = True):
        """Record normal and tangential force histories every ``stride`` steps.

        ``pairs``: a list of (disk_a, disk_b) ids, or None for every pair in contact
        or within the skin at the start.  ``walls``: also record, at the same samples,
        every disk-wall contact that carries force (whichever disk, whenever it
        closes): its normal and tangential force and its direction
        (``SimulationResult.wall_contact_*``).
        """
        self.attach(ContactRecorder(pairs, stride))
        self.recorders = [r for r in self.recorders if type(r) is not WallContactRecorder]
        if walls:
            self.attach(WallContactRecorder(stride))
        return self

    def record_disks(self, disks=None, stride: int = 1):
        """Record position, velocity, spin and rotation of chosen disks (ids; None = all), in the assembly's order."""
        self.attach(DiskRecorder(disks, stride))
        return self

    def record_energy(self, stride: int = 1):
        """Record the energy budget: kinetic, elastic, work of loads, dissipation."""
        self.attach(EnergyRecorder(stride))
        return self

    # ------------------------------------------------------------- results and checkpoints
    def peaks(self):
        """Per-contact peak normal force and its time, for every pair that ever closed."""
        return self.peak_rec.pairs(self)

    def wall_peaks(self):
        """((disk id, wall index) pairs, (peak normal force, time)) of every disk-wall contact that ever closed."""
        return self.peak_rec.walls(self)

    def result(self) -> SimulationResult:
        """What the run recorded, as a :class:`granwave.results.SimulationResult`."""
        fields = self.peak_rec.fields(self, self.recorder(ContactRecorder))
        empty = {"contact_pairs": np.zeros((0, 2), np.int64), "contact_time": np.zeros(0),
                 "contact_normal": np.zeros((0, 0)), "contact_tangential": np.zeros((0, 0)),
                 "disk_ids": np.zeros(0, np.int64), "disk_time": np.zeros(0), "disk_position": np.zeros((0, 0, 2)),
                 "disk_velocity": np.zeros((0, 0, 2)), "disk_omega": np.zeros((0, 0)),
                 "disk_rotation": np.zeros((0, 0)), "energy_time": np.zeros(0), "energy": {}}
        fields = empty | fields
        extra = []
        for r in self.recorders:
            part = r.fields(self)
            if isinstance(part, dict):
                fields.update(part)
            else:                       # a recorder of its own kind gives a Dataset to merge
                extra.append(part)
        res = SimulationResult(**fields, assembly=self.assembly, parameters=self.parameters(), loading=self.loading)
        for part in extra:
            res.dataset = res.dataset.merge(part)
        return res

    def parameters(self) -> dict:
        c = self.contact
        return {
            # None where nothing bounds the step (every disk fixed, or no stiffness): JSON has no inf
            "dt_s": self.dt, "dt_critical_s": self.dt_critical if np.isfinite(self.dt_critical) else None,
            "steps": self.step_count, "time_s": self.time,
            "contact_law": c.kind, "contact_models": c.name, "damping_coefficient": c.damping_coefficient,
            "alpha": c.alpha,
            "normal_stiffness_N_per_m": float(self.pair_params[0, 0, K.P_KN]),
            "tangential_stiffness_N_per_m": float(self.pair_params[0, 0, K.P_KT]),
            "friction": c.friction, "cohesion_N": c.cohesion, "normal_damping_N_s_per_m": c.normal_damping,
            "tangential_damping_N_s_per_m": c.tangential_damping, "global_damping_N_s_per_m": self.global_damping,
            "n_disks": int(self.pos.shape[0]), "materials": [m.name for m in self.materials],
            # the tuner's choice where it timed the counts (it may change during a run), else the size's
            "threads": (self._tuner.best if self._tuner is not None and self._tuner.per_step
                        else threads.threads_for(self.pos.shape[0])),
            "seconds_per_step_by_threads": ({str(k): v for k, v in self._tuner.per_step.items()}
                                            if self._tuner is not None else {}),
        }

    def save_checkpoint(self, path, metadata: dict | None = None) -> None:
        """Write the state, and what the recorders took since the last checkpoint (append-only); see
        :mod:`granwave.dem.checkpoint`."""
        from granwave.dem import checkpoint

        checkpoint.save(self, path, metadata)

    def load_checkpoint(self, path) -> dict:
        """Restore a state written by :meth:`save_checkpoint` for the same scenario; returns its metadata."""
        from granwave.dem import checkpoint

        return checkpoint.load(self, path)


def read_checkpoint(path) -> dict:
    """The arrays of a granwave checkpoint's state file, or a GranwaveError saying what the file is not."""
    from granwave.dem import checkpoint

    return checkpoint.read(path)

"""The distinct element simulation: one object holding the state, with loads and recorders attached."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numba
import numpy as np

from granwave.assembly.core import Assembly
from granwave.dem import kernels as K
from granwave.dem.contact import ContactLaw
from granwave.dem.loads import Loading
from granwave.errors import GranwaveError
from granwave.materials import get as get_material
from granwave.results import SimulationResult, parabolic_peak_time


class UnstableTimeStep(ValueError):
    """The requested time step exceeds the critical one."""


class Overflow(ValueError):
    """The motion left double precision: loads or stiffnesses of no real experiment."""


MAX_INITIAL_OVERLAP = 0.01      # initial overlap allowed, as a fraction of the smaller radius
CHECKPOINT_FORMAT = 1           # version of the npz checkpoint layout


def set_threads(n: int) -> None:
    """Number of threads the kernels use (results do not depend on it)."""
    if n < 1 or n > numba.config.NUMBA_NUM_THREADS:
        raise ValueError(f"threads = {n}: give 1..{numba.config.NUMBA_NUM_THREADS}")
    numba.set_num_threads(n)


@dataclass
class ContactRecord:
    """Histories of chosen contacts (user disk ids) and, if ``walls``, of the disk-wall contacts.

    Disk-wall contacts close and open during a run, so each sample keeps the
    (disk id, wall index) keys of the ones that carry force; :meth:`wall_histories`
    aligns them.
    """

    pairs: np.ndarray                      # (C, 2) user ids, disk_a < disk_b
    time: list = field(default_factory=list)
    normal: list = field(default_factory=list)
    tangential: list = field(default_factory=list)
    walls: bool = False
    wall_keys: list = field(default_factory=list)          # per sample (k, 2): disk id, wall index
    wall_normal: list = field(default_factory=list)        # per sample (k,)
    wall_tangential: list = field(default_factory=list)    # per sample (k,)
    wall_direction: list = field(default_factory=list)     # per sample (k, 2)

    def clear(self) -> None:
        for series in (self.time, self.normal, self.tangential, self.wall_keys, self.wall_normal,
                       self.wall_tangential, self.wall_direction):
            series.clear()

    def wall_histories(self):
        """(pairs (W, 2), normal (T, W), tangential (T, W), direction (T, W, 2)) of every disk-wall contact that
        carried force at a sample, ordered by disk id, then wall index; zero force and a zero direction where it
        was open."""
        nt = len(self.time)
        keys, fn_all, ft_all, n_all = self.wall_samples()
        pairs, col = np.unique(keys, axis=0, return_inverse=True)     # rows sorted by (disk id, wall index)
        row = np.repeat(np.arange(nt), [k.shape[0] for k in self.wall_keys])
        w = pairs.shape[0]
        fn, ft = np.zeros((nt, w)), np.zeros((nt, w))
        direction = np.zeros((nt, w, 2))      # zero while open: no NaN in any output
        fn[row, col.reshape(-1)] = fn_all
        ft[row, col.reshape(-1)] = ft_all
        direction[row, col.reshape(-1)] = n_all
        return pairs, fn, ft, direction

    def wall_samples(self):
        """The wall samples concatenated: keys (N, 2), F_n (N,), F_t (N,), direction (N, 2)."""
        return (np.concatenate(self.wall_keys + [np.zeros((0, 2), np.int64)]),
                np.concatenate(self.wall_normal + [np.zeros(0)]),
                np.concatenate(self.wall_tangential + [np.zeros(0)]),
                np.concatenate(self.wall_direction + [np.zeros((0, 2))]))


def _keep_max(table: dict, key, peak) -> None:
    """Keep the larger (peak, time) of a contact that left the neighbour list."""
    prev = table.get(key)
    if prev is None or peak[0] > prev[0]:
        table[key] = peak.copy()


def _peak_list(retired: dict, keys, peaks) -> tuple[np.ndarray, np.ndarray]:
    """Sorted (keys, (peak, time)) of the retired contacts and the live ones."""
    table = {k: v.copy() for k, v in retired.items()}
    for key, pk in zip(keys, peaks):
        _keep_max(table, key, pk)
    keys = sorted(table)
    return np.array(keys, np.int64).reshape(-1, 2), np.array([table[k] for k in keys]).reshape(-1, 2)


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
        thick = np.array([a.thickness[a.material == m].min() if np.any(a.material == m) else a.thickness.min()
                          for m in range(len(materials))])
        self.pair_params = contact.pair_table(materials, thick)
        self.law = contact.law_code
        with np.errstate(over="ignore"):       # refused just below
            mass = a.masses()[o]
            inertia = a.inertias()[o]
        bad = ~(np.isfinite(mass) & (mass > 0) & np.isfinite(inertia))   # positions: checked by Assembly
        if np.any(bad):
            k = int(np.argmax(bad))       # radii of 1e300 m square to an infinite mass
            raise ValueError(
                f"assembly: disk {self.ids[k]} (radius {self.radius[k]:.4g} m at {self.pos[k].tolist()} m) has "
                f"mass {mass[k]:.4g} kg, not a finite positive number; give the diameter and thickness in "
                "metres of a real disk, e.g. diameter = '12.7 mm'")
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
        self.time = 0.0
        self.step_count = 0
        # external loads: static part plus the pulses, rewritten each step
        g = np.asarray(self.loading.gravity, float)
        self.fext_static = np.where(fixed[:, None], 0.0, mass[:, None] * g[None, :])
        for s in self.loading.static:
            idx = self.rank[a.index_of(s.disks)]
            self.fext_static[idx] += np.asarray(s.force, float)
        self.pulse_idx = [self.rank[a.index_of(p.disks)] for p in self.loading.pulses]
        self.fext = self.fext_static.copy()
        self.has_ext = bool(self.loading.pulses) or bool(np.any(self.fext_static))
        # walls
        nw = len(self.loading.walls)
        self.wall_a = np.array([w.a for w in self.loading.walls], float).reshape(nw, 2)
        self.wall_b = np.array([w.b for w in self.loading.walls], float).reshape(nw, 2)
        self.wall_mat = np.array(wall_mat, np.int64)
        self.skin = 0.25 * self.radius.min() if skin is None else float(skin)
        if not self.skin > 0:
            raise ValueError(f"skin = {skin!r} must be > 0 (m)")
        self.cell_size = 2.0 * self.radius.max() + self.skin
        self._empty_pairs()
        self.retired: dict[tuple[int, int], np.ndarray] = {}       # (disk id, disk id) -> peak, time
        self.wall_retired: dict[tuple[int, int], np.ndarray] = {}  # (disk id, wall index) -> peak, time
        self._rebuild()
        self._check_physics()
        self.dissipated = {"local_damping": 0.0, "friction": 0.0, "global_damping": 0.0}
        self.work_loads = 0.0
        self.dt_critical = self.critical_time_step()
        if dt is None:
            if not np.isfinite(self.dt_critical):
                raise ValueError("run.dt: nothing bounds the time step of this assembly (every disk is fixed, or no "
                                 "contact is stiff), so there is no critical step to take a fraction of; give run.dt, "
                                 "e.g. '1 us'")
            dt = safety * self.dt_critical
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt = {dt!r} must be a positive time step in s")
        if dt > self.dt_critical:
            raise UnstableTimeStep(
                f"dt = {dt:.4g} s is unstable: the critical time step of this assembly is "
                f"{self.dt_critical:.4g} s (stiffest contact, lightest disk); use dt <= {self.dt_critical:.4g} s")
        self.dt = float(dt)
        self._check_pulses()
        self._first = True
        self._contact_rec: ContactRecord | None = None
        self._contact_stride = 0
        self._disk_rec = None
        self._energy_rec = None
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
        row_ptr, ci, cj = K.build_pairs(self.pos, self.radius, self.skin, self.cell_size)
        m = ci.shape[0]
        ft = np.zeros((m, 1))
        peak = _peak_table(m)
        matched = np.zeros(self.ci.shape[0], np.bool_)
        K.merge_history(self.row_ptr, self.cj, self.ft_spring.reshape(-1, 1), row_ptr, cj, ft, matched)
        matched[:] = False
        K.merge_history(self.row_ptr, self.cj, self.peak, row_ptr, cj, peak, matched)
        if self.ci.size:
            for k in np.nonzero(~matched & (self.peak[:, 0] > 0))[0]:
                _keep_max(self.retired, self._pair_key(self.ci[k], self.cj[k]), self.peak[k])
        self.row_ptr, self.ci, self.cj = row_ptr, ci, cj
        self.ft_spring = ft.reshape(-1)
        self.peak = peak
        self.force = np.zeros((self.pos.shape[0], 4))    # Fx, Fy, torque, pad: a disk in 32 bytes
        self.pair_keys = ci.astype(np.int64) * self.pos.shape[0] + cj
        self.stripe = int((cj - ci).max()) + 1 if m else max(1, self.pos.shape[0])
        self.travel = 0.0          # bound on any disk's displacement since this rebuild
        cand_d, cand_w = K.wall_candidates(self.pos, self.radius, self.wall_a, self.wall_b, self.skin)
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
                    _keep_max(self.wall_retired, (int(self.ids[d]), int(w)), self.wall_peak[k])
        self.wall_state = (cand_d, cand_w)
        self.ft_wall = hist
        self.wall_peak = wpeak
        self.wforce = np.zeros((cand_d.size, 2))
        self.wtorque = np.zeros(cand_d.size)
        self.wall_force_disk = np.zeros_like(self.pos)
        self.wall_torque_disk = np.zeros(self.pos.shape[0])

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
                raise ValueError(
                    f"assembly: disks {ids[self.ci[k]]} and {ids[self.cj[k]]} overlap by {ov * 1e3:.4g} mm "
                    f"({rel[k]:.1%} of the smaller radius) at the start, the worst pair of "
                    f"{int(np.sum(rel > MAX_INITIAL_OVERLAP))}; the engine allows {MAX_INITIAL_OVERLAP:.0%}: "
                    "move the disks apart or make them smaller")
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
                raise ValueError(
                    f"wall {w} (from {self.wall_a[w].tolist()} to {self.wall_b[w].tolist()} m) cuts through disk "
                    f"{ids[cand_d[k]]} by {(r[k] - gap[k]) * 1e3:.4g} mm ({rel[k]:.1%} of its radius; the engine "
                    f"allows {MAX_INITIAL_OVERLAP:.0%}): move the wall out to touch the disks, not cross them")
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
                raise ValueError(f"load.{k}.duration = {p.duration:.4g} s spans fewer than two time steps of "
                                 f"dt = {self.dt:.4g} s, so the run would miss the pulse; give a longer pulse "
                                 f"or run.dt <= {p.duration / 10:.3g} s")

    def set_time_step(self, dt: float) -> None:
        """Change the time step (e.g. so that a whole number of steps ends at a duration); refused above critical."""
        if not (np.isfinite(dt) and 0 < dt <= self.dt_critical * (1 + 1e-12)):
            raise UnstableTimeStep(f"dt = {dt!r} s: give 0 < dt <= {self.dt_critical:.4g} s (critical)")
        self.dt = float(dt)
        self._check_pulses()

    def _pair_key(self, i, j) -> tuple[int, int]:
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
            omega = max(omega, K.gershgorin_omega_max(self.pos, self.radius, self.inv_mass, self.inv_inertia,
                                                      self.ci, self.cj, self.material,
                                                      np.ascontiguousarray(kn_all, float),
                                                      np.ascontiguousarray(kt_all, float)))
        if omega == 0:
            return np.inf
        rate = damping.rate(p, m_min, np.sqrt(rmin * dref), normal.secant(p, rmin, dref))
        zeta = np.broadcast_to(rate, used.shape)[used].max() / omega
        dt = 2.0 / omega / (np.hypot(1.0, zeta) + zeta)     # = 2/omega (sqrt(1+z^2) - z), without overflow
        cg = self.contact.global_damping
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
    def _apply_pulses(self, t):
        if not self.loading.pulses:
            return
        self.fext[:] = self.fext_static
        for pulse, idx in zip(self.loading.pulses, self.pulse_idx):
            self.fext[idx] += pulse.amplitude(t) * np.asarray(pulse.direction)

    def max_overlap(self) -> float:
        return float(K.max_overlap(self.pos, self.radius, self.ci, self.cj))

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
        K.pair_forces(self.state, self.material, ci.astype(np.int64), cj.astype(np.int64), kidx, self.pair_params,
                      self.law, self.ft_spring, fn, ft)
        return fn, ft

    def _evaluate(self, dt):
        dd, df = K.disk_forces(self._state_flat, self.material, self.row_ptr, self.ci, self.cj, self.stripe,
                               self.pair_params, self.law, dt, self.ft_spring, self.peak[:, 0], self.peak[:, 1],
                               self.time, self.force.reshape(-1))
        if self.wall_state[0].size:
            wd, wf = K.wall_forces(self.pos, self.vel, self.omega, self.radius, self.material, self.wall_a,
                                   self.wall_b, self.wall_mat, self.wall_state[0], self.wall_state[1],
                                   self.pair_params, self.law, dt, self.ft_wall, self.wforce, self.wtorque,
                                   self.wall_peak, self.time, numba.get_num_threads())
            K.scatter_wall(self.wall_state[0], self.wforce, self.wtorque, self.wall_force_disk,
                           self.wall_torque_disk)
            dd += wd
            df += wf
        self.dissipated["local_damping"] += dd
        self.dissipated["friction"] += df

    def step(self):
        """Advance one time step."""
        dt = self.dt
        cg = self.contact.global_damping
        fext_prev = [self.fext[idx] for idx in self.pulse_idx]   # fancy indexing copies
        vmax2, work, dglob = K.advance(self._state_flat, self.theta, self.force.reshape(-1), self.stripe,
                                       self.wall_state[0].size > 0, self.wall_force_disk, self.wall_torque_disk,
                                       self.has_ext, self.fext, cg, dt, 0.5 if self._first else 1.0)
        self._first = False
        self.work_loads += work
        self.dissipated["global_damping"] += dglob
        if not vmax2 < np.inf:
            self._overflowed()
        self.step_count += 1
        self.time = self.step_count * dt
        self.travel += np.sqrt(vmax2) * dt
        if self.travel > 0.5 * self.skin:
            self._rebuild()
        if self.contact.stiffens and self.step_count % 50 == 0:
            self._check_running_dt()      # Hertz contacts stiffen as they load
        self._apply_pulses(self.time)
        # trapezoidal work of the pulses: the kernel took F_n . v_(n+1/2) dt, add half the change
        for idx, prev in zip(self.pulse_idx, fext_prev):
            self.work_loads += 0.5 * dt * float(np.sum((self.fext[idx] - prev) * self.vel[idx]))
        self._evaluate(dt)
        self._record()

    def _overflowed(self):
        loads = ", ".join(f"load.{k}.peak = {p.max_force:.4g} N" for k, p in enumerate(self.loading.pulses))
        raise Overflow(
            f"at t = {self.time:.4g} s a disk's speed overflowed double precision: "
            f"the loads ({loads or 'none'}) or contact constants are beyond what it can "
            "follow on these disks; give the loads and stiffnesses of a real experiment")

    def _check_running_dt(self):
        crit = self.critical_time_step()
        if self.dt > crit:
            raise UnstableTimeStep(f"at t = {self.time:.4g} s the Hertz contacts have stiffened: dt = {self.dt:.4g} s "
                                   f"now exceeds the critical step {crit:.4g} s; rerun with dt <= {crit:.4g} s")

    def run(self, duration: float | None = None, steps: int | None = None, progress=None, every: int = 200):
        """Run for ``duration`` seconds or ``steps`` steps; ``progress(done, total)`` is called every ``every`` steps."""
        if (duration is None) == (steps is None):
            raise ValueError("run: give exactly one of duration (s) or steps")
        if steps is None:
            if not (np.isfinite(duration) and duration > 0):
                raise ValueError(f"run duration = {duration!r} must be a positive time in s")
            steps = int(round(duration / self.dt))
        for s in range(steps):
            self.step()
            if progress is not None and ((s + 1) % every == 0 or s + 1 == steps):
                progress(s + 1, steps)
        return self

    def settle(self, damping_ratio: float = 1.0, tolerance: float = 1e-6, max_steps: int = 200000):
        """Static equilibrium under the static loads and gravity before the pulse (e.g. a prestress).

        Runs with critical global damping until the kinetic energy falls below
        ``tolerance`` times the work done, then resets time, peaks and budgets so the
        pulse starts from the prestressed state at t = 0.
        """
        m_mean = self.mass[~self.fixed].mean()
        kn = self.pair_params[..., K.P_KN][self._pair_mask()].max()
        saved = self.contact, self.loading.pulses
        # critical damping of one contact, kept within the explicit limit Cg dt < m / 2
        self.contact = replace(self.contact, global_damping=min(damping_ratio * 2 * np.sqrt(kn * m_mean),
                                                                0.5 * self.mass[~self.fixed].min() / self.dt))
        self.loading.pulses = []
        self.fext[:] = self.fext_static
        converged = False
        try:
            for s in range(max_steps):
                self.step()
                if s % 50 == 49:
                    ke = 0.5 * np.sum(self.mass[:, None] * self.vel ** 2)
                    if ke <= tolerance * max(self.work_loads, 1e-300):
                        converged = True
                        break
        finally:
            self.contact, self.loading.pulses = saved
        if not converged:
            raise RuntimeError(f"settle: no static equilibrium within {max_steps} steps; "
                               "check the supports (a free body under load cannot settle) or raise max_steps")
        self.vel[:] = 0.0
        self.omega[:] = 0.0
        self.time = 0.0
        self.step_count = 0
        self._first = True
        self.peak[:] = 0.0
        self.wall_peak[:] = 0.0
        self.retired.clear()
        self.wall_retired.clear()
        self.prestress_energy = self.elastic_energy()
        self.work_loads = 0.0
        for k in self.dissipated:
            self.dissipated[k] = 0.0
        if self._contact_rec is not None:
            self._contact_rec.clear()
        for rec in (self._disk_rec, self._energy_rec):
            for v in (rec or {}).values():
                if isinstance(v, list):
                    v.clear()
        self._apply_pulses(0.0)
        self._evaluate(0.0)
        self._record()
        return self

    # ------------------------------------------------------------- recorders
    def record_contacts(self, pairs=None, stride: int = 1, walls: bool = True):
        """Record normal and tangential force histories every ``stride`` steps.

        ``pairs``: a list of (disk_a, disk_b) ids, or None for every pair in contact
        or within the skin at the start.  ``walls``: also record, at the same samples,
        every disk-wall contact that carries force (whichever disk, whenever it
        closes): its normal and tangential force and its direction
        (``SimulationResult.wall_contact_*``).
        """
        self._check_stride(stride)
        if pairs is None:
            internal = np.stack([self.ci, self.cj], axis=1).astype(np.int64)
        else:
            p = np.asarray(pairs, np.int64).reshape(-1, 2)
            a = self.rank[self.assembly.index_of(p[:, 0])]
            b = self.rank[self.assembly.index_of(p[:, 1])]
            internal = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)
        pairs_ids = np.sort(np.stack([self.ids[internal[:, 0]], self.ids[internal[:, 1]]], 1), axis=1)
        order = np.lexsort((pairs_ids[:, 1], pairs_ids[:, 0]))    # one order everywhere: (disk_a, disk_b) ascending
        internal = internal[order]
        self._rec_internal = (internal[:, 0].copy(), internal[:, 1].copy())
        self._contact_rec = ContactRecord(pairs=pairs_ids[order], walls=bool(walls))
        self._contact_stride = stride
        self._record(force=True, only="contacts")
        return self

    def record_disks(self, disks=None, stride: int = 1):
        """Record position, velocity, spin and rotation of chosen disks (ids; None = all), in the assembly's order."""
        self._check_stride(stride)
        user = np.arange(self.pos.shape[0]) if disks is None else np.sort(self.assembly.index_of(disks))
        idx = self.rank[user]
        self._disk_rec = {"idx": idx, "stride": stride, "time": [], "pos": [], "vel": [], "omega": [], "theta": []}
        self._record(force=True, only="disks")
        return self

    def record_energy(self, stride: int = 1):
        """Record the energy budget: kinetic, elastic, work of loads, dissipation."""
        self._check_stride(stride)
        self._energy_rec = {"stride": stride, "time": [], "kinetic": [], "elastic": [], "work_of_loads": [],
                            "local_damping": [], "friction": [], "global_damping": []}
        self._record(force=True, only="energy")
        return self

    @staticmethod
    def _check_stride(stride):
        if int(stride) != stride or stride < 1:
            raise ValueError(f"stride = {stride!r} must be a whole number of steps >= 1")

    def full_step_velocities(self):
        """Velocities at the force time: v_n = v_(n-1/2) + dt/2 a_n (for recorders and energy)."""
        f = self.force[:, :2] + self.fext - self.contact.global_damping * self.vel
        tq = self.force[:, 2] - self.contact.global_damping * self.radius ** 2 * self.omega
        if self.wall_state[0].size:
            f = f + self.wall_force_disk
            tq = tq + self.wall_torque_disk
        h = 0.0 if self._first else 0.5 * self.dt
        return self.vel + h * f * self.inv_mass[:, None], self.omega + h * tq * self.inv_inertia

    def elastic_energy(self) -> float:
        e = K.elastic_energy(self.law, self.pos, self.radius, self.material, self.row_ptr, self.cj,
                             self.ft_spring, self.pair_params)
        if self.wall_state[0].size:
            e += K.wall_elastic_energy(self.law, self.pos, self.radius, self.material, self.wall_a, self.wall_b,
                                       self.wall_mat, self.wall_state[0], self.wall_state[1], self.ft_wall,
                                       self.pair_params)
        return e

    def _record(self, force=False, only=None):
        s = self.step_count
        rec = self._contact_rec
        if rec is not None and only in (None, "contacts") and (force or s % self._contact_stride == 0):
            fn, ft = self.contact_forces(self._rec_internal)
            rec.time.append(self.time)
            rec.normal.append(fn)
            rec.tangential.append(ft)
            if rec.walls:
                self._record_walls(rec)
        dr = self._disk_rec
        er = self._energy_rec
        need_disk = dr is not None and only in (None, "disks") and (force or s % dr["stride"] == 0)
        need_energy = er is not None and only in (None, "energy") and (force or s % er["stride"] == 0)
        if not (need_disk or need_energy):
            return
        v, w = self.full_step_velocities()
        if need_disk:
            i = dr["idx"]
            dr["time"].append(self.time)
            dr["pos"].append(self.pos[i].copy())
            dr["vel"].append(v[i])
            dr["omega"].append(w[i])
            dr["theta"].append(self.theta[i].copy())
        if need_energy:
            inertia = np.where(self.fixed, 0.0, 0.5 * self.mass * self.radius ** 2)
            ke = 0.5 * float(np.sum(np.where(self.fixed, 0.0, self.mass) * (v ** 2).sum(axis=1))
                             + np.sum(inertia * w ** 2))
            er["time"].append(self.time)
            er["kinetic"].append(ke)
            er["elastic"].append(self.elastic_energy())
            er["work_of_loads"].append(self.work_loads)
            for key in ("local_damping", "friction", "global_damping"):
                er[key].append(self.dissipated[key])

    def _record_walls(self, rec: ContactRecord) -> None:
        """One sample of the disk-wall contacts that carry force: F_n, F_t of the force ``wforce`` the step
        applied (``kernels.wall_forces``: -(F_n n + F_t t)) and n, the unit vector from the centre to the wall.

        Only loaded contacts, so that the record does not depend on the neighbour skin or on when the list
        was rebuilt."""
        on = np.flatnonzero((self.wforce[:, 0] != 0.0) | (self.wforce[:, 1] != 0.0))
        d, w = self.wall_state[0][on], self.wall_state[1][on]
        a, b = self.wall_a[w], self.wall_b[w]
        c = self.pos[d]
        ab = b - a
        s = np.clip(np.sum((c - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
        v = a + s[:, None] * ab - c
        n = v / np.hypot(v[:, 0], v[:, 1])[:, None]          # a loaded disk's centre is off the wall
        f = self.wforce[on]
        rec.wall_keys.append(np.stack([self.ids[d], w], axis=1).astype(np.int64))
        rec.wall_normal.append(-(f[:, 0] * n[:, 0] + f[:, 1] * n[:, 1]))
        rec.wall_tangential.append(-(f[:, 0] * n[:, 1] - f[:, 1] * n[:, 0]))
        rec.wall_direction.append(n)

    # ------------------------------------------------------------- results and checkpoints
    def peaks(self):
        """Per-contact peak normal force and its time, for every pair that ever closed."""
        live = np.nonzero(self.peak[:, 0] > 0)[0]
        return _peak_list(self.retired, [self._pair_key(self.ci[k], self.cj[k]) for k in live], self.peak[live])

    def wall_peaks(self):
        """((disk id, wall index) pairs, (peak normal force, time)) of every disk-wall contact that ever closed."""
        live = np.nonzero(self.wall_peak[:, 0] > 0)[0]
        d, w = self.wall_state
        return _peak_list(self.wall_retired, [(int(self.ids[d[k]]), int(w[k])) for k in live], self.wall_peak[live])

    def result(self) -> SimulationResult:
        rec = self._contact_rec
        dr = self._disk_rec
        er = self._energy_rec
        pairs, vals = self.peaks()
        if rec is not None and self._contact_stride == 1 and len(rec.time) >= 3:
            vals = self._refine_peak_times(pairs, vals)
        wpairs, wvals = self.wall_peaks()
        nd = 0 if dr is None else dr["idx"].size
        nt = 0 if rec is None else len(rec.time)
        walls = rec.wall_histories() if rec is not None and rec.walls else (
            np.zeros((0, 2), np.int64), np.zeros((nt, 0)), np.zeros((nt, 0)), np.zeros((nt, 0, 2)))
        return SimulationResult(
            contact_pairs=np.zeros((0, 2), np.int64) if rec is None else rec.pairs,
            contact_time=np.array([] if rec is None else rec.time),
            contact_normal=np.zeros((0, 0)) if rec is None else np.array(rec.normal).reshape(len(rec.time), -1),
            contact_tangential=np.zeros((0, 0)) if rec is None else np.array(rec.tangential).reshape(len(rec.time), -1),
            peak_pairs=pairs, peak_normal=vals[:, 0], peak_time=vals[:, 1],
            wall_peak_pairs=wpairs, wall_peak_normal=wvals[:, 0], wall_peak_time=wvals[:, 1],
            disk_ids=np.zeros(0, np.int64) if dr is None else self.ids[dr["idx"]],
            disk_time=np.array([] if dr is None else dr["time"]),
            disk_position=np.zeros((0, nd, 2)) if dr is None else np.array(dr["pos"]).reshape(-1, nd, 2),
            disk_velocity=np.zeros((0, nd, 2)) if dr is None else np.array(dr["vel"]).reshape(-1, nd, 2),
            disk_omega=np.zeros((0, nd)) if dr is None else np.array(dr["omega"]).reshape(-1, nd),
            disk_rotation=np.zeros((0, nd)) if dr is None else np.array(dr["theta"]).reshape(-1, nd),
            energy_time=np.array([] if er is None else er["time"]),
            energy={} if er is None else {k: np.array(v) for k, v in er.items() if k not in ("stride", "time")},
            assembly=self.assembly,
            parameters=self.parameters(),
            loading=self.loading,
            wall_contact_pairs=walls[0], wall_contact_normal=walls[1], wall_contact_tangential=walls[2],
            wall_contact_direction=walls[3],
        )

    def _refine_peak_times(self, pairs, vals):
        """Peak times between steps: a parabola through the three recorded samples around each maximum.

        Only for contacts recorded at every step whose recorded maximum is the peak the
        kernel kept; the peak force stays the largest force the run reached.
        """
        rec = self._contact_rec
        t = np.asarray(rec.time)
        fn = np.asarray(rec.normal).reshape(t.size, -1)
        where = {(int(a), int(b)): k for k, (a, b) in enumerate(rec.pairs)}
        out = vals.copy()
        for n, (a, b) in enumerate(pairs):
            k = where.get((int(a), int(b)))
            if k is None:
                continue
            j = int(np.argmax(fn[:, k]))
            if fn[j, k] == vals[n, 0] and abs(t[j] - vals[n, 1]) <= 0.5 * self.dt:
                out[n, 1] = parabolic_peak_time(t, fn[:, k])
        return out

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
            "tangential_damping_N_s_per_m": c.tangential_damping, "global_damping_N_s_per_m": c.global_damping,
            "n_disks": int(self.pos.shape[0]), "materials": [m.name for m in self.materials],
            "threads": numba.get_num_threads(),
        }

    _STATE = ("state", "theta", "ft_spring", "peak", "ft_wall", "wall_peak", "fext")

    def save_checkpoint(self, path, metadata: dict | None = None) -> None:
        """Write the whole state and the recorders to an npz file (data only, no pickle), atomically.

        ``metadata`` (JSON-serialisable, e.g. the scenario) is stored beside the state and
        returned by :func:`checkpoint_metadata`.  The file is written under a temporary name
        and renamed, so a crash never leaves a half-written checkpoint under ``path``.
        """
        import json

        from granwave.io.files import atomic_write

        data = {k: getattr(self, k) for k in self._STATE}
        data.update(granwave_checkpoint=np.array(CHECKPOINT_FORMAT), metadata=np.array(json.dumps(metadata or {})),
                    time=np.array(self.time), step_count=np.array(self.step_count), first=np.array(self._first),
                    work_loads=np.array(self.work_loads), travel=np.array(self.travel), row_ptr=self.row_ptr,
                    ci=self.ci, cj=self.cj, wall_d=self.wall_state[0], wall_w=self.wall_state[1])
        for k, v in self.dissipated.items():
            data[f"dissipated_{k}"] = np.array(v)
        for name, table in (("retired", self.retired), ("wall_retired", self.wall_retired)):
            keys = sorted(table)
            data[f"{name}_keys"] = np.array(keys, np.int64).reshape(-1, 2)
            data[f"{name}_values"] = np.array([table[k] for k in keys], float).reshape(-1, 2)
        rec = self._contact_rec
        if rec is not None:
            c = rec.pairs.shape[0]
            data.update(contact_pairs=rec.pairs, contact_time=np.array(rec.time), contact_stride=np.array(
                self._contact_stride), contact_i=self._rec_internal[0], contact_j=self._rec_internal[1],
                contact_normal=np.array(rec.normal, float).reshape(len(rec.time), c),
                contact_tangential=np.array(rec.tangential, float).reshape(len(rec.time), c))
            if rec.walls:      # ragged: each sample's contacts, concatenated, with their counts
                data["wall_rec_counts"] = np.array([k.shape[0] for k in rec.wall_keys], np.int64)
                data.update(zip(("wall_rec_keys", "wall_rec_normal", "wall_rec_tangential", "wall_rec_direction"),
                                rec.wall_samples()))
        dr = self._disk_rec
        if dr is not None:
            nd, nt = dr["idx"].size, len(dr["time"])
            data.update(disk_idx=dr["idx"], disk_stride=np.array(dr["stride"]), disk_time=np.array(dr["time"]),
                        disk_pos=np.array(dr["pos"], float).reshape(nt, nd, 2),
                        disk_vel=np.array(dr["vel"], float).reshape(nt, nd, 2),
                        disk_omega=np.array(dr["omega"], float).reshape(nt, nd),
                        disk_theta=np.array(dr["theta"], float).reshape(nt, nd))
        er = self._energy_rec
        if er is not None:
            data.update({f"energy_{k}": np.array(v) for k, v in er.items()})

        def write(tmp):
            with open(tmp, "wb") as fh:      # a handle: savez would add .npz to a name without it
                np.savez(fh, **data)
        atomic_write(path, write)

    def load_checkpoint(self, path) -> dict:
        """Restore a state written by :meth:`save_checkpoint` for the same scenario; returns its metadata."""
        data = read_checkpoint(path)
        if data["state"].shape != self.state.shape:
            raise ValueError(f"checkpoint {path}: it holds {data['state'].shape[0]} disks, the scenario "
                             f"{self.pos.shape[0]}; resume with the scenario that wrote it")
        self.row_ptr, self.ci, self.cj = data["row_ptr"], data["ci"], data["cj"]
        self.wall_state = (data["wall_d"], data["wall_w"])
        m = self.ci.size
        self.pair_keys = self.ci.astype(np.int64) * self.pos.shape[0] + self.cj
        self.stripe = int((self.cj - self.ci).max()) + 1 if m else max(1, self.pos.shape[0])
        nwc = self.wall_state[0].size
        self.wforce, self.wtorque = np.zeros((nwc, 2)), np.zeros(nwc)
        self.state[:] = data["state"]      # in place: pos, vel and omega are views of it
        self.theta, self.ft_spring, self.ft_wall = data["theta"], data["ft_spring"], data["ft_wall"]
        self.fext, self.wall_peak = data["fext"], data["wall_peak"]
        self.peak = _peak_table(m)          # by column, as the kernel reads it
        self.peak[:] = data["peak"]
        self.force = np.zeros((self.pos.shape[0], 4))
        self.travel = float(data["travel"]) if "travel" in data else 0.0   # so lists rebuild when they would have
        self.time, self.step_count = float(data["time"]), int(data["step_count"])
        self._first, self.work_loads = bool(data["first"]), float(data["work_loads"])
        self.dissipated = {k: float(data[f"dissipated_{k}"]) for k in self.dissipated}
        self.retired = {tuple(map(int, k)): v.copy() for k, v in zip(data["retired_keys"], data["retired_values"])}
        self.wall_retired = {tuple(map(int, k)): v.copy()
                             for k, v in zip(data["wall_retired_keys"], data["wall_retired_values"])}
        if "contact_pairs" in data:
            rec = ContactRecord(pairs=data["contact_pairs"], time=list(data["contact_time"]),
                                normal=list(data["contact_normal"]), tangential=list(data["contact_tangential"]),
                                walls="wall_rec_counts" in data)
            if rec.walls:
                cut = np.cumsum(data["wall_rec_counts"])
                rec.wall_keys, rec.wall_normal, rec.wall_tangential, rec.wall_direction = (
                    np.split(data[f"wall_rec_{k}"], cut)[:-1] for k in ("keys", "normal", "tangential", "direction"))
            self._contact_rec, self._contact_stride = rec, int(data["contact_stride"])
            self._rec_internal = (data["contact_i"], data["contact_j"])
        if "disk_idx" in data:
            self._disk_rec = {"idx": data["disk_idx"], "stride": int(data["disk_stride"]),
                              "time": list(data["disk_time"]), "pos": list(data["disk_pos"]),
                              "vel": list(data["disk_vel"]), "omega": list(data["disk_omega"]),
                              "theta": list(data["disk_theta"])}
        if "energy_stride" in data:
            self._energy_rec = {"stride": int(data["energy_stride"])} | {
                k: list(data[f"energy_{k}"]) for k in ("time", "kinetic", "elastic", "work_of_loads",
                                                       "local_damping", "friction", "global_damping")}
        # forces at the restored state without a tangential increment (they were stored before the save)
        saved = [a.copy() for a in (self.ft_spring, self.peak, self.ft_wall, self.wall_peak)]
        self._evaluate(0.0)
        for a, b in zip((self.ft_spring, self.peak, self.ft_wall, self.wall_peak), saved):
            a[:] = b
        return data["metadata"]


def read_checkpoint(path) -> dict:
    """The arrays of a granwave checkpoint (npz, loaded without pickle), or a ValueError saying what the file is not."""
    import json
    import zipfile

    data = None
    try:
        z = np.load(path, allow_pickle=False)
        if isinstance(z, np.lib.npyio.NpzFile):
            with z:
                data = {k: z[k] for k in z.files}
    except FileNotFoundError:
        raise ValueError(f"checkpoint {path}: no such file") from None
    except (OSError, ValueError, zipfile.BadZipFile, EOFError) as exc:
        raise ValueError(f"checkpoint {path}: not a granwave checkpoint (an npz file written by granwave run): "
                         f"{exc}; delete it and run again without --resume") from None
    if data is None or "granwave_checkpoint" not in data:
        raise ValueError(f"checkpoint {path}: not a granwave checkpoint (no granwave_checkpoint entry); delete it "
                         "and run again without --resume")
    if int(data["granwave_checkpoint"]) != CHECKPOINT_FORMAT:
        raise ValueError(f"checkpoint {path}: format {int(data['granwave_checkpoint'])}, this granwave reads "
                         f"{CHECKPOINT_FORMAT}; run again without --resume")
    data["metadata"] = json.loads(str(data["metadata"]))
    return data

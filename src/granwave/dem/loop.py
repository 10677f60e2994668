"""The compiled multi-step loop: many leapfrog steps of Paper B (eqs. 1-8) in one numba call.

One step is: kick and drift (``kernels.advance``), the pulses at the new time,
the contact and wall forces, then the recorders' samples that fall due.  The
loop leaves only when Python work is needed: the neighbour list must be
rebuilt (the step is then half done: the caller rebuilds and re-enters with
``resume_mid``), a disk's speed left double precision, or the steps are done.
``Simulation.step`` is this loop with one step, so the step-by-step path and
the compiled one give the same bits.

The loop is serial: it is the path of the small assemblies (``dem.threads``),
where a parallel region's wait would be most of a step.  Large assemblies step
the parallel kernels from Python instead, where a step's work dwarfs the calls.
"""

from __future__ import annotations

import numpy as np
import hashlib
from pathlib import Path

from numba import njit

from granwave.dem import kernels as K

DONE, REBUILD, OVERFLOW = 0, 1, 2
TRIANGULAR, HALF_SINE, TABLE = 0, 1, 2
WALL_CHUNKS = 8            # fixed, so the wall energy sums do not depend on the thread count

# scalar state, one float array: time, travel since the last rebuild, work of loads, dissipation
S_TIME, S_TRAVEL, S_WORK, S_LOCAL, S_FRICTION, S_GLOBAL, S_FIRST = range(7)
N_SCALARS = 7
# integer state: steps done, the sample counts of the contact, disk and energy recorders, and the law's
# three sub-model codes (read by the loop that is not compiled for one law)
I_STEP, I_NCONTACT, I_NDISK, I_NENERGY, I_LAW = range(5)
N_INTS = I_LAW + 3
# the laws with a loop of their own: the two presets (the report's linear law, Hertz-Mindlin) and LAMMPS's
# usual hertz/material + tsuji + mindlin.  The other combinations of sub-models share one loop that reads its
# law at run time: no compile of their own, at 7-15 % of speed on small assemblies (benchmarks/law_loops.py)
FROZEN_LAWS = ((K.NORMAL_HOOKE, K.DAMPING_VELOCITY, K.TANGENTIAL_LINEAR),
               (K.NORMAL_HERTZ, K.DAMPING_VELOCITY, K.TANGENTIAL_MINDLIN),
               (K.NORMAL_HERTZ, K.DAMPING_TSUJI, K.TANGENTIAL_MINDLIN))
RUNTIME_LAW = (-1, -1, -1)
# energy record columns
E_TIME, E_KINETIC, E_ELASTIC, E_WORK, E_LOCAL, E_FRICTION, E_GLOBAL = range(7)
ENERGY_COLUMNS = ("time", "kinetic", "elastic", "work_of_loads", "local_damping", "friction", "global_damping")


@njit(cache=True, error_model="numpy")
def pulse_amplitude(kind, peak, duration, rise, start, tab_t, tab_f, t):
    """F(t) / direction of one pulse: triangular, half-sine or a table (zero outside it)."""
    s = t - start
    if kind == TABLE:
        x = s + tab_t[0]
        if x < tab_t[0] or x > tab_t[-1]:
            return 0.0
        lo, hi = 0, tab_t.size          # the last tab_t[j] <= x, by bisection (np.searchsorted compiles 0.8 s)
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if tab_t[mid] <= x:
                lo = mid
            else:
                hi = mid
        j = min(lo, tab_t.size - 2)
        w = (x - tab_t[j]) / (tab_t[j + 1] - tab_t[j])
        return peak * (tab_f[j] + w * (tab_f[j + 1] - tab_f[j]))
    if s <= 0.0 or s >= duration:
        return 0.0
    if kind == HALF_SINE:
        return peak * np.sin(np.pi * s / duration)
    return peak * (s / rise if s < rise else (duration - s) / (duration - rise))


@njit(cache=True, error_model="numpy")
def apply_pulses(t, fext_static, fext, pk_kind, pk_val, pk_dir, tab_ptr, tab_t, tab_f, disk_ptr, pk_disks):
    """fext = static loads + every pulse at time t.  ``pk_val`` rows: peak, duration, rise, start."""
    for i in range(fext.shape[0]):      # element by element: a slice assignment compiles its shape-error message
        fext[i, 0] = fext_static[i, 0]
        fext[i, 1] = fext_static[i, 1]
    for p in range(pk_kind.shape[0]):
        a = pulse_amplitude(pk_kind[p], pk_val[p, 0], pk_val[p, 1], pk_val[p, 2], pk_val[p, 3],
                            tab_t[tab_ptr[p]:tab_ptr[p + 1]], tab_f[tab_ptr[p]:tab_ptr[p + 1]], t)
        for q in range(disk_ptr[p], disk_ptr[p + 1]):
            i = pk_disks[q]
            fext[i, 0] += a * pk_dir[p, 0]
            fext[i, 1] += a * pk_dir[p, 1]


@njit(cache=True, error_model="numpy")
def full_step_velocities(state, force, fext, has_wall, wall_force_disk, wall_torque_disk, cg, h, vel, omega):
    """v_n = v_(n-1/2) + h a_n at the force time (h = dt/2, 0 before the first step), into vel, omega."""
    for i in range(state.shape[0]):
        r = state[i, 5]
        fx = force[i, 0] + fext[i, 0] - cg * state[i, 2]
        fy = force[i, 1] + fext[i, 1] - cg * state[i, 3]
        tq = force[i, 2] - cg * r * r * state[i, 4]
        if has_wall:
            fx += wall_force_disk[i, 0]
            fy += wall_force_disk[i, 1]
            tq += wall_torque_disk[i]
        vel[i, 0] = state[i, 2] + h * fx * state[i, 6]
        vel[i, 1] = state[i, 3] + h * fy * state[i, 6]
        omega[i] = state[i, 4] + h * tq * state[i, 7]


@njit(cache=True, error_model="numpy")
def kinetic_energy(mass, fixed, vel, omega, radius):
    """Translational plus rotational energy of the free disks (I = m R^2 / 2)."""
    e = 0.0
    for i in range(mass.shape[0]):
        if not fixed[i]:
            e += 0.5 * mass[i] * (vel[i, 0] * vel[i, 0] + vel[i, 1] * vel[i, 1])
            e += 0.25 * mass[i] * radius[i] * radius[i] * omega[i] * omega[i]
    return e


@njit(cache=True, error_model="numpy")
def wall_sample(pos, wall_a, wall_b, cand_d, cand_w, wforce, out):
    """One sample of the disk-wall contacts into ``out`` (candidates, 4): F_n, F_t of the force the step
    applied (-(F_n n + F_t t)) and n, the unit vector from the centre to the wall; zeros where open."""
    for k in range(cand_d.shape[0]):
        fx = wforce[k, 0]
        fy = wforce[k, 1]
        if fx == 0.0 and fy == 0.0:
            out[k, 0] = 0.0
            out[k, 1] = 0.0
            out[k, 2] = 0.0
            out[k, 3] = 0.0
            continue
        w = cand_w[k]
        i = cand_d[k]
        vx, vy = K._to_wall(pos[i, 0], pos[i, 1], wall_a[w], wall_b[w])
        d = np.sqrt(vx * vx + vy * vy)       # a loaded disk's centre is off the wall
        nx = vx / d
        ny = vy / d
        out[k, 0] = -(fx * nx + fy * ny)
        out[k, 1] = -(fx * ny - fy * nx)
        out[k, 2] = nx
        out[k, 3] = ny


_LOOPS: dict = {}
# numba's disk cache of a function follows its own file only; the loop inlines kernels.py, so it is keyed
# on that file's text too (a frozen value), or an edit there would run the loop cached before it
KERNELS_SOURCE = hashlib.sha256(Path(K.__file__).read_bytes()).hexdigest()

def loop_kernel(law, single: bool):
    """The compiled loop for one law and one or many materials (built once a process, cached on disk by numba
    under its frozen choices); laws outside :data:`FROZEN_LAWS` get the loop that reads the law from ``ic``."""
    key = (tuple(law) if tuple(law) in FROZEN_LAWS else RUNTIME_LAW, single)
    if key not in _LOOPS:
        _LOOPS[key] = _build_loop(*key)
    return _LOOPS[key]


def _build_loop(frozen_law, single):
    """The loop with the kernels inlined (their prange loops run as plain loops) and ``law``, ``single``
    frozen.  Only ints and bools are frozen: numba keys its disk cache on the frozen values, which a
    frozen function object would make new in every process.  Fast-math only as reassociation (it lets the
    contact loop vectorise) and no signed zeros: the overflow check must still see a NaN or an infinite speed,
    and fused or reciprocal arithmetic would leave rounding where a force must be exactly zero."""
    frozen = frozen_law != RUNTIME_LAW
    kernels_source = KERNELS_SOURCE

    @njit(cache=True, error_model="numpy", fastmath={"reassoc", "nsz"})
    def loop(nsteps, resume_mid, evaluate_only, dt, cg, skin, sc, ic,
             state, theta, force, material, mass, fixed, row_ptr, ci, cj, stripe, pair_params, ft_spring, peak_f,
             peak_t, wall_a, wall_b, wall_mat, cand_d, cand_w, ft_wall, wforce, wtorque, wall_peak, wall_force_disk,
             wall_torque_disk, has_ext, fext, fext_static,
             pk_kind, pk_val, pk_dir, tab_ptr, tab_t, tab_f, disk_ptr, pk_disks, prev,
             c_stride, c_i, c_j, c_kidx, c_time, c_fn, c_ft, c_walls, c_wall,
             d_stride, d_idx, d_time, d_pos, d_vel, d_omega, d_theta,
             e_stride, e_buf, vel_full, omega_full):
        """Advance up to ``nsteps`` steps; returns (steps done, DONE | REBUILD | OVERFLOW).  ``evaluate_only``:
        the forces at the current state with increments over ``dt``, nothing else (the engine's start)."""
        if len(kernels_source) == 0:     # never: it only puts the kernels' text in the cache key
            return 0, DONE
        # numba prunes the branch not taken: frozen, the law stays a literal the kernels specialise on
        if frozen:
            law = frozen_law
        else:
            law = (ic[I_LAW], ic[I_LAW + 1], ic[I_LAW + 2])
        flat = state.reshape(-1)
        fflat = force.reshape(-1)
        has_wall = cand_d.shape[0] > 0
        pos = state[:, 0:2]
        vel = state[:, 2:4]
        omega = state[:, 4]
        radius = state[:, 5]
        npulse_disks = pk_disks.shape[0]
        c_first = ic[I_NCONTACT]        # c_wall holds this call's samples only
        for s in range(nsteps):
            if not (s == 0 and resume_mid):
                vmax2, work, dglob = K.advance(flat, theta, fflat, stripe, has_wall, wall_force_disk,
                                             wall_torque_disk, has_ext, fext, cg, dt,
                                             0.5 if sc[S_FIRST] != 0.0 else 1.0)
                sc[S_FIRST] = 0.0
                sc[S_WORK] += work
                sc[S_GLOBAL] += dglob
                ic[I_STEP] += 1
                sc[S_TIME] = ic[I_STEP] * dt
                if not vmax2 < np.inf:
                    return s, OVERFLOW
                sc[S_TRAVEL] += np.sqrt(vmax2) * dt
                if sc[S_TRAVEL] > 0.5 * skin:
                    return s, REBUILD
            t = sc[S_TIME]
            if pk_kind.shape[0] and not evaluate_only:
                for q in range(npulse_disks):
                    prev[q, 0] = fext[pk_disks[q], 0]
                    prev[q, 1] = fext[pk_disks[q], 1]
                apply_pulses(t, fext_static, fext, pk_kind, pk_val, pk_dir, tab_ptr, tab_t, tab_f, disk_ptr,
                             pk_disks)
                # trapezoidal work of the pulses: the kick took F_n . v_(n+1/2) dt, add half the change
                for p in range(pk_kind.shape[0]):
                    acc = 0.0
                    for q in range(disk_ptr[p], disk_ptr[p + 1]):
                        i = pk_disks[q]
                        acc += (fext[i, 0] - prev[q, 0]) * vel[i, 0] + (fext[i, 1] - prev[q, 1]) * vel[i, 1]
                    sc[S_WORK] += 0.5 * dt * acc
            dd, df = K.serial_disk_forces(law, single, flat, material, row_ptr, ci, cj, stripe, pair_params, dt,
                                    ft_spring, peak_f, peak_t, t, fflat)
            if has_wall:
                wd, wf = K.wall_forces(pos, vel, omega, radius, material, wall_a, wall_b, wall_mat, cand_d, cand_w,
                                     pair_params, law, dt, ft_wall, wforce, wtorque, wall_peak, t, WALL_CHUNKS)
                K.scatter_wall(cand_d, wforce, wtorque, wall_force_disk, wall_torque_disk)
                dd += wd
                df += wf
            sc[S_LOCAL] += dd
            sc[S_FRICTION] += df
            if evaluate_only:
                return 0, DONE
            step = ic[I_STEP]
            if c_stride > 0 and step % c_stride == 0:
                r = ic[I_NCONTACT]
                c_time[r] = t
                K.pair_forces(state, material, c_i, c_j, c_kidx, pair_params, law, ft_spring, c_fn[r], c_ft[r])
                if c_walls:
                    wall_sample(pos, wall_a, wall_b, cand_d, cand_w, wforce, c_wall[r - c_first])
                ic[I_NCONTACT] = r + 1
            need_d = d_stride > 0 and step % d_stride == 0
            need_e = e_stride > 0 and step % e_stride == 0
            if need_d or need_e:
                full_step_velocities(state, force, fext, has_wall, wall_force_disk, wall_torque_disk, cg,
                                     0.5 * dt, vel_full, omega_full)
            if need_d:
                r = ic[I_NDISK]
                d_time[r] = t
                for q in range(d_idx.shape[0]):
                    i = d_idx[q]
                    d_pos[r, q, 0] = state[i, 0]
                    d_pos[r, q, 1] = state[i, 1]
                    d_vel[r, q, 0] = vel_full[i, 0]
                    d_vel[r, q, 1] = vel_full[i, 1]
                    d_omega[r, q] = omega_full[i]
                    d_theta[r, q] = theta[i]
                ic[I_NDISK] = r + 1
            if need_e:
                r = ic[I_NENERGY]
                e = K.elastic_energy(law, pos, radius, material, row_ptr, cj, ft_spring, pair_params)
                if has_wall:
                    e += K.wall_elastic_energy(law, pos, radius, material, wall_a, wall_b, wall_mat, cand_d, cand_w, ft_wall,
                                      pair_params)
                e_buf[r, E_TIME] = t
                e_buf[r, E_KINETIC] = kinetic_energy(mass, fixed, vel_full, omega_full, radius)
                e_buf[r, E_ELASTIC] = e
                e_buf[r, E_WORK] = sc[S_WORK]
                e_buf[r, E_LOCAL] = sc[S_LOCAL]
                e_buf[r, E_FRICTION] = sc[S_FRICTION]
                e_buf[r, E_GLOBAL] = sc[S_GLOBAL]
                ic[I_NENERGY] = r + 1
        return nsteps, DONE

    return loop

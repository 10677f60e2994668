"""Numba kernels of the distinct element engine (Paper B eqs. 1-8, Paper C eqs. 2.1-2.8).

Pure functions over arrays. Disks are held in a spatially sorted internal order;
contacts are a half neighbour list in CSR rows (partners j > i), evaluated in
stripes so that threads never write the same disk and every disk sums its
forces in an order fixed by the stripes: results do not depend on the number
of threads.

Sign conventions follow Paper B Fig. 1: ``n`` points from disk i (disk 1) to
disk j (disk 2), ``t = (n_y, -n_x)``, so that the relative tangential velocity is
eq. 2, ``v_t = (v_i - v_j).t - (w_i R_i + w_j R_j)``.  The force on disk j is
``Fn n + Ft t`` and on disk i its negative; the torques are ``Ft R``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange
from numba.core import types
from numba.core.compiler import Compiler
from numba.extending import overload

# A law is one code per role, (normal, damping, tangential), frozen into each force kernel as a constant;
# granwave.dem.contact_models holds the sub-model classes that own them.
NORMAL_HOOKE, NORMAL_HERTZ = 0, 1
DAMPING_VELOCITY, DAMPING_MASS_VELOCITY, DAMPING_VISCOELASTIC, DAMPING_TSUJI = 0, 1, 2, 3
TANGENTIAL_LINEAR, TANGENTIAL_MINDLIN = 0, 1
LAW_LINEAR = (NORMAL_HOOKE, DAMPING_VELOCITY, TANGENTIAL_LINEAR)
LAW_HERTZ = (NORMAL_HERTZ, DAMPING_VELOCITY, TANGENTIAL_MINDLIN)

# columns of the per-material-pair parameter table; P_RHOH is rho*h of the first material's disks (the
# wall kernel's disk mass, rho pi R^2 h)
P_KN, P_KT, P_CN, P_CT, P_MU, P_COH, P_ESTAR, P_GSTAR, P_RHOH = range(9)
N_PAIR_PARAMS = 9
PAD = 8  # per-thread accumulators a cache line apart (no false sharing)


# ----------------------------------------------------------------- neighbour search
@njit(cache=True, inline="always", error_model="numpy")
def _bucket(cx, cy, ncx, nbucket):
    """Cell (cx, cy)'s list: the cell itself on a dense grid (nbucket = 0), else a hash of it."""
    if nbucket == 0:
        return cy * ncx + cx
    return ((cx * 73856093) ^ (cy * 19349663)) & (nbucket - 1)


@njit(cache=True, error_model="numpy")
def bin_disks(pos, cell_size):
    """Counting sort of disks into square cells; returns the grid and the cell lists.

    A dense grid while it has no more than about 2 cells a disk; beyond (a disk
    flung far from the rest) the cells are hashed into a power-of-two table of
    about 2 lists a disk, so memory and time stay O(n) however far disks fly.
    """
    n = pos.shape[0]
    xmin, ymin, xmax, ymax = pos[0, 0], pos[0, 1], pos[0, 0], pos[0, 1]
    for i in range(n):          # by hand: numpy's min and max compile their empty-array errors, 1 s a process
        xmin = min(xmin, pos[i, 0])
        ymin = min(ymin, pos[i, 1])
        xmax = max(xmax, pos[i, 0])
        ymax = max(ymax, pos[i, 1])
    ncx = int((xmax - xmin) / cell_size) + 1
    ncy = int((ymax - ymin) / cell_size) + 1
    nbucket = 0
    nlist = ncx * ncy
    if float(ncx) * float(ncy) > 2.0 * n + 64:
        nbucket = 64
        while nbucket < 2 * n:
            nbucket *= 2
        nlist = nbucket
    cell_x = np.empty(n, np.int64)
    cell_y = np.empty(n, np.int64)
    cell_of = np.empty(n, np.int64)
    count = np.zeros(nlist + 1, np.int64)
    for i in range(n):
        cx = int((pos[i, 0] - xmin) / cell_size)
        cy = int((pos[i, 1] - ymin) / cell_size)
        cell_x[i] = cx
        cell_y[i] = cy
        c = _bucket(cx, cy, ncx, nbucket)
        cell_of[i] = c
        count[c + 1] += 1
    for c in range(nlist):
        count[c + 1] += count[c]
    start = count.copy()
    members = np.empty(n, np.int64)
    fill = count[:-1].copy()
    for i in range(n):
        c = cell_of[i]
        members[fill[c]] = i
        fill[c] += 1
    return xmin, ymin, ncx, ncy, nbucket, cell_x, cell_y, start, members


@njit(cache=True, error_model="numpy")
def _row_candidates(i, pos, radius, skin, ncx, ncy, nbucket, cell_x, cell_y, start, members, out, write):
    """Neighbours of disk i within ``skin`` (counted, or written to ``out``)."""
    cx = cell_x[i]
    cy = cell_y[i]
    m = 0
    for dy in range(-1, 2):
        yy = cy + dy
        if yy < 0 or yy >= ncy:
            continue
        for dx in range(-1, 2):
            xx = cx + dx
            if xx < 0 or xx >= ncx:
                continue
            c = _bucket(xx, yy, ncx, nbucket)
            for s in range(start[c], start[c + 1]):
                j = members[s]
                # a hashed list also holds other cells' disks: take j only from its own cell
                if j <= i or cell_x[j] != xx or cell_y[j] != yy:
                    continue
                ddx = pos[j, 0] - pos[i, 0]
                ddy = pos[j, 1] - pos[i, 1]
                reach = radius[i] + radius[j] + skin
                if ddx * ddx + ddy * ddy < reach * reach:
                    if write:
                        out[m] = j
                    m += 1
    return m


@njit(cache=True, parallel=True, error_model="numpy")
def build_pairs(pos, radius, skin, cell_size):
    """Half neighbour list (partners j > i) of pairs closer than ``skin`` (gap), rows sorted by j.

    ``pos``: x, y in its first two columns (the engine hands its packed state, C-ordered at any size, so one
    compile serves every assembly)."""
    n = pos.shape[0]
    xmin, ymin, ncx, ncy, nbucket, cell_x, cell_y, start, members = bin_disks(pos, cell_size)
    counts = np.zeros(n + 1, np.int64)
    dummy = np.empty(0, np.int32)
    for i in prange(n):
        counts[i + 1] = _row_candidates(np.int64(i), pos, radius, skin, ncx, ncy, nbucket, cell_x, cell_y, start,
                                        members, dummy, False)
    for i in range(n):
        counts[i + 1] += counts[i]
    cj = np.empty(counts[n], np.int32)
    ci = np.empty(counts[n], np.int32)
    for i in prange(n):
        a = counts[i]
        row = cj[a:counts[i + 1]]
        _row_candidates(np.int64(i), pos, radius, skin, ncx, ncy, nbucket, cell_x, cell_y, start, members, row, True)
        # insertion sort: rows are short and must be ordered for the history merge
        for p in range(1, row.shape[0]):
            v = row[p]
            q = p - 1
            while q >= 0 and row[q] > v:
                row[q + 1] = row[q]
                q -= 1
            row[q + 1] = v
        for p in range(a, counts[i + 1]):
            ci[p] = i
    return counts, ci, cj


@njit(cache=True, parallel=True, error_model="numpy")
def merge_history(old_ptr, old_cj, old_state, new_ptr, new_cj, new_state, matched):
    """Carry per-contact state (tangential spring, peaks) from the old list to the new one.

    ``old_state``/``new_state`` are (k, M) arrays, C-ordered whatever M (one compile for every list);
    ``matched[k_old]`` is set where the old pair survives, so the caller can retire the others.
    """
    n = new_ptr.shape[0] - 1
    for i in prange(n):
        p = old_ptr[i]
        pe = old_ptr[i + 1]
        for q in range(new_ptr[i], new_ptr[i + 1]):
            j = new_cj[q]
            while p < pe and old_cj[p] < j:
                p += 1
            if p < pe and old_cj[p] == j:
                for c in range(old_state.shape[0]):
                    new_state[c, q] = old_state[c, p]
                matched[p] = True
                p += 1


# ----------------------------------------------------------------- contact law
# Each role function takes the role's code first.  Where the code is frozen in a kernel (a literal type: the
# closures of _force_kernel) the overload inlines that code's implementation alone, so the pair loop has no
# branch left and vectorises; where it is known only at run time (pair_forces, the energies) it branches.
def _frozen(code, implementations: dict):
    """The implementation of a code frozen at compile time, or None where the code is a run-time value."""
    return implementations[code.literal_value] if isinstance(code, types.IntegerLiteral) else None


@njit(cache=True, inline="always", error_model="numpy")
def _hooke(overlap, kn, estar, rstar):
    """Paper B eq. 5 integrated from first touch: F = Kn overlap."""
    return kn * overlap, 0.5 * kn * overlap * overlap, np.sqrt(rstar * overlap), kn


@njit(cache=True, inline="always", error_model="numpy")
def _hertz(overlap, kn, estar, rstar):
    """F = 4/3 E* a overlap, a = sqrt(R* overlap) (LAMMPS gran_sub_mod_normal hertz); energy 2/5 F overlap."""
    a = np.sqrt(rstar * overlap)
    ksec = 4.0 / 3.0 * estar * a
    f = ksec * overlap
    return f, 0.4 * f * overlap, a, ksec


def _normal_law(normal, overlap, kn, estar, rstar):
    """Elastic normal force, its energy, the contact radius a = sqrt(R* overlap) and F/overlap (numba only)."""
    raise NotImplementedError


@overload(_normal_law, inline="always", prefer_literal=True)
def _normal_law_overload(normal, overlap, kn, estar, rstar):
    f = _frozen(normal, {NORMAL_HOOKE: _hooke, NORMAL_HERTZ: _hertz})
    if f is not None:
        return lambda normal, overlap, kn, estar, rstar: f(overlap, kn, estar, rstar)

    def branching(normal, overlap, kn, estar, rstar):
        if normal == NORMAL_HOOKE:
            return _hooke(overlap, kn, estar, rstar)
        return _hertz(overlap, kn, estar, rstar)
    return branching


@njit(cache=True, inline="always", error_model="numpy")
def _velocity(c, meff, a, ksec):
    return c


@njit(cache=True, inline="always", error_model="numpy")
def _mass_velocity(c, meff, a, ksec):
    return c * meff


@njit(cache=True, inline="always", error_model="numpy")
def _viscoelastic(c, meff, a, ksec):
    return c * meff * a


@njit(cache=True, inline="always", error_model="numpy")
def _tsuji(c, meff, a, ksec):
    return c * np.sqrt(meff * ksec)


def _damping_coefficient(damping, c, meff, a, ksec):
    """The normal dashpot C (N s/m) of the damping model from its coefficient c (LAMMPS gran_sub_mod_damping):
    ``velocity`` c; ``mass_velocity`` c m*; ``viscoelastic`` c m* a; ``tsuji`` c sqrt(m* F_el/overlap), with
    c = sqrt(2) alpha(e) from the sub-model (numba only)."""
    raise NotImplementedError


@overload(_damping_coefficient, inline="always", prefer_literal=True)
def _damping_coefficient_overload(damping, c, meff, a, ksec):
    f = _frozen(damping, {DAMPING_VELOCITY: _velocity, DAMPING_MASS_VELOCITY: _mass_velocity,
                          DAMPING_VISCOELASTIC: _viscoelastic, DAMPING_TSUJI: _tsuji})
    if f is not None:
        return lambda damping, c, meff, a, ksec: f(c, meff, a, ksec)

    def branching(damping, c, meff, a, ksec):
        if damping == DAMPING_VELOCITY:
            return _velocity(c, meff, a, ksec)
        if damping == DAMPING_MASS_VELOCITY:
            return _mass_velocity(c, meff, a, ksec)
        if damping == DAMPING_VISCOELASTIC:
            return _viscoelastic(c, meff, a, ksec)
        return _tsuji(c, meff, a, ksec)
    return branching


@njit(cache=True, inline="always", error_model="numpy")
def _linear_spring(kt, gstar, a):
    return kt


@njit(cache=True, inline="always", error_model="numpy")
def _mindlin(kt, gstar, a):
    return 8.0 * gstar * a


def _tangential_stiffness(tangential, kt, gstar, a):
    """Tangential spring stiffness: K_t (Paper B eq. 6) or Mindlin's no-slip 8 G* a (numba only).  At a = 0 it
    is the stiffness that holds a released spring's energy (none for Mindlin)."""
    raise NotImplementedError


@overload(_tangential_stiffness, inline="always", prefer_literal=True)
def _tangential_stiffness_overload(tangential, kt, gstar, a):
    f = _frozen(tangential, {TANGENTIAL_LINEAR: _linear_spring, TANGENTIAL_MINDLIN: _mindlin})
    if f is not None:
        return lambda tangential, kt, gstar, a: f(kt, gstar, a)

    def branching(tangential, kt, gstar, a):
        if tangential == TANGENTIAL_LINEAR:
            return _linear_spring(kt, gstar, a)
        return _mindlin(kt, gstar, a)
    return branching


@njit(cache=True, inline="always", error_model="numpy")
def _contact(law, ov, vn, vt, rstar, meff, kn, kt, cn, ct, mu, coh, estar, gstar, dt, ft_old):
    """One closed contact: (Fn, Ft total, new tangential spring, damping loss, friction loss).

    Paper B eqs. 3, 5-7 and the local dashpots of eq. 8, each role by its sub-model; no tension.
    Written with selects, not branches, so that the pair loop vectorises.
    """
    fel, _, a, ksec = _normal_law(law[0], ov, kn, estar, rstar)
    kt = _tangential_stiffness(law[2], kt, gstar, a)
    fn = max(fel + _damping_coefficient(law[1], cn, meff, a, ksec) * vn, 0.0)
    ddamp = (fn - fel) * vn * dt
    ftrial = ft_old + kt * vt * dt
    fdamp = ct * vt
    ftot = ftrial + fdamp
    limit = mu * fn + coh
    slip = abs(ftot) > limit
    fs = limit if ftot > 0.0 else -limit
    # slipping, the spring went from ft_old to fs over the step's tangential displacement (ftrial - ft_old) / kt:
    # the work put in, by the trapezoid the integrator's energy follows, less what the spring gained, is lost
    # to friction: (ft_old + fs)(ftrial - fs) / 2kt.  (Counting the drop of a spring from ftrial to fs,
    # (ftrial^2 - fs^2) / 2kt, adds (ftrial - fs)^2 / 2kt a step while it slides: first order in dt.)
    dfric = (ft_old + fs) * (ftrial - fs) * (0.5 / kt if kt > 0.0 else 0.0)
    return (fn, fs if slip else ftot, fs if slip else ftrial, ddamp if slip else ddamp + fdamp * vt * dt,
            dfric if slip else 0.0)


@njit(cache=True, inline="always", error_model="numpy")
def _effective_mass(inv_i, inv_j):
    """m* = 1 / (1/m_i + 1/m_j); a fixed disk (1/m = 0) is infinitely heavy, and two fixed ones get 0."""
    s = inv_i + inv_j
    return 1.0 / s if s > 0.0 else 0.0


BLOCK = 256  # pairs evaluated as vectors before their forces are scattered to the disks


@njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _pair_block(law, single, k0, m, state, material, ci, cj, pair_params, dt, ft_spring, peak_f, peak_t, time_now,
                fxa, fya, fta, dda, dfa):
    """Contact law of pairs k0 .. k0+m-1 into fxa, fya (force on disk j) and fta (Ft).

    Branch-free, with unsigned indices and ``law``/``single`` constant at every
    call site, so LLVM vectorises it with gathers.  Open pairs get zero force;
    their tangential history restarts when they close again, and the energy the
    released linear spring held is lost (counted as friction).  The energy each pair loses to local
    damping and to friction goes to ``dda`` and ``dfa``: no sum in the loop, so it vectorises without
    fast-math reassociation.
    """
    m0 = material[0]            # ``single``: every disk is of this material (walls may be of others)
    kn, kt, cn, ct, mu, coh, estar, gstar = (pair_params[m0, m0, P_KN], pair_params[m0, m0, P_KT],
                                             pair_params[m0, m0, P_CN], pair_params[m0, m0, P_CT],
                                             pair_params[m0, m0, P_MU], pair_params[m0, m0, P_COH],
                                             pair_params[m0, m0, P_ESTAR], pair_params[m0, m0, P_GSTAR])
    for q in range(m):
        k = np.uint64(k0 + q)
        i = np.uint64(ci[k])
        j = np.uint64(cj[k])
        if not single:
            mi = material[i]
            mj = material[j]
            kn, kt, cn, ct = (pair_params[mi, mj, P_KN], pair_params[mi, mj, P_KT], pair_params[mi, mj, P_CN],
                              pair_params[mi, mj, P_CT])
            mu, coh, estar, gstar = (pair_params[mi, mj, P_MU], pair_params[mi, mj, P_COH],
                                     pair_params[mi, mj, P_ESTAR], pair_params[mi, mj, P_GSTAR])
        i8 = i * np.uint64(8)
        j8 = j * np.uint64(8)
        dx = state[j8] - state[i8]
        dy = state[j8 + np.uint64(1)] - state[i8 + np.uint64(1)]
        ri = state[i8 + np.uint64(5)]
        rj = state[j8 + np.uint64(5)]
        rsum = ri + rj
        d2 = dx * dx + dy * dy
        touch = d2 < rsum * rsum
        d = np.sqrt(d2)
        inv = 1.0 / d
        nx = dx * inv
        ny = dy * inv
        rvx = state[i8 + np.uint64(2)] - state[j8 + np.uint64(2)]
        rvy = state[i8 + np.uint64(3)] - state[j8 + np.uint64(3)]
        vn = rvx * nx + rvy * ny                                                                    # eq. 1
        vt = rvx * ny - rvy * nx - (state[i8 + np.uint64(4)] * ri + state[j8 + np.uint64(4)] * rj)  # eq. 2
        rstar = ri * rj / rsum
        meff = _effective_mass(state[i8 + np.uint64(6)], state[j8 + np.uint64(6)])
        fold = ft_spring[k]
        fn, ft, fs, dd, df = _contact(law, max(rsum - d, 0.0), vn, vt, rstar, meff, kn, kt, cn, ct, mu, coh, estar,
                                      gstar, dt, fold)
        kt0 = _tangential_stiffness(law[2], kt, gstar, 0.0)      # the released spring's stiffness
        released = fold * fold * (0.5 / kt0) if kt0 > 0.0 else 0.0
        fn = fn if touch else 0.0
        ft = ft if touch else 0.0
        ft_spring[k] = fs if touch else 0.0
        dda[q] = dd if touch else 0.0
        dfa[q] = df if touch else released
        pk = peak_f[k]
        up = fn > pk
        peak_f[k] = fn if up else pk
        peak_t[k] = time_now if up else peak_t[k]
        fxa[q] = fn * nx + ft * ny
        fya[q] = fn * ny - ft * nx
        fta[q] = ft


@njit(cache=True, inline="always", error_model="numpy", fastmath=True)
def _disk_forces(law, single, state, material, row_ptr, ci, cj, stripe, pair_params, dt, ft_spring, peak_f, peak_t,
                 time_now, out):
    """:func:`disk_forces` for one law and one or many materials, inlined into a kernel of its own.

    Each kernel then holds one copy of the pair loop with ``law`` and ``single``
    constant, which is what lets LLVM vectorise it.
    """
    out[:] = 0.0
    n = row_ptr.shape[0] - 1
    nstripe = (n + stripe - 1) // stripe
    loss = np.zeros((nstripe, 2))
    for phase in range(2):
        for h in prange((nstripe - phase + 1) // 2):
            st = 2 * h + phase
            # block by block: the law as vectors, then the scatter in pair order
            fxa = np.empty(BLOCK)
            fya = np.empty(BLOCK)
            fta = np.empty(BLOCK)
            dda = np.empty(BLOCK)
            dfa = np.empty(BLOCK)
            acc_damp = 0.0
            acc_fric = 0.0
            k_end = row_ptr[min(n, (st + 1) * stripe)]
            for k0 in range(row_ptr[st * stripe], k_end, BLOCK):
                m = min(BLOCK, k_end - k0)
                _pair_block(law, single, k0, m, state, material, ci, cj, pair_params, dt, ft_spring, peak_f, peak_t,
                            time_now, fxa, fya, fta, dda, dfa)
                for q in range(m):
                    acc_damp += dda[q]
                    acc_fric += dfa[q]
                    k = np.uint64(k0 + q)
                    i4 = np.uint64(ci[k]) * np.uint64(4)
                    j4 = np.uint64(cj[k]) * np.uint64(4)
                    out[j4] += fxa[q]
                    out[j4 + np.uint64(1)] += fya[q]
                    out[j4 + np.uint64(2)] += fta[q] * state[j4 + j4 + np.uint64(5)]
                    out[i4] -= fxa[q]
                    out[i4 + np.uint64(1)] -= fya[q]
                    out[i4 + np.uint64(2)] += fta[q] * state[i4 + i4 + np.uint64(5)]
            loss[st, 0] = acc_damp
            loss[st, 1] = acc_fric
    tot = in_order(loss)
    return tot[0], tot[1]


class NoAliasCompiler(Compiler):
    """numba's pipeline, with the array arguments declared not to alias one another, as numba declares the
    bodies of its parallel loops.  Without it LLVM does not vectorise the serial contact pass: 1.8x slower on
    linear contacts and 3.5x on Hertz ones at 80,000 disks (benchmarks/README.md)."""

    def __init__(self, typingctx, targetctx, library, args, return_type, flags, locals):
        flags = flags.copy()
        flags.noalias = True
        super().__init__(typingctx, targetctx, library, args, return_type, flags, locals)


@njit(cache=True, error_model="numpy", fastmath={"reassoc", "nsz"}, pipeline_class=NoAliasCompiler)
def serial_disk_forces(law, single, flat, material, row_ptr, ci, cj, stripe, pair_params, dt, ft_spring, peak_f,
                       peak_t, t, fflat):
    """The loop's contact pass, compiled apart so that its arrays can be declared apart: each is its own
    buffer (the peaks two columns of one, whose elements never meet; tests/dem/test_engine_loop.py checks)."""
    return _disk_forces(law, single, flat, material, row_ptr, ci, cj, stripe, pair_params, dt, ft_spring,
                        peak_f, peak_t, t, fflat)


def _force_kernel(law, single):
    """A parallel kernel of :func:`_disk_forces` with ``law`` and ``single`` frozen as constants.

    numba caches each closure under the hash of its frozen values.  Fast-math only as reassociation and no
    signed zeros, as the compiled loop: with every fast-math flag, the kernel a process compiled and the same
    kernel loaded from numba's cache gave different last bits from the second step on.
    """
    @njit(cache=True, parallel=True, error_model="numpy", fastmath={"reassoc", "nsz"})
    def kernel(state, material, row_ptr, ci, cj, stripe, pair_params, dt, ft_spring, peak_f, peak_t, t, out):
        return _disk_forces(law, single, state, material, row_ptr, ci, cj, stripe, pair_params, dt, ft_spring,
                            peak_f, peak_t, t, out)
    return kernel


# (law, one material) -> its kernel, compiled on first use
_FORCE_KERNELS: dict = {}


def one_material(material) -> bool:
    """Whether every disk is of one material: the pair loop then reads that pair's constants once, not a pair
    at a time (the walls' materials do not count: their contacts have a loop of their own)."""
    return bool((material == material[0]).all())


def disk_forces(state, material, row_ptr, ci, cj, stripe, pair_params, law, dt, ft_spring, peak_f, peak_t, time_now,
                out, single: bool):
    """Contact force and torque on every disk from the half list (Paper B eqs. 1-8).

    ``state`` is the packed state (x, y, vx, vy, omega, R, 1/m, 1/I a disk, one
    cache line) flattened; ``out`` (flat, 4 a disk) receives (Fx, Fy, torque);
    ``peak_f``/``peak_t`` hold each pair's peak normal force and its time.
    Rows (disk i, its partners j > i) are cut into stripes of ``stripe`` disks,
    where ``stripe`` exceeds every j - i: a stripe then writes only to itself and
    the next one, so even stripes run in parallel, then odd ones, without races.
    Within a stripe the law runs over blocks of ``BLOCK`` pairs as SIMD vectors
    (gathers of the packed state), and the block's forces are then scattered to
    its disks in pair order.  The order in which any disk's forces are summed is
    fixed by the pair order, not by the threads, so results do not depend on the
    thread count.  Returns the energy lost in this step to local damping and to
    friction slip.  ``single``: every disk is of one material (:func:`one_material`).
    Compiled with reassociation (and no signed zeros) as its only fast-math: every
    value stays finite (the "no friction limit" is 1e250, not inf), and the
    reassociation is fixed at compile time, so results stay bit-identical whatever
    the thread count, and whether this process compiled the kernel or loaded it
    from numba's cache.
    """
    key = (tuple(law), bool(single))
    if key not in _FORCE_KERNELS:
        _FORCE_KERNELS[key] = _force_kernel(*key)
    return _FORCE_KERNELS[key](state, material, row_ptr, ci, cj, stripe, pair_params, dt, ft_spring, peak_f, peak_t, time_now,
                  out)


@njit(cache=True, parallel=True, inline="always", error_model="numpy")
def pair_forces(state, material, ci, cj, kidx, pair_params, law, ft_spring, fn_out, ft_out):
    """Normal and total tangential force of chosen pairs at the last evaluation (for recorders).

    Evaluates the law with a zero increment on the stored spring, which gives the
    force of that evaluation; a spring stored at the slip limit slipped, and its
    force is the limit.
    ``kidx`` is each pair's place in the contact list, -1 when it is not listed.
    """
    for q in prange(ci.shape[0]):
        i = ci[q]
        j = cj[q]
        fn_out[q] = 0.0
        ft_out[q] = 0.0
        if kidx[q] < 0:
            continue
        dx = state[j, 0] - state[i, 0]
        dy = state[j, 1] - state[i, 1]
        ri = state[i, 5]
        rj = state[j, 5]
        rsum = ri + rj
        d2 = dx * dx + dy * dy
        if d2 >= rsum * rsum:
            continue
        d = np.sqrt(d2)
        nx = dx / d
        ny = dy / d
        rvx = state[i, 2] - state[j, 2]
        rvy = state[i, 3] - state[j, 3]
        vn = rvx * nx + rvy * ny
        vt = rvx * ny - rvy * nx - (state[i, 4] * ri + state[j, 4] * rj)
        prm = pair_params[material[i], material[j]]
        spring = ft_spring[kidx[q]]
        fn, ft, _, _, _ = _contact(law, rsum - d, vn, vt, ri * rj / rsum, _effective_mass(state[i, 6], state[j, 6]),
                                   prm[P_KN], prm[P_KT], prm[P_CN], prm[P_CT], prm[P_MU], prm[P_COH], prm[P_ESTAR],
                                   prm[P_GSTAR], 0.0, spring)
        if abs(spring) >= (prm[P_MU] * fn + prm[P_COH]) * (1.0 - 1e-9):
            ft = spring  # it slipped: the force sat at the limit, whatever the tangential dashpot adds now
        fn_out[q] = fn
        ft_out[q] = ft


@njit(cache=True, parallel=True, inline="always", error_model="numpy")
def wall_forces(pos, vel, omega, radius, material, wall_a, wall_b, wall_mat, cand_disk, cand_wall,
                pair_params, law, dt, ft_wall, wforce, wtorque, peak_wall, time_now, nchunk):
    """Disk-wall contacts: rigid straight segments with the same contact law.

    The wall plays disk j at rest with infinite radius and mass (m* = m_i = rho h pi R^2, from the table's
    P_RHOH).  Per candidate pair the force on the disk is written to ``wforce`` and its torque to ``wtorque``.
    """
    m = cand_disk.shape[0]
    loss = np.zeros((nchunk, PAD))      # damping, friction: a chunk's own cache line
    size = (m + nchunk - 1) // nchunk
    for c in prange(nchunk):
        for k in range(c * size, min(m, (c + 1) * size)):
            i = cand_disk[k]
            w = cand_wall[k]
            dx, dy = _to_wall(pos[i, 0], pos[i, 1], wall_a[w], wall_b[w])
            d2 = dx * dx + dy * dy
            wforce[k, 0] = 0.0
            wforce[k, 1] = 0.0
            wtorque[k] = 0.0
            if d2 >= radius[i] * radius[i] or d2 == 0.0:
                if ft_wall[k] != 0.0:
                    prm = pair_params[material[i], wall_mat[w]]
                    kt = _tangential_stiffness(law[2], prm[P_KT], prm[P_GSTAR], 0.0)
                    if kt > 0.0:
                        loss[c, 1] += ft_wall[k] * ft_wall[k] / (2.0 * kt)
                    ft_wall[k] = 0.0
                continue
            d = np.sqrt(d2)
            nx = dx / d
            ny = dy / d
            vn = vel[i, 0] * nx + vel[i, 1] * ny
            vt = vel[i, 0] * ny - vel[i, 1] * nx - omega[i] * radius[i]
            prm = pair_params[material[i], wall_mat[w]]
            fn, ft, fs, dd, df = _contact(law, radius[i] - d, vn, vt, radius[i], prm[P_RHOH] * np.pi * radius[i] ** 2,
                                          prm[P_KN], prm[P_KT], prm[P_CN], prm[P_CT], prm[P_MU], prm[P_COH],
                                          prm[P_ESTAR], prm[P_GSTAR], dt, ft_wall[k])
            ft_wall[k] = fs
            loss[c, 0] += dd
            loss[c, 1] += df
            wforce[k, 0] = -(fn * nx + ft * ny)
            wforce[k, 1] = -(fn * ny - ft * nx)
            wtorque[k] = ft * radius[i]
            if fn > peak_wall[k, 0]:
                peak_wall[k, 0] = fn
                peak_wall[k, 1] = time_now
    tot = in_order(loss)
    return tot[0], tot[1]


@njit(cache=True, inline="always", error_model="numpy")
def _to_wall(x, y, a, b):
    """Vector from a disk centre to the nearest point of the wall segment a-b."""
    ex = b[0] - a[0]
    ey = b[1] - a[1]
    s = ((x - a[0]) * ex + (y - a[1]) * ey) / (ex * ex + ey * ey)
    s = min(1.0, max(0.0, s))
    return a[0] + s * ex - x, a[1] + s * ey - y


@njit(cache=True, error_model="numpy")
def wall_candidates(pos, radius, wall_a, wall_b, skin):
    """Disk-wall pairs whose gap is below ``skin``."""
    n = pos.shape[0]
    nw = wall_a.shape[0]
    disks = []
    walls = []
    for w in range(nw):
        for i in range(n):
            dx, dy = _to_wall(pos[i, 0], pos[i, 1], wall_a[w], wall_b[w])
            if np.sqrt(dx * dx + dy * dy) - radius[i] < skin:
                disks.append(i)
                walls.append(w)
    return np.array(disks, np.int64), np.array(walls, np.int64)


# ----------------------------------------------------------------- integrate
@njit(cache=True, inline="always", error_model="numpy")
def _kick_stripe(st, stripe, state, theta, force, has_wall, wall_force_disk, wall_torque_disk, has_ext, fext, cg, dt,
                 kick):
    """Leapfrog kick and drift of the disks of stripe ``st`` (Paper B eqs. 4 and 8); clears their forces.

    The disk's force sums its contacts (``force``, flat, 4 a disk: Fx, Fy,
    torque), walls, the external load ``fext`` and the global damping ``-Cg v``
    (torque ``-Cg R^2 w``, the dimensionally consistent reading of eq. 8).
    Returns (largest squared speed, work of the external loads, energy
    dissipated by global damping).
    """
    n = theta.shape[0]
    vmax = 0.0
    work = 0.0
    dglob = 0.0
    for ii in range(st * stripe, min(n, (st + 1) * stripe)):
        i = np.uint64(ii)
        i8 = i * np.uint64(8)
        i4 = i * np.uint64(4)
        fx = force[i4]
        fy = force[i4 + np.uint64(1)]
        tq = force[i4 + np.uint64(2)]
        force[i4] = 0.0
        force[i4 + np.uint64(1)] = 0.0
        force[i4 + np.uint64(2)] = 0.0
        if has_ext:
            fx += fext[i, 0]
            fy += fext[i, 1]
        if has_wall:
            fx += wall_force_disk[i, 0]
            fy += wall_force_disk[i, 1]
            tq += wall_torque_disk[i]
        r = state[i8 + np.uint64(5)]
        if cg > 0.0:
            fx -= cg * state[i8 + np.uint64(2)]
            fy -= cg * state[i8 + np.uint64(3)]
            tq -= cg * r * r * state[i8 + np.uint64(4)]
        vx = state[i8 + np.uint64(2)] + kick * dt * fx * state[i8 + np.uint64(6)]
        vy = state[i8 + np.uint64(3)] + kick * dt * fy * state[i8 + np.uint64(6)]
        w = state[i8 + np.uint64(4)] + kick * dt * tq * state[i8 + np.uint64(7)]
        state[i8 + np.uint64(2)] = vx
        state[i8 + np.uint64(3)] = vy
        state[i8 + np.uint64(4)] = w
        state[i8] += vx * dt
        state[i8 + np.uint64(1)] += vy * dt
        theta[i] += w * dt
        if has_ext:
            work += (fext[i, 0] * vx + fext[i, 1] * vy) * dt
        if cg > 0.0:
            dglob += cg * (vx * vx + vy * vy + r * r * w * w) * dt
        v2 = vx * vx + vy * vy
        if not v2 <= vmax:
            vmax = v2 if v2 == v2 else np.inf    # a NaN speed must not hide in the max
    return vmax, work, dglob


@njit(cache=True, parallel=True, inline="always", error_model="numpy")
def advance(state, theta, force, stripe, has_wall, wall_force_disk, wall_torque_disk, has_ext, fext, cg, dt, kick):
    """Leapfrog step v += kick*dt*a, x += v*dt on the flat packed ``state``, stripe by stripe.

    ``kick`` is 1 for a full step and 0.5 for the first (velocity-Verlet start);
    the contact forces in ``force`` are used up and cleared.  Returns (largest
    squared speed, inf if any is NaN; work of the external loads; energy dissipated
    by global damping) over the step, summed in stripe order whatever the thread count.
    """
    n = theta.shape[0]
    nstripe = (n + stripe - 1) // stripe
    acc = np.zeros((nstripe, 3))
    for st in prange(nstripe):
        acc[st, 0], acc[st, 1], acc[st, 2] = _kick_stripe(st, stripe, state, theta, force, has_wall, wall_force_disk,
                                                          wall_torque_disk, has_ext, fext, cg, dt, kick)
    tot = in_order(acc)
    return acc[:, 0].max(), tot[1], tot[2]


# fastmath=False said outright: these sums keep their order whatever kernel calls them
@njit(cache=True, error_model="numpy", fastmath=False)
def in_order(acc):
    """The column sums of ``acc`` (a row a stripe or chunk), row after row, whatever the thread count: in a
    parallel kernel numba splits a sum among the threads, which changes its last bits with their count (and
    fast-math would reorder it)."""
    tot = np.zeros(acc.shape[1])
    for r in range(acc.shape[0]):
        for c in range(acc.shape[1]):
            tot[c] += acc[r, c]
    return tot


@njit(cache=True, error_model="numpy")
def scatter_wall(cand_disk, wforce, wtorque, out_force, out_torque):
    """Sum the wall contact forces per disk (few pairs: serial)."""
    out_force[:] = 0.0
    out_torque[:] = 0.0
    for k in range(cand_disk.shape[0]):
        i = cand_disk[k]
        out_force[i, 0] += wforce[k, 0]
        out_force[i, 1] += wforce[k, 1]
        out_torque[i] += wtorque[k]


@njit(cache=True, error_model="numpy")
def elastic_energy(law, pos, radius, material, row_ptr, cj, ft_spring, pair_params):
    """Energy stored in the normal and tangential springs (each pair once)."""
    e = 0.0
    for i in range(pos.shape[0]):
        for k in range(row_ptr[i], row_ptr[i + 1]):
            j = cj[k]
            rsum = radius[i] + radius[j]
            ov = rsum - np.hypot(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])
            if ov > 0.0:
                e += _spring_energy(law, ov, radius[i] * radius[j] / rsum, pair_params[material[i], material[j]],
                                    ft_spring[k])
    return e


@njit(cache=True, inline="always", error_model="numpy")
def _spring_energy(law, ov, rstar, prm, ft):
    """Normal plus tangential spring energy of one contact (the dashpots store none)."""
    _, en, a, _ = _normal_law(law[0], ov, prm[P_KN], prm[P_ESTAR], rstar)
    kt = _tangential_stiffness(law[2], prm[P_KT], prm[P_GSTAR], a)
    if kt > 0.0:
        en += ft * ft / (2.0 * kt)
    return en


@njit(cache=True, error_model="numpy")
def wall_elastic_energy(law, pos, radius, material, wall_a, wall_b, wall_mat, cand_disk, cand_wall,
                        ft_wall, pair_params):
    e = 0.0
    for k in range(cand_disk.shape[0]):
        i = cand_disk[k]
        w = cand_wall[k]
        dx, dy = _to_wall(pos[i, 0], pos[i, 1], wall_a[w], wall_b[w])
        ov = radius[i] - np.sqrt(dx * dx + dy * dy)
        if ov > 0.0:
            e += _spring_energy(law, ov, radius[i], pair_params[material[i], wall_mat[w]], ft_wall[k])
    return e


@njit(cache=True, error_model="numpy")
def max_overlap(pos, radius, ci, cj):
    """Largest overlap R_i + R_j - d over the pairs (0 if none overlap)."""
    worst = 0.0
    for k in range(ci.shape[0]):
        i = ci[k]
        j = cj[k]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        worst = max(worst, radius[i] + radius[j] - np.sqrt(dx * dx + dy * dy))
    return worst


@njit(cache=True, error_model="numpy")
def gershgorin_omega_max(pos, radius, inv_mass, inv_inertia, ci, cj, material, kn_table, kt_table):
    """Upper bound of the highest angular frequency of the contact network.

    Gershgorin's bound on M^-1/2 K M^-1/2 with the contact stiffness
    K_c = kn a a^T + kt b b^T, a = (n, 0, -n, 0), b = (t, -R_i, -t, -R_j)
    over the dofs (u_i, w_i, u_j, w_j), kn and kt from the (material, material)
    tables.  Fixed disks (zero inverse mass) carry no dof.
    """
    n = pos.shape[0]
    rows = np.zeros(3 * n)
    for k in range(ci.shape[0]):
        i = ci[k]
        j = cj[k]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        d = np.sqrt(dx * dx + dy * dy)
        nx = abs(dx / d)
        ny = abs(dy / d)
        si = np.sqrt(inv_mass[i])
        sj = np.sqrt(inv_mass[j])
        ri = np.sqrt(inv_inertia[i]) * radius[i]
        rj = np.sqrt(inv_inertia[j]) * radius[j]
        # |a| = (nx, ny, 0) si, (nx, ny, 0) sj and |b| = (ny, nx) si, ri, (ny, nx) sj, rj
        ka = kn_table[material[i], material[j]] * (nx + ny) * (si + sj)
        kb = kt_table[material[i], material[j]] * ((nx + ny) * (si + sj) + ri + rj)
        rows[3 * i] += ka * nx * si + kb * ny * si
        rows[3 * i + 1] += ka * ny * si + kb * nx * si
        rows[3 * i + 2] += kb * ri
        rows[3 * j] += ka * nx * sj + kb * ny * sj
        rows[3 * j + 1] += ka * ny * sj + kb * nx * sj
        rows[3 * j + 2] += kb * rj
    top = 0.0
    for r in rows:              # by hand, as in bin_disks; a NaN row stays NaN, as with rows.max()
        if not r <= top:
            top = r
            if r != r:
                break
    return np.sqrt(top)

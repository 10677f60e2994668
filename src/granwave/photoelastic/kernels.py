"""Numba kernels of the photoelastic forward model: whole-disk stress from boundary forces, fringe images.

A disk of radius R and thickness h under point forces F_k at boundary points p_k:
the Flamant radial fields  sigma = -(2 / (pi h)) (F.r) r r^T / |r|^4,  r = x - p_k,
superposed, plus the isotropic stress (1 / (2 pi R h)) sum_k F_k.(-u_k) (u_k the
outward normal at p_k).  For balanced forces that is the whole field: the rim is
traction-free.  Near a contact |r|^2 is taken as |r|^2 + b_k^2, b_k the Hertz
half-length of that force, so the fringe count stays finite where the point-force
field would be singular.

Forces that do not balance (net force F, net moment M about the centre) accelerate
the disk: a = F/m, alpha = M/I, m = rho pi R^2 h, I = m R^2 / 2.  Its elastostatic
field in the disk's frame (the same quasi-static picture: waves inside the disk
are not drawn) carries the d'Alembert body force per unit volume

    b = -rho a - rho alpha (e_z x r) = -F / (pi R^2 h) - (2 M / (pi R^4 h)) (e_z x r)

(rho cancels; the centripetal rho omega^2 r is left out: omega is not in the
forces, and in a DEM run of the report's pulse it stays below 1 % of b at the rim).
Particular fields for b (sxx = -bx X, syy = -by Y for the uniform part;
sxy = c (Y^2 - X^2) / 2 for b = c (-Y, X); X, Y from the centre) leave a rim
traction; so does the Flamant sum, whose rim traction for unbalanced point forces
is exactly -(F + (M / R) e_theta) / (2 pi R h).  The two add to a self-balanced
traction of harmonics 2 and 3 only, whose Michell (polynomial Airy) solution is
closed-form.  Particular field and correction together are deviatoric, added to
the Flamant + isotropic field:

    (sxx - syy) / 2 + i sxy = (F z + i M z^2 / R^2) / (2 pi R^2 h),   z = X + i Y,  F = Fx + i Fy.

Closed form rather than the rim traction cut into many small point forces: it is
exact (no discretization artefact to keep sub-pixel), a few flops a pixel, and
exactly zero for balanced forces.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always", error_model="numpy")
def _disk_load(cx, cy, radius, thickness, fpos, fvec, k0, k1):
    """Per-disk constants, once per disk rather than per pixel: the isotropic stress, net force and moment / R^2."""
    iso = 0.0
    fx = 0.0
    fy = 0.0
    m = 0.0
    for k in range(k0, k1):
        ux = (fpos[k, 0] - cx) / radius
        uy = (fpos[k, 1] - cy) / radius
        iso -= fvec[k, 0] * ux + fvec[k, 1] * uy
        fx += fvec[k, 0]
        fy += fvec[k, 1]
        m += (ux * fvec[k, 1] - uy * fvec[k, 0]) / radius
    return iso / (2.0 * np.pi * radius * thickness), fx, fy, m


@njit(cache=True, inline="always", error_model="numpy")
def _disk_stress(px, py, cx, cy, radius, thickness, fpos, fvec, breg, k0, k1, load):
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    for k in range(k0, k1):
        rx = px - fpos[k, 0]
        ry = py - fpos[k, 1]
        r2 = rx * rx + ry * ry + breg[k] * breg[k]
        fr = fvec[k, 0] * rx + fvec[k, 1] * ry
        c = -2.0 / (np.pi * thickness) * fr / (r2 * r2)
        sxx += c * rx * rx
        syy += c * ry * ry
        sxy += c * rx * ry
    iso, fx, fy, m = load
    # d'Alembert term of the net force and moment of exactly these forces (module docstring)
    x = px - cx
    y = py - cy
    q = 1.0 / (2.0 * np.pi * radius * radius * thickness)
    dre = q * (fx * x - fy * y - 2.0 * m * x * y)
    dim = q * (fx * y + fy * x + m * (x * x - y * y))
    return sxx + iso + dre, syy + iso - dre, sxy + dim


@njit(cache=True, error_model="numpy")
def disk_stress(points, cx, cy, radius, thickness, fpos, fvec, breg):
    """Stress (sxx, syy, sxy) at points (n, 2) of one disk under all forces given (accelerating if unbalanced)."""
    n = points.shape[0]
    out = np.empty((n, 3))
    k1 = fpos.shape[0]
    load = _disk_load(cx, cy, radius, thickness, fpos, fvec, 0, k1)
    for i in range(n):
        s = _disk_stress(points[i, 0], points[i, 1], cx, cy, radius, thickness, fpos, fvec, breg, 0, k1, load)
        out[i, 0] = s[0]
        out[i, 1] = s[1]
        out[i, 2] = s[2]
    return out


@njit(cache=True, inline="always", error_model="numpy")
def _fringe(sxx, syy, sxy, thickness, fringe_value):
    """Stress-optic law, N = h (sigma_1 - sigma_2) / f_sigma."""
    d = np.sqrt((sxx - syy) * (sxx - syy) + 4.0 * sxy * sxy)
    return d * thickness / fringe_value


@njit(cache=True, inline="always", error_model="numpy")
def _disk_pixels(n_out, x0, y0, px_per_m, cx, cy, r, thickness, fringe_value, fpos, fvec, breg, k0, k1):
    """The pixels strictly inside one disk, a row at a time: the forces' sums run over the row's chord in the
    innermost loop, which vectorises, with the same operations in the same order as :func:`_disk_stress`."""
    rows, cols = n_out.shape
    inner = r - 0.5 / px_per_m
    c0 = max(0, int((cx - r - x0) * px_per_m))
    c1 = min(cols, int((cx + r - x0) * px_per_m) + 2)
    r0 = max(0, int((y0 - (cy + r)) * px_per_m))
    r1 = min(rows, int((y0 - (cy - r)) * px_per_m) + 2)
    w = c1 - c0
    if w <= 0:
        return
    iso, fx, fy, m = _disk_load(cx, cy, r, thickness, fpos, fvec, k0, k1)
    coef = -2.0 / (np.pi * thickness)
    q = 1.0 / (2.0 * np.pi * r * r * thickness)
    px = np.empty(w)
    for j in range(w):
        px[j] = x0 + (c0 + j + 0.5) / px_per_m
    inside = np.empty(w, np.bool_)
    sxx = np.empty(w)
    syy = np.empty(w)
    sxy = np.empty(w)
    for i in range(r0, r1):
        py = y0 - (i + 0.5) / px_per_m
        for j in range(w):
            inside[j] = (px[j] - cx) ** 2 + (py - cy) ** 2 < inner * inner
        lo = 0
        while lo < w and not inside[lo]:
            lo += 1
        if lo == w:
            continue
        hi = w
        while not inside[hi - 1]:
            hi -= 1
        sxx[lo:hi] = 0.0
        syy[lo:hi] = 0.0
        sxy[lo:hi] = 0.0
        for k in range(k0, k1):
            ax = fpos[k, 0]
            ry = py - fpos[k, 1]
            b2 = breg[k] * breg[k]
            gx = fvec[k, 0]
            gy = fvec[k, 1]
            for j in range(lo, hi):
                rx = px[j] - ax
                r2 = rx * rx + ry * ry + b2
                c = coef * (gx * rx + gy * ry) / (r2 * r2)
                sxx[j] += c * rx * rx
                syy[j] += c * ry * ry
                sxy[j] += c * rx * ry
        y = py - cy
        for j in range(lo, hi):
            if inside[j]:
                x = px[j] - cx
                # d'Alembert term of the net force and moment of exactly these forces (module docstring)
                dre = q * (fx * x - fy * y - 2.0 * m * x * y)
                dim = q * (fx * y + fy * x + m * (x * x - y * y))
                n_out[i, c0 + j] = _fringe(sxx[j] + iso + dre, syy[j] + iso - dre, sxy[j] + dim, thickness,
                                           fringe_value)


@njit(cache=True, parallel=True, error_model="numpy")
def fringe_field(n_out, x0, y0, px_per_m, centres, radii, thickness, fringe_value, ptr, fpos, fvec, breg):
    """Fringe order N of every pixel strictly inside a disk.

    ``n_out`` (rows, cols) spans x from x0 and y down from y0 at ``px_per_m``;
    disk d has the forces ptr[d]:ptr[d+1] of ``fpos``/``fvec``.  Disks are done in
    parallel; a pixel is written only strictly inside one disk, so threads never
    share a pixel.  Pixels outside all disks keep their value.
    """
    for d in prange(centres.shape[0]):
        _disk_pixels(n_out, x0, y0, px_per_m, centres[d, 0], centres[d, 1], radii[d], thickness, fringe_value,
                     fpos, fvec, breg, ptr[d], ptr[d + 1])


@njit(cache=True, nogil=True, error_model="numpy")
def one_disk_fringe(n_out, x0, y0, px_per_m, cx, cy, r, thickness, fringe_value, fpos, fvec, breg):
    """Fringe order of a single disk, serial and without the GIL (many disks are fitted on threads)."""
    _disk_pixels(n_out, x0, y0, px_per_m, cx, cy, r, thickness, fringe_value, fpos, fvec, breg, 0, fpos.shape[0])

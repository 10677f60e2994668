"""Numba kernels of the photoelastic forward model: whole-disk stress from boundary forces, fringe images.

A disk of radius R and thickness h under point forces F_k at boundary points p_k
in equilibrium: the Flamant radial fields  sigma = -(2 / (pi h)) (F.r) r r^T / |r|^4,
r = x - p_k, superposed, plus the isotropic stress (1 / (2 pi R h)) sum_k F_k.(-u_k)
that makes the rim traction-free (u_k the outward normal at p_k).  Near a contact
|r|^2 is taken as |r|^2 + b_k^2, b_k the Hertz half-length of that force, so the
fringe count stays finite where the point-force field would be singular.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always", error_model="numpy")
def _disk_stress(px, py, cx, cy, radius, thickness, fpos, fvec, breg, k0, k1):
    sxx = 0.0
    syy = 0.0
    sxy = 0.0
    iso = 0.0
    for k in range(k0, k1):
        rx = px - fpos[k, 0]
        ry = py - fpos[k, 1]
        r2 = rx * rx + ry * ry + breg[k] * breg[k]
        fr = fvec[k, 0] * rx + fvec[k, 1] * ry
        c = -2.0 / (np.pi * thickness) * fr / (r2 * r2)
        sxx += c * rx * rx
        syy += c * ry * ry
        sxy += c * rx * ry
        ux = (fpos[k, 0] - cx) / radius
        uy = (fpos[k, 1] - cy) / radius
        iso -= fvec[k, 0] * ux + fvec[k, 1] * uy
    iso /= 2.0 * np.pi * radius * thickness
    return sxx + iso, syy + iso, sxy


@njit(cache=True, error_model="numpy")
def disk_stress(points, cx, cy, radius, thickness, fpos, fvec, breg):
    """Stress (sxx, syy, sxy) at points (n, 2) of one disk under all forces given."""
    n = points.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        s = _disk_stress(points[i, 0], points[i, 1], cx, cy, radius, thickness, fpos, fvec, breg, 0, fpos.shape[0])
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
    rows, cols = n_out.shape
    inner = r - 0.5 / px_per_m
    c0 = max(0, int((cx - r - x0) * px_per_m))
    c1 = min(cols, int((cx + r - x0) * px_per_m) + 2)
    r0 = max(0, int((y0 - (cy + r)) * px_per_m))
    r1 = min(rows, int((y0 - (cy - r)) * px_per_m) + 2)
    for i in range(r0, r1):
        py = y0 - (i + 0.5) / px_per_m
        for j in range(c0, c1):
            px = x0 + (j + 0.5) / px_per_m
            if (px - cx) ** 2 + (py - cy) ** 2 >= inner * inner:
                continue
            sxx, syy, sxy = _disk_stress(px, py, cx, cy, r, thickness, fpos, fvec, breg, k0, k1)
            n_out[i, j] = _fringe(sxx, syy, sxy, thickness, fringe_value)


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

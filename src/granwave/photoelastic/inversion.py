"""Image inversion: contact forces of disks from their fringe images (what PeGS and pepe do).

For a disk with known contact points, the unknowns are each contact's normal and
tangential force.  Force and moment balance are enforced exactly by searching
only the null space of the balance equations (2K - 3 unknowns for K contacts).
A scan of the overall load scale picks the start, then nonlinear least squares
(scipy) matches the model intensity sin^2(pi N) (or cos^2) to the image pixels.
Many disks are fitted on threads; the forward kernel runs without the GIL.

Dynamic photoelasticity: during a pulse the disks accelerate, so the forces of a
disk need not balance.  The camera draws each disk in its own accelerating frame
(``kernels`` docstring), and ``fit_disk(dynamic=True)`` searches that model: all
2K forces are free (the acceleration unknown), or, with a known ``acceleration``
(from tracking between frames), they balance with m a and I alpha.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy.linalg import null_space
from scipy.optimize import least_squares

from granwave.photoelastic import disk as pdisk
from granwave.photoelastic import kernels


@dataclass
class DiskFit:
    angles: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    residual_rms: float
    pixels: int
    evaluations: int
    seconds: float
    coordinates: np.ndarray | None = None    # the fitted q, forces = offset + basis @ q


def balance_rows(angles) -> np.ndarray:
    """Rows giving (sum F_x, sum F_y, moment / R) of p = (F_n,1..K, F_t,1..K) (``disk.forces_at_angles``)."""
    a = np.asarray(angles, float)
    k = a.size
    eq = np.zeros((3, 2 * k))
    eq[0, :k], eq[0, k:] = -np.cos(a), -np.sin(a)
    eq[1, :k], eq[1, k:] = -np.sin(a), np.cos(a)
    eq[2, k:] = 1.0
    return eq


@dataclass
class DiskImage:
    """A disk in an image: centre (col, row) and radius in pixels, contact angles (radians, from +x, y up)."""

    image: np.ndarray
    centre_px: tuple[float, float]
    radius_px: float
    angles: np.ndarray


def balance_basis(angles) -> np.ndarray:
    """Null space of force and moment balance for p = (F_n,1..K, F_t,1..K)."""
    return null_space(balance_rows(angles))


def contact_angles_from_points(centre_px, radius_px, points_px, tol: float = 0.1) -> np.ndarray:
    """Contact angles from contact points in pixels; refuses points off the disk's rim."""
    c = np.asarray(centre_px, float)
    p = np.asarray(points_px, float).reshape(-1, 2)
    d = np.hypot(*(p - c).T)
    bad = np.nonzero(np.abs(d / radius_px - 1) > tol)[0]
    if bad.size:
        k = bad[0]
        raise ValueError(f"contact {k} at pixel ({p[k, 0]:.1f}, {p[k, 1]:.1f}) lies {d[k]:.1f} px from the centre, "
                         f"not on the rim of the disk (radius {radius_px:.1f} px); check the contact positions")
    return np.arctan2(-(p[:, 1] - c[1]), p[:, 0] - c[0])      # image rows grow downwards


def contact_signal(image, centre_px, radius_px: float, angles, reach: float = 0.3) -> np.ndarray:
    """The fringe signal at each contact: mean squared image gradient (G^2, as PeGS measures it) over the part of
    the disk within ``reach`` radii of the contact point.  Fringes crowd where a contact is loaded."""
    img = np.asarray(image, float)
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2)
    gy, gx = np.gradient(img)
    g2 = gx ** 2 + gy ** 2
    rows, cols = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    cc, rr = centre_px
    inside = np.hypot(cols - cc, rows - rr) < 0.95 * radius_px
    out = np.zeros(len(angles))
    for k, a in enumerate(np.asarray(angles, float)):
        px, py = cc + radius_px * np.cos(a), rr - radius_px * np.sin(a)       # image rows grow downwards
        near = inside & (np.hypot(cols - px, rows - py) < reach * radius_px)
        out[k] = g2[near].mean() if near.any() else 0.0
    return out


class _Model:
    def __init__(self, d: DiskImage, px_per_m, thickness, fringe_value, youngs, poisson, field):
        img = np.asarray(d.image, float)
        if img.ndim == 3:
            img = img[..., :3].mean(axis=2)
        self.r = d.radius_px / px_per_m
        cc, rr = d.centre_px
        # metres: x right, y up, disk centre at (cx, cy) in a frame whose top-left pixel corner is (0, rows)
        self.rows, self.cols = img.shape
        self.cx, self.cy = (cc + 0.5) / px_per_m, (self.rows - rr - 0.5) / px_per_m
        self.ppm = px_per_m
        self.h, self.f, self.e, self.nu = thickness, fringe_value, youngs, poisson
        yy, xx = np.mgrid[0:self.rows, 0:self.cols]
        mask = np.hypot(xx - cc, yy - rr) < 0.97 * d.radius_px - 0.5
        self.mask = mask
        self.data = img[mask]
        self.angles = np.asarray(d.angles, float)
        self.basis = balance_basis(self.angles)
        self.offset = np.zeros(2 * self.angles.size)
        self.dark = field == "dark"
        self.buf = np.full((self.rows, self.cols), np.nan)
        self.calls = 0

    def forces(self, q):
        p = self.offset + self.basis @ q
        k = self.angles.size
        return p[:k], p[k:]

    def intensity(self, q):
        fn, ft = self.forces(q)
        pos, fvec = pdisk.forces_at_angles(self.r, self.angles, fn, ft, (self.cx, self.cy))
        breg = pdisk.hertz_widths(fvec, pos, np.array([self.cx, self.cy]), self.r, self.h, self.e, self.nu)
        kernels.one_disk_fringe(self.buf, 0.0, self.rows / self.ppm, self.ppm, self.cx, self.cy, self.r, self.h,
                                self.f, pos, fvec, breg)
        self.calls += 1
        s = np.sin(np.pi * self.buf[self.mask]) ** 2
        return s if self.dark else 1.0 - s

    def residual(self, q):
        return self.intensity(q) - self.data


def disk_model(d: DiskImage, px_per_m: float, thickness: float, fringe_value: float, youngs: float,
               poisson: float, field: str = "dark", tangential: bool = True, dynamic: bool = False,
               acceleration=None, density: float | None = None):
    """The forward model of one disk image and the search space of its forces (see :func:`fit_disk`).

    Returns the model (forces = ``offset + basis @ q``) and the rows of the
    equilibrium it keeps (force and moment balance, and zero tangential loads
    when ``tangential`` is off).
    """
    k = len(d.angles)
    if k < (1 if dynamic else 2):
        raise ValueError("fit_disk: a disk in equilibrium needs at least two contacts; an accelerating one "
                         "(dynamic=True) at least one")
    m = _Model(d, px_per_m, thickness, fringe_value, youngs, poisson, field)
    if m.mask.sum() < 4 * k:
        raise ValueError(f"fit_disk: only {m.mask.sum()} pixels inside the disk; the image is too small to fit "
                         f"{k} contacts")
    eqn = balance_rows(m.angles)
    rhs = np.zeros(3)
    if not tangential:                  # every tangential component zero
        eqn = np.vstack([eqn, np.hstack([np.zeros((k, k)), np.eye(k)])])
        rhs = np.zeros(3 + k)
    if dynamic and acceleration is not None:
        if density is None or not density > 0:
            raise ValueError("fit_disk: a known acceleration needs the disk's density (kg/m^3) for its inertia")
        mass = density * np.pi * m.r ** 2 * thickness
        ax, ay, alpha = np.asarray(acceleration, float).reshape(3)
        rhs[:3] = mass * ax, mass * ay, 0.5 * mass * m.r * alpha        # (I alpha) / R, I = m R^2 / 2
        m.offset = np.linalg.lstsq(eqn, rhs, rcond=None)[0]
        m.basis = null_space(eqn)
    elif dynamic:
        free = np.eye(2 * k)
        m.basis = free[:, :k] if not tangential else free
    elif not tangential:
        m.basis = null_space(eqn)
    return m, eqn


def fit_disk(d: DiskImage, px_per_m: float, thickness: float, fringe_value: float, youngs: float, poisson: float,
             field: str = "dark", max_force: float = 5000.0, tangential: bool = True, dynamic: bool = False,
             acceleration=None, density: float | None = None, start_normal=None) -> DiskFit:
    """Contact forces of one disk from its image.

    Static (default): force and moment balance enforced.  ``dynamic=True``: the
    disk may accelerate; with ``acceleration = (a_x, a_y, alpha)`` (m/s^2, rad/s^2)
    and ``density`` the forces balance with its inertia, else all forces are free.
    ``start_normal``: relative normal loads to start from; by default the fringe
    signal at each contact (:func:`contact_signal`).  The overall scale is scanned.
    """
    m, eqn = disk_model(d, px_per_m, thickness, fringe_value, youngs, poisson, field, tangential, dynamic,
                        acceleration, density)
    return fit_model(d, m, eqn, dynamic, max_force, start_normal)


def fit_model(d: DiskImage, m, eqn, dynamic: bool, max_force: float = 5000.0, start_normal=None) -> DiskFit:
    """:func:`fit_disk` on the model and equilibrium rows :func:`disk_model` built for ``d`` with ``dynamic``
    (so that a caller that needs the model again builds it once)."""
    t0 = time.perf_counter()
    k = m.angles.size
    # starts: relative normal loads -- the fringe signal at each contact, its square (the signal saturates
    # where fringes crowd), equal loads, and each contact dominant in turn -- each made the closest balanced set
    # (an accelerating disk also tries it unbalanced), its scale scanned; the cheapest start is refined
    if start_normal is None:
        start_normal = contact_signal(d.image, d.centre_px, d.radius_px, m.angles)
    rel = np.maximum(np.asarray(start_normal, float).reshape(k), 0.0)
    patterns = [rel, rel ** 2, np.ones(k)] + [0.2 + 0.8 * (np.arange(k) == j) for j in range(k)]
    static = null_space(eqn)
    units = []
    for pat in patterns:
        if not pat.max() > 0:
            continue
        target = np.concatenate([pat / pat.max(), np.zeros(k)])
        if static.size:
            units.append(static @ (static.T @ target))
        if dynamic:
            units.append(target)
    if not dynamic and not any(np.linalg.norm(u) > 1e-9 for u in units):
        raise ValueError("fit_disk: these contact angles cannot carry balanced compressive loads")
    # the scan: every start on a coarse grid of scales, then the three best on a finer grid about their own
    coarse = np.geomspace(max_force * 1e-4, max_force, 24)
    ratio = coarse[1] / coarse[0]
    tried = []
    for unit in units:
        if not unit[:k].max() > 1e-9:
            continue
        unit = unit / unit[:k].max()
        for sc in coarse:
            q = m.basis.T @ (sc * unit - m.offset)
            tried.append((float(np.sum(m.residual(q) ** 2)), sc, unit))
    best = (np.inf, None, None)
    for _, sc0, unit in sorted(tried, key=lambda x: x[0])[:3]:
        for sc in sc0 * ratio ** np.linspace(-1, 1, 9):
            q = m.basis.T @ (sc * unit - m.offset)
            cost = float(np.sum(m.residual(q) ** 2))
            if cost < best[0]:
                best = (cost, q, sc)
    sol = least_squares(m.residual, best[1], x_scale=best[2], diff_step=1e-4, method="trf")
    fn, ft = m.forces(sol.x)
    rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    return DiskFit(m.angles, fn, ft, rms, int(m.mask.sum()), m.calls, time.perf_counter() - t0, sol.x)


def fit_disks(disks: list[DiskImage], threads: int = 2, **kw) -> list[DiskFit]:
    """Fit many disks in parallel threads (the forward model releases the GIL)."""
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(lambda d: fit_disk(d, **kw), disks))


def synthetic_image(radius_px: float, angles, normal, tangential, px_per_m: float, thickness: float,
                    fringe_value: float, youngs: float, poisson: float, field: str = "dark", noise: float = 0.0,
                    seed: int = 0, accelerating: bool = False) -> DiskImage:
    """A disk image from known forces (for round trips and benchmarks); Gaussian noise of std ``noise``.

    Forces that do not balance are refused unless ``accelerating``: the disk is then drawn in its own
    accelerating frame, as the camera draws it."""
    size = int(2 * radius_px + 4)
    d = DiskImage(np.zeros((size, size)), (size / 2 - 0.5, size / 2 - 0.5), radius_px, np.asarray(angles, float))
    m = _Model(d, px_per_m, thickness, fringe_value, youngs, poisson, field)
    a = np.asarray(angles, float)
    fn = np.broadcast_to(np.asarray(normal, float), a.shape)
    ft = np.broadcast_to(np.asarray(tangential, float), a.shape)
    pos, fvec = pdisk.forces_at_angles(m.r, a, fn, ft, (m.cx, m.cy))
    if not accelerating:
        pdisk.check_equilibrium(pos, fvec, np.array([m.cx, m.cy]))
    breg = pdisk.hertz_widths(fvec, pos, np.array([m.cx, m.cy]), m.r, thickness, youngs, poisson)
    kernels.one_disk_fringe(m.buf, 0.0, m.rows / px_per_m, px_per_m, m.cx, m.cy, m.r, thickness, fringe_value,
                            pos, fvec, breg)
    s = np.sin(np.pi * np.nan_to_num(m.buf)) ** 2
    img = s if field == "dark" else 1.0 - s
    img = img + np.random.default_rng(seed).normal(0, noise, img.shape) if noise else img
    d.image = img
    return d

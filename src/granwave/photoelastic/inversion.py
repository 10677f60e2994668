"""Image inversion: contact forces of disks from their fringe images (what PeGS and pepe do).

For a disk with known contact points, the unknowns are each contact's normal and
tangential force.  Force and moment balance are enforced exactly by searching
only the null space of the balance equations (2K - 3 unknowns for K contacts).
A scan of the overall load scale picks the start, then nonlinear least squares
(scipy) matches the model intensity sin^2(pi N) (or cos^2) to the image pixels.
Many disks are fitted on threads; the forward kernel runs without the GIL.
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


@dataclass
class DiskImage:
    """A disk in an image: centre (col, row) and radius in pixels, contact angles (radians, from +x, y up)."""

    image: np.ndarray
    centre_px: tuple[float, float]
    radius_px: float
    angles: np.ndarray


def balance_basis(angles) -> np.ndarray:
    """Null space of force and moment balance for p = (F_n,1..K, F_t,1..K)."""
    a = np.asarray(angles, float)
    k = a.size
    eq = np.zeros((3, 2 * k))
    eq[0, :k], eq[0, k:] = -np.cos(a), -np.sin(a)
    eq[1, :k], eq[1, k:] = -np.sin(a), np.cos(a)
    eq[2, k:] = 1.0
    return null_space(eq)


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
        self.dark = field == "dark"
        self.buf = np.full((self.rows, self.cols), np.nan)
        self.calls = 0

    def forces(self, q):
        p = self.basis @ q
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


def fit_disk(d: DiskImage, px_per_m: float, thickness: float, fringe_value: float, youngs: float, poisson: float,
             field: str = "dark", max_force: float = 5000.0, tangential: bool = True) -> DiskFit:
    """Contact forces of one disk from its image (force and moment balance enforced)."""
    t0 = time.perf_counter()
    if len(d.angles) < 2:
        raise ValueError("fit_disk: a disk in equilibrium needs at least two contacts")
    m = _Model(d, px_per_m, thickness, fringe_value, youngs, poisson, field)
    if m.mask.sum() < 4 * len(d.angles):
        raise ValueError(f"fit_disk: only {m.mask.sum()} pixels inside the disk; the image is too small to fit "
                         f"{len(d.angles)} contacts")
    k = m.angles.size
    if not tangential:
        # normal forces only: force balance, and every tangential component zero
        eqn = np.zeros((2 + k, 2 * k))
        eqn[0, :k], eqn[1, :k] = -np.cos(m.angles), -np.sin(m.angles)
        eqn[2:, k:] = np.eye(k)
        m.basis = null_space(eqn)
    # start: the balanced set closest to equal normal forces, scaled by a scan of the load
    target = np.concatenate([np.ones(k), np.zeros(k)])
    q1 = m.basis.T @ target
    if np.linalg.norm(m.basis @ q1) < 1e-9:
        raise ValueError("fit_disk: these contact angles cannot carry balanced compressive loads")
    unit = m.basis @ q1
    q1 = q1 / max(unit[:k].max(), 1e-12)
    scales = np.geomspace(max_force * 1e-4, max_force, 60)
    costs = [np.sum(m.residual(s * q1) ** 2) for s in scales]
    best = int(np.argmin(costs))
    sol = least_squares(m.residual, scales[best] * q1, x_scale=scales[best], diff_step=1e-4, method="trf")
    fn, ft = m.forces(sol.x)
    rms = float(np.sqrt(np.mean(sol.fun ** 2)))
    return DiskFit(m.angles, fn, ft, rms, int(m.mask.sum()), m.calls, time.perf_counter() - t0)


def fit_disks(disks: list[DiskImage], threads: int = 2, **kw) -> list[DiskFit]:
    """Fit many disks in parallel threads (the forward model releases the GIL)."""
    with ThreadPoolExecutor(max_workers=threads) as pool:
        return list(pool.map(lambda d: fit_disk(d, **kw), disks))


def synthetic_image(radius_px: float, angles, normal, tangential, px_per_m: float, thickness: float,
                    fringe_value: float, youngs: float, poisson: float, field: str = "dark", noise: float = 0.0,
                    seed: int = 0) -> DiskImage:
    """A disk image from known forces (for round trips and benchmarks); Gaussian noise of std ``noise``."""
    size = int(2 * radius_px + 4)
    d = DiskImage(np.zeros((size, size)), (size / 2 - 0.5, size / 2 - 0.5), radius_px, np.asarray(angles, float))
    m = _Model(d, px_per_m, thickness, fringe_value, youngs, poisson, field)
    a = np.asarray(angles, float)
    fn = np.broadcast_to(np.asarray(normal, float), a.shape)
    ft = np.broadcast_to(np.asarray(tangential, float), a.shape)
    pos, fvec = pdisk.forces_at_angles(m.r, a, fn, ft, (m.cx, m.cy))
    pdisk.check_equilibrium(pos, fvec, np.array([m.cx, m.cy]))
    breg = pdisk.hertz_widths(fvec, pos, np.array([m.cx, m.cy]), m.r, thickness, youngs, poisson)
    kernels.one_disk_fringe(m.buf, 0.0, m.rows / px_per_m, px_per_m, m.cx, m.cy, m.r, thickness, fringe_value,
                            pos, fvec, breg)
    s = np.sin(np.pi * np.nan_to_num(m.buf)) ** 2
    img = s if field == "dark" else 1.0 - s
    img = img + np.random.default_rng(seed).normal(0, noise, img.shape) if noise else img
    d.image = img
    return d

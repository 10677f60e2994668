"""Image inversion: contact forces of disks from their fringe images (what PeGS and pepe do).

For a disk with K known contact points the unknowns are each contact's normal and
tangential force.  A dry contact carries no tension and no more friction than
Coulomb allows; each contact's forces are written as

    u = mu (F_n + c) + F_t >= 0,   v = mu (F_n + c) - F_t >= 0

(c the cohesion, 0 unless asked for: ``Limits``), which is exactly F_n >= -c and
|F_t| <= mu (F_n + c) with the forces linear in (u, v).  The fit is a bounded
least squares (``bounded_lsq``, Levenberg-Marquardt whose steps are small bounded
linear least squares): every answer keeps the limits, and a contact whose u or v
ends on its bound is flagged.  Force and moment balance are rows of the same
least squares, weighted far above the pixels, and what is left of them is
reported per disk (``DiskFit.balance``).  Each disk's light intensity and
background are fitted with its forces (a dark field is never black), and a lens
blur can be given (``blur_px``).

A scan of starts -- relative loads from the fringe signal at each contact, equal
loads, each contact dominant in turn -- and of the overall load scale picks the
starts; the best two are refined, and the spread of equally good answers enters
the uncertainty beside the statistical one, whose pixel count is cut to the
number of independent residual patches (residuals of a wrong model are
correlated over many pixels).  Many disks are fitted on threads; the forward
kernel runs without the GIL.

Dynamic photoelasticity: during a pulse the disks accelerate, so the forces of a
disk need not balance.  The camera draws each disk in its own accelerating frame
(``kernels`` docstring), and ``fit_disk(dynamic=True)`` searches that model: all
2K forces are free (the acceleration unknown; ``DiskFit.balance`` is then the
d'Alembert force m a, I alpha / R), or, with a known ``acceleration`` (from
tracking between frames), they balance with m a and I alpha.
"""

from __future__ import annotations

import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.linalg import null_space
from scipy.optimize import least_squares

from granwave.photoelastic import disk as pdisk
from granwave.photoelastic import kernels

LIGHT_BOUNDS = (0.4, 2.0)    # a disk's fitted light intensity, over the flattened image's full scale
BACKGROUND_BOUNDS = (-0.05, 0.5)


@dataclass(frozen=True)
class Limits:
    """What a contact can carry: F_n >= -cohesion and |F_t| <= mu (F_n + cohesion).

    ``cohesion`` (N) is for glued or wet disks; dry ones (0, the default) carry no
    tension.  ``mu`` = 0 fits no tangential force.
    """

    mu: float = 0.5
    cohesion: float = 0.0

    def __post_init__(self):
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"mu = {self.mu}: give a friction coefficient >= 0 (0.5 for most photoelastic disks)")
        if not (np.isfinite(self.cohesion) and self.cohesion >= 0):
            raise ValueError(f"cohesion = {self.cohesion}: give a tensile strength >= 0 N (0 for dry disks)")

    def cone(self, k: int, tangential: bool = True):
        """The linear map from k contacts' coordinates x >= 0 to their forces: (F_n, F_t) = T x + offset.

        With friction, x = (u, v) per contact, u = mu (F_n + c) + F_t and
        v = mu (F_n + c) - F_t: both >= 0 is exactly F_n >= -c and |F_t| <= mu (F_n + c),
        so bounds x >= 0 keep the limits and the forces stay linear in x.  Without
        (mu = 0 or ``tangential`` off), x = F_n + c and F_t = 0.  T is (2k, 2k) or
        (2k, k); forces are ordered (F_n 1..k, F_t 1..k), coordinates (u or s 1..k, v 1..k)."""
        j = np.arange(k)
        off = np.concatenate([np.full(k, -self.cohesion), np.zeros(k)])
        if tangential and self.mu > 0:
            t = np.zeros((2 * k, 2 * k))
            t[j, j] = t[j, k + j] = 1.0 / (2 * self.mu)
            t[k + j, j], t[k + j, k + j] = 0.5, -0.5
        else:
            t = np.zeros((2 * k, k))
            t[j, j] = 1.0
        return t, off

    def coordinates(self, fn, ft, tangential: bool = True) -> np.ndarray:
        """The coordinates (``cone``) of the nearest forces the limits allow."""
        s = np.asarray(fn, float) + self.cohesion
        if not (tangential and self.mu > 0):
            return np.maximum(s, 0.0)
        ft = np.asarray(ft, float)
        return np.maximum(np.concatenate([self.mu * s + ft, self.mu * s - ft]), 0.0)

    def bound(self, fn, ft, scale: float) -> list[str]:
        """Per contact the bound it sits on: "normal" (F_n = -cohesion: no load seen), "coulomb" (sliding) or ""."""
        tol = 1e-6 * scale
        out = []
        for n_, t_ in zip(np.atleast_1d(fn), np.atleast_1d(ft)):
            lim = self.mu * (n_ + self.cohesion)
            out.append("normal" if n_ + self.cohesion <= tol else
                       ("coulomb" if self.mu > 0 and abs(t_) >= lim - tol else ""))
        return out


@dataclass
class DiskFit:
    """One disk's fit.  ``balance``: net force (x, y) and moment / R of the fitted forces (N) -- the residual of
    force and moment balance, or the d'Alembert force of an accelerating disk; ``bound`` per contact as
    ``Limits.bound``; ``light``, ``background``: the fitted photometry; ``sigma_*``: standard uncertainties with
    model error (module docstring)."""

    angles: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray
    residual_rms: float
    pixels: int
    evaluations: int
    seconds: float
    coordinates: np.ndarray | None = None    # the fitted unknowns (F_n, F_t, light, background)
    sigma_normal: np.ndarray | None = None
    sigma_tangential: np.ndarray | None = None
    bound: list | None = None
    balance: np.ndarray | None = None
    light: float = 1.0
    background: float = 0.0
    correlation_px: float = 1.0
    max_order: float = 0.0                   # the largest fitted fringe order over the disk's pixels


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
    visible: np.ndarray | None = None       # pixels of the image that show the disk (False where a frame hides it)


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
    if min(img.shape) < 3:                   # a disk all but out of the picture shows no fringes
        return np.zeros(len(angles))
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
    """The forward model of one disk: its pixels' intensity from its contact forces and photometry."""

    def __init__(self, d: DiskImage, px_per_m, thickness, fringe_value, youngs, poisson, field, blur_px=0.0):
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
        dist = np.hypot(xx - cc, yy - rr)
        self.mask = dist < 0.97 * d.radius_px - 0.5
        if d.visible is not None:
            self.mask &= np.asarray(d.visible, bool)
        self.inside = dist < d.radius_px - 0.5            # what the lens blurs together
        self.data = img[self.mask]
        self.angles = np.asarray(d.angles, float)
        self.dark = field == "dark"
        self.blur = float(blur_px)
        if self.blur > 0:
            self.weight = ndimage.gaussian_filter(self.inside.astype(float), self.blur)[self.mask]
            self.lit = np.zeros((self.rows, self.cols))      # the disk's light, dark outside it
            # the lens's taps, taken once from scipy's own filter (the blur of a unit impulse): the blur is then
            # two correlations a call, the same arithmetic as gaussian_filter without rebuilding its kernel
            reach = int(4.0 * self.blur + 0.5)
            impulse = np.zeros(2 * reach + 1)
            impulse[reach] = 1.0
            self.taps = ndimage.gaussian_filter1d(impulse, self.blur, mode="constant")
        self.buf = np.full((self.rows, self.cols), np.nan)
        self.eqn = balance_rows(self.angles)
        self.rhs = np.zeros(3)
        self.calls = 0
        self._memo: list[tuple[bytes, np.ndarray]] = []

    def shade(self, fn, ft) -> np.ndarray:
        """sin^2(pi N) (dark field) or cos^2 at the fitted pixels, N = h (s1 - s2) / f_sigma (Paper B eq. 9),
        blurred by the lens.

        The last two are kept: a finite-difference step of a joint solve that does
        not move this disk's forces costs nothing."""
        key = np.concatenate([fn, ft]).tobytes()
        for k, v in self._memo:
            if k == key:
                return v
        self._draw(fn, ft)
        self.calls += 1
        if self.blur > 0:                 # normalised: the blur of the disk's own light, not of the gap around it
            lit = np.sin(np.pi * self.buf[self.inside]) ** 2
            self.lit[self.inside] = lit if self.dark else 1.0 - lit
            s = ndimage.correlate1d(ndimage.correlate1d(self.lit, self.taps, axis=0), self.taps, axis=1)
            s = s[self.mask] / self.weight
        else:
            s = np.sin(np.pi * self.buf[self.mask]) ** 2
            s = s if self.dark else 1.0 - s
        self._memo = (self._memo + [(key, s)])[-2:]
        return s

    def orders(self, fn, ft) -> np.ndarray:
        """The fringe order N at the fitted pixels."""
        self._draw(fn, ft)
        return self.buf[self.mask]

    def _draw(self, fn, ft) -> None:
        """The disk's fringe orders under these forces, into ``buf``."""
        pos, fvec = pdisk.forces_at_angles(self.r, self.angles, fn, ft, (self.cx, self.cy))
        breg = pdisk.hertz_widths(fvec, pos, np.array([self.cx, self.cy]), self.r, self.h, self.e, self.nu)
        kernels.one_disk_fringe(self.buf, 0.0, self.rows / self.ppm, self.ppm, self.cx, self.cy, self.r, self.h,
                                self.f, pos, fvec, breg)

    def photometry(self, shade, least: float = LIGHT_BOUNDS[0]) -> tuple[float, float]:
        """The light intensity (at least ``least``) and background that best match ``shade`` to the data, within
        their bounds."""
        # the least-squares line of the data on the shade, in closed form (a fit calls this thousands of times)
        ds = shade - shade.mean()
        var = float(ds @ ds)
        if var > 1e-20 * float(shade @ shade):       # not flat to round-off
            light = float(ds @ self.data) / var
        else:                            # a flat shade: the minimum-norm solution of c light + bg = mean(data)
            c = float(shade[0]) if shade.size else 0.0
            light = c * float(self.data.mean()) / (c * c + 1.0)
        light = float(np.clip(light, least, max(least, LIGHT_BOUNDS[1])))
        bg = float(np.clip(np.mean(self.data - light * shade), *BACKGROUND_BOUNDS))
        return light, bg

    def balance(self, fn, ft) -> np.ndarray:
        """Net force (x, y) and moment / R of these forces, less what a known acceleration asks for."""
        return self.eqn @ np.concatenate([fn, ft]) - self.rhs


def disk_model(d: DiskImage, px_per_m: float, thickness: float, fringe_value: float, youngs: float,
               poisson: float, field: str = "dark", tangential: bool = True, dynamic: bool = False,
               acceleration=None, density: float | None = None, blur_px: float = 0.0):
    """The forward model of one disk image and the equilibrium it keeps (see :func:`fit_disk`).

    ``model.balanced`` says whether force and moment balance are kept (static, or a
    known acceleration in ``model.rhs``); ``model.tangential`` whether tangential
    forces are fitted.
    """
    k = len(d.angles)
    if k < (1 if dynamic else 2):
        raise ValueError("fit_disk: a disk in equilibrium needs at least two contacts; an accelerating one "
                         "(dynamic=True) at least one")
    if not (np.isfinite(blur_px) and blur_px >= 0):
        raise ValueError(f"blur_px = {blur_px}: give the lens blur as a Gaussian sigma >= 0 pixels")
    m = _Model(d, px_per_m, thickness, fringe_value, youngs, poisson, field, blur_px)
    if m.mask.sum() < 4 * k:
        raise ValueError(f"fit_disk: only {m.mask.sum()} pixels inside the disk; the image is too small to fit "
                         f"{k} contacts")
    m.tangential = bool(tangential)
    m.balanced = not dynamic or acceleration is not None
    if dynamic and acceleration is not None:
        if density is None or not density > 0:
            raise ValueError("fit_disk: a known acceleration needs the disk's density (kg/m^3) for its inertia")
        mass = density * np.pi * m.r ** 2 * thickness
        ax, ay, alpha = np.asarray(acceleration, float).reshape(3)
        m.rhs = np.array([mass * ax, mass * ay, 0.5 * mass * m.r * alpha])        # (I alpha) / R, I = m R^2 / 2
    return m


def fit_disk(d: DiskImage, px_per_m: float, thickness: float, fringe_value: float, youngs: float, poisson: float,
             field: str = "dark", max_force: float = 5000.0, tangential: bool = True, dynamic: bool = False,
             acceleration=None, density: float | None = None, start_normal=None, limits: Limits | None = None,
             blur_px: float = 0.0) -> DiskFit:
    """Contact forces of one disk from its image, within ``limits`` (default: dry, mu = 0.5).

    Static (default): force and moment balance kept.  ``dynamic=True``: the disk
    may accelerate; with ``acceleration = (a_x, a_y, alpha)`` (m/s^2, rad/s^2) and
    ``density`` the forces balance with its inertia, else all forces are free.
    ``start_normal``: relative normal loads to start from; by default the fringe
    signal at each contact (:func:`contact_signal`).  The overall scale is scanned.
    """
    m = disk_model(d, px_per_m, thickness, fringe_value, youngs, poisson, field, tangential, dynamic, acceleration,
                   density, blur_px)
    return fit_model(d, m, limits or Limits(), max_force, start_normal)


def bounded_lsq(fun, normal, x0, scale, lo, hi, max_iter: int = 40, rtol: float = 1e-6):
    """Least squares, min |fun(x)|^2 within bounds lo <= x <= hi.

    Levenberg-Marquardt: each step solves the damped Gauss-Newton model under
    the bounds as a small bounded linear least squares (``scipy.optimize.lsq_linear``
    on the Cholesky factor of the model), so every iterate keeps them.
    ``normal(x, f)`` gives J^T J and J^T f at x (f = fun(x)): a large problem never
    forms J, and the few unknowns' normal equations stay small.  ``scale``: the
    unknowns' typical sizes.  Returns x, f, J^T J at x and the number of steps.
    """
    from scipy.optimize import lsq_linear

    d = np.asarray(scale, float)
    lo_y, hi_y = np.asarray(lo, float) / d, np.asarray(hi, float) / d
    y = np.clip(np.asarray(x0, float) / d, lo_y, hi_y)
    x = y * d
    f = fun(x)
    cost = float(f @ f)
    lam, steps = 1e-3, 0
    h, g = normal(x, f)
    for steps in range(1, max_iter + 1):
        hs, gs = h * np.outer(d, d), g * d
        diag = np.maximum(np.diag(hs), 1e-12 * max(np.diag(hs).max(), 1e-300))
        while True:
            a = hs + lam * np.diag(diag)
            low = np.linalg.cholesky(a)
            step = lsq_linear(low.T, -np.linalg.solve(low, gs), bounds=(lo_y - y, hi_y - y), method="bvls").x
            xn = (y + step) * d
            fn = fun(xn)
            cn = float(fn @ fn)
            if cn < cost:
                break
            lam *= 4.0
            if lam > 1e10:
                return x, f, h, steps
        gain = cost - cn
        y, x, f, cost = y + step, xn, fn, cn
        lam = max(lam / 3.0, 1e-9)
        h, g = normal(x, f)
        if gain < rtol * cost or np.linalg.norm(step) < 1e-9 * (np.linalg.norm(y) + 1e-9):
            break
    return x, f, h, steps


def correlation_area(m, residual) -> float:
    """Pixels per independent residual: the area under the residual image's autocorrelation (within R/4).

    The model's misfit, unlike pixel noise, is correlated over many pixels, and
    s^2 (J^T J)^-1 counts every pixel as independent; scaling it by this area
    counts independent patches instead."""
    shape = (2 * m.rows, 2 * m.cols)
    img = np.zeros((m.rows, m.cols))
    img[m.mask] = residual - residual.mean()
    ac = np.fft.irfft2(np.abs(np.fft.rfft2(img, s=shape)) ** 2, s=shape)
    ones = np.zeros((m.rows, m.cols))
    ones[m.mask] = 1.0
    cnt = np.fft.irfft2(np.abs(np.fft.rfft2(ones, s=shape)) ** 2, s=shape)
    if not ac[0, 0] > 0:
        return 1.0
    rho = ac / np.maximum(cnt, 1.0) / (ac[0, 0] / cnt[0, 0])
    lag = np.fft.fftfreq(shape[0], 1 / shape[0])[:, None] ** 2 + np.fft.fftfreq(shape[1], 1 / shape[1]) ** 2
    near = (lag <= (0.25 * m.r * m.ppm) ** 2) & (cnt > 0.5 * cnt[0, 0])
    return float(max(1.0, np.sum(rho[near])))


def covariance(h, sigma2: float, free) -> np.ndarray:
    """sigma^2 (J^T J)^-1 over the unknowns not held at a bound (``free``); zero for those that are."""
    free = np.asarray(free, bool)
    out = np.zeros_like(h)
    if free.any():
        out[np.ix_(free, free)] = sigma2 * np.linalg.pinv(h[np.ix_(free, free)])
    return out


def force_jacobian(m, fn, ft, light, columns: int) -> np.ndarray:
    """d(pixels)/d(F_n 1..K, F_t 1..K) of a disk's model (its first ``columns``), forward differences."""
    base = m.shade(fn, ft)
    k = fn.size
    p = np.concatenate([fn, ft])
    j = np.empty((base.size, columns))
    for c in range(columns):
        h = 1e-4 * max(abs(p[c]), 1e-3 * max(np.abs(p).max(), 1e-6))
        q = p.copy()
        q[c] += h
        j[:, c] = light * (m.shade(q[:k], q[k:]) - base) / h
    return j


class _Layout:
    """One disk's unknowns x = (its contacts' cone coordinates, ``Limits.cone``; light; background)."""

    def __init__(self, m, limits: Limits, max_force: float):
        self.k = k = m.angles.size
        self.tangential = m.tangential and limits.mu > 0
        self.t, self.off = limits.cone(k, self.tangential)
        self.nf = self.t.shape[1]
        self.n = self.nf + 2
        self.limits = limits
        cap = 2 * max(limits.mu, 1.0) * max_force
        self.lo = np.concatenate([np.zeros(self.nf), [LIGHT_BOUNDS[0], BACKGROUND_BOUNDS[0]]])
        self.hi = np.concatenate([np.full(self.nf, cap), [LIGHT_BOUNDS[1], BACKGROUND_BOUNDS[1]]])
        # balance rows on the coordinates, weighted so that it is kept to well below a per cent of the load
        self.eqn = m.eqn @ self.t
        self.rhs = m.rhs - m.eqn @ self.off
        self.balanced = m.balanced

    def forces(self, x):
        p = self.t @ np.asarray(x, float)[:self.nf] + self.off
        return p[:self.k], p[self.k:]

    def pack(self, fn, ft, light, bg):
        return np.concatenate([self.limits.coordinates(fn, ft, self.tangential), [light, bg]])


def fit_model(d: DiskImage, m, limits: Limits, max_force: float = 5000.0, start_normal=None) -> DiskFit:
    """:func:`fit_disk` on the model :func:`disk_model` built for ``d`` (so that a caller that needs the model
    again builds it once)."""
    t0 = time.perf_counter()
    k = m.angles.size
    lay = _Layout(m, limits, max_force)
    # starts: relative normal loads -- the fringe signal at each contact, its square (the signal saturates
    # where fringes crowd), equal loads, and each contact dominant in turn -- each made the closest balanced set
    # (an accelerating disk also tries it unbalanced); its scale scanned
    if start_normal is None:
        start_normal = contact_signal(d.image, d.centre_px, d.radius_px, m.angles)
    rel = np.maximum(np.asarray(start_normal, float).reshape(k), 0.0)
    patterns = [rel, rel ** 2, np.ones(k)] + [0.2 + 0.8 * (np.arange(k) == j) for j in range(k)]
    eqn = m.eqn if lay.tangential else m.eqn[:, :k]
    static = null_space(eqn)
    units = []
    for pat in patterns:
        if not pat.max() > 0:
            continue
        target = pat / pat.max()
        target = np.concatenate([target, np.zeros(k)]) if lay.tangential else target
        if static.size:
            units.append(static @ (static.T @ target))
        if not m.balanced:
            units.append(target)
    units = [x / x[:k].max() for x in units if x[:k].max() > 1e-9]
    if m.balanced and not units:
        raise ValueError("fit_disk: these contact angles cannot carry balanced compressive loads")

    def split(p):
        return (p[:k], p[k:]) if lay.tangential else (p, np.zeros(k))

    # the light is at least most of the span the disk's own pixels show (2nd to 98th percentile): without
    # that floor a wrong load scale, its fringes out of phase, would be matched by a dim grey
    lo_p, hi_p = np.percentile(m.data, [2, 98])
    floor = float(np.clip(0.8 * (hi_p - lo_p), *LIGHT_BOUNDS))
    lay.lo[lay.nf] = floor
    lay.hi[lay.nf] = max(lay.hi[lay.nf], floor)

    def cost_at(p):
        fn, ft = lay.forces(lay.pack(*split(p), 1.0, 0.0))
        sh = m.shade(fn, ft)
        light, bg = m.photometry(sh, floor)
        return float(np.sum((bg + light * sh - m.data) ** 2)), light, bg

    # the scan: every start on a coarse grid of scales; the best two starts on a finer grid about their own
    coarse = np.geomspace(max_force * 1e-4, max_force, 24)
    ratio = coarse[1] / coarse[0]
    tried = sorted(((cost_at(sc * x)[0], sc, j) for j, x in enumerate(units) for sc in coarse), key=lambda t: t[0])
    starts, seen = [], set()
    for _, sc0, j in tried:
        if j in seen:
            continue
        seen.add(j)
        fine = [(cost_at(sc * units[j]), sc) for sc in sc0 * ratio ** np.linspace(-1, 1, 9)]
        (c, light, bg), sc = min(fine, key=lambda t: t[0][0])
        starts.append((c, sc, j, light, bg))
        if len(starts) == 2:
            break
    sols = [_refine(m, lay, lay.pack(*split(sc * units[j]), light, bg), sc) for _, sc, j, light, bg in sorted(starts)]
    sols.sort(key=lambda t: t[0])
    cost, x, res, h = sols[0]
    fn, ft = lay.forces(x)
    npx = m.data.size
    rms = float(np.sqrt(np.mean(res[:npx] ** 2)))
    area = correlation_area(m, res[:npx])
    top = max(float(np.abs(fn).max()), 1e-9)
    free = np.concatenate([x[:lay.nf] > 1e-6 * top, [True, True]])
    # statistical part, with pixels counted in independent patches; then the spread of an equally good answer
    cov = covariance(h, cost / max(npx - lay.n, 1) * area, free)
    tf = np.zeros((2 * k, lay.n))
    tf[:, :lay.nf] = lay.t
    var = np.maximum(np.einsum("ij,jk,ik->i", tf, cov, tf), 0.0)
    spread = np.zeros(2 * k)
    for other in sols[1:]:
        if other[0] <= 1.1 * cost:
            spread = np.maximum(spread, np.abs(np.concatenate(lay.forces(other[1])) - np.concatenate([fn, ft])))
    sig = np.sqrt(var + spread ** 2)
    return DiskFit(m.angles, fn, ft, rms, int(m.mask.sum()), m.calls, time.perf_counter() - t0, x, sig[:k], sig[k:],
                   limits.bound(fn, ft, top), m.balance(fn, ft), float(x[lay.nf]), float(x[lay.nf + 1]), area,
                   float(m.orders(fn, ft).max()))


SINGLE_BALANCE = 100.0       # a single fit's balance rows: 2 % of the load unbalanced costs like an rms of 2


def _refine(m, lay: _Layout, x0, scale: float):
    """One disk's bounded least squares from x0: its pixels, and its balance as heavily weighted rows."""
    w = SINGLE_BALANCE * np.sqrt(m.data.size) / scale if lay.balanced else 0.0

    def fun(x):
        fn, ft = lay.forces(x)
        r = x[lay.nf + 1] + x[lay.nf] * m.shade(fn, ft) - m.data
        return np.concatenate([r, w * (lay.eqn @ x[:lay.nf] - lay.rhs)]) if w else r

    def normal(x, f):
        fn, ft = lay.forces(x)
        jf = force_jacobian(m, fn, ft, x[lay.nf], lay.nf if not lay.tangential else 2 * lay.k)
        j = np.column_stack([jf @ lay.t[:jf.shape[1]], m.shade(fn, ft), np.ones(m.data.size)])
        h, g = j.T @ j, j.T @ f[:m.data.size]
        if w:
            a = np.hstack([w * lay.eqn, np.zeros((3, 2))])
            h, g = h + a.T @ a, g + a.T @ f[m.data.size:]
        return h, g
    scale_x = np.concatenate([np.full(lay.nf, scale), [0.1, 0.05]])
    x, f, h, _ = bounded_lsq(fun, normal, x0, scale_x, lay.lo, lay.hi)
    return float(f[:m.data.size] @ f[:m.data.size]), x, f, h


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

"""Distributed body theory (Paper A): 1D acceleration waves in granular media with voids.

Goodman-Cowin distributed body, volume distribution v(X) with rho = v*gamma (eq. 1).
Fast wave speed U_F (eq. 12), amplitude a(X) by the Bernoulli equation (eq. 10) with
the coefficients of eq. 11, integrated by 4th-order Runge-Kutta as the report did, and
in closed form.  SI units throughout.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.interpolate import UnivariateSpline
from scipy.special import roots_legendre

# ----------------------------------------------------------------- volume distributions


@dataclass(frozen=True)
class VolumeDistribution:
    """v0(X) with its first two derivatives, vectorised over X (m).

    ``scale`` (m) is the shortest length over which v changes (the period l, the
    decay length 1/B, a table's spacing): the solvers set their steps from it, not
    from the depths asked for.
    """

    name: str
    v: Callable[[np.ndarray], np.ndarray]
    dv: Callable[[np.ndarray], np.ndarray]
    d2v: Callable[[np.ndarray], np.ndarray]
    scale: float

    def porosity(self, x):
        """n = 1 - v (eq. 2)."""
        return 1.0 - self.v(np.asarray(x, float))

    def void_ratio(self, x):
        """e = 1/v - 1 (eq. 2)."""
        return 1.0 / self.v(np.asarray(x, float)) - 1.0

    def check(self, x) -> None:
        v = self.v(np.asarray(x, float))
        bad = np.nonzero(~((v > 0) & (v <= 1 + 1e-12)))[0]
        if bad.size:
            raise ValueError(f"volume distribution {self.name}: v0 = {v[bad[0]]:.4g} at X = {x[bad[0]]:.4g} m "
                             "lies outside 0 < v <= 1 (eq. 2); check v_a, v_b")


def periodic(v_a: float, l: float) -> VolumeDistribution:
    """v0 = v_a + (1 - v_a) cos(2 pi X / l) (Paper A, eq. 14)."""
    _check_fraction("v_a", v_a)
    _check_positive("l", l)
    k = 2 * np.pi / l
    return VolumeDistribution(
        f"periodic(v_a={v_a}, l={l} m)",
        lambda x: v_a + (1 - v_a) * np.cos(k * x),
        lambda x: -(1 - v_a) * k * np.sin(k * x),
        lambda x: -(1 - v_a) * k * k * np.cos(k * x),
        float(np.min(l)),
    )


def exponential(v_b: float, b: float) -> VolumeDistribution:
    """v0 = 1 - (1 - v_b) exp(-B X) (Paper A, eq. 15)."""
    _check_fraction("v_b", v_b)
    _check_positive("B", b)
    return VolumeDistribution(
        f"exponential(v_b={v_b}, B={b} 1/m)",
        lambda x: 1 - (1 - v_b) * np.exp(-b * x),
        lambda x: (1 - v_b) * b * np.exp(-b * x),
        lambda x: -(1 - v_b) * b * b * np.exp(-b * x),
        float(1.0 / np.max(b)),
    )


def periodic_exponential(v_a: float, l: float, v_b: float, b: float) -> VolumeDistribution:
    """v0 = [v_a + (1 - v_a) cos(2 pi X / l)] [1 - (1 - v_b) exp(-B X)] (Paper A, eq. 16)."""
    p, e = periodic(v_a, l), exponential(v_b, b)
    return VolumeDistribution(
        f"periodic-exponential(v_a={v_a}, l={l} m, v_b={v_b}, B={b} 1/m)",
        lambda x: p.v(x) * e.v(x),
        lambda x: p.dv(x) * e.v(x) + p.v(x) * e.dv(x),
        lambda x: p.d2v(x) * e.v(x) + 2 * p.dv(x) * e.dv(x) + p.v(x) * e.d2v(x),
        min(p.scale, e.scale),
    )


def from_table(x, v, smoothing: float | None = None) -> VolumeDistribution:
    """A measured v0(X): a quintic smoothing spline gives the derivatives.

    Differencing noisy data twice would amplify the noise; the spline's second
    derivative is smooth.  ``smoothing`` is the spline's residual sum of squares;
    by default n * sigma^2, with the noise sigma estimated from the median of the
    data's second differences.
    """
    x = np.asarray(x, float)
    v = np.asarray(v, float)
    if x.ndim != 1 or x.shape != v.shape or x.size < 5 or np.any(np.diff(x) <= 0):
        raise ValueError("from_table: give >= 5 points with strictly increasing depths X and one v per X")
    lo, hi = x[0], x[-1]
    span = hi - lo
    if smoothing is None:
        sigma = np.median(np.abs(np.diff(v, 2))) / 0.6745 / np.sqrt(6.0)
        smoothing = x.size * sigma ** 2
    spl = UnivariateSpline((x - lo) / span, v, k=5, s=smoothing)
    d1, d2 = spl.derivative(1), spl.derivative(2)

    def inside(f, scale):
        def g(xx):
            xx = np.asarray(xx, float)
            if np.any((xx < lo - 1e-12 * span) | (xx > hi + 1e-12 * span)):
                raise ValueError(f"from_table: depth outside the table's range [{lo:.4g}, {hi:.4g}] m")
            return f((xx - lo) / span) * scale
        return g
    return VolumeDistribution("table", inside(spl, 1.0), inside(d1, 1 / span), inside(d2, 1 / span ** 2),
                              span / (x.size - 1))


def from_function(f: Callable[[np.ndarray], np.ndarray], scale: float) -> VolumeDistribution:
    """Any smooth v0(X); derivatives by 4th-order central differences with a step of 1e-3 * ``scale`` (m).

    ``scale`` is the length over which v changes (e.g. the period or 1/B); the
    step balances truncation (h^4) against round-off (eps/h^2).
    """
    _check_positive("scale", scale)
    h = 1e-3 * scale

    def d1(x):
        x = np.asarray(x, float)
        return (-f(x + 2 * h) + 8 * f(x + h) - 8 * f(x - h) + f(x - 2 * h)) / (12 * h)

    def d2(x):
        x = np.asarray(x, float)
        return (-f(x + 2 * h) + 16 * f(x + h) - 30 * f(x) + 16 * f(x - h) - f(x - 2 * h)) / (12 * h * h)
    return VolumeDistribution("function", lambda x: f(np.asarray(x, float)), d1, d2, float(scale))


def _check_fraction(name, value):
    if not np.all((np.asarray(value) > 0) & (np.asarray(value) <= 1)):
        raise ValueError(f"{name} = {value!r}: a volume fraction must lie in (0, 1]")


def _check_positive(name, value):
    if not np.all(np.isfinite(value) & (np.asarray(value) > 0)):
        raise ValueError(f"{name} = {value!r} must be > 0")


# ----------------------------------------------------------------- constitutive model


@dataclass(frozen=True)
class Constitutive:
    """Constant constitutive parameters of eq. 6 (SI): alpha_e, alpha_ee in N; Lambda_e, Lambda_ee in Pa.

    ``granule_density`` gamma (kg/m^3) is not given in Paper A; the default 2650
    kg/m^3 is quartz, the granule of sands.  ``k``, ``h_vx``, ``h_e``, ``t_vx``
    are the equilibrated inertia and the derivatives of the equilibrated stress and
    of the stress used by the general speeds of eqs. 8-9 (zero by default).
    """

    alpha_e: float
    alpha_ee: float
    lambda_e: float
    lambda_ee: float
    granule_density: float = 2650.0

    def modulus(self, d: VolumeDistribution, x) -> np.ndarray:
        """First-order modulus E (eq. 7)."""
        return d.v(x) * (self.lambda_e + 0.5 * self.alpha_e * d.dv(x) ** 2)

    def second_modulus(self, d: VolumeDistribution, x) -> np.ndarray:
        """Second-order modulus E~ (eq. 7)."""
        return d.v(x) * (self.lambda_ee + 0.5 * self.alpha_ee * d.dv(x) ** 2)

    def check_real_speed(self, d: VolumeDistribution, x) -> None:
        """Eq. 13: Lambda_e + alpha_e v_X^2 / 2 >= 0 everywhere, else U_F is imaginary."""
        x = np.asarray(x, float)
        g = np.broadcast_to(self.lambda_e + 0.5 * self.alpha_e * d.dv(x) ** 2, np.broadcast(x, d.dv(x)).shape)
        bad = np.argwhere(g < 0)
        if bad.size:
            k = tuple(bad[0])
            xk = np.broadcast_to(x, g.shape)[k]
            raise ValueError(
                f"eq. 13 fails at X = {xk:.4g} m: Lambda_e + alpha_e/2 (dv/dX)^2 = {g[k]:.4g} Pa < 0, so the "
                f"fast wave speed would be imaginary ({d.name}, alpha_e = {self.alpha_e:.4g} N); lower "
                "|alpha_e| or the gradient of v")


def fast_speed(c: Constitutive, d: VolumeDistribution, x) -> np.ndarray:
    """Local fast wave speed U_F = sqrt(E0 / (v0 gamma)) (eq. 12)."""
    x = np.asarray(x, float)
    c.check_real_speed(d, x)
    return np.sqrt(c.modulus(d, x) / (d.v(x) * c.granule_density))


def wave_speeds(c1_sq, c2_sq, beta):
    """Fast and slow speeds of the quartic (eqs. 8): U^2 = [C1^2 + C2^2 +- sqrt((C1^2-C2^2)^2 + 4 beta)] / 2."""
    c1_sq, c2_sq, beta = (np.asarray(a, float) for a in (c1_sq, c2_sq, beta))
    disc = (c1_sq - c2_sq) ** 2 + 4 * beta
    if np.any(disc < 0):
        raise ValueError("eqs. 8: (C1^2 - C2^2)^2 + 4 beta < 0, the speeds are complex; check h, k and T_vx")
    root = np.sqrt(disc)
    fast = 0.5 * (c1_sq + c2_sq + root)
    slow = 0.5 * (c1_sq + c2_sq - root)
    return np.sqrt(fast), np.sqrt(np.maximum(slow, 0.0))


def general_speeds(c: Constitutive, d: VolumeDistribution, x, k: float, h_vx: float, h_e: float = 0.0,
                   t_vx: float = 0.0):
    """U_F and U_S of eqs. 8-9 for material at rest in its reference state (v+ = v0).

    C1^2 = (vT)_e / (rho0 v0), C2^2 = h_vx / (rho0 k), beta = h_e T_vx / (rho0^2 k), rho0 = v0 gamma.
    With h_e T_vx = 0 the fast speed is max(C1, C2) and C1 is eq. 12's U_F.
    """
    x = np.asarray(x, float)
    if not k > 0:
        raise ValueError(f"k = {k!r}: the equilibrated inertia must be > 0")
    v0 = d.v(x)
    rho0 = v0 * c.granule_density
    c1 = v0 * c.modulus(d, x) / (rho0 * v0)
    c2 = h_vx / (rho0 * k) * np.ones_like(x)
    beta = h_e * t_vx / (rho0 ** 2 * k)
    return wave_speeds(c1, c2, beta)


def average_speed(c: Constitutive, d: VolumeDistribution, x, order: int = 8, cell: float | None = None):
    """Average speed over [0, X]: X divided by the travel time int_0^X dX/U_F, by Gauss-Legendre quadrature.

    The report's code averaged by Gauss quadrature; we take the average that a
    front-arrival measurement gives (distance over time).  The depth is cut into
    cells of ``cell`` metres (default X_max / 2000) with ``order`` Gauss points each.
    """
    x = np.asarray(x, float)
    if np.any(x <= 0):
        raise ValueError("average_speed: depths must be > 0")
    xmax = x.max()
    n_cells = max(200, int(np.ceil(xmax / (cell or xmax / 2000))))
    edges = np.linspace(0.0, xmax, n_cells + 1)
    g, w = roots_legendre(order)
    mid = 0.5 * (edges[1:] + edges[:-1])
    half = 0.5 * np.diff(edges)
    pts = mid[:, None] + half[:, None] * g[None, :]
    slowness = 1.0 / fast_speed(c, d, pts.ravel()).reshape(pts.shape)
    cell_time = (slowness * w[None, :]).sum(axis=1) * half
    t_edges = np.concatenate([[0.0], np.cumsum(cell_time)])
    # within a cell, interpolate the travel time with the local slowness (exact at the edges)
    t = np.interp(x, edges, t_edges)
    return x / t


# ----------------------------------------------------------------- amplitude


def coefficients(c: Constitutive, d: VolumeDistribution, x):
    """mu(X) and kappa(X) of the Bernoulli equation (eq. 11)."""
    x = np.asarray(x, float)
    u2 = fast_speed(c, d, x) ** 2
    v0, dv, d2v = d.v(x), d.dv(x), d.d2v(x)
    gamma = c.granule_density
    mu = (u2 / v0 + c.alpha_e / (2 * gamma) * d2v) * dv / (2 * u2)
    kappa = -c.second_modulus(d, x) / (2 * v0 * gamma * u2 ** 2)
    return mu, kappa


def amplitude_rk4(c: Constitutive, d: VolumeDistribution, a0, x_end: float, n: int):
    """a(X) on n+1 equal steps of [0, x_end] by classical RK4 on eq. 10 (n is the solver's resolution).

    Vectorised: ``a0`` may be an array, and the distribution's parameters may be
    arrays of shape (S, 1) (one distribution per sample); ``a`` has the depth first.
    :func:`amplitude` chooses the steps itself.
    """
    if n < 1:
        raise ValueError("amplitude_rk4: n >= 1 steps")
    x = np.linspace(0.0, x_end, n + 1)
    return x, _rk4(c, d, a0, x)


STEPS_PER_SCALE = 32      # the solvers' coarsest step: the distribution's scale / 32, then halved
MAX_REFINEMENTS = 12


def _converged(new, old, rtol) -> bool:
    """Every finite value within rtol of the previous resolution's (and the same values infinite)."""
    fin = np.isfinite(new)
    if not np.array_equal(fin, np.isfinite(old)):
        return False
    return bool(np.all(np.abs(new[fin] - old[fin]) <= rtol * np.abs(new[fin])))


def _refine(solve, what: str, rtol: float):
    """solve(split) with every step split in 1, 2, 4, ... until two successive results agree within rtol."""
    split = 1
    prev = solve(split)
    for _ in range(MAX_REFINEMENTS):
        split *= 2
        cur = solve(split)
        if _converged(cur, prev, rtol):
            return cur
        prev = cur
    raise ValueError(f"{what}: no convergence to rtol = {rtol:g} with steps of 1/{split * STEPS_PER_SCALE} of the "
                     "distribution's scale; loosen rtol")


def _nodes(x, h, split: int = 1):
    """A grid from 0 through every depth of x (each depth a node), steps <= h, each then split in ``split``.

    Returns (grid, index of each x in it).
    """
    knots = np.unique(np.concatenate([[0.0], x]))
    n = split * np.maximum(1, np.ceil(np.diff(knots) / h - 1e-9).astype(int))
    start = np.repeat(knots[:-1], n)
    frac = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    grid = np.concatenate([start + frac * np.repeat(np.diff(knots) / n, n), knots[-1:]])
    return grid, np.searchsorted(grid, x)


def amplitude(c: Constitutive, d: VolumeDistribution, a0, x, rtol: float = 1e-8):
    """a(X) at the depths x by RK4 on eq. 10, with steps set by the distribution and a tolerance.

    The steps start at d.scale / STEPS_PER_SCALE and halve until two resolutions agree
    within ``rtol`` at every depth; every depth asked for is a node of the steps, so
    how many depths are asked for does not change the values.  Shape: x first, then a0's.
    """
    x = np.asarray(x, float)
    if x.ndim != 1 or np.any(x < 0):
        raise ValueError("amplitude: give depths X >= 0 as a 1D array")

    def solve(split):
        grid, idx = _nodes(x, d.scale / STEPS_PER_SCALE, split)
        return _rk4(c, d, a0, grid)[idx]
    return _refine(solve, "amplitude", rtol)


def _rk4(c: Constitutive, d: VolumeDistribution, a0, grid):
    """Classical RK4 on eq. 10 over the nodes of ``grid`` (any steps); a at every node, depth first."""
    h = np.diff(grid)
    mu_n, ka_n = (np.moveaxis(np.atleast_1d(q), -1, 0) for q in coefficients(c, d, grid))
    mu_m, ka_m = (np.moveaxis(np.atleast_1d(q), -1, 0) for q in coefficients(c, d, grid[:-1] + 0.5 * h))
    a = np.empty((grid.size,) + np.broadcast_shapes(mu_n.shape[1:], np.shape(a0)))
    a[0] = a0
    with np.errstate(over="ignore", invalid="ignore"):
        for i in range(h.size):
            ai, hi = a[i], h[i]
            k1 = ka_n[i] * ai * ai - mu_n[i] * ai
            y = ai + 0.5 * hi * k1
            k2 = ka_m[i] * y * y - mu_m[i] * y
            y = ai + 0.5 * hi * k2
            k3 = ka_m[i] * y * y - mu_m[i] * y
            y = ai + hi * k3
            k4 = ka_n[i + 1] * y * y - mu_n[i + 1] * y
            a[i + 1] = ai + hi / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return a


def amplitude_closed_form(c: Constitutive, d: VolumeDistribution, a0, x, rtol: float = 1e-10):
    """a(X) = a0 e^{-M} / (1 - a0 int_0^X kappa e^{-M} ds), M = int_0^X mu (the Bernoulli solution).

    The integrals by cumulative Simpson on steps set by the distribution's scale,
    halved until two resolutions agree within ``rtol`` at every depth (each depth a
    node), so the values do not depend on how many depths are asked for.
    """
    from scipy.integrate import cumulative_simpson

    x = np.asarray(x, float)
    a0 = np.asarray(a0, float)

    def solve(split):
        grid, idx = _nodes(x, d.scale / STEPS_PER_SCALE, split)
        mu, kappa = coefficients(c, d, grid)
        m = cumulative_simpson(mu, x=grid, initial=0.0)
        q = cumulative_simpson(kappa * np.exp(-m), x=grid, initial=0.0)
        mx, qx = m[idx], q[idx]
        den = 1.0 - np.multiply.outer(qx, a0) if a0.ndim else 1.0 - a0 * qx
        num = np.multiply.outer(np.exp(-mx), a0) if a0.ndim else a0 * np.exp(-mx)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(den > 0, num / den, np.inf)
    return _refine(solve, "amplitude_closed_form", rtol)


def shock_distance(c: Constitutive, d: VolumeDistribution, a0: float, x_max: float, per_scale: int = 256) -> float:
    """Depth where the amplitude blows up (a shock forms): a0 int_0^X kappa e^{-M} = 1; inf if not within x_max.

    Simpson's rule on ``per_scale`` steps per scale of the distribution.
    """
    from scipy.integrate import cumulative_simpson

    fine, _ = _nodes(np.array([x_max]), d.scale / per_scale)
    mu, kappa = coefficients(c, d, fine)
    m = cumulative_simpson(mu, x=fine, initial=0.0)
    q = a0 * cumulative_simpson(kappa * np.exp(-m), x=fine, initial=0.0)
    hit = np.nonzero(q >= 1.0)[0]
    if not hit.size:
        return float("inf")
    k = hit[0]
    return float(np.interp(1.0, q[k - 1:k + 1], fine[k - 1:k + 1]))


def critical_amplitude(c: Constitutive, d: VolumeDistribution, x) -> np.ndarray:
    """a_c = mu / kappa: a wave above it grows (kappa > 0) toward a shock, below it decays."""
    mu, kappa = coefficients(c, d, x)
    with np.errstate(divide="ignore"):
        return np.where(kappa != 0, mu / kappa, np.inf)

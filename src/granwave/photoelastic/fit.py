"""The over-determined fit of contact fringe data (Shukla & Nigam, used throughout the report).

From many measured points (x, z, N) around a contact, fit the half contact
length b and the friction factor beta -- and, when asked, the contact's position
(x0, z0) and orientation -- by nonlinear least squares, and give the normal and
tangential loads with their standard uncertainties.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from granwave.photoelastic import contact, optics


@dataclass
class ContactFit:
    b: float
    beta: float
    x0: float
    z0: float
    angle: float
    normal_load: float
    tangential_load: float
    normal_load_std: float
    tangential_load_std: float
    residual_rms: float
    n_points: int


def model(x, z, b, beta, delta_, thickness, fringe_value, x0=0.0, z0=0.0, angle=0.0):
    """Fringe order at measured points for a contact at (x0, z0) turned by ``angle`` (radians)."""
    c, s = np.cos(angle), np.sin(angle)
    xl = c * (x - x0) + s * (z - z0)
    zl = -s * (x - x0) + c * (z - z0)
    sd = optics.principal_difference(*contact.stress(xl, np.maximum(zl, 1e-12), b, beta, delta_))
    return optics.fringe_order(sd, fringe_value, thickness)


def fit_contact(x, z, n, delta_: float, thickness: float, fringe_value: float, geometry: bool = False,
                b0: float | None = None) -> ContactFit:
    """Fit b, beta (and x0, z0, angle if ``geometry``) to fringe orders ``n`` at points (x, z), metres."""
    x, z, n = (np.asarray(a, float).ravel() for a in (x, z, n))
    if not (x.size == z.size == n.size):
        raise ValueError("fit_contact: x, z and N must have one value per measured point")
    n_par = 5 if geometry else 2
    if x.size < n_par + 1:
        raise ValueError(f"fit_contact: {x.size} points are too few for {n_par} unknowns; the fit is "
                         f"over-determined only with at least {n_par + 1} (Shukla & Nigam use 20 or more)")
    if np.any(z <= 0) and not geometry:
        raise ValueError("fit_contact: every point must lie inside the body (z > 0 below the contact surface)")
    if np.any(n < 0):
        raise ValueError("fit_contact: fringe orders must be >= 0")
    scale = float(np.median(np.hypot(x, z)))
    # coarse grid for a start that does not depend on the user's guess
    bs = np.geomspace(scale * 0.02, scale * 3, 40) if b0 is None else np.array([b0])
    betas = np.linspace(-0.6, 0.6, 13)
    best = min(((np.sum((model(x, z, b, be, delta_, thickness, fringe_value) - n) ** 2), b, be)
                for b in bs for be in betas))
    p0 = [best[1] / scale, best[2]] + ([0.0, 0.0, 0.0] if geometry else [])

    def resid(p):
        b = p[0] * scale
        if geometry:
            return model(x, z, b, p[1], delta_, thickness, fringe_value, p[2] * scale, p[3] * scale, p[4]) - n
        return model(x, z, b, p[1], delta_, thickness, fringe_value) - n

    lo = [1e-6, -2.0] + ([-np.inf] * 3 if geometry else [])
    hi = [np.inf, 2.0] + ([np.inf] * 3 if geometry else [])
    sol = least_squares(resid, p0, bounds=(lo, hi), x_scale="jac")
    dof = max(x.size - n_par, 1)
    s2 = 2 * sol.cost / dof
    cov = np.linalg.pinv(sol.jac.T @ sol.jac) * s2
    b, beta = sol.x[0] * scale, sol.x[1]
    var_b = cov[0, 0] * scale ** 2
    fn, ft = contact.loads(b, beta, delta_, thickness)
    dfn_db = 2 * fn / b
    std_fn = float(np.sqrt(dfn_db ** 2 * var_b))
    # F_t = beta F_n: gradient (dFt/db, dFt/dbeta) = (beta dFn/db, Fn)
    g = np.array([beta * dfn_db * scale, fn])
    std_ft = float(np.sqrt(g @ cov[:2, :2] @ g))
    x0, z0, ang = (sol.x[2] * scale, sol.x[3] * scale, sol.x[4]) if geometry else (0.0, 0.0, 0.0)
    return ContactFit(b, beta, x0, z0, ang, fn, ft, std_fn, std_ft, float(np.sqrt(s2)), x.size)

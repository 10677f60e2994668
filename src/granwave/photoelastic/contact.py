"""The 2D Hertz contact field with friction (Smith & Liu), as Papers E, F and I write it.

Coordinates: x along the contact surface, z into the body (depth); compression
is negative.  b is the half contact length, beta the friction factor (tangential
over normal traction), Delta = (1/(A+B)) ((1-nu1^2)/E1 + (1-nu2^2)/E2) with
A + B = (1/R1 + 1/R2)/2 for two disks (their second principal radii are
infinite) -- Paper E, eqs. 1-3; Paper F, eqs. 2-3.

The scanned Paper E prints ``+ 2 b^2`` under the square root of phi1 and phi2,
Paper F ``- 2 b^2``.  The minus sign is the right one: with it the surface
traction under the contact is the Hertz pressure -p0 sqrt(1 - x^2/b^2) and the
field equals the Flamant line-load kernel integrated over that pressure
(tests/photoelastic/test_photoelastic.py checks both); with the plus sign the traction at the
surface would vanish.
"""

from __future__ import annotations

import numpy as np


def delta(r1: float, r2: float, e1: float, nu1: float, e2: float, nu2: float) -> float:
    """Delta of Paper E (eq. 3) for two disks of radii r1, r2 (use np.inf for a flat body)."""
    a_plus_b = 0.5 * (1.0 / r1 + 1.0 / r2)
    return ((1 - nu1 ** 2) / e1 + (1 - nu2 ** 2) / e2) / a_plus_b


def phis(x, z, b):
    """phi1, phi2 of Paper F eq. 3 (with the minus sign under the root).

    The root of 2MN + 2x^2 + 2z^2 - 2b^2 cancels catastrophically under the
    contact (MN -> b^2 - x^2 as z -> 0); since (MN)^2 - (b^2 - x^2 - z^2)^2 =
    4 b^2 z^2, it is evaluated as 8 b^2 z^2 / (MN + b^2 - x^2 - z^2) there.
    ``z`` is held at least 1e-9 b so the fields stay finite at the surface.
    """
    x = np.asarray(x, float)
    z = np.maximum(np.asarray(z, float), 1e-9 * b)
    m = np.sqrt((b + x) ** 2 + z ** 2)
    n = np.sqrt((b - x) ** 2 + z ** 2)
    mn = m * n
    s = b ** 2 - x ** 2 - z ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        root2 = np.where(s > 0, 8 * b ** 2 * z ** 2 / (mn + s), 2 * (mn - s))
    den = mn * np.sqrt(root2)
    return np.pi * (m + n) / den, np.pi * (m - n) / den


def stress(x, z, b: float, beta: float, delta_: float):
    """(sigma_xx, sigma_zz, sigma_zx) of the contact field (Paper E eqs. 1-3), Pa; z > 0 inside the body."""
    x = np.asarray(x, float)
    z = np.maximum(np.asarray(z, float), 1e-9 * b)
    p1, p2 = phis(x, z, b)
    c = -b / (np.pi * delta_)
    szz = c * (z * (b * p1 - x * p2) + beta * z ** 2 * p2)
    sxx = c * (z * ((b ** 2 + 2 * z ** 2 + 2 * x ** 2) / b * p1 - 2 * np.pi / b - 3 * x * p2)
               + beta * ((2 * x ** 2 - 2 * b ** 2 - 3 * z ** 2) * p2 + 2 * np.pi * x / b
                         + 2 * (b ** 2 - x ** 2 - z ** 2) * x / b * p1))
    szx = c * (z ** 2 * p2 + beta * ((b ** 2 + 2 * x ** 2 + 2 * z ** 2) * z / b * p1 - 2 * np.pi * z / b
                                     - 3 * x * z * p2))
    return sxx, szz, szx


def max_pressure(b: float, delta_: float) -> float:
    """p0 = b / Delta."""
    return b / delta_


def loads(b: float, beta: float, delta_: float, thickness: float) -> tuple[float, float]:
    """Normal and tangential contact loads (N): F_n = pi b^2 h / (2 Delta) (Hertz, b^2 = 2 P Delta / pi), F_t = beta F_n."""
    fn = np.pi * b ** 2 * thickness / (2 * delta_)
    return fn, beta * fn


def half_length(normal_load: float, delta_: float, thickness: float) -> float:
    """b from the normal load: b = sqrt(2 F_n Delta / (pi h))."""
    if normal_load < 0:
        raise ValueError("half_length: the normal load must be >= 0 (compression)")
    return float(np.sqrt(2 * normal_load * delta_ / (np.pi * thickness)))


def flamant_integral(x, z, b: float, beta: float, delta_: float, n: int = 4000):
    """The same field by integrating the Flamant line-load kernel over the Hertz tractions (a check).

    Tractions on the surface z = 0: normal p(s) = p0 sqrt(1 - s^2/b^2) pressing into
    the body and tangential q = beta p along +x.
    """
    x = np.asarray(x, float)[..., None]
    z = np.asarray(z, float)[..., None]
    theta = (np.arange(n) + 0.5) * np.pi / n              # s = -b cos(theta): Gauss-Chebyshev-like nodes
    s = -b * np.cos(theta)
    w = b * np.sin(theta) * np.pi / n
    p = max_pressure(b, delta_) * np.sqrt(1 - (s / b) ** 2) * w
    q = beta * p
    dx = x - s
    r4 = (dx ** 2 + z ** 2) ** 2
    # Flamant (Johnson eq. 2.15): a normal line load P and a tangential Q at (s, 0)
    k = -2.0 / np.pi
    sxx = k * (p * dx ** 2 * z + q * dx ** 3) / r4
    szz = k * (p * z ** 3 + q * dx * z ** 2) / r4
    sxz = k * (p * dx * z ** 2 + q * dx ** 2 * z) / r4
    return sxx.sum(-1), szz.sum(-1), sxz.sum(-1)

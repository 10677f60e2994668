"""Size of a dynamic contact between an explosively excited disk and a disk or a half-plane (Paper H, eqs. 1-2).

Two disks of radii R1, R2 touch at (R1, 0).  When disk 1's edge moves out by the
radial displacement u_r of the pulse, the circles of radii R1 + u_r and R2 cross at
x0 = R1 eps (eq. 2), and A'A'' = 2 a with

    a = R1 sqrt((1 + u_r/R1)^2 - eps^2)                         (eq. 1)

is an upper bound of the contact half-length (the receptor's own motion is left
out).  The scan prints the first term unsquared, (1 + u_r/R1); squared is what the
intersection of the two circles gives, and what :func:`half_length` uses (the
tests check it against the intersection found numerically).  eps = 1 for a half-plane.

The edge displacement comes from the plane-wave ("far-field") relation of Paper H,
sigma_r = rho c1 v_r, integrated over a half-sine stress pulse of length Lambda.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from granwave.materials import Material


def eps(u_r, r1: float, r2: float):
    """eps of Paper H eq. 2 (1 for a half-plane, r2 = inf)."""
    u_r = np.asarray(u_r, float)
    if np.isinf(r2):
        return np.ones_like(u_r)
    return (r1 / r2 + u_r ** 2 / (2 * r1 * r2) + u_r / r2 + 1) / (1 + r1 / r2)


def half_length(u_r, r1: float, r2: float = np.inf):
    """Upper bound a(t) of the contact half-length for an edge displacement u_r (Paper H eq. 1, squared term)."""
    if not (r1 > 0 and r2 > 0):
        raise ValueError(f"half_length: radii r1 = {r1!r}, r2 = {r2!r} must be > 0 (np.inf for a half-plane)")
    u_r = np.asarray(u_r, float)
    return r1 * np.sqrt(np.clip((1 + u_r / r1) ** 2 - eps(u_r, r1, r2) ** 2, 0.0, None))


def plane_wave_stress(fringe_order: float, fringe_value: float, thickness: float, poisson: float) -> float:
    """Radial stress of a plane dilatational pulse in a plate from its isochromatic order (Dally 1967, ref. 11 of
    Paper H): in plane stress with no lateral strain sigma_theta = nu sigma_r, so sigma_r = N f / (h (1 - nu))."""
    return fringe_order * fringe_value / (thickness * (1 - poisson))


def edge_displacement(t, peak_stress: float, pulse_length: float, density: float, c1: float):
    """Radial displacement u_r(t) of a point the half-sine pulse of length Lambda passes (sigma_r = rho c1 v_r).

    v_r = sigma_r / (rho c1) with sigma_r = peak sin(pi t / T), T = Lambda / c1,
    integrated in closed form; compressive stress (positive ``peak_stress``) moves
    the point outwards.  The free edge doubles v_r (reflection); left out here, so
    this is the incident pulse's displacement.
    """
    t = np.asarray(t, float)
    period = pulse_length / c1
    tc = np.clip(t, 0.0, period)
    return peak_stress / (density * c1) * period / np.pi * (1 - np.cos(np.pi * tc / period))


def rayleigh_ratio(c1: float, c2: float) -> float:
    """c_R / c2 from the Rayleigh equation (2 - xi^2)^2 = 4 sqrt(1 - xi^2 (c2/c1)^2) sqrt(1 - xi^2), root in (0, 1)."""
    if not 0 < c2 < c1:
        raise ValueError(f"rayleigh_ratio: need 0 < c2 < c1, got c1 = {c1!r}, c2 = {c2!r} m/s")
    k2 = (c2 / c1) ** 2
    f = lambda x: (2 - x * x) ** 2 - 4 * np.sqrt(1 - x * x * k2) * np.sqrt(1 - x * x)  # noqa: E731
    return float(brentq(f, 1e-3, 1 - 1e-12, xtol=1e-14))


def rayleigh_speed(material: Material) -> float:
    """Rayleigh surface-wave speed along the edge of a thin plate of ``material`` (plane-stress c1, c2)."""
    c1, c2 = material.plate_wave_speeds()
    return rayleigh_ratio(c1, c2) * c2


def contact_bounds(fringe_order: float, pulse_length: float, material: Material, thickness: float, r1: float,
                   r2: float, c1: float | None = None, free_edge: bool = False) -> dict[str, float]:
    """Paper H's figures from its inputs: peak stress, edge displacement, a/R bound, and the contact time.

    ``c1`` defaults to the material's plate dilatational speed.  The contact time
    is read as the time for the pulse and its reflection at the edge to pass,
    2 Lambda / c1 (see docs/rock.md: eqs. 1-2 with a plane wave give a contact that
    never closes, so the text's 12 us is not derived from them).
    """
    c1 = material.plate_wave_speeds()[0] if c1 is None else c1
    sigma = plane_wave_stress(fringe_order, material.fringe_value, thickness, material.poisson_ratio)
    u = float(edge_displacement(pulse_length / c1, sigma, pulse_length, material.density, c1)) * (2 if free_edge else 1)
    a = float(half_length(u, r1, r2))
    return {"peak_stress": sigma, "u_r": u, "a_over_R": a / r1, "contact_time": 2 * pulse_length / c1, "c1": c1}


def displacement_for(a_over_r: float, r1: float, r2: float = np.inf) -> float:
    """The edge displacement u_r that gives a contact half-length a = a_over_r * R1 (eq. 1 inverted, brentq)."""
    return float(brentq(lambda u: half_length(u, r1, r2) / r1 - a_over_r, 0.0, r1, xtol=1e-18))

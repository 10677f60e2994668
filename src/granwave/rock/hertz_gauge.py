"""Strain gauge at height z above a frictionless Hertz contact: gauge strain <-> contact half-width <-> load.

Paper I, eqs. 1-4 with beta = 0: the 2D Hertz contact field (the one in
:mod:`granwave.photoelastic.contact`, Paper E eqs. 1-3) and the plane-stress gauge
strain eps_zz = (sigma_zz - nu sigma_xx) / E (Paper I, eq. 4).  The load follows from
the half-width by Hertz, F = pi b^2 h / (2 Delta).

Conditioning, computed rather than assumed (:func:`invert`): on the gauge axis
(x = 0) eps_zz = (b / (E Delta)) f(z / b), and at a fixed height |eps| grows
monotonically with b -- as b (inside the contact zone, z << b) and as b^2 (far field,
z >> b, the Flamant line load).  So d ln F / d ln eps lies between 1 and 2 at every
height: a point gauge of known position never makes the inversion ill-posed in the
load.  What the strain peak at z ~ 0.32 b (z ~ 1 mm for b ~ 3 mm, Paper I's
"peak around z = 1.0 mm") does break is the gauge's measurement model: there the
strain's curvature is largest and changes the sign of its slope across the gauge, so
a gauge of finite size reads an average far from its centre value (the averaging
error of :func:`averaging_error`, Paper I Fig. 5), and the inverted load inherits that
error times the condition number.  :class:`Inversion` returns both numbers and the
flag ``ill_posed`` when their product exceeds the caller's tolerance (5 % of the
load by default).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from granwave.materials import Material
from granwave.photoelastic import contact

GRID = 100      # Paper I: "the strain gage grid is divided into a matrix of 100 x 100 points"


def chain_delta(material: Material, radius: float) -> float:
    """Delta of two equal disks of ``material`` in contact (Paper I, after eq. 3)."""
    e, nu = material.youngs_modulus, material.poisson_ratio
    return contact.delta(radius, radius, e, nu, e, nu)


def strain(z, b: float, material: Material, radius: float, x=0.0):
    """Gauge strain eps_zz = (sigma_zz - nu sigma_xx) / E at (x, z) of the contact field (Paper I, eq. 4, beta = 0).

    Compressive strain is negative; z > 0 into the disk, m.
    """
    sxx, szz, _ = contact.stress(x, z, b, 0.0, chain_delta(material, radius))
    return (szz - material.poisson_ratio * sxx) / material.youngs_modulus


def load_of(b: float, material: Material, radius: float, thickness: float) -> float:
    """Normal contact load (N) of half-width b (Hertz, b^2 = 2 F Delta / (pi h))."""
    return contact.loads(b, 0.0, chain_delta(material, radius), thickness)[0]


def half_width_of(load: float, material: Material, radius: float, thickness: float) -> float:
    """Hertz half-width b (m) of a contact carrying ``load`` (N)."""
    return contact.half_length(load, chain_delta(material, radius), thickness)


def gauge_strain(load: float, z: float, material: Material, radius: float, thickness: float) -> float:
    """Strain read by a point gauge at height z above a contact carrying ``load`` (the forward model)."""
    if load <= 0:
        return 0.0
    return float(strain(z, half_width_of(load, material, radius, thickness), material, radius))


def peak_height(b: float, material: Material, radius: float) -> float:
    """Height above the contact where |eps_zz| on the axis peaks, for half-width b (Paper I, Fig. 4)."""
    r = minimize_scalar(lambda z: strain(z, b, material, radius), bounds=(1e-6 * b, 5 * b), method="bounded",
                        options={"xatol": 1e-6 * b})
    return float(r.x)


def averaging_error(z: float, length: float, b: float, material: Material, radius: float, n: int = GRID) -> float:
    """Relative error of the strain averaged over an L x L gauge grid centred at height z, against its centre value.

    Paper I, Fig. 5: the grid is divided into n x n points (cell centres here) and
    the strain of eq. 4 averaged over them.  Positive when the gauge reads more than
    its centre.
    """
    if not 0 < length < 2 * z:
        raise ValueError(f"averaging_error: gauge length {length!r} m must lie in (0, 2 z) = (0, {2 * z:g}) m "
                         "so the grid stays inside the disk; shorten the gauge or raise z")
    s = (np.arange(n) + 0.5) / n - 0.5
    xx, zz = np.meshgrid(length * s, z + length * s)
    mean = strain(zz, b, material, radius, x=xx).mean()
    return float(mean / strain(z, b, material, radius) - 1.0)


def length_for_error(error: float, z: float, b: float, material: Material, radius: float) -> float:
    """Gauge length L whose averaging error at height z is ``error`` (|error| grows with L): brentq on L."""
    f = lambda length: abs(averaging_error(z, length, b, material, radius)) - abs(error)  # noqa: E731
    hi = 1.99 * z
    if f(hi) < 0:
        raise ValueError(f"length_for_error: no gauge shorter than 2 z reaches an error of {error:g} at z = {z:g} m")
    return float(brentq(f, 1e-4 * z, hi, xtol=1e-9))


@dataclass
class Inversion:
    """Result of :func:`invert`.

    ``condition``: d ln F / d ln eps, the relative load error per relative strain
    error (between 1 and 2 for a point gauge, see the module docstring).
    ``position_sensitivity``: d ln F / d ln z at fixed strain (error from the gauge's
    height).  ``averaging_error``: of a gauge of the given length (0 for a point
    gauge).  ``ill_posed``: condition x |averaging_error| above ``tolerance`` -- the
    gauge sits in the steep near field, near the strain peak at ``peak_height``.
    """

    strain: float
    height: float
    half_width: float
    load: float
    condition: float
    position_sensitivity: float
    peak_height: float
    averaging_error: float
    ill_posed: bool


def invert(measured_strain: float, z: float, material: Material, radius: float, thickness: float,
           gauge_length: float = 0.0, tolerance: float = 0.05) -> Inversion:
    """Contact half-width b and load from the strain at a gauge at height z above the contact (Paper I, eqs. 1-4).

    The report read b off its Fig. 4 by interpolation; here eq. 4 is solved for b
    by brentq (|eps| is monotone in b at fixed z).  The sign of the strain is
    ignored (gauges are wired either way); zero strain gives zero load.
    """
    for name, v in (("z", z), ("radius", radius), ("thickness", thickness)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"invert: {name} = {v!r} must be a positive length in m")
    if not np.isfinite(measured_strain):
        raise ValueError(f"invert: strain = {measured_strain!r} is not a number")
    target = abs(measured_strain)
    if target == 0:
        return Inversion(0.0, z, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, False)
    mag = lambda b: abs(float(strain(z, b, material, radius)))  # noqa: E731
    hi = z
    while mag(hi) < target:
        hi *= 2
        if hi > radius:
            raise ValueError(f"invert: strain {measured_strain:g} needs a contact wider than the disk radius "
                             f"({radius:g} m) at z = {z:g} m; check the gauge height and the strain unit")
    b = brentq(lambda b: mag(b) - target, 1e-9 * z, hi, xtol=1e-15, rtol=1e-12)
    h = 1e-4
    dlne_dlnb = (np.log(mag(b * (1 + h))) - np.log(mag(b * (1 - h)))) / (np.log1p(h) - np.log1p(-h))
    mz = lambda zz: abs(float(strain(zz, b, material, radius)))  # noqa: E731
    dlne_dlnz = (np.log(mz(z * (1 + h))) - np.log(mz(z * (1 - h)))) / (np.log1p(h) - np.log1p(-h))
    condition = 2.0 / dlne_dlnb                     # F ~ b^2
    err = averaging_error(z, gauge_length, b, material, radius) if gauge_length > 0 else 0.0
    return Inversion(float(measured_strain), z, float(b), load_of(b, material, radius, thickness), float(condition),
                     float(-condition * dlne_dlnz), peak_height(b, material, radius), err,
                     bool(condition * abs(err) > tolerance))

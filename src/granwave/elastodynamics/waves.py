"""Closed forms of plane-stress waves in a plate: P, S (``Material.plate_wave_speeds``), Rayleigh, head wave."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from granwave.materials import Material


def rayleigh_speed(material: Material) -> float:
    """c_R: the root in (0, c_s) of (2 - x^2)^2 = 4 sqrt(1 - k^2 x^2) sqrt(1 - x^2), x = c / c_s, k = c_s / c_p,
    with the plate's plane-stress c_p and c_s (Rayleigh's equation)."""
    cp, cs = material.plate_wave_speeds()
    k = cs / cp

    def f(x):
        return (2 - x * x) ** 2 - 4 * np.sqrt(1 - k * k * x * x) * np.sqrt(1 - x * x)

    return float(cs * brentq(f, 0.5, 1 - 1e-12))


def head_wave_angle(material: Material) -> float:
    """theta (rad) of the head wave's front to the surface normal: sin theta = c_s / c_p."""
    cp, cs = material.plate_wave_speeds()
    return float(np.arcsin(cs / cp))

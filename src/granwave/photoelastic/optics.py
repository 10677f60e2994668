"""The stress-optic law and circular-polariscope intensities (Paper B eq. 9)."""

from __future__ import annotations

import numpy as np

# wavelengths (m) and weights of a white source seen through R, G, B filters (CIE-like, coarse)
WHITE = np.array([450e-9, 500e-9, 550e-9, 600e-9, 650e-9])
RGB = np.array([[0.00, 0.05, 0.35, 0.90, 1.00],     # R
                [0.05, 0.60, 1.00, 0.55, 0.05],     # G
                [1.00, 0.45, 0.05, 0.00, 0.00]])    # B
REFERENCE_WAVELENGTH = 550e-9                      # fringe values are quoted for green light


def principal_difference(sxx, szz, sxz):
    """sigma_1 - sigma_2 = sqrt((sxx - szz)^2 + 4 sxz^2)."""
    return np.sqrt((np.asarray(sxx) - szz) ** 2 + 4 * np.asarray(sxz) ** 2)


def fringe_order(stress_difference, fringe_value: float, thickness: float):
    """N = h (sigma_1 - sigma_2) / f_sigma (Paper B eq. 9)."""
    if not fringe_value > 0 or not thickness > 0:
        raise ValueError("fringe_order: the fringe value (N/m) and the thickness (m) must be > 0")
    return np.asarray(stress_difference) * thickness / fringe_value


def intensity(n, field: str = "dark"):
    """Circular polariscope: dark field I = sin^2(pi N), light field I = cos^2(pi N)."""
    if field not in ("dark", "light"):
        raise ValueError(f"field = {field!r}: use 'dark' or 'light'")
    s = np.sin(np.pi * np.asarray(n)) ** 2
    return s if field == "dark" else 1.0 - s


def white_light(n_green, field: str = "dark"):
    """RGB image of a white source: each wavelength sees N scaled by 550 nm / lambda (f_sigma ~ lambda)."""
    n = np.asarray(n_green)[..., None] * (REFERENCE_WAVELENGTH / WHITE)
    i = intensity(n, field)
    rgb = i @ RGB.T / RGB.sum(axis=1)
    return np.clip(rgb, 0.0, 1.0)

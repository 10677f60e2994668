"""Calcite, the mineral of white Vermont marble (Paper I): moduli of a crack-free aggregate from the crystal.

White Vermont marble is nearly pure calcite (the Shelburne marble is 97 % calcite:
USGS Open-File Report 87-447, 1987).  Its moduli here are the Voigt-Reuss-Hill
average of calcite's single-crystal constants (Peselnick & Robie, J. Appl. Phys.
33, 2889, 1962: C11 = 137, C33 = 81.1, C44 = 35.0, C12 = 48.2, C13 = 56.8,
C14 = -20.0 GPa), computed by :func:`hill_average`: E = 81.5 GPa, nu = 0.315, and
calcite's density 2712 kg/m^3 (Deer, Howie & Zussman, An Introduction to the
Rock-Forming Minerals).  Real marble is softer (grain-boundary cracks;
granwave.materials.MARBLE's typical 50 GPa).
"""

from __future__ import annotations

import numpy as np

from granwave.materials import Material

# Peselnick & Robie (1962), calcite at 25 C, GPa
CALCITE_CIJ = {"c11": 137.0, "c33": 81.1, "c44": 35.0, "c12": 48.2, "c13": 56.8, "c14": -20.0}
CALCITE_DENSITY = 2712.0


def trigonal_stiffness(c11, c33, c44, c12, c13, c14) -> np.ndarray:
    """6x6 Voigt stiffness of a trigonal (3m) crystal."""
    c = np.zeros((6, 6))
    c[0, 0] = c[1, 1] = c11
    c[2, 2] = c33
    c[3, 3] = c[4, 4] = c44
    c[5, 5] = (c11 - c12) / 2
    c[0, 1] = c[1, 0] = c12
    c[0, 2] = c[2, 0] = c[1, 2] = c[2, 1] = c13
    c[0, 3] = c[3, 0] = c[4, 5] = c[5, 4] = c14
    c[1, 3] = c[3, 1] = -c14
    return c


def hill_average(c: np.ndarray) -> tuple[float, float]:
    """(E, nu) of a random aggregate: the Voigt-Reuss-Hill average of the bulk and shear moduli."""
    s = np.linalg.inv(c)
    kv = (np.trace(c[:3, :3]) + 2 * (c[0, 1] + c[0, 2] + c[1, 2])) / 9
    gv = (np.trace(c[:3, :3]) - (c[0, 1] + c[0, 2] + c[1, 2]) + 3 * np.trace(c[3:, 3:])) / 15
    kr = 1 / (np.trace(s[:3, :3]) + 2 * (s[0, 1] + s[0, 2] + s[1, 2]))
    gr = 15 / (4 * np.trace(s[:3, :3]) - 4 * (s[0, 1] + s[0, 2] + s[1, 2]) + 3 * np.trace(s[3:, 3:]))
    k, g = (kv + kr) / 2, (gv + gr) / 2
    return float(9 * k * g / (3 * k + g)), float((3 * k - 2 * g) / (2 * (3 * k + g)))


_E, _NU = hill_average(trigonal_stiffness(**{k: v * 1e9 for k, v in CALCITE_CIJ.items()}))
CALCITE = Material("vermont_marble", _E, _NU, CALCITE_DENSITY,
                   source="Voigt-Reuss-Hill average of calcite, Peselnick & Robie (1962); density of calcite")

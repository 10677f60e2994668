"""Materials of the report's experiments and those photoelasticians use today."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Material:
    """An isotropic elastic disk material, SI units.

    ``fringe_value`` is the material fringe value f_sigma (N/m) of the stress-optic
    law (Paper B eq. 9); ``None`` for a material that is not birefringent.
    """

    name: str
    youngs_modulus: float
    poisson_ratio: float
    density: float
    fringe_value: float | None = None
    source: str = ""

    def __post_init__(self):
        for field, value, fix in (
            ("youngs_modulus", self.youngs_modulus, "give a positive modulus in Pa, e.g. '4.8 GPa'"),
            ("density", self.density, "give a positive density in kg/m^3"),
        ):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"material {self.name!r}: {field} = {value!r} is not valid; {fix}")
        if not (-1.0 < self.poisson_ratio < 0.5):
            raise ValueError(
                f"material {self.name!r}: poisson_ratio = {self.poisson_ratio!r} must lie in (-1, 0.5)")

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    def plate_wave_speeds(self) -> tuple[float, float]:
        """Dilatational (plane stress) and shear wave speeds in a thin plate."""
        e, nu, rho = self.youngs_modulus, self.poisson_ratio, self.density
        return float(np.sqrt(e / (rho * (1.0 - nu * nu)))), float(np.sqrt(e / (2.0 * rho * (1.0 + nu))))


HOMALITE_100 = Material(
    "homalite100", 4.8e9, 0.35, 1200.0, fringe_value=21.9e3,
    source="E, nu and f_sigma: report Paper F; density: Dally & Riley, Experimental Stress Analysis",
)
STEEL = Material("steel", 200e9, 0.29, 7850.0, source="typical structural steel (Paper C inclusions)")
PSM4 = Material("psm4", 4.0e6, 0.5 - 1e-3, 1050.0, fringe_value=0.7e3,
                source="Vishay PSM-4 data sheet (nu ~ 0.5)")
POLYCARBONATE = Material("polycarbonate", 2.4e9, 0.38, 1200.0, fringe_value=7.0e3,
                         source="Dally & Riley, Table 13.2")
POLYURETHANE = Material("polyurethane", 3.0e6, 0.46, 1100.0, fringe_value=0.2e3,
                        source="typical cast photoelastic urethane rubber")
MARBLE = Material("marble", 50e9, 0.25, 2700.0, source="white Vermont marble, typical (Paper I)")

LIBRARY = {m.name: m for m in (HOMALITE_100, STEEL, PSM4, POLYCARBONATE, POLYURETHANE, MARBLE)}


def get(name: str) -> Material:
    try:
        return LIBRARY[name.lower()]
    except KeyError:
        raise ValueError(f"unknown material {name!r}; known: {', '.join(sorted(LIBRARY))}, "
                         "or define it in [materials.NAME] with youngs_modulus, poisson_ratio, density") from None

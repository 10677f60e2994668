"""Porous plates (Paper G): Homalite 100 plates with arrays of holes, dry or water-filled, under an explosive pulse.

* ``geometry``: hole arrays A (square) and B (hexagonal), porosity, the plate, the report's Tables 1-4 and
  their data check;
* ``mesh``: gmsh meshes of the half plate with truly circular holes, finest on the rims of the column below the
  charge;
* ``solver``: the plate on ``granwave.elastodynamics`` (its water, mirror, charge and the rim fringe orders);
* ``measure``: isochromatic frames, fringe-front speeds, hole fringe orders and the attenuation k.

See docs/porous.md.
"""

from granwave.porous.geometry import HoleArray, Plate, data_check, homalite_plate, porosity
from granwave.porous.solver import Charge, assemble, run

__all__ = ["HoleArray", "Plate", "data_check", "homalite_plate", "porosity", "Charge", "assemble", "run"]

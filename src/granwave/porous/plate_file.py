"""Plate files: one Paper G plate, its charge and the run's settings in TOML (read by `granwave porous`).

Quantities are strings with units, read by pint; every table is optional::

    [plate]                  # Paper G: 254 x 305 x 6.4 mm, porous zone below the charge
    width = "254 mm"
    height = "305 mm"
    thickness = "6.4 mm"
    zone_top = "25.4 mm"
    zone_width = "152.4 mm"
    zone_depth = "152.4 mm"
    saturated = false
    [holes]                  # leave out for the unflawed plate
    geometry = "A"           # A: square array, B: hexagonal
    pitch = "12.7 mm"
    diameter = "6.3 mm"
    [charge]                 # the 80 mg lead azide stand-in
    peak_force = "20 kN"
    duration = "10 us"
    width = "6.4 mm"
    [run]
    mesh_size = "2 mm"
    angles = [0, 15, 30]     # degrees from the downward vertical
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from granwave.errors import GranwaveError
from granwave.files import read_toml
from granwave.porous.geometry import HoleArray, Plate
from granwave.porous.solver import Charge
from granwave.units import to_si


def _q(dim):
    return BeforeValidator(lambda v: to_si(v, dim))


Length = Annotated[float, _q("m")]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PlateSpec(_Strict):
    width: Length = 254e-3
    height: Length = 305e-3
    thickness: Length = 6.4e-3
    zone_top: Length = 25.4e-3
    zone_width: Length = 152.4e-3
    zone_depth: Length = 152.4e-3
    saturated: bool = False


class HolesSpec(_Strict):
    geometry: Literal["A", "B"] = "A"
    pitch: Length
    diameter: Length


class ChargeSpec(_Strict):
    peak_force: Annotated[float, _q("N")] = 20e3
    duration: Annotated[float, _q("s")] = 10e-6
    width: Length = 6.4e-3


class RunSpec(_Strict):
    mesh_size: Length = 2e-3
    angles: list[Annotated[float, Field(ge=0, lt=90)]] = [0.0, 15.0, 30.0]


class PlateFile(_Strict):
    plate: PlateSpec = PlateSpec()
    holes: HolesSpec | None = None
    charge: ChargeSpec = ChargeSpec()
    run: RunSpec = RunSpec()


@dataclass
class PlateSetup:
    """A plate file read: the plate, its charge, the mesh size (m) and the rays (degrees) to read speeds along."""

    plate: Plate
    charge: Charge
    mesh_size: float
    angles: list[float]


def parse(raw: dict, where: str = "plate file") -> PlateSetup:
    """A plate file's TOML data checked and in SI; GranwaveError naming the field and the fix."""
    try:
        spec = PlateFile.model_validate(raw)
    except ValidationError as exc:
        e = exc.errors()[0]
        field = ".".join(str(x) for x in e["loc"])
        raise GranwaveError(f"{where} field {field}: {e['msg'].removeprefix('Value error, ')}", field) from None
    holes = None if spec.holes is None else HoleArray(spec.holes.geometry, spec.holes.pitch, spec.holes.diameter)
    return PlateSetup(Plate(holes=holes, **spec.plate.model_dump()), Charge(**spec.charge.model_dump()),
                      spec.run.mesh_size, list(spec.run.angles))


def load(path: str | Path) -> PlateSetup:
    """Read a plate file (docs/porous.md)."""
    return parse(read_toml(path, "plate file"))

"""Plate files: one Paper G plate, its charge and the run's settings in TOML (read by `granwave porous`).

The format, its fields and their defaults: docs/porous.md, "The plate file".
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


MAX_NODES = 2e6      # nodes of a plate mesh, about width x height / mesh_size^2: beyond this a run takes days
MAX_RIM_RATIO = 200  # the finest rim elements: the hole radius / 200 (a/20 is within 1 % of the rim's peak)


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
    mesh_size: Annotated[float, _q("m"), Field(gt=0)] = 2e-3
    rim_size: Annotated[float, _q("m"), Field(gt=0)] | None = None
    angles: list[Annotated[float, Field(ge=0, lt=90)]] = [0.0, 15.0, 30.0]


class PlateFile(_Strict):
    plate: PlateSpec = PlateSpec()
    holes: HolesSpec | None = None
    charge: ChargeSpec = ChargeSpec()
    run: RunSpec = RunSpec()


@dataclass
class PlateSetup:
    """A plate file read: the plate, its charge, the mesh size (m), the rays (degrees) to read speeds along and the
    column's rim elements (m; None: the hole radius / 20)."""

    plate: Plate
    charge: Charge
    mesh_size: float
    angles: list[float]
    rim_size: float | None = None


def parse(raw: dict, where: str = "plate file") -> PlateSetup:
    """A plate file's TOML data checked and in SI; GranwaveError naming the field and the fix."""
    try:
        spec = PlateFile.model_validate(raw)
    except ValidationError as exc:
        e = exc.errors()[0]
        field = ".".join(str(x) for x in e["loc"])
        raise GranwaveError(f"{where} field {field}: {e['msg'].removeprefix('Value error, ')}", field) from None
    nodes = spec.plate.width * spec.plate.height / spec.run.mesh_size ** 2
    if not nodes <= MAX_NODES:
        raise GranwaveError(f"{where} field run.mesh_size: {spec.run.mesh_size:.3g} m on a {spec.plate.width:.3g} x "
                            f"{spec.plate.height:.3g} m plate makes about {nodes:.3g} nodes, more than "
                            f"{MAX_NODES:.0e}; give a coarser mesh_size (Paper G plates: '2 mm')", "run.mesh_size")
    holes = None if spec.holes is None else HoleArray(spec.holes.geometry, spec.holes.pitch, spec.holes.diameter)
    if holes is not None and spec.run.rim_size is not None and spec.run.rim_size < holes.diameter / 2 / MAX_RIM_RATIO:
        raise GranwaveError(f"{where} field run.rim_size: {spec.run.rim_size:.3g} m is finer than the hole radius / "
                            f"{MAX_RIM_RATIO} ({holes.diameter / 2 / MAX_RIM_RATIO:.3g} m), where a run takes hours; "
                            "give a coarser rim_size or leave it out (the hole radius / 20)", "run.rim_size")
    return PlateSetup(Plate(holes=holes, **spec.plate.model_dump()), Charge(**spec.charge.model_dump()),
                      spec.run.mesh_size, list(spec.run.angles), spec.run.rim_size)


def load(path: str | Path) -> PlateSetup:
    """Read a plate file (docs/porous.md)."""
    return parse(read_toml(path, "plate file"))

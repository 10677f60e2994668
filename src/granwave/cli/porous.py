"""`granwave porous PLATE.toml --out DIR`: one Paper G plate, simulated and measured as the report did.

PLATE.toml (quantities as strings with units, read by pint; every table optional)::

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

Writes OUT/fields.nc (fringe order of the 20 frames), OUT/frames/ (PNG per frame
and sequence.gif), OUT/measurements.json and OUT/attenuation.csv.
"""

from __future__ import annotations

import json
import tomllib
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
import typer
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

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


def _fail(msg: str):
    from granwave.cli.main import _fail as fail     # main registers this command: imported late
    fail(msg)


def load(path: Path):
    """The plate, charge and run settings of a plate file; ValueError naming the field and the fix."""
    from granwave.porous import geometry as G
    from granwave.porous.solver import Charge

    try:
        raw = tomllib.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"plate file {str(path)!r} cannot be read: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"plate file {str(path)!r} is not valid TOML: {exc}") from None
    try:
        spec = PlateFile.model_validate(raw)
    except ValidationError as exc:
        e = exc.errors()[0]
        where = ".".join(str(x) for x in e["loc"])
        raise ValueError(f"plate file field {where}: {e['msg'].removeprefix('Value error, ')}") from None
    holes = None if spec.holes is None else G.HoleArray(spec.holes.geometry, spec.holes.pitch, spec.holes.diameter)
    plate = G.Plate(holes=holes, **spec.plate.model_dump())
    return plate, Charge(**spec.charge.model_dump()), spec.run


def porous(plate: Path = typer.Argument(..., help="plate TOML file (see granwave.cli.porous)"),
           out: Path = typer.Option(..., "--out", help="folder for the results"),
           gif: bool = typer.Option(True, help="also write frames/sequence.gif")):
    """Simulate a Paper G porous plate and measure it as the report did (front speeds, hole fringe orders, k)."""
    import xarray as xr
    from rich.progress import Progress

    from granwave.io.files import atomic_write
    from granwave.photoelastic import camera
    from granwave.porous import measure as Me
    from granwave.porous import mesh as M
    from granwave.porous import solver as S
    from granwave.report.photoelastic import paper_g_camera_times

    try:
        pl, charge, run = load(plate)
    except ValueError as exc:
        _fail(str(exc))
    from granwave.cli.main import _out_folder
    _out_folder(out)
    times = paper_g_camera_times()
    with Progress() as prog:
        task = prog.add_task("meshing", total=1)
        try:
            pm = M.build(pl, run.mesh_size)
            model = S.assemble(pm, pl)
        except ValueError as exc:
            prog.stop()
            _fail(str(exc))
        prog.update(task, description=f"stepping ({pm.mesh.p.shape[1]} nodes)")
        r = S.run(model, charge, times[-1] + 1e-7, frame_times=times,
                  progress=lambda d, n: prog.update(task, completed=d, total=n))
        prog.update(task, description="measuring")
        frames = Me.frame_images(r)
    speeds = {}
    for th in run.angles:
        try:
            speeds[f"{th:g}"] = Me.front_speed(r, frames, th)
        except ValueError as exc:          # the front never crossed the zone along this ray
            speeds[f"{th:g}"] = None
            typer.echo(f"warning: theta = {th:g} deg: {exc}", err=True)
    result = dict(porosity=pl.porosity, nodes=int(pm.mesh.p.shape[1]), dt_s=r.dt, dt_critical_s=model.dt_critical,
                  front_speed_m_per_s=speeds, frame_times_s=[float(t) for t in r.frame_times])
    if pl.holes is not None:
        a = Me.hole_attenuation(r)
        result["attenuation_k_per_mm"] = a.k * 1e-3
        result["attenuation_N0"] = a.n0
        rows = ["hole,y_mm,n_max,n_max_normalised"] + [
            f"{i + 1},{y * 1e3:.3f},{n:.5g},{nn:.5g}" for i, (y, n, nn) in enumerate(zip(a.y, a.n_max, a.normalised))]
        atomic_write(out / "attenuation.csv", lambda p: p.write_text("\n".join(rows) + "\n"))
    atomic_write(out / "measurements.json", lambda p: p.write_text(json.dumps(result, indent=1)))
    x0, x1, y0, y1 = frames[0].extent
    ny, nx = frames[0].fringe_order.shape
    da = xr.DataArray(np.stack([f.fringe_order for f in frames]).astype(np.float32), dims=("time", "y", "x"),
                      coords=dict(time=r.frame_times, x=np.linspace(x0, x1, nx, endpoint=False) + (x1 - x0) / nx / 2,
                                  y=y1 - (np.arange(ny) + 0.5) * (y1 - y0) / ny),
                      name="fringe_order", attrs=dict(units="1", note="isochromatic fringe order; nan off the solid"))
    atomic_write(out / "fields.nc", lambda p: da.to_dataset().to_netcdf(p, engine="h5netcdf"))
    paths = camera.save_sequence(frames, out / "frames")
    if not gif:
        paths[-1].unlink()
    typer.echo(json.dumps(result | {"out": str(out)}, indent=1))

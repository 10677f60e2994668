"""`granwave porous PLATE.toml --out DIR`: one Paper G plate, simulated and measured as the report did.

PLATE.toml is a plate file (docs/porous.md documents its tables; quantities as strings with units).
The plate runs through ``granwave.porous.experiment.run_plate``, the pipeline the report's plates
use, with the report's camera (``granwave.report.photoelastic.paper_g_camera_times``).

Writes OUT/fields.nc (fringe order of the 20 frames), OUT/frames/ (anti-aliased PNG per frame
and sequence.gif), OUT/measurements.json and OUT/attenuation.csv.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer


LABEL_PX = 18          # the label's text height in pixels: legible on a 508 x 610 px frame


def _fail(msg: str):
    from granwave.cli.main import _fail as fail     # main registers this command: imported late
    fail(msg)


def save_pictures(pictures, folder: Path, gif: bool = True) -> list[Path]:
    """PNG per (time, picture in [0, 1]) and, with ``gif``, sequence.gif (4 frames a second); each labelled
    with its number and time in white on a black box, large enough to read on the plate's fringes."""
    from PIL import Image, ImageDraw, ImageFont

    from granwave.files import atomic_write

    folder.mkdir(parents=True, exist_ok=True)
    font = ImageFont.load_default(size=LABEL_PX)
    paths, images = [], []
    for k, (t, pic) in enumerate(pictures):
        img = Image.fromarray(np.round(255 * pic).astype(np.uint8)).convert("RGB")
        draw = ImageDraw.Draw(img)
        text = f"frame {k + 1}, t = {t * 1e6:.1f} us"
        box = draw.textbbox((6, 4), text, font=font)
        draw.rectangle((box[0] - 4, box[1] - 3, box[2] + 4, box[3] + 3), fill=(0, 0, 0))
        draw.text((6, 4), text, font=font, fill=(255, 255, 255))
        paths.append(folder / f"frame_{k + 1:02d}.png")
        atomic_write(paths[-1], lambda p, img=img: img.save(p, format="PNG"))
        images.append(img)
    if gif and images:
        paths.append(folder / "sequence.gif")
        atomic_write(paths[-1], lambda p: images[0].save(p, format="GIF", save_all=True, append_images=images[1:],
                                                        duration=250, loop=0))
    return paths


def porous(plate: Path = typer.Argument(..., help="plate TOML file: [plate], [holes], [charge], [run] "
                                                  "(see docs/porous.md, 'The plate file')"),
           out: Path = typer.Option(..., "--out", help="folder for the results"),
           gif: bool = typer.Option(True, help="also write frames/sequence.gif")):
    """Simulate a Paper G porous plate and measure it as the report did (front speeds, hole fringe orders, k)."""
    import xarray as xr
    from rich.progress import Progress

    from granwave.files import atomic_write
    from granwave.porous import measure as Me
    from granwave.porous import plate_file
    from granwave.porous.experiment import run_plate
    from granwave.report.photoelastic import paper_g_camera_times

    try:
        setup = plate_file.load(plate)
    except ValueError as exc:
        _fail(str(exc))
    from granwave.cli.main import _out_folder
    _out_folder(out)
    pl = setup.plate
    with Progress() as prog:
        task = prog.add_task("meshing", total=1)
        try:
            run = run_plate(pl, setup.charge, paper_g_camera_times(), setup.angles, setup.mesh_size,
                            stage=lambda name: prog.update(task, description=name),
                            progress=lambda d, n: prog.update(task, completed=d, total=n),
                            rim_size=setup.rim_size)
        except (ValueError, RuntimeError) as exc:       # RuntimeError: gmsh
            prog.stop()
            _fail(str(exc))
    r, frames = run.result, run.frames
    for th, msg in run.errors.items():
        typer.echo(f"warning: theta = {th:g} deg: {msg}", err=True)
    if run.attenuation_error:
        typer.echo(f"warning: {run.attenuation_error}", err=True)
    result = dict(porosity=pl.porosity, nodes=run.nodes, rim_element_m=r.model.pm.rim_size, dt_s=r.dt,
                  dt_critical_s=run.dt_critical,
                  front_speed_m_per_s={f"{th:g}": v for th, v in run.speeds.items()},
                  frame_times_s=[float(t) for t in r.frame_times])
    if run.attenuation_error:
        result["attenuation_error"] = run.attenuation_error
    if run.attenuation is not None:
        a = run.attenuation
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
    save_pictures(Me.frame_pictures(r), out / "frames", gif)
    typer.echo(json.dumps(result | {"out": str(out)}, indent=1))

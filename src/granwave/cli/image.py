"""`granwave solve-image PHOTO --out DIR`: a photograph of a packing to its contact-force network.

A plain function; cli/main.py registers it with ``app.command("solve-image")(solve_image)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import numpy as np
import typer


def _radius_range(text: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--radius {text!r}: give the disks' radius range in pixels as MIN,MAX, e.g. 20,40") from None
    return lo, hi


def solve_image(photo: Path = typer.Argument(..., help="photograph (PNG, JPEG, TIFF or camera raw through rawpy; colour or grey)"),
                out: Path = typer.Option(..., "--out", help="folder for network.csv/.json and the figures"),
                fringes: Optional[Path] = typer.Option(None, help="a separate fringe image (PHOTO then shows the "
                                                       "particles)"),
                particle_channel: str = typer.Option("red", help="channel of PHOTO showing the disks: red, green, "
                                                     "blue or grey"),
                fringe_channel: str = typer.Option("green", help="channel showing the fringes: red, green, blue or "
                                                   "grey"),
                radius: Optional[str] = typer.Option(None, help="radius range of the disks in pixels, MIN,MAX"),
                disks: Optional[Path] = typer.Option(None, help="CSV of known disks (x_px,y_px,r_px) instead of "
                                                     "detection"),
                pixel_size: str = typer.Option(..., help="size of one pixel on the model, e.g. '0.5 mm'"),
                thickness: str = typer.Option("6.35 mm", help="disk thickness"),
                fringe_value: str = typer.Option("21.9 kN/m", help="material fringe value f_sigma (Homalite 100)"),
                youngs: str = typer.Option("4.8 GPa", help="Young's modulus (Homalite 100)"),
                poisson: float = typer.Option(0.31, help="Poisson's ratio (Homalite 100)"),
                density: str = typer.Option("1200 kg/m^3", help="density (for a known acceleration)"),
                mask: Optional[Path] = typer.Option(None, help="image of the walls and frames (non-zero on them)"),
                dynamic: bool = typer.Option(False, help="disks may accelerate (a frame taken during a pulse)"),
                field: str = typer.Option("dark", help="dark or light field polariscope"),
                joint: bool = typer.Option(True, help="reconcile the two sides of every contact"),
                threads: int = typer.Option(2, help="disks fitted at once")):
    """Find the disks, their contacts and every contact force in a photograph (Papers B-G; PeGS, pepe)."""
    from granwave.cli.main import _fail, _out_folder, _progress, console
    from granwave.photoelastic import detect, network
    from granwave.units import to_si

    if field not in ("dark", "light"):
        _fail(f"--field {field!r}: use dark or light")
    if threads < 1:
        _fail(f"--threads {threads}: give 1 or more")
    if (radius is None) == (disks is None):
        _fail("give either --radius MIN,MAX (pixels) to detect the disks, or --disks FILE.csv")
    try:
        optics = network.Optics(1.0 / to_si(pixel_size, "m", "--pixel-size"), to_si(thickness, "m", "--thickness"),
                                to_si(fringe_value, "N/m", "--fringe-value"), to_si(youngs, "Pa", "--youngs"),
                                float(poisson), to_si(density, "kg/m**3", "--density"), field)
        for name, v in (("--pixel-size", 1 / optics.px_per_m), ("--thickness", optics.thickness),
                        ("--fringe-value", optics.fringe_value), ("--youngs", optics.youngs),
                        ("--density", optics.density)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0")
        if not 0 <= poisson < 0.5:
            raise ValueError(f"--poisson {poisson}: give a value in [0, 0.5)")
        if fringes is None:
            img = detect.read_image(photo, "raw")
            particles = detect.channel(img, particle_channel)
            fringe = detect.channel(img, fringe_channel)
        else:
            particles = detect.read_image(photo, particle_channel)
            fringe = detect.read_image(fringes, fringe_channel)
        walls = detect.read_image(mask, "grey") > 0.5 if mask is not None else None
        known = detect.read_disks_csv(disks) if disks is not None else None
        rng = _radius_range(radius) if radius is not None else None
    except ValueError as exc:
        _fail(str(exc))
    _out_folder(out)
    prog, update = _progress("solve-image")
    try:
        with prog:
            net = network.solve_photograph(particles, fringe, rng, optics, disks=known, walls=walls,
                                           dynamic=dynamic, joint=joint, threads=threads, progress=update)
    except ValueError as exc:
        _fail(str(exc))
    paths = net.write(out)
    photo_rgb = np.dstack([particles, fringe, np.zeros_like(fringe)]) if fringes is not None else \
        detect.read_image(photo, "raw")
    figs = network.figures(net, photo_rgb, fringe, out)
    loaded = np.isfinite(net.normal) & (net.normal > 0)
    console.print(f"{net.disks.n} disks, {net.contacts.n} contacts ({len(net.contacts.rejected)} neighbours without "
                  f"load); {int(net.fitted.sum())} disks solved, median rms {np.nanmedian(net.rms):.3g}; largest "
                  f"force {np.nanmax(net.normal[loaded]) if loaded.any() else 0:.4g} N")
    console.print(f"wrote {paths['csv']}, {paths['json']} and {', '.join(p.name for p in figs)}")

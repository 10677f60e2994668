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
                mask: Optional[Path] = typer.Option(None, help="image of the walls and frames (non-zero on them); "
                                                    "overrides the walls found from the frame's straight edges"),
                find_walls: bool = typer.Option(True, help="find the frame's straight edges as walls"),
                mu: float = typer.Option(0.5, help="friction coefficient: |F_t| <= mu F_n at every contact"),
                cohesion: str = typer.Option("0 N", help="tensile strength of a contact (glued or wet disks); "
                                             "0: dry, no tension"),
                blur: float = typer.Option(0.0, help="lens blur, a Gaussian sigma in pixels"),
                dynamic: bool = typer.Option(False, help="disks may accelerate (a frame taken during a pulse)"),
                field: str = typer.Option("dark", help="dark or light field polariscope"),
                joint: bool = typer.Option(True, help="reconcile the two sides of every contact"),
                threads: int = typer.Option(2, help="disks fitted at once")):
    """Find the disks, their contacts and every contact force in a photograph (Papers B-G; PeGS, pepe)."""
    from granwave.cli.main import _fail, _out_folder, _progress, console
    from granwave.photoelastic import detect, inversion, network
    from granwave.units import to_si

    if field not in ("dark", "light"):
        _fail(f"--field {field!r}: use dark or light")
    if threads < 1:
        _fail(f"--threads {threads}: give 1 or more")
    if (radius is None) == (disks is None):
        _fail("give either --radius MIN,MAX (pixels) to detect the disks, or --disks FILE.csv")
    try:
        pixel = to_si(pixel_size, "m", "--pixel-size")
        if not pixel > 0:
            raise ValueError(f"--pixel-size {pixel_size!r} must be > 0, e.g. '0.1 mm'")
        optics = network.Optics(1.0 / pixel, to_si(thickness, "m", "--thickness"),
                                to_si(fringe_value, "N/m", "--fringe-value"), to_si(youngs, "Pa", "--youngs"),
                                float(poisson), to_si(density, "kg/m**3", "--density"), field, float(blur))
        if not (np.isfinite(blur) and blur >= 0):
            raise ValueError(f"--blur {blur}: give the lens blur as a Gaussian sigma >= 0 pixels")
        coh = to_si(cohesion, "N", "--cohesion")
        try:
            limits = inversion.Limits(float(mu), coh)
        except ValueError as exc:           # Limits names its fields as the options are named, less the dashes
            raise ValueError(f"--{exc}") from None
        for name, v in (("--pixel-size", 1 / optics.px_per_m), ("--thickness", optics.thickness),
                        ("--fringe-value", optics.fringe_value), ("--youngs", optics.youngs),
                        ("--density", optics.density)):
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be > 0")
        if not 0 <= poisson < 0.5:
            raise ValueError(f"--poisson {poisson}: give a value in [0, 0.5)")
        if fringes is None:
            img = detect.read_image(photo, "raw")
            particles = detect.channel(img, particle_channel, "--particle-channel")
            fringe = detect.channel(img, fringe_channel, "--fringe-channel")
        else:
            particles = detect.read_image(photo, particle_channel, "--particle-channel")
            fringe = detect.read_image(fringes, fringe_channel, "--fringe-channel")
        walls = detect.read_image(mask, "grey") > 0.5 if mask is not None else None
        if walls is not None and walls.shape != particles.shape:
            raise ValueError(f"--mask: the mask is {walls.shape[1]} x {walls.shape[0]} px but the photograph "
                             f"{particles.shape[1]} x {particles.shape[0]}; give a mask of the photograph's size")
        known = detect.read_disks_csv(disks) if disks is not None else None
        rng = _radius_range(radius) if radius is not None else None
    except ValueError as exc:
        _fail(str(exc))
    _out_folder(out)
    prog, update = _progress("solve-image")
    try:
        with prog:
            net = network.solve_photograph(particles, fringe, rng, optics, disks=known, walls=walls,
                                           dynamic=dynamic, joint=joint, threads=threads, progress=update,
                                           limits=limits, find_walls=find_walls)
    except ValueError as exc:
        _fail(str(exc))
    paths = net.write(out)
    photo_rgb = np.dstack([particles, fringe, np.zeros_like(fringe)]) if fringes is not None else \
        detect.read_image(photo, "raw")
    figs = []
    for name, fig in network.figures(net, photo_rgb, fringe).items():
        figs.append(out / f"{name}.png")
        fig.savefig(figs[-1], dpi=120, bbox_inches="tight")
    loaded = np.isfinite(net.normal) & (net.normal > 0)
    checks = net.checks()
    console.print(f"{net.disks.n} disks, {net.contacts.n} contacts ({len(net.contacts.rejected)} neighbours without "
                  f"load), {len(net.contacts.walls)} walls; {int(net.fitted.sum())} disks solved, median rms "
                  f"{np.nanmedian(net.rms):.3g}; largest force "
                  f"{np.nanmax(net.normal[loaded]) if loaded.any() else 0:.4g} N; "
                  f"{checks['at_bound']['share']:.0%} of contacts on a bound; "
                  + (f"{sum(map(bool, net.disk_flags()))} disks failed (below)" if any(net.disk_flags()) else
                     "every disk fitted"), highlight=False)
    for w in checks["walls"]:
        console.print(f"wall {w['wall']} ({w['kind']}): {w['contacts']} contacts, {w['load_N']:.4g} N")
    failures = net.failures()
    for text in failures:
        console.print(f"[yellow]flagged:[/] {text}", highlight=False)
    for text in checks["warnings"]:
        if text not in failures:
            console.print(f"[yellow]warning:[/] {text}", highlight=False)
    console.print(f"wrote {paths['csv']}, {paths['json']} and {', '.join(p.name for p in figs)}")

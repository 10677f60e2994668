"""`granwave calibrate-frames FRAMES... --out DIR`: a high-speed photograph sequence to a calibrated DEM.

A plain function; cli/main.py registers it with ``app.command("calibrate-frames")(calibrate_frames)``.
"""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import numpy as np
import typer


def _values(text: str) -> dict:
    """``name=quantity,...`` (each quantity in its parameter's unit, through pint; a bare number is SI) as SI
    values."""
    from granwave.sequence.model import PARAMETERS
    from granwave.units import to_si

    out = {}
    for part in filter(None, (p.strip() for p in text.split(","))):
        name, eq, q = part.partition("=")
        name = name.strip()
        if not eq or name not in PARAMETERS:
            raise ValueError(f"--start {part!r}: give name=value pairs, names among {', '.join(PARAMETERS)}, e.g. "
                             "'kn=6.4e6 N/m,peak=1 kN'")
        try:
            out[name] = float(q)
        except ValueError:
            out[name] = to_si(q.strip(), PARAMETERS[name].unit, f"--start {name}")
    return out


def _load_on(text: str, assembly, walls) -> tuple[tuple[int, ...], tuple[float, float] | None]:
    """Disk ids of --load-on (a tag such as charge, ids 0,1, or wall:K) and, for a wall, its inward normal."""
    from granwave.sequence.model import wall_named

    if text.startswith("wall:"):
        ids, normal = wall_named(assembly, walls, text[5:])
        return tuple(ids), normal
    if text in assembly.tags:
        return tuple(int(i) for i in assembly.tags[text]), None
    try:
        ids = tuple(int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--load-on {text!r}: give a tag ({', '.join(assembly.tags) or 'none here'}), disk ids "
                         "such as 0,1, or wall:K") from None
    try:
        assembly.index_of(ids)
    except ValueError as exc:
        raise ValueError(f"--load-on {text}: {exc}") from None
    return ids, None


def calibrate_frames(
        frames: List[Path] = typer.Argument(..., help="the frames, in order (PNG, JPEG, TIFF or camera raw)"),
        out: Path = typer.Option(..., "--out", help="folder for calibration.json, histories.nc and the figures"),
        times: Optional[Path] = typer.Option(None, help="CSV of the frame times (column time_s)"),
        frame_rate: Optional[float] = typer.Option(None, help="frames a second (instead of --times)"),
        delay: str = typer.Option("0 s", help="first frame's time after the pulse's start (with --frame-rate)"),
        pixel_size: str = typer.Option(..., help="size of one pixel on the model, e.g. '0.5 mm'"),
        scenario: Optional[Path] = typer.Option(None, help="scenario TOML of the assembly (checked against the "
                                                "disks detected in the first frame)"),
        radius: Optional[str] = typer.Option(None, help="disk radius range in pixels MIN,MAX, for detection"),
        material: str = typer.Option("homalite100", help="disk material (without --scenario)"),
        thickness: str = typer.Option("6.35 mm", help="disk thickness (without --scenario)"),
        law: str = typer.Option("linear", help="contact law to fit: linear or hertz"),
        free: str = typer.Option("kn,cn,peak", help="free parameters: kn, cn, kt_ratio, mu (linear) or modulus "
                                 "(hertz); peak, duration, rise, t0"),
        start: str = typer.Option("", help="start (free) or fixed values, e.g. 'kn=6.4e6 N/m,duration=60 us'"),
        shape: str = typer.Option("triangular", help="pulse family: triangular, half-sine or auto (fit both)"),
        load_on: str = typer.Option("charge", help="where the pulse acts: a disk tag, disk ids, or wall:K"),
        direction: str = typer.Option("0,-1", help="the pulse's direction on a disk (x,y)"),
        field: str = typer.Option("dark", help="dark or light field polariscope"),
        blur: float = typer.Option(0.0, help="lens blur, a Gaussian sigma in pixels"),
        fringe_channel: str = typer.Option("green", help="channel with the fringes"),
        particle_channel: str = typer.Option("red", help="channel with the disks"),
        image: bool = typer.Option(True, help="also fit the DEM drawn through the camera to the pixels"),
        bootstrap: int = typer.Option(20, help="bootstrap resamples over frames (0: none)"),
        folds: int = typer.Option(4, help="leave-frames-out folds (0: none)"),
        threads: int = typer.Option(2, help="disks inverted at once")):
    """Calibrate the DEM on a Cranz-Schardin sequence: contact law, pulse and every contact's force history."""
    from granwave import materials as mat
    from granwave.cli.main import _fail, _out_folder, _progress, console
    from granwave.cli.image import _radius_range
    from granwave.photoelastic import detect, network
    from granwave.sequence import frames as F
    from granwave.sequence.forcefit import check_count
    from granwave.sequence import layout
    from granwave.sequence.model import FAMILIES, Spec
    from granwave.sequence.render import View
    from granwave.units import to_si

    if field not in ("dark", "light"):
        _fail(f"--field {field!r}: use dark or light")
    if (times is None) == (frame_rate is None):
        _fail("give the frame times: either --times FILE.csv or --frame-rate (and --delay)")
    if (scenario is None) and (radius is None):
        _fail("give the assembly: --scenario FILE.toml, or --radius MIN,MAX (pixels) to detect it in the first frame")
    if threads < 1 or bootstrap < 0 or folds < 0:
        _fail("--threads must be >= 1, --bootstrap and --folds >= 0")
    try:
        pixel = to_si(pixel_size, "m", "--pixel-size")
        if not pixel > 0:
            raise ValueError(f"--pixel-size {pixel_size!r} must be > 0, e.g. '0.1 mm'")
        if not (np.isfinite(blur) and blur >= 0):
            raise ValueError(f"--blur {blur}: give the lens blur as a Gaussian sigma >= 0 pixels")
        t = F.read_times(times, len(frames)) if times is not None else \
            F.times_from_rate(len(frames), frame_rate, to_si(delay, "s", "--delay"))
        seq = F.read_frames(frames, t, fringe_channel, particle_channel)
        walls, fixed = [], []
        if scenario is not None:
            from granwave.io import scenario as scn

            sc, base = scn.load(scenario)
            assembly = scn.build_assembly(sc, base)
            sim_walls = scn.build_simulation(sc, base).loading
            walls, fixed = sim_walls.walls, sim_walls.fixed
            found = detect.detect_disks(seq.particles[0], _radius_range(radius)) if radius else \
                detect.detect_disks(seq.particles[0], (0.8 * assembly.radii.min() / pixel,
                                                       1.2 * assembly.radii.max() / pixel))
            place = layout.match(assembly, found, 1.0 / pixel)
        else:
            m = mat.get(material)
            found = detect.detect_disks(seq.particles[0], _radius_range(radius))
            assembly, place = layout.from_disks(found, 1.0 / pixel, to_si(thickness, "m", "--thickness"), m)
        m = assembly.materials[assembly.material[0]]
        if m.fringe_value is None:
            raise ValueError(f"--material {m.name}: it has no fringe value, it is not birefringent")
        on, normal = _load_on(load_on, assembly, walls)
        try:
            u = tuple(float(v) for v in direction.split(","))
        except ValueError:
            raise ValueError(f"--direction {direction!r}: give x,y, e.g. 0,-1") from None
        if normal is not None:
            u = normal
        auto = shape == "auto"
        spec = Spec(law, tuple(s.strip() for s in free.split(",") if s.strip()), _values(start),
                    "triangular" if auto else shape, on, u)
        check_count(seq.n, spec.free)
        opt = network.Optics(1.0 / pixel, float(assembly.thickness[0]), m.fringe_value, m.youngs_modulus,
                             m.poisson_ratio, m.density, field, float(blur))
        view = View(place, *seq.shape)
    except ValueError as exc:
        _fail(str(exc))
    from granwave.sequence import calibrate, outputs

    _out_folder(out)
    prog, update = _progress("calibrate-frames: frames inverted")
    try:
        with prog:
            cal = calibrate.calibrate(seq, assembly, view, spec, opt, shapes=FAMILIES if auto else None,
                                      image=image, n_boot=bootstrap, folds=folds, walls=walls, fixed=fixed,
                                      threads=threads, progress=update)
    except ValueError as exc:
        _fail(str(exc))
    paths = outputs.write(cal, out)
    st = cal.stats["parameters"]
    console.print(f"{seq.n} frames, {assembly.n} disks, {len(cal.model.contacts)} contacts; force fit "
                  f"({cal.spec.law}, {cal.spec.shape} pulse): " + ", ".join(
                      f"{n} = {st[n]['value']:.4g} +- {st[n]['sigma_jacobian']:.2g} {st[n]['unit']}"
                      + ("" if st[n]["identified"] else " (not identified)") for n in cal.spec.free)
                  + f"; reduced chi^2 {cal.force.reduced_chi2:.3g}, residual test "
                  + ("passed" if cal.force.passes else "FAILED: the law does not explain the frames"),
                  highlight=False)
    console.print(f"pulse shape: {'identified' if cal.shape['identified'] else 'NOT identified'} "
                  f"({cal.shape['why']})", highlight=False)
    if cal.image is not None:
        console.print("image fit: " + ", ".join(f"{n} = {cal.image.values[n]:.4g}" for n in cal.spec.free),
                      highlight=False)
    console.print(f"supported: {cal.support['fit']} ({cal.support['why']})", highlight=False)
    console.print(f"wrote {', '.join(str(p) for p in paths.values())}")
    if not cal.converged:
        _fail("; ".join(cal.messages()), code=1)

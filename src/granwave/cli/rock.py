"""`granwave gauges FILE.csv` and `granwave brazil FILE.csv`: strain-gauge records and Brazilian tests (Paper I).

Plain functions; cli/main.py registers them with ``app.command("gauges")(gauges)``
and ``app.command("brazil")(brazil)``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer


def _fail(msg: str):
    from granwave.cli.main import _fail as fail     # main registers these commands: imported late
    fail(msg)


def _folder(out: Path) -> None:
    from granwave.cli.main import _out_folder
    _out_folder(out)


def _length(value: str, name: str) -> float:
    from granwave import units
    try:
        v = units.to_si(value, "m", field=name)
    except ValueError as exc:
        _fail(str(exc))
    if not v > 0:
        _fail(f"{name} = {value!r} must be a positive length, e.g. '31.75 mm'")
    return v


def gauges(data: Path = typer.Argument(..., help="gauge CSV: a time column (time_s/ms/us), one column per gauge, "
                                                  "and a '# position: 0 mm, 31.75 mm, ...' line (docs/rock.md)"),
           out: Path = typer.Option(Path("gauges-out"), "--out", help="folder for summary.json and the figures"),
           front: str = typer.Option("peak", help="time of the front at each gauge: 'peak' (the report's) or "
                                                  "'arrival' (first crossing of the threshold)"),
           threshold: float = typer.Option(0.1, help="arrival and duration threshold, fraction of each peak"),
           height: str = typer.Option("", help="gauge height above its contact, e.g. '7 mm': also invert each peak "
                                               "strain to the contact load (Paper I eqs. 1-4); default: the file's "
                                               "'# height:' line, else no loads"),
           material: str = typer.Option("vermont_marble", help="disk material for the load inversion "
                                                               "(vermont_marble or a granwave.materials name)"),
           diameter: str = typer.Option("31.75 mm", help="disk diameter for the load inversion"),
           thickness: str = typer.Option("12.7 mm", help="disk thickness for the load inversion")):
    """Read a strain-gauge record: arrival and peak at each gauge, wave speed with its uncertainty, attenuation,
    pulse duration and wavelength; optionally the contact loads.  Writes OUT/summary.json and two figures."""
    from granwave.io.figures import save
    from granwave.files import atomic_write
    from granwave.rock import gauges as G, hertz_gauge
    from granwave.rock.calcite import CALCITE

    if front not in ("peak", "arrival"):
        _fail(f"--front {front!r}: use 'peak' or 'arrival'")
    if not 0 < threshold < 1:
        _fail(f"--threshold {threshold!r} must lie in (0, 1), a fraction of each gauge's peak")
    try:
        rec = G.read_csv(data)
        an = G.analyse(rec, front=front, fraction=threshold)
    except G.RecordError as exc:
        _fail(str(exc))
    z = _length(height, "--height") if height else rec.height
    if z is not None and not z >= G.MIN_HEIGHT:
        _fail(f"--height {height!r}: a gauge sits at least 1 um above its contact, e.g. '7 mm'")
    summary = {"file": str(data), "front": front, "speed_m_per_s": an.speed, "speed_error_m_per_s": an.speed_error,
               "peak_drop_over_span": an.attenuation, "pulse_duration_s": an.duration, "wavelength_m": an.wavelength,
               "gauges": []}
    mat = None
    if z is not None:
        from granwave import materials
        try:
            mat = CALCITE if material.lower() == CALCITE.name else materials.get(material)
        except ValueError as exc:
            _fail(f"--material: {exc}")
        radius, h = _length(diameter, "--diameter") / 2, _length(thickness, "--thickness")
        summary["gauge_height_m"] = z
    for name, x, r, norm in zip(rec.names, rec.positions, an.readings, an.normalized_peaks):
        row = {"gauge": name, "position_m": float(x), "peak_strain": r.peak, "time_of_peak_s": r.peak_time,
               "arrival_s": r.arrival, "pulse_duration_s": r.duration, "noise_strain": r.noise,
               "normalized_peak": float(norm)}
        if mat is not None:
            try:
                inv = hertz_gauge.invert(r.peak, z, mat, radius, h)
            except ValueError as exc:
                _fail(f"gauge {name!r}: {exc}")
            row |= {"contact_half_width_m": inv.half_width, "peak_load_N": inv.load, "condition": inv.condition,
                    "strain_peak_height_m": inv.peak_height}
        summary["gauges"].append(row)
    _folder(out)
    atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps(summary, indent=2)))
    figs = save({f"gauges_{k}.png": f for k, f in G.plot(rec, an).items()}, out)
    typer.echo(f"speed {an.speed:.1f} +- {an.speed_error:.1f} m/s over {len(rec.names)} gauges, pulse "
               f"{1e6 * an.duration:.1f} us, wavelength {1e3 * an.wavelength:.1f} mm; wrote {out / 'summary.json'}, "
               + ", ".join(str(p) for p in figs))


def brazil(data: Path = typer.Argument(..., help="CSV, one row per specimen group: 'grade' and either "
                                                 "test_1..test_n (strengths, Pa) or load_1..load_n (P_max, N); "
                                                 "optional printed_average"),
           out: Path = typer.Option(Path("brazil-out"), "--out", help="folder for summary.json and the figure"),
           diameter: str = typer.Option("31.75 mm", help="disk diameter D of eq. 5"),
           thickness: str = typer.Option("12.7 mm", help="disk thickness T of eq. 5")):
    """Brazilian (tensile splitting) tests: sigma_t = 2 P_max / (pi D T) (Paper I eq. 5), averages and scatter per
    group, and the data checks (printed averages against their entries).  Writes OUT/summary.json and a figure."""
    from granwave.files import atomic_write
    from granwave.rock import brazil as B

    d, t = _length(diameter, "--diameter"), _length(thickness, "--thickness")
    try:
        table = B.read_table(data)
    except B.TableError as exc:
        _fail(str(exc))
    loads = [c for c in table.columns if c.startswith("load_")]
    if "grade" not in table.columns:
        _fail(f"{data}: no 'grade' column; name each row's specimen group in a column 'grade'")
    if loads:
        for r in table.rows:
            for c in loads:
                r[c.replace("load_", "test_")] = float(B.tensile_strength(r[c], d, t))
        table.columns += [c.replace("load_", "test_") for c in loads]
    try:
        with np.errstate(over="ignore", invalid="ignore"):    # an overflow is refused below, in one line
            av = B.averages(table)
    except B.TableError as exc:
        _fail(f"{exc}; or give loads as load_1, load_2, ... in N")
    over = [g for g, a in av.items() if not (np.isfinite(a["mean"]) and np.isfinite(a["std"]))]
    if over:
        _fail(f"{data}: group {over[0]!r}: its mean or scatter is not finite (an entry near 1e308 overflows); "
              "fix the entries")
    notes = []
    for g, a in av.items():
        if np.isfinite(a["printed_average"]) and abs(a["mean"] - a["printed_average"]) > 1.0:
            notes.append(f"{g}: the printed average {a['printed_average']:g} is not the mean of its entries, "
                         f"{a['mean']:g}")
    _folder(out)
    atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps(
        {"file": str(data), "diameter_m": d, "thickness_m": t, "groups": av, "checks": notes}, indent=2)))
    from matplotlib.figure import Figure

    from granwave.io.figures import save
    fig = Figure(figsize=(5, 3.4), dpi=110)
    ax = fig.subplots()
    names = list(av)
    ax.bar(names, [av[g]["mean"] for g in names], yerr=[av[g]["std"] for g in names], capsize=4)
    ax.set_ylabel("tensile splitting strength (mean +- sd)")
    fig.tight_layout()
    save({"brazil.png": fig}, out)
    for g in names:
        typer.echo(f"{g}: {av[g]['mean']:.4g} +- {av[g]['std']:.2g} (n = {av[g]['n']})")
    for n in notes:
        typer.echo(f"check: {n}")
    typer.echo(f"wrote {out / 'summary.json'}, {out / 'brazil.png'}")

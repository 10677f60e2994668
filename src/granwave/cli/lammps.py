"""`granwave export-lammps` and `granwave import-lammps` (registered in cli/main.py)."""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path
from typing import Optional

import typer


def export_lammps(scenario: Path = typer.Argument(..., help="scenario TOML file (see docs/scenario.md)"),
                  out: Path = typer.Option(..., "--out", help="folder for in.granwave, in.continue, data.granwave, "
                                           "granwave.json, assembly.npz"),
                  peak_every: Optional[int] = typer.Option(None, "--peak-every", help="steps between the dumps "
                                                           "peaks are taken from (default: 20 per shortest pulse)"),
                  compress: bool = typer.Option(True, "--gzip/--text", help="contact dumps as dump local/gz "
                                                "(--text for a LAMMPS without its COMPRESS package)"),
                  run: bool = typer.Option(False, "--run", help="run the deck here with lmp when written"),
                  ranks: int = typer.Option(1, "--ranks", help="MPI ranks for --run (mpirun -np RANKS)")):
    """Write a LAMMPS GRANULAR deck for the scenario; run it with `lmp -in in.granwave` inside OUT."""
    from granwave.cli.main import _fail, _out_folder     # at call time: main imports this module
    from granwave.io import lammps as L

    if ranks < 1:
        _fail(f"--ranks {ranks}: give a whole number >= 1")
    _out_folder(out)
    try:
        paths = L.export(scenario, out, peak_every=peak_every, compress=compress)
        if run:
            wall = L.run_deck(out, ranks)
    except ValueError as exc:            # ScenarioError, LammpsError: the field and the fix
        _fail(str(exc))
    typer.echo(f"wrote {paths['deck']}, {paths['continue']}, {paths['data']} and {paths['meta']}; "
               + (f"LAMMPS ran it on {ranks} rank(s) in {wall:.1f} s; " if run else
                  f"run: cd {out} && lmp -in {L.DECK} (after a stop: lmp -in {L.CONTINUE}); ")
               + f"then: granwave import-lammps {out} --out RESULTS")


def import_lammps(folder: Path = typer.Argument(..., help="a folder written by export-lammps, after LAMMPS ran it"),
                  out: Path = typer.Option(..., "--out", help="folder for results.nc, summary.json, waves.json, vtk/")):
    """Stream LAMMPS's dumps into granwave's results, for render, the wave analysis and the figures.

    An interrupted import goes on where it stopped when run again with the same --out."""
    from granwave.analysis.waves import run_waves
    from granwave.cli.main import _fail, _out_folder
    from granwave.files import atomic_write
    from granwave.io import lammps as L
    from granwave.io.results import load, plot_histories, summary, write_vtk

    _out_folder(out)
    before = signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))   # a kill closes results.nc: resumable
    try:
        L.import_run(folder, out)
    except ValueError as exc:
        _fail(str(exc))
    finally:
        signal.signal(signal.SIGTERM, before)
    res = load(out)
    waves = run_waves(res)
    atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps(summary(res) | {"waves": waves}, indent=1)))
    atomic_write(out / "waves.json", lambda p: p.write_text(json.dumps(waves, indent=1)))
    write_vtk(res, out / "vtk")
    plot_histories(res, out / "contact_forces.png")
    typer.echo(f"{res.contact_time.size} frames of {res.contact_pairs.shape[0]} recorded contacts, "
               f"{res.peak_pairs.shape[0]} contacts that closed; wrote {out / 'results.nc'}, {out / 'summary.json'}, "
               f"{out / 'waves.json'}, {out / 'vtk'}, {out / 'contact_forces.png'}")

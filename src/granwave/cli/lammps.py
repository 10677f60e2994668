"""`granwave export-lammps` and `granwave import-lammps` (registered in cli/main.py)."""

from __future__ import annotations

import json
from pathlib import Path

import typer


def export_lammps(scenario: Path = typer.Argument(..., help="scenario TOML file (see docs/scenario.md)"),
                  out: Path = typer.Option(..., "--out", help="folder for in.granwave, data.granwave, granwave.json")):
    """Write a LAMMPS GRANULAR deck for the scenario; run it with `lmp -in in.granwave` inside OUT."""
    from granwave.cli.main import _fail, _out_folder     # at call time: main imports this module
    from granwave.io import lammps as L

    _out_folder(out)
    try:
        paths = L.export(scenario, out)
    except ValueError as exc:            # ScenarioError, LammpsError: the field and the fix
        _fail(str(exc))
    typer.echo(f"wrote {paths['deck']}, {paths['data']} and {paths['meta']}; run: cd {out} && lmp -in "
               f"{L.DECK}; then: granwave import-lammps {out} --out RESULTS")


def import_lammps(folder: Path = typer.Argument(..., help="a folder written by export-lammps, after LAMMPS ran it"),
                  out: Path = typer.Option(..., "--out", help="folder for results.nc, summary.json, waves.json, vtk/")):
    """Read LAMMPS's dumps into granwave's results, for render, the wave analysis and the figures."""
    from granwave.analysis.waves import run_waves
    from granwave.io import lammps as L
    from granwave.files import atomic_write
    from granwave.io.results import write_outputs
    from granwave.cli.main import _fail, _out_folder

    _out_folder(out)
    try:
        res = L.read(folder)
    except ValueError as exc:
        _fail(str(exc))
    waves = run_waves(res)
    paths = write_outputs(res, out, extra={"waves": waves})
    atomic_write(out / "waves.json", lambda p: p.write_text(json.dumps(waves, indent=1)))
    typer.echo(f"{res.contact_time.size} frames, {res.peak_pairs.shape[0]} contacts that closed; wrote "
               + ", ".join(str(p) for p in paths.values()) + f", {out / 'waves.json'}")

"""`granwave sweep`: a family of runs on dask.distributed (registered in cli/main.py)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer


def sweep(sweep_file: Path = typer.Argument(..., help="sweep TOML file (see docs/sweep.md)"),
          out: Path = typer.Option(..., "--out", help="folder for points/ and table.nc"),
          scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of a running dask scheduler "
                                                  "(default: a local cluster)"),
          workers: int = typer.Option(2, "--workers", help="workers of the local cluster (one thread each)")):
    """Run a parameter sweep; each point writes its own results, table.nc gathers the measurements.

    Points already completed in OUT are kept and skipped, so an interrupted sweep is resumed by running it again.
    """
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    from granwave import sweep as S
    from granwave.cli.main import _fail, _out_folder, console     # at call time: main imports this module

    if workers < 1:
        _fail(f"--workers {workers}: give a whole number >= 1")
    _out_folder(out)
    try:
        sw = S.load(sweep_file)
    except S.SweepError as exc:
        _fail(str(exc))
    prog = Progress(TextColumn("sweep"), BarColumn(), MofNCompleteColumn(), TextColumn("points"),
                    TimeRemainingColumn(), console=console)
    task = prog.add_task("sweep", total=len(sw.points))
    try:
        with prog:
            table, ran = S.run(sw, out, scheduler=scheduler, workers=workers,
                               progress=lambda d, t: prog.update(task, completed=d, total=t),
                               on_start=lambda link: console.print(f"dask dashboard: {link}", markup=False))
    except S.SweepError as exc:
        _fail(str(exc))
    lost = len(json.loads(table.attrs["lost"]))
    failed = int((~table["completed"].values).sum()) - lost
    console.print(f"{len(sw.points)} points ({ran} run now, {len(sw.points) - ran - lost} already complete"
                  + (f", {failed} refused: see table.nc attribute 'errors'" if failed else "")
                  + f"); wrote {out / 'table.nc'}", markup=False)
    if lost:
        _fail(f"{lost} point(s) lost with their dask worker ({'; '.join(json.loads(table.attrs['lost']))}): run the "
              "same sweep again to run them; the completed points are kept", code=1)

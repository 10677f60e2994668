"""`granwave contact SCENARIO.toml --out DIR`: elastic bodies in dynamic contact on the finite elements.

SCENARIO.toml has [[bodies]], [charge], [[contact]], [frames], [[probes]] and [run] tables
(``granwave.elastodynamics.scenario``; docs/elastodynamics.md; examples/contact_disc_halfplane.toml).
Writes OUT/contact.csv (per contact: normal and tangential force N, contact length m, over time),
OUT/probes.csv (recovered stress at each probe, Pa), OUT/summary.json and OUT/frames/ (isochromatic
PNG per frame and sequence.gif).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import typer


def _fail(msg: str):
    from granwave.cli.main import _fail as fail     # main registers this command: imported late
    fail(msg)


def contact(scenario_file: Path = typer.Argument(..., help="scenario TOML: [[bodies]], [charge], [[contact]], "
                                                             "[frames], [[probes]], [run] (docs/elastodynamics.md)"),
            out: Path = typer.Option(..., "--out", help="folder for the results")):
    """Simulate elastic bodies in unilateral contact under a charge (Paper H's experiments and their like)."""
    from rich.progress import Progress

    from granwave.cli.main import _out_folder
    from granwave.elastodynamics import render, scenario
    from granwave.files import atomic_write, read_toml
    from granwave.photoelastic.camera import save_sequence

    try:
        spec = read_toml(scenario_file, "contact scenario", error=ValueError)
        sc = scenario.build(spec)
    except (ValueError, RuntimeError) as exc:          # RuntimeError: gmsh
        _fail(str(exc))
    _out_folder(out)
    with Progress() as prog:
        task = prog.add_task("marching", total=1)
        try:
            run = scenario.run(sc, progress=lambda d, n: prog.update(task, completed=d, total=n))
        except (ValueError, RuntimeError) as exc:
            prog.stop()
            _fail(str(exc))
    scale = 2.0 if sc.mirror else 1.0          # a mirror run holds half of each contact
    cols, data = ["time_s"], [run.time]
    for name, h in run.contact.items():
        cols += [f"{name} normal_N", f"{name} tangential_N", f"{name} length_m"]
        data += [scale * h["normal"], scale * h["tangential"], scale * h["length"]]
    _csv(out / "contact.csv", cols, data, atomic_write)
    if sc.probes.size:
        cols, data = ["time_s"], [run.time]
        for k in range(sc.probes.shape[0]):
            for j, c in enumerate(("sxx_Pa", "syy_Pa", "sxy_Pa")):
                cols.append(f"probe{k} {c}")
                data.append(run.probe_stress[:, k, j])
        _csv(out / "probes.csv", cols, data, atomic_write)
    written = []
    if sc.frame_times.size:
        fr = render.frames(run, run.frame_times, px_per_m=sc.px_per_m, mirror=sc.mirror)
        written = save_sequence(fr, out / "frames")
    summary = dict(nodes=int(run.model.p.shape[1]), elements=int(run.model.t.shape[1]), dt_s=run.dt,
                   steps=int(round(sc.t_end / run.dt)), mirror=sc.mirror,
                   peak_normal_force_N={n: float(scale * h["normal"].max()) for n, h in run.contact.items()},
                   longest_contact_m={n: float(scale * h["length"].max()) for n, h in run.contact.items()},
                   energy_J={k: float(v[-1]) * scale for k, v in run.energy.items()},
                   frames=[p.name for p in written])
    atomic_write(out / "summary.json", lambda p: p.write_text(json.dumps(summary, indent=1)))
    typer.echo(f"wrote {out}/contact.csv, summary.json" + (", probes.csv" if sc.probes.size else "")
               + (f", frames/ ({len(written) - 1} frames and sequence.gif)" if written else ""))


def _csv(path: Path, cols: list, data: list, atomic_write) -> None:
    body = np.column_stack(data)
    text = ",".join(cols) + "\n" + "\n".join(",".join(f"{v:.7g}" for v in row) for row in body) + "\n"
    atomic_write(path, lambda p: p.write_text(text))

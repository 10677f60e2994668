"""The `granwave` command line."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="granwave: stress waves in granular, rock and porous media.")
console = Console()


def _fail(msg: str):
    console.print(f"[bold red]error:[/] {msg}")
    raise typer.Exit(2)


def _progress(label: str):
    prog = Progress(TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total} steps"),
                    TimeRemainingColumn(), console=console, transient=False)
    task = prog.add_task(label, total=1)

    def update(done, total):
        prog.update(task, completed=done, total=total)
    return prog, update


@app.command()
def run(scenario: Path = typer.Argument(..., help="scenario TOML file (see docs/scenario.md)"),
        out: Path = typer.Option(..., "--out", help="folder for the results"),
        resume: bool = typer.Option(False, help="continue from OUT/checkpoint.pkl")):
    """Run a DEM scenario and write results.nc, summary.json, vtk/ and contact_forces.png into OUT."""
    from granwave.io import scenario as scn
    from granwave.io.results import write_outputs

    try:
        sc, base = scn.load(scenario)
        sim = scn.build_simulation(sc, base)
        if sc.run.settle:
            sim.settle()
        scn.attach_recorders(sim, sc)
    except ValueError as exc:
        _fail(str(exc))
    out.mkdir(parents=True, exist_ok=True)
    ckpt = out / "checkpoint.pkl"
    if resume:
        if not ckpt.exists():
            _fail(f"--resume: no checkpoint at {ckpt}; run without --resume first")
        sim.load_checkpoint(ckpt)
    total = scn.n_steps(sim, sc)
    every = sc.run.checkpoint_every or max(total // 10, 1)
    prog, update = _progress("DEM")
    with prog:
        while sim.step_count < total:
            n = min(every, total - sim.step_count)
            start = sim.step_count
            sim.run(steps=n, progress=lambda d, t: update(start + d, total))
            sim.save_checkpoint(ckpt)
    paths = write_outputs(sim.result(), out)
    console.print(f"{sim.pos.shape[0]} disks, {total} steps of {sim.dt:.3g} s "
                  f"(critical {sim.dt_critical:.3g} s); wrote " + ", ".join(str(p) for p in paths.values()))


@app.command()
def demo(out: Path = typer.Option(Path("granwave-demo"), "--out", help="folder for the demo's outputs")):
    """An explosive pulse down an HCP block of Homalite disks with the report's parameters."""
    from granwave.cli.demo import run_demo

    console.print("HCP block of Homalite 100 disks (25.4 mm, 6.35 mm thick), Kn = Kt = 6.4e6 N/m, "
                  "Cn = 32 N s/m, triangular 60 us pulse of 1 kN on the top-centre disk, dt = 2 us")
    prog, update = _progress("demo")
    with prog:
        rep = run_demo(out, progress=update)
    table = Table(title="peak contact load / input along the primary chains (from the charge down)")
    table.add_column("contact")
    for name in rep["chains"]:
        table.add_column(f"{name} chain")
    n = max(len(c["normalized_peak"]) for c in rep["chains"].values())
    for k in range(n):
        row = [str(k + 1)]
        for c in rep["chains"].values():
            row.append(f"{c['normalized_peak'][k]:.3f}" if k < len(c["normalized_peak"]) else "")
        table.add_row(*row)
    console.print(table)
    console.print(f"wave speed along the primary chains (least-squares fit of arrival vs distance): "
                  f"{rep['wave_speed_m_per_s']:.0f} m/s; single-chain long-wave theory D*sqrt(K/m) = "
                  f"{rep['chain_theory_speed_m_per_s']:.0f} m/s; the report measured about 995 m/s (Paper C)")
    console.print(f"outputs in {out}/: results.nc, summary.json, vtk/, contact_forces.png")


@app.command()
def bench(disks: int = typer.Option(80000, help="disks in the hexagonal packing"),
          steps: int = typer.Option(2000, help="time steps to time"),
          threads: str = typer.Option("1,2", help="thread counts to time, comma separated"),
          peer: str = typer.Option("lammps", help="'lammps' to time LAMMPS gran/hooke/history beside us, 'none'"),
          json_out: Optional[Path] = typer.Option(None, "--json", help="write the figures to this JSON file")):
    """Particle-steps per second of the engine, beside LAMMPS GRANULAR on the same problem."""
    from granwave.dem import benchmark as B

    try:
        counts = [int(t) for t in threads.split(",")]
    except ValueError:
        _fail(f"--threads {threads!r}: give thread counts like 1,2")
    results = []
    for th in counts:
        try:
            r = B.run_granwave(disks, steps, th)
        except ValueError as exc:
            _fail(str(exc))
        console.print(f"granwave, {th} thread(s): {r['particle_steps_per_s']:.3g} particle-steps/s")
        results.append(r)
    if peer == "lammps":
        try:
            r = B.run_lammps(disks, steps)
        except RuntimeError as exc:
            _fail(str(exc))
        console.print(f"LAMMPS gran/hooke/history, 1 rank: {r['particle_steps_per_s']:.3g} particle-steps/s")
        results.append(r)
    summary = {"n_disks": disks, "steps": steps, "runs": results}
    ours = {r["threads"]: r["particle_steps_per_s"] for r in results if r["code"] == "granwave"}
    if 1 in ours:
        summary["particle_steps_per_s"] = ours[1]
        if len(ours) > 1:
            summary["thread_speedup"] = {str(t): v / ours[1] for t, v in ours.items()}
    lam = [r for r in results if r["code"] == "lammps"]
    if lam and 1 in ours:
        summary["ratio_vs_lammps_1core"] = ours[1] / lam[0]["particle_steps_per_s"]
        console.print(f"ratio granwave/LAMMPS on one core: {summary['ratio_vs_lammps_1core']:.2f}")
    if json_out:
        json_out.write_text(json.dumps(summary, indent=1))


def main():  # pragma: no cover
    app()

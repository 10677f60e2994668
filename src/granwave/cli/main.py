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


def _out_folder(out: Path) -> None:
    """Make the output folder before any work, or fail naming it (an existing file, no permission)."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        _fail(f"--out {str(out)!r} is a file, not a folder: name a folder to write into")
    except OSError as exc:
        _fail(f"--out {str(out)!r} cannot be made: {exc.strerror}")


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
    if disks < 2 or steps < 1:
        _fail(f"--disks {disks} --steps {steps}: the benchmark needs at least 2 disks and 1 step")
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


@app.command()
def reproduce(out: Path = typer.Option(Path("granwave-reproduce"), "--out", help="folder for reproduce.json/.md"),
              only: Optional[list[str]] = typer.Option(None, "--only", help="ids or id prefixes to compute"),
              figures: bool = typer.Option(True, help="draw the report's figures into OUT/figures")):
    """Compute every figure the report states and set it beside the measured value."""
    from granwave.report import reproduce as rp

    _out_folder(out)
    prog, update = _progress("reproduce")
    try:
        with prog:
            rows = rp.run(only, progress=update)
    except ValueError as exc:
        _fail(str(exc))
    figs = []
    if figures:
        from granwave.report.continuum import plot_figures
        from granwave.report.granular import figures as granular_figures
        from granwave.report.transfer import figures as transfer_figures
        if "_figures" in rp.run.extras:
            figs += granular_figures(rp.run.extras, out / "figures")
        if "_transfer_figures" in rp.run.extras:
            figs += transfer_figures(rp.run.extras, out / "figures")
        if any(r.id.startswith("dbt.") for r in rows):
            figs += plot_figures(out / "figures")
    paths = rp.write(rows, out, figs, rp.run.extras.get("_parameter_sets"))
    table = Table(title="report vs granwave")
    for col in ("id", "measured", "computed", "status"):
        table.add_column(col)
    for r in rows:
        table.add_row(r.id, rp._fmt(r.measured), rp._fmt(r.computed), r.status)
    console.print(table)
    counts = rp.summary(rows)
    console.print(", ".join(f"{v} {k.replace('_', ' ')}" for k, v in counts.items()) + f" of {len(rows)} figures; "
                  f"wrote {paths['json']} and {paths['report']}")


@app.command()
def dbt(kind: str = typer.Option("periodic", help="periodic | exponential | periodic-exponential"),
        v_a: float = typer.Option(0.8, help="average volume fraction (eq. 14)"),
        l: str = typer.Option("0.1 in", help="characteristic length (eq. 14)"),
        v_b: float = typer.Option(0.75, help="surface volume fraction (eq. 15)"),
        b: str = typer.Option("0.72 1/in", help="consolidation rate B (eq. 15)"),
        a0: str = typer.Option("1e4 in/s^2", help="initial acceleration amplitude"),
        depth: str = typer.Option("2 in", help="depth of the profile"),
        points: int = typer.Option(2000, help="depth points"),
        samples: int = typer.Option(0, help="Monte Carlo samples with l and v_a random (periodic only; 0: none)"),
        std_va: float = typer.Option(0.02, help="standard deviation of v_a (truncated normal)"),
        std_l: str = typer.Option("0.01 in", help="standard deviation of l (truncated normal)"),
        seed: int = typer.Option(0, help="seed of the Monte Carlo sample"),
        length_unit: str = typer.Option("m", help="unit of the depths written, e.g. in"),
        speed_unit: str = typer.Option("m/s", help="unit of the speeds written, e.g. in/s"),
        accel_unit: str = typer.Option("m/s^2", help="unit of the amplitudes written, e.g. in/s^2"),
        out: Path = typer.Option(Path("granwave-dbt"), "--out")):
    """Wave speed and amplitude vs depth in a distributed body (Paper A), with the report's constitutive sets."""
    import numpy as np
    from granwave.continuum import dbt as D
    from granwave.report import continuum
    from granwave.units import from_si, to_si

    try:
        if kind not in continuum.CONSTITUTIVE:
            raise ValueError(f"--kind {kind!r}: use one of {', '.join(continuum.CONSTITUTIVE)}")
        L, B, A0, X = to_si(l, "m", "--l"), to_si(b, "1/m", "--b"), to_si(a0, "m/s**2", "--a0"), \
            to_si(depth, "m", "--depth")
        d = continuum.distribution(kind, v_a=v_a, l=L, v_b=v_b, b=B)
        c = continuum.constitutive(kind)
        x = np.linspace(X / points, X, points)
        avg, local = D.average_speed(c, d, x), D.fast_speed(c, d, x)
        xa, amp = D.amplitude_rk4(c, d, A0, X, points)
    except ValueError as exc:
        _fail(str(exc))
    try:
        for unit, dim, opt in ((length_unit, "m", "--length-unit"), (speed_unit, "m/s", "--speed-unit"),
                               (accel_unit, "m/s**2", "--accel-unit")):
            to_si(f"1 {unit}", dim, opt)          # refuses a unit of the wrong dimension
        ul, us, ua = from_si(1.0, length_unit), from_si(1.0, speed_unit), from_si(1.0, accel_unit)
    except ValueError as exc:
        _fail(str(exc))
    out.mkdir(parents=True, exist_ok=True)
    np.savetxt(out / "profile.csv", np.column_stack([x * ul, local * us, avg * us, amp[1:] * ua]), delimiter=",",
               header=f"depth [{length_unit}],local_speed [{speed_unit}],average_speed [{speed_unit}],"
                      f"amplitude [{accel_unit}]", comments="")
    console.print(f"{d.name}: average speed at {depth} = {avg[-1] * us:.4g} {speed_unit}, amplitude a/a0 = "
                  f"{amp[-1] / A0:.3f}; wrote {out / 'profile.csv'}")
    if samples:
        from granwave.continuum.probabilistic import monte_carlo
        try:
            if kind != "periodic":
                raise ValueError("--samples: the probabilistic study (ref. 34) randomises the periodic model's "
                                 "l and v_a; use --kind periodic")
            mc = monte_carlo(c, v_a, std_va, L, to_si(std_l, "m", "--std-l"), A0, X, points, samples, seed)
        except ValueError as exc:
            _fail(str(exc))
        np.savetxt(out / "monte_carlo.csv", np.column_stack([mc.depth * ul, mc.speed_mean * us, mc.speed_std * us,
                                                            mc.amplitude_mean * ua, mc.amplitude_std * ua]),
                   delimiter=",", comments="",
                   header=f"depth [{length_unit}],speed_mean [{speed_unit}],speed_std [{speed_unit}],"
                          f"amplitude_mean [{accel_unit}],amplitude_std [{accel_unit}]")
        console.print(f"Monte Carlo, {samples} samples (seed {seed}): speed at {depth} = "
                      f"{mc.speed_mean[-1] * us:.4g} +- {mc.speed_std[-1] * us:.2g} {speed_unit}; "
                      f"wrote {out / 'monte_carlo.csv'}")


@app.command()
def render(result: Path = typer.Argument(..., help="a run's folder or its results.nc"),
           out: Path = typer.Option(Path("granwave-frames"), "--out"),
           frames: int = typer.Option(20, help="frames (the report's camera took 20)"),
           px_per_m: float = typer.Option(4000.0, help="pixels per metre"),
           field: str = typer.Option("dark", help="dark or light field circular polariscope"),
           white: bool = typer.Option(False, help="white light instead of monochromatic")):
    """Synthetic high-speed camera: the run's isochromatics as PNG frames and an animation."""
    from granwave.io.results import load
    from granwave.photoelastic import camera

    try:
        res = load(result)
        if field not in ("dark", "light"):
            raise ValueError(f"--field {field!r}: use dark or light")
        fr = camera.frames(res, camera.cranz_schardin_times(res, frames), px_per_m)
    except ValueError as exc:
        _fail(str(exc))
    paths = camera.save_sequence(fr, out, field, white)
    console.print(f"{len(fr)} frames of {fr[0].fringe_order.shape[1]} x {fr[0].fringe_order.shape[0]} px; "
                  f"wrote {out}/frame_01.png .. and {paths[-1].name}")


transfer_app = typer.Typer(no_args_is_help=True, help="Load transfer coefficients and the hybrid predictor (Paper D).")
app.add_typer(transfer_app, name="transfer")


@transfer_app.command("table")
def transfer_table(out: Path = typer.Option(..., "--out", help="folder for points.csv and table.csv"),
                   series: str = typer.Option("two,three,four", help="Paper D series to run: two, three, four"),
                   step: float = typer.Option(5.0, help="angle step of the sweep, degrees"),
                   parameters: str = typer.Option("report", "--set",
                                                  help="report (the printed set) or frictional (tangential on)"),
                   scheduler: Optional[str] = typer.Option(None, help="address of a dask scheduler (default: "
                                                           "a local cluster of two workers)")):
    """Run Paper D's calibration series in the DEM; a rerun keeps the finished points."""
    from granwave.report import transfer as T
    from granwave.transfer import calibration

    sets = T.SETS
    if parameters not in sets:
        _fail(f"--set {parameters!r}: use report or frictional")
    if not 0 < step <= 45:
        _fail(f"--step {step}: give an angle step in (0, 45] degrees")
    try:
        points = [q for which in series.split(",") for q in calibration.series(which.strip(), step)]
    except ValueError as exc:
        _fail(f"--series: {exc}")
    _out_folder(out)
    client = None
    if scheduler:
        from dask.distributed import Client
        try:
            client = Client(scheduler, timeout=10)
        except OSError as exc:
            _fail(f"--scheduler {scheduler!r} cannot be reached: {exc}")
    prog, update = _progress("transfer table")
    with prog:
        table = calibration.sweep(T.virtual_test(sets[parameters]), points, out, client=client,
                                  source=f"granwave DEM, Paper D models, {parameters} set", progress=update)
    console.print(f"{len(points)} angle triples; wrote {out / 'table.csv'} ({len(table.points)} coefficients)")


@transfer_app.command("predict")
def transfer_predict(scenario: Path = typer.Argument(..., help="scenario TOML (its assembly and first load)"),
                     table: Path = typer.Option(..., "--table", help="coefficient CSV (granwave transfer table)"),
                     out: Path = typer.Option(..., "--out", help="folder for peaks.csv"),
                     speed: Optional[str] = typer.Option(None, help="constant wave speed for the arrival times "
                                                         "(default 1000 m/s; with --superpose time, the DEM's)"),
                     superpose: str = typer.Option("space", help="space (Paper D: peaks add) or time (pulses add; "
                                                   "durations behind each branch angle from the DEM)"),
                     parameters: str = typer.Option("report", "--set", help="parameter set of the DEM durations "
                                                    "for --superpose time: report or frictional")):
    """Predict the peak load at every contact from the scenario's charge (Paper D, eqs. 3-4, Fig. 7)."""
    import numpy as np

    from granwave.io import scenario as scn
    from granwave.report import transfer as T
    from granwave.transfer import calibration, predict, read_csv
    from granwave.units import to_si

    if superpose not in ("space", "time"):
        _fail(f"--superpose {superpose!r}: use space (Paper D) or time")
    if parameters not in T.SETS:
        _fail(f"--set {parameters!r}: use report or frictional")
    try:
        sc, base = scn.load(scenario)
        a = scn.build_assembly(sc, base)
        if not sc.load:
            raise ValueError(f"scenario {str(scenario)!r} has no [[load]]: the predictor needs the charge's disk")
        ld = sc.load[0]
        source = scn.disk_ids(ld.disks, a, "load.0.disks")[0]
        coeff = read_csv(table)
        c = to_si(speed, "m/s", "--speed") if speed else None
        curve = calibration.pulse_curve(T.virtual_test(T.SETS[parameters])) if superpose == "time" else None
        pred = predict.predict(a, source, ld.peak, coeff.coefficient, speed=c or (curve and curve.speed),
                               source_direction=ld.direction, superpose=superpose, duration=curve)
    except ValueError as exc:
        _fail(str(exc))
    _out_folder(out)
    np.savetxt(out / "peaks.csv", np.column_stack([pred.pairs, pred.peaks]), delimiter=",",
               header="disk_a,disk_b,peak_normal_force_N", comments="", fmt=["%d", "%d", "%.6g"])
    console.print(f"{a.n} disks, {len(pred.peaks)} contacts; largest predicted peak {pred.peaks.max():.4g} N; "
                  f"wrote {out / 'peaks.csv'}")


@app.command("fit-contact")
def fit_contact_cmd(data: Path = typer.Argument(..., help="CSV with columns x_m,z_m,N around one contact"),
                    radius: str = typer.Option("12.7 mm", help="radius of both disks"),
                    thickness: str = typer.Option("6.35 mm"),
                    material: str = typer.Option("homalite100"),
                    geometry: bool = typer.Option(False, help="also fit the contact's position and orientation")):
    """Shukla-Nigam over-determined fit of fringe data to the contact's normal and tangential loads."""
    import numpy as np
    from granwave.materials import get
    from granwave.photoelastic import contact, fit
    from granwave.units import to_si

    try:
        m = get(material)
        if m.fringe_value is None:
            raise ValueError(f"--material {material!r} has no fringe value")
        try:
            d = np.genfromtxt(data, delimiter=",", names=True)
            x, z, n = d["x_m"], d["z_m"], d["N"]
        except (OSError, ValueError, KeyError) as exc:
            raise ValueError(f"{data}: cannot read a CSV with columns x_m,z_m,N ({exc})") from None
        r, h = to_si(radius, "m", "--radius"), to_si(thickness, "m", "--thickness")
        dl = contact.delta(r, r, m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio)
        f = fit.fit_contact(x, z, n, dl, h, m.fringe_value, geometry=geometry)
    except ValueError as exc:
        _fail(str(exc))
    console.print(f"b = {f.b * 1e3:.4g} mm, beta = {f.beta:.4g}; normal load {f.normal_load:.4g} +- "
                  f"{f.normal_load_std:.2g} N, tangential {f.tangential_load:.4g} +- {f.tangential_load_std:.2g} N "
                  f"({f.n_points} points, rms residual {f.residual_rms:.3g} fringes)")


@app.command("fit-image")
def fit_image_cmd(image: Path = typer.Argument(..., help="grey or RGB image of one disk"),
                  centre: str = typer.Option(..., help="disk centre in pixels, 'col,row'"),
                  radius_px: float = typer.Option(..., help="disk radius in pixels"),
                  contacts: str = typer.Option(..., help="contact points in pixels, 'c1,r1;c2,r2;...'"),
                  diameter: str = typer.Option("25.4 mm", help="real disk diameter (sets the scale)"),
                  thickness: str = typer.Option("6.35 mm"),
                  material: str = typer.Option("homalite100"),
                  field: str = typer.Option("dark")):
    """Contact forces of a disk from its fringe image, with force and moment balance enforced."""
    import numpy as np
    from matplotlib import image as mpimg
    from granwave.materials import get
    from granwave.photoelastic import inversion
    from granwave.units import to_si

    try:
        try:
            img = mpimg.imread(image)
        except (OSError, ValueError, SyntaxError) as exc:
            raise ValueError(f"{image}: cannot read the image ({exc})") from None
        img = img.astype(float) / (255.0 if img.dtype == np.uint8 else 1.0)
        c = tuple(float(v) for v in centre.split(","))
        pts = [tuple(float(v) for v in p.split(",")) for p in contacts.split(";") if p.strip()]
        ang = inversion.contact_angles_from_points(c, radius_px, pts)
        m = get(material)
        ppm = 2 * radius_px / to_si(diameter, "m", "--diameter")
        f = inversion.fit_disk(inversion.DiskImage(img, c, radius_px, ang), ppm, to_si(thickness, "m", "--thickness"),
                               m.fringe_value, m.youngs_modulus, m.poisson_ratio, field)
    except ValueError as exc:
        _fail(str(exc))
    table = Table(title=f"contact forces (rms residual {f.residual_rms:.3g}, {f.pixels} px, {f.seconds:.2f} s)")
    for col in ("contact", "angle (deg)", "normal (N)", "tangential (N)"):
        table.add_column(col)
    for k in range(len(f.normal)):
        table.add_row(str(k + 1), f"{np.degrees(f.angles[k]):.1f}", f"{f.normal[k]:.4g}", f"{f.tangential[k]:.4g}")
    console.print(table)


def main():  # pragma: no cover
    app()

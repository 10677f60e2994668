"""The `granwave` command line."""

from __future__ import annotations

import json
import sys
import warnings
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="granwave: stress waves in granular, rock and porous media.")
# long lines are not broken mid-phrase; redirected to a file or a pipe, rich would take 80 columns and cut a
# table's cells to "me..."; REDIRECTED_WIDTH lets them wrap whole instead
REDIRECTED_WIDTH = 200
console = Console(soft_wrap=True, width=None if sys.stdout.isatty() else REDIRECTED_WIDTH)
# the pixels a rendered frame may have (the camera's own limit), checked here so the refusal says why
MAX_PIXELS = 50_000_000
# whose warnings guess at a file that is no image (then refused in one line): not shown
IMAGE_READERS = ("imageio", "/pil/", "tifffile", "rawpy")


@app.callback()
def _quiet_libraries():
    """A library's warning is one line on stderr, not its source line; image readers' guesses about a broken
    file are not shown (the file is then refused in one line)."""
    warnings.showwarning = _one_line_warning


def _one_line_warning(message, category, filename, *_args, **_kw):
    text = " ".join(str(message).split())
    if any(w in f"{filename} {text}".lower() for w in IMAGE_READERS):
        return
    typer.echo(f"warning: {text}", err=True)


def _fail(msg: str, code: int = 2):
    """The error on stderr, on one line, as written (no markup, no wrapping); exit with ``code``."""
    typer.echo("error: " + " ".join(str(msg).split()), err=True)
    raise typer.Exit(code)


def _out_folder(out: Path) -> None:
    """Make the output folder before any work, or fail naming it (an existing file, no permission)."""
    import tempfile

    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except (FileExistsError, NotADirectoryError):
        _fail(f"--out {str(out)!r} is a file, not a folder: name a folder to write into")
    except OSError as exc:
        _fail(f"--out {str(out)!r} cannot be written: {exc.strerror}; name a folder you can write into")


def _out_file(path: Path, option: str) -> None:
    """Check before any work that a file can be written at ``path`` (its folder exists and takes files)."""
    if path.is_dir():
        _fail(f"{option} {str(path)!r} is a folder: name a file to write, e.g. bench.json")
    _out_folder(path.parent if str(path.parent) else Path("."))


def _at_least_one(**options) -> None:
    for name, value in options.items():
        if value < 1:
            _fail(f"--{name} {value}: give a whole number >= 1")


def _finite(name: str, value: float, unit: str) -> float:
    """Refuse an option that is not a finite number above 0 before any work."""
    if not (np.isfinite(value) and value > 0):
        _fail(f"--{name} {value:.4g}: give a finite number above 0 ({unit})")
    return value


def _positive(value: str, unit: str, option: str) -> float:
    """A quantity option in SI that must be > 0 (a radius, a thickness); ValueError naming the option."""
    from granwave.units import to_si

    v = to_si(value, unit, option)
    if not v > 0:
        raise ValueError(f"{option} {value!r}: give a value above 0, e.g. '12.7 mm'")
    return v


def _all_finite(what: str, values, inputs: str) -> None:
    """A result that holds inf or NaN is never written as an answer: one line naming the inputs instead."""
    v = np.asarray(values, float)
    if not np.all(np.isfinite(v)):
        _fail(f"{what}: {int(np.sum(~np.isfinite(v)))} of {v.size} values are not finite (overflow); "
              f"check {inputs}")


def _progress(label: str):
    prog = Progress(TextColumn(label), BarColumn(), TextColumn("{task.completed}/{task.total} steps"),
                    TimeRemainingColumn(), console=console, transient=False)
    task = prog.add_task(label, total=1)

    def update(done, total):
        prog.update(task, completed=done, total=total)
    return prog, update


class _Stopped(Exception):
    """SIGINT or SIGTERM arrived; raised between steps, where the state is whole."""


@app.command()
def run(scenario: Path = typer.Argument(..., help="scenario TOML file (see docs/scenario.md)"),
        out: Path = typer.Option(..., "--out", help="folder for the results"),
        resume: bool = typer.Option(False, help="continue from OUT/checkpoint.npz (the same scenario only)")):
    """Run a DEM scenario; write results.nc, summary.json, waves.json, vtk/ and contact_forces.png into OUT."""
    import signal

    from granwave import pipeline
    from granwave.dem.simulation import read_checkpoint
    from granwave.errors import GranwaveError
    from granwave.files import check_npz
    from granwave.io import scenario as scn

    _out_folder(out)
    try:
        sc, base = scn.load(scenario)
        sim = pipeline.prepare(sc, base)
        meta = scn.fingerprint(sc, base)
    except (ValueError, RuntimeError) as exc:
        _fail(str(exc))
    if not (sc.load or sc.static_load or any(sc.supports.gravity)):
        typer.echo(f"warning: {scenario} has no [[load]], [[static_load]] or gravity: nothing drives the "
                   "assembly, and its contact forces are round-off", err=True)
    meta["dt_s"] = sim.dt
    ckpt = out / "checkpoint.npz"
    total = scn.n_steps(sim, sc)
    if resume:
        if not ckpt.exists():
            _fail(f"--resume: no checkpoint at {ckpt}; run without --resume first")
        try:
            check_npz(ckpt, "checkpoint")
            diff = scn.differences(read_checkpoint(ckpt)["metadata"], meta)
            if diff:
                raise ValueError(f"--resume: {scenario} is not the scenario that wrote {ckpt}; it differs in "
                                 + "; ".join(diff) + ". Resume with the same scenario, or run without --resume "
                                 "to start again")
            sim.load_checkpoint(ckpt)
        except ValueError as exc:
            _fail(str(exc))
    every = sc.run.checkpoint_every or max(total // 10, 1)
    size = scn.record_bytes(sim, total)
    if size["results.nc"] + size["checkpoint.npz"] > 100e6:
        console.print(f"expected size: results.nc {size['results.nc'] / 1e6:.0f} MB, checkpoint.npz "
                      f"{size['checkpoint.npz'] / 1e6:.0f} MB ({size['what']}); [record] strides and contacts "
                      "make it smaller (docs/scenario.md)", markup=False)
    stop = []

    def on_signal(signum, frame):
        stop.append(signal.Signals(signum).name)

    handlers = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    prog, update = _progress("DEM")
    try:
        with prog:
            while sim.step_count < total:
                n = min(every, total - sim.step_count)
                start = sim.step_count

                def tick(done, _n, start=start):
                    update(start + done, total)
                    if stop:
                        raise _Stopped
                sim.run(steps=n, progress=tick, every=20)
                sim.save_checkpoint(ckpt, meta)
    except (ValueError, RuntimeError) as exc:      # mid-run: Hertz contacts stiffened, or an overflow
        msg = scn.toml_message(exc) if isinstance(exc, GranwaveError) else str(exc)
        _fail(f"{msg} (the last checkpoint, {ckpt}, is from before it)" if ckpt.exists() else msg)
    except _Stopped:
        sim.save_checkpoint(ckpt, meta)
        _fail(f"stopped by {stop[0]} at step {sim.step_count} of {total} (t = {sim.time * 1e6:.6g} us); "
              f"{ckpt} holds step {sim.step_count}; resume with: granwave run {scenario} --out {out} --resume", 130)
    finally:
        for sig, h in handlers.items():
            signal.signal(sig, h)
    res = sim.result()
    paths, waves = pipeline.write_run(res, out)
    crit = f"critical step {sim.dt_critical:.3g} s" if np.isfinite(sim.dt_critical) else "nothing bounds the step"
    console.print(f"{sim.pos.shape[0]} disks, {total} steps of {sim.dt:.4g} s to t = {sim.time:.4g} s ({crit})")
    _print_peaks(res)
    _print_waves(waves)
    console.print("wrote " + ", ".join(str(p) for p in paths.values()), markup=False)


def _print_peaks(res, n: int = 10) -> None:
    order = np.argsort(-res.peak_normal, kind="stable")[:n]
    if not order.size:
        console.print("no contact closed during the run")
        return
    ref = max([p.max_force for p in res.loading.pulses], default=0.0) if res.loading else 0.0
    table = Table(title=f"the {order.size} largest contact peaks" + (f" (input {ref:.4g} N)" if ref else ""))
    for col in ("disk_a", "disk_b", "peak (N)", "peak / input", "time of peak (us)"):
        table.add_column(col, justify="right")
    for k in order:
        a, b = res.peak_pairs[k]
        table.add_row(str(a), str(b), f"{res.peak_normal[k]:.4g}",
                      f"{res.peak_normal[k] / ref:.3f}" if ref else "—", f"{res.peak_time[k] * 1e6:.2f}")
    console.print(table)


def _print_waves(waves: dict) -> None:
    h = waves.get("headline")
    if h is None:
        console.print("wave speed: no loaded path with three contacts to fit (see waves.json)")
        return
    std = "" if h["speed_std_m_per_s"] is None else f" +- {h['speed_std_m_per_s']:.0f}"
    console.print(f"wave speed {h['speed_m_per_s']:.0f}{std} m/s by {h['method']} ({h['fit']}); the other "
                  "measures are in waves.json, by method", markup=False)


@app.command()
def demo(out: Path = typer.Option(Path("granwave-demo"), "--out", help="folder for the demo's outputs")):
    """An explosive pulse down an HCP block of Homalite disks with the report's parameters."""
    from granwave.cli.demo import run_demo

    _out_folder(out)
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
    console.print(f"wave speed along the primary chains ({rep['wave_speed_method']}): "
                  f"{rep['wave_speed_m_per_s']:.0f} m/s; single-chain long-wave theory D*sqrt(K/m) = "
                  f"{rep['chain_theory_speed_m_per_s']:.0f} m/s; the report measured about 995 m/s (Paper C)")
    console.print(f"outputs in {out}/: results.nc, summary.json, vtk/, contact_forces.png")


@app.command()
def bench(case: str = typer.Option("bench", help="chain (20 disks) | hcp (10 x 11 block in its frame) | bench "
                                              "(the dense packing of --disks) | million (it at 10^6 disks)"),
          disks: int = typer.Option(80000, help="disks in the hexagonal packing"),
          steps: int = typer.Option(2000, help="time steps to time"),
          threads: str = typer.Option("1,2", help="thread counts to time, comma separated"),
          laws: str = typer.Option("linear,hertz", help="contact laws to time, comma separated: linear, hertz"),
          peer: str = typer.Option("lammps", help="'lammps' to time LAMMPS gran/hooke/history and "
                                                  "gran/hertz/history beside us, on as many MPI ranks as "
                                                  "threads, 'none'"),
          json_out: Optional[Path] = typer.Option(None, "--json", help="write the figures to this JSON file")):
    """Particle-steps per second of the engine, beside LAMMPS GRANULAR on the same problem, for each law."""
    from granwave.dem import benchmark as B

    try:
        counts = [int(t) for t in threads.split(",")]
    except ValueError:
        _fail(f"--threads {threads!r}: give thread counts like 1,2")
    chosen = [w.strip() for w in laws.split(",")]
    for w in chosen:
        if w not in B.LAWS:
            _fail(f"--laws {laws!r}: {w!r} is not a law; use {', '.join(B.LAWS)}")
    if peer not in ("lammps", "none"):
        _fail(f"--peer {peer!r}: use 'lammps' or 'none'")
    if case not in ("chain", "hcp", "bench", "million"):
        _fail(f"--case {case!r}: use chain, hcp, bench or million")
    _at_least_one(disks=disks, steps=steps)
    if case in ("chain", "hcp"):
        return _bench_case(case, steps, counts, peer, json_out)
    if case == "million":
        disks = 1_000_000
    if disks < 2:
        _fail(f"--disks {disks}: the benchmark needs at least 2 disks")
    if json_out:
        _out_file(json_out, "--json")
    summary = {"n_disks": disks, "steps": steps, "runs": [], "laws": {}}
    for law in chosen:
        results = []
        for th in counts:
            try:
                r = B.run_granwave(disks, steps, th, law)
            except ValueError as exc:
                _fail(str(exc))
            console.print(f"granwave {law}, {th} thread(s): {r['particle_steps_per_s']:.3g} particle-steps/s")
            results.append(r)
        for th in counts if peer == "lammps" else ():      # LAMMPS at equal cores: one MPI rank a thread
            try:
                r = B.run_lammps(disks, steps, law, ranks=th)
            except RuntimeError as exc:
                _fail(str(exc))
            console.print(f"LAMMPS {r['version']}, {th} rank(s): {r['particle_steps_per_s']:.3g} particle-steps/s")
            results.append(r)
        summary["runs"] += results
        figures = {}
        ours = {r["threads"]: r["particle_steps_per_s"] for r in results if r["code"] == "granwave"}
        lam = {r["threads"]: r["particle_steps_per_s"] for r in results if r["code"] == "lammps"}
        if 1 in ours:
            figures["particle_steps_per_s"] = ours[1]
            if len(ours) > 1:
                figures["thread_speedup"] = {str(t): v / ours[1] for t, v in ours.items()}
        if lam:
            figures["ratio_vs_lammps"] = {str(t): ours[t] / lam[t] for t in lam}
            for t, ratio in figures["ratio_vs_lammps"].items():
                console.print(f"ratio granwave/LAMMPS on {t} core(s), {law}: {ratio:.2f}")
        summary["laws"][law] = figures
    if json_out:
        from granwave.files import atomic_write
        atomic_write(json_out, lambda p: p.write_text(json.dumps(summary, indent=1)))


def _bench_case(case: str, steps: int, counts: list[int], peer: str, json_out: Path | None) -> None:
    """Microseconds a step of a small case (granwave.bench), per thread count and beside LAMMPS on one rank."""
    from granwave import bench as GB
    from granwave.dem import threads as T

    for th in counts:
        if not 1 <= th <= T.available():
            _fail(f"--threads {th}: give counts from 1 to {T.available()} (the cores available)")
    out = {"case": case, "steps": steps, "us_per_step": {}}
    for th in counts:
        us = GB.granwave_case(case, steps, th) * 1e6
        out["us_per_step"][f"granwave_{th}"] = us
        console.print(f"granwave {case}, {th} thread(s): {us:.2f} us a step")
    us = GB.granwave_case(case, steps, None) * 1e6
    out["us_per_step"]["granwave_default"] = us
    console.print(f"granwave {case}, threads chosen by size: {us:.2f} us a step")
    if peer == "lammps":
        try:
            lam = GB.lammps_case(case, steps) * 1e6
        except RuntimeError as exc:
            _fail(str(exc))
        out["us_per_step"]["lammps_1"] = lam
        out["ratio_vs_lammps_1core"] = lam / out["us_per_step"].get("granwave_1", us)
        console.print(f"LAMMPS, 1 rank: {lam:.2f} us a step; granwave/LAMMPS speed on one core "
                      f"{out['ratio_vs_lammps_1core']:.2f}x")
    if json_out:
        from granwave.files import atomic_write
        atomic_write(json_out, lambda p: p.write_text(json.dumps(out, indent=1)))


@app.command()
def reproduce(out: Path = typer.Option(Path("granwave-reproduce"), "--out", help="folder for reproduce.json/.md"),
              only: Optional[list[str]] = typer.Option(None, "--only",
                                                       help="an id or id prefix (repeatable): run only what these need"),
              figures: bool = typer.Option(True, help="draw the report's figures into OUT/figures"),
              timings: bool = typer.Option(False, "--timings", help="print the wall and CPU time of each pillar"),
              frames: bool = typer.Option(False, "--frames", help="also the 'frames' parameter set: K_n and C_n "
                                          "calibrated from 20 frames of the finite element chain (about 30 s)")):
    """Compute every figure the report states and set it beside the measured value (with --only: only what those
    ids need)."""
    from granwave.report import reproduce as rp

    _out_folder(out)
    prog, update = _progress("reproduce")
    try:
        with prog:
            rep = rp.run(only, progress=update, frames=frames)
    except ValueError as exc:
        _fail(str(exc))
    rows = rep.rows
    figs = rep.write_figures(out / "figures") if figures else []
    paths = rp.write(rows, out, figs, rep.parameter_sets, rep.notes)
    for note in rep.notes:
        console.print("--only: " + note, markup=False)
    table = Table(title="report vs granwave")
    table.add_column("id", no_wrap=True)
    for col in ("measured", "computed", "relative difference", "verdict"):
        table.add_column(col, no_wrap=col == "verdict")
    for r in rows:
        table.add_row(r.id, rp.with_unit(r.measured, r.unit), rp.with_unit(r.computed, r.unit),
                      rp.relative(r.difference), r.verdict,
                      style="bold red" if r.verdict.startswith("disagrees") else None)
    console.print(table, markup=False)
    counts = rp.verdict_counts(rows)
    console.print(", ".join(f"{v} {k}" for k, v in counts.items() if v) + f" of {len(rows)} figures (a number agrees "
                  f"within {rp.AGREE_WITHIN:.0%} of the report's); wrote {paths['json']}, {paths['report']} and "
                  f"{paths['html']}",
                  markup=False)
    if timings:
        console.print("time by pillar: " + ", ".join(f"{k} {w:.1f} s wall ({c:.1f} s CPU)"
                                                     for k, (w, c) in rep.timings.items())
                      + f"; {rep.wall:.1f} s in all"
                      + (" (the porous plates run in worker processes beside the other pillars, from the start)"
                         if "porous" in rep.timings and len(rep.timings) > 1 else ""), markup=False)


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
    from granwave.continuum import dbt as D
    from granwave.report import continuum
    from granwave.units import from_si, to_si

    _at_least_one(points=points)
    if samples < 0:
        _fail(f"--samples {samples}: give 0 (no Monte Carlo) or a number of samples >= 1")
    _out_folder(out)
    try:
        if kind not in continuum.CONSTITUTIVE:
            raise ValueError(f"--kind {kind!r}: use one of {', '.join(continuum.CONSTITUTIVE)}")
        L, B, A0, X = to_si(l, "m", "--l"), to_si(b, "1/m", "--b"), to_si(a0, "m/s**2", "--a0"), \
            to_si(depth, "m", "--depth")
        d = continuum.distribution(kind, v_a=v_a, l=L, v_b=v_b, b=B)
        c = continuum.constitutive(kind)
        x = np.linspace(X / points, X, points)
        avg, local = D.average_speed(c, d, x), D.fast_speed(c, d, x)
        amp = D.amplitude(c, d, A0, x)
    except ValueError as exc:
        _fail(str(exc))
    _all_finite("dbt profile", np.concatenate([local, avg, amp]), "--a0, --b, --l and --depth")
    try:
        for unit, dim, opt in ((length_unit, "m", "--length-unit"), (speed_unit, "m/s", "--speed-unit"),
                               (accel_unit, "m/s**2", "--accel-unit")):
            to_si(f"1 {unit}", dim, opt)          # refuses a unit of the wrong dimension
        ul, us, ua = from_si(1.0, length_unit), from_si(1.0, speed_unit), from_si(1.0, accel_unit)
    except ValueError as exc:
        _fail(str(exc))
    from granwave.files import atomic_write
    atomic_write(out / "profile.csv", lambda p: np.savetxt(
        p, np.column_stack([x * ul, local * us, avg * us, amp * ua]), delimiter=",", comments="",
        header=f"depth [{length_unit}],local_speed [{speed_unit}],average_speed [{speed_unit}],"
               f"amplitude [{accel_unit}]"))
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
        atomic_write(out / "monte_carlo.csv", lambda p: np.savetxt(
            p, np.column_stack([mc.depth * ul, mc.speed_mean * us, mc.speed_std * us, mc.amplitude_mean * ua,
                                mc.amplitude_std * ua]), delimiter=",", comments="",
            header=f"depth [{length_unit}],speed_mean [{speed_unit}],speed_std [{speed_unit}],"
                   f"amplitude_mean [{accel_unit}],amplitude_std [{accel_unit}]"))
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
    from granwave.files import atomic_write
    from granwave.io.results import load
    from granwave.photoelastic import camera

    _at_least_one(frames=frames)
    if frames > 1000:
        _fail(f"--frames {frames}: give at most 1000 (the report's camera took 20)")
    _finite("px-per-m", px_per_m, unit="pixels per metre, e.g. 4000")
    _out_folder(out)
    try:
        res = load(result)
        if field not in ("dark", "light"):
            raise ValueError(f"--field {field!r}: use dark or light")
        a = res.assembly
        span = np.ptp(np.concatenate([a.positions - a.radii[:, None], a.positions + a.radii[:, None]]), axis=0)
        pixels = float(span[0] * px_per_m + 1) * float(span[1] * px_per_m + 1)      # inf, not a warning
        if pixels > MAX_PIXELS:
            raise ValueError(f"--px-per-m {px_per_m:.4g}: a frame of this {span[0]:.3g} x {span[1]:.3g} m "
                             f"assembly would hold {pixels:.3g} pixels, more than {MAX_PIXELS:.0e}; give at most "
                             f"{np.sqrt(MAX_PIXELS / np.prod(span)):.4g} pixels per metre")
        fr = camera.frames(res, camera.cranz_schardin_times(res, frames), px_per_m)
    except ValueError as exc:
        _fail(str(exc))
    paths = camera.save_sequence(fr, out, field, white)
    times = [(k + 1, float(f.time)) for k, f in enumerate(fr)]
    atomic_write(out / "frames.csv", lambda p: p.write_text(
        "frame,time_s\n" + "".join(f"{k},{t:.9g}\n" for k, t in times)))
    console.print(f"{len(fr)} frames of {fr[0].fringe_order.shape[1]} x {fr[0].fringe_order.shape[0]} px; "
                  f"wrote {out}/frame_01.png .. and {paths[-1].name}; frames.csv gives each frame's time",
                  soft_wrap=True)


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

    _out_folder(out)
    sets = T.SETS
    if parameters not in sets:
        _fail(f"--set {parameters!r}: use report or frictional")
    if not 0 < step <= 45:
        _fail(f"--step {step}: give an angle step in (0, 45] degrees")
    try:
        points = [q for which in series.split(",") for q in calibration.series(which.strip(), step)]
    except ValueError as exc:
        _fail(f"--series: {exc}")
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

    from granwave.io import scenario as scn
    from granwave.report import transfer as T
    from granwave.transfer import calibration, predict, read_csv
    from granwave.units import to_si

    _out_folder(out)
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
    _all_finite("predicted peaks", pred.peaks, f"the coefficients in {table} and the load's peak")
    from granwave.files import atomic_write
    atomic_write(out / "peaks.csv", lambda p: np.savetxt(p, np.column_stack([pred.pairs, pred.peaks]), delimiter=",",
                 header="disk_a,disk_b,peak_normal_force_N", comments="", fmt=["%d", "%d", "%.6g"]))
    console.print(f"{a.n} disks, {len(pred.peaks)} contacts; largest predicted peak {pred.peaks.max():.4g} N; "
                  f"wrote {out / 'peaks.csv'}")


@app.command("fit-contact")
def fit_contact_cmd(data: Path = typer.Argument(..., help="CSV with columns x_m,z_m,N around one contact"),
                    radius: str = typer.Option("12.7 mm", help="radius of both disks"),
                    thickness: str = typer.Option("6.35 mm"),
                    material: str = typer.Option("homalite100"),
                    geometry: bool = typer.Option(False, help="also fit the contact's position and orientation")):
    """Shukla-Nigam over-determined fit of fringe data to the contact's normal and tangential loads."""
    from granwave.files import read_csv
    from granwave.materials import get
    from granwave.photoelastic import contact, fit
    from granwave.units import to_si

    try:
        m = get(material)
        if m.fringe_value is None:
            raise ValueError(f"--material {material!r} has no fringe value")
        header, rows = read_csv(data, "fringe CSV", need=("x_m", "z_m", "N"))
        if not rows:
            raise ValueError(f"fringe CSV {str(data)!r} has no data rows: give one row x_m,z_m,N per fringe point")
        cols = [header.index(c) for c in ("x_m", "z_m", "N")]
        x, z, n = np.empty((3, len(rows)))
        for k, (line, cells) in enumerate(rows):
            try:
                x[k], z[k], n[k] = (float(cells[c]) for c in cols)
            except ValueError:
                x[k] = np.nan
            if not (np.all(np.isfinite([x[k], z[k], n[k]])) and max(abs(x[k]), abs(z[k])) < 1.0
                    and 0 <= n[k] < 1e3):
                raise ValueError(f"fringe CSV {str(data)!r}, line {line} is not three numbers x_m,z_m,N with x_m, "
                                 "z_m within 1 m of the contact and N a fringe order in [0, 1000); fix or delete "
                                 "the row")
        r, h = _positive(radius, "m", "--radius"), _positive(thickness, "m", "--thickness")
        dl = contact.delta(r, r, m.youngs_modulus, m.poisson_ratio, m.youngs_modulus, m.poisson_ratio)
        with np.errstate(all="ignore"):       # a point on the contact itself: refused below, in one line
            try:
                f = fit.fit_contact(x, z, n, dl, h, m.fringe_value, geometry=geometry)
            except ValueError as exc:
                raise ValueError(f"fringe CSV {str(data)!r}: the fit cannot start ({exc}); check the points (one "
                                 "at the contact itself?) and --radius") from None
        if not np.all(np.isfinite([f.normal_load, f.tangential_load, f.b])):
            raise ValueError(f"fringe CSV {str(data)!r}: the fit did not converge to finite loads; check the points "
                             "and --radius")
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
        if not (len(c) == 2 and np.all(np.isfinite(c)) and pts and np.all(np.isfinite(pts))):
            raise ValueError(f"--centre {centre!r} / --contacts {contacts!r}: give finite pixel positions 'col,row'")
        _finite("radius-px", radius_px, unit="pixels")
        if not radius_px >= 1.0:
            raise ValueError(f"--radius-px {radius_px:g}: a disk must span at least a pixel; give its radius in "
                             "pixels, e.g. 50")
        ang = inversion.contact_angles_from_points(c, radius_px, pts)
        m = get(material)
        ppm = 2 * radius_px / _positive(diameter, "m", "--diameter")
        h = _positive(thickness, "m", "--thickness")
        f = inversion.fit_disk(inversion.DiskImage(img, c, radius_px, ang), ppm, h,
                               m.fringe_value, m.youngs_modulus, m.poisson_ratio, field)
    except ValueError as exc:
        _fail(str(exc))
    table = Table(title=f"contact forces (rms residual {f.residual_rms:.3g}, {f.pixels} px, {f.seconds:.2f} s)")
    for col in ("contact", "angle (deg)", "normal (N)", "tangential (N)"):
        table.add_column(col)
    for k in range(len(f.normal)):
        table.add_row(str(k + 1), f"{np.degrees(f.angles[k]):.1f}", f"{f.normal[k]:.4g}", f"{f.tangential[k]:.4g}")
    console.print(table)


from granwave.cli.contact import contact  # noqa: E402
from granwave.cli.image import solve_image  # noqa: E402  (their options only; heavy imports stay inside)
from granwave.cli.lammps import export_lammps, import_lammps  # noqa: E402
from granwave.cli.porous import porous  # noqa: E402
from granwave.cli.rock import brazil, gauges  # noqa: E402
from granwave.cli.sequence import calibrate_frames  # noqa: E402
from granwave.cli.sweep import sweep  # noqa: E402

app.command("solve-image")(solve_image)
app.command("porous")(porous)
app.command("contact")(contact)
app.command("gauges")(gauges)
app.command("brazil")(brazil)
app.command("sweep")(sweep)
app.command("export-lammps")(export_lammps)
app.command("import-lammps")(import_lammps)
app.command("calibrate-frames")(calibrate_frames)


def main():  # pragma: no cover
    app()

"""The small assemblies the report's studies are made of, timed beside LAMMPS on the same scenario.

Cases ``chain`` (the 20-disk Homalite chain: K_n 6.4e6 N/m, C_n 32 N s/m, no tangential force,
dt 0.1 us, a 60 us 1 N triangular pulse on disk 1) and ``hcp`` (a 10 x 11 HCP block in its steel
frame under a 1 kN pulse, tangential springs and friction on) are scenario files in
``granwave/data/bench``.  LAMMPS runs the deck ``granwave export-lammps`` writes for the same file,
without its dumps, on one rank; granwave runs the scenario through ``io.scenario``.  Both are timed
around the run only, after a warm-up of 200 steps (compilation excluded).
"""

from __future__ import annotations

import os
import tempfile
import time
from importlib import resources
from pathlib import Path

CASES = ("chain", "hcp")


def case_file(case: str) -> Path:
    if case not in CASES:
        raise ValueError(f"--case {case!r}: use one of {', '.join(CASES)}")
    return Path(str(resources.files("granwave") / "data" / "bench" / f"{case}.toml"))


def granwave_case(case: str, steps: int, threads: int | None = None, record: bool = False) -> float:
    """Seconds per step of granwave on the case; ``threads`` None: the engine's choice by size.
    ``record``: every contact at every step and the energy every 10 steps, as the report's studies keep."""
    from granwave.dem import threads as T
    from granwave.io import scenario as scn

    before = T.chosen()
    T.set_threads(threads)
    try:
        sc, base = scn.load(case_file(case))
        sim = scn.build_simulation(sc, base)
        if record:
            sim.record_contacts(stride=1)
            sim.record_energy(stride=10)
        sim.run(steps=200)
        t0 = time.perf_counter()
        sim.run(steps=steps)
        return (time.perf_counter() - t0) / steps
    finally:
        T.set_threads(before)


def lammps_case(case: str, steps: int) -> float:
    """Seconds per step of LAMMPS on one rank running granwave's exported deck of the case, dumps removed."""
    from granwave.dem.benchmark import _preload_mpi
    from granwave.io import lammps as glmp

    _preload_mpi()
    try:
        from lammps import lammps
    except ImportError as exc:  # pragma: no cover - optional peer
        raise RuntimeError("the LAMMPS peer needs the bench extra: pip install 'granwave[bench]'") from exc
    cwd = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        glmp.export(case_file(case), tmp)
        deck = [ln for ln in (Path(tmp) / glmp.DECK).read_text().splitlines()
                if not ln.startswith(("dump", "run ", "compute", "thermo", "restart", "print"))]
        lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
        os.chdir(tmp)                # the deck reads its data file by a relative name
        try:
            for line in deck:
                lmp.command(line)
            lmp.command("thermo 0")
            lmp.command("run 200")
            t0 = time.perf_counter()
            lmp.command(f"run {steps}")
            return (time.perf_counter() - t0) / steps
        finally:
            os.chdir(cwd)
            lmp.close()

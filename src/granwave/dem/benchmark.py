"""Throughput benchmark of the engine, with the same problem in LAMMPS GRANULAR beside it.

The problem: a hexagonal packing of Homalite disks (25.4 mm, tangential springs
with history, Coulomb friction 0.5, rotation), its outer ring of disks held still
as a box, compressed by 1e-5 of a diameter and shaken by random velocities
(0.05 m/s) so contacts stay dense while they open, close and slide.  Two laws:

* ``linear``: the report's stiffness 6.4e6 N/m, normal dashpot 32 N s/m; LAMMPS
  ``gran/hooke/history``.
* ``hertz``: Hertz-Mindlin from Homalite's E and nu (F_n = 4/3 E* sqrt(R*) d^3/2,
  k_t = 8 G* sqrt(R* d)), undamped; LAMMPS ``gran/hertz/history`` with
  K_n = 4/3 E*, K_t = 8 G*.  LAMMPS damps with sqrt(R* d) m* gamma_n, granwave
  with a constant dashpot, so the Hertz problem is run without damping to keep
  the two the same problem.
"""

from __future__ import annotations

import ctypes
import resource
import sys
import time
from pathlib import Path

import numpy as np

from granwave.assembly.core import Assembly
from granwave.dem.contact import ContactLaw, effective_modulus, effective_shear_modulus
from granwave.dem.loads import Loading
from granwave.dem.simulation import Simulation, set_threads
from granwave.materials import HOMALITE_100

DIAMETER = 25.4e-3
KN = 6.4e6
CN = 32.0
MU = 0.5
DT = 2e-6
THICKNESS = 6.35e-3
DISK_MASS = HOMALITE_100.density * np.pi * (DIAMETER / 2) ** 2 * THICKNESS
SPEED = 0.05
LAWS = ("linear", "hertz")


def hex_problem(n_disks: int, seed: int = 1):
    """Positions, initial velocities and the held outer ring of a near-square hexagonal block."""
    cols = max(2, int(np.sqrt(n_disks * np.sqrt(3) / 2)))
    rows = int(np.ceil(n_disks / cols))
    a = DIAMETER * (1 - 1e-5)
    r, c = np.divmod(np.arange(rows * cols), cols)
    pos = np.stack([(c + 0.5 * (r % 2)) * a, r * a * np.sqrt(3) / 2], axis=1)[:n_disks]
    vel = np.random.default_rng(seed).uniform(-SPEED, SPEED, size=pos.shape)
    lo, hi = pos.min(axis=0), pos.max(axis=0)
    edge = np.any((pos < lo + 0.9 * DIAMETER) | (pos > hi - 0.9 * DIAMETER), axis=1)
    vel[edge] = 0.0
    return pos, vel, np.nonzero(edge)[0]


def _check_law(law: str) -> None:
    if law not in LAWS:
        raise ValueError(f"law {law!r}: use one of {', '.join(LAWS)}")


def build(n_disks: int, law: str = "linear") -> Simulation:
    """The benchmark problem as a granwave simulation, shaken and ready to run."""
    _check_law(law)
    pos, vel, edge = hex_problem(n_disks)
    asm = Assembly.from_arrays(pos, DIAMETER / 2, thickness=THICKNESS, materials=[HOMALITE_100])
    if law == "linear":
        contact = ContactLaw(normal_stiffness=KN, tangential_stiffness_ratio=1.0, friction=MU, normal_damping=CN)
    else:
        contact = ContactLaw(kind="hertz", tangential_stiffness_ratio=1.0, friction=MU)
    sim = Simulation(asm, contact, Loading(fixed=edge.tolist()), dt=DT)
    sim.set_velocity(asm.ids, vel)
    return sim


def run_granwave(n_disks: int, steps: int, threads: int, law: str = "linear") -> dict:
    set_threads(threads)
    sim = build(n_disks, law)
    sim.run(steps=20)                      # compile and warm up outside the timing
    t0 = time.perf_counter()
    sim.run(steps=steps)
    wall = time.perf_counter() - t0
    v, _ = sim.full_step_velocities()
    return {"code": "granwave", "law": law, "threads": threads, "n_disks": n_disks, "steps": steps, "wall_s": wall,
            "particle_steps_per_s": n_disks * steps / wall, "contacts": int((sim.contact_forces()[0] > 0).sum()),
            "translational_ke_J": 0.5 * float(np.sum(sim.mass[:, None] * v ** 2)),
            "peak_rss_MB": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def _preload_mpi():
    lib = Path(sys.prefix) / "lib"
    for name in ("libmpi.so.12", "libmpi.so", "libmpi.so.40"):
        if (lib / name).exists():
            ctypes.CDLL(str(lib / name), mode=ctypes.RTLD_GLOBAL)
            return


def lammps_pair_style(law: str) -> str:
    """The ``pair_style`` line of the same law in LAMMPS GRANULAR."""
    _check_law(law)
    if law == "linear":
        gamma_n = CN / (DISK_MASS / 2)              # LAMMPS damps with m_eff * gamma_n
        return f"pair_style gran/hooke/history {KN} {KN} {gamma_n} 0.0 {MU} 1 limit_damping"
    kn = 4.0 / 3.0 * effective_modulus(HOMALITE_100, HOMALITE_100)
    kt = 8.0 * effective_shear_modulus(HOMALITE_100, HOMALITE_100)
    return f"pair_style gran/hertz/history {kn} {kt} 0.0 0.0 {MU} 1"


_RANK_CHILD = """
import json, sys
from granwave.dem.benchmark import run_lammps
r = run_lammps(int(sys.argv[1]), int(sys.argv[2]), sys.argv[3])
if r.pop("rank", 0) == 0:
    print("RESULT " + json.dumps(r))
"""


def run_lammps(n_disks: int, steps: int, law: str = "linear", ranks: int = 1) -> dict:
    """The same problem with ``gran/hooke/history`` or ``gran/hertz/history``; ``ranks`` > 1: under the
    ``mpirun`` of the ``lammps[mpi]`` extra (MPICH), each rank a process of its own."""
    if ranks > 1:
        return _run_lammps_ranks(n_disks, steps, law, ranks)
    style = lammps_pair_style(law)
    _preload_mpi()
    try:
        from lammps import lammps
    except ImportError as exc:  # pragma: no cover - optional peer
        raise RuntimeError("the LAMMPS peer needs the bench extra: pip install 'granwave[bench]'") from exc
    pos, vel, edge = hex_problem(n_disks)
    lmp = lammps(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    lo = pos.min(axis=0) - 2 * DIAMETER
    hi = pos.max(axis=0) + 2 * DIAMETER
    for cmd in (
        "units si", "dimension 2", "atom_style sphere", "boundary f f p", "comm_modify vel yes",
        f"region box block {lo[0]} {hi[0]} {lo[1]} {hi[1]} -0.01 0.01", "create_box 1 box",
    ):
        lmp.command(cmd)
    x3 = np.zeros((n_disks, 3))
    x3[:, :2] = pos
    v3 = np.zeros((n_disks, 3))
    v3[:, :2] = vel
    lmp.create_atoms(n_disks, list(range(1, n_disks + 1)), [1] * n_disks, x3.ravel().tolist(),
                     v3.ravel().tolist())
    for cmd in (
        f"set group all diameter {DIAMETER}", f"set group all mass {DISK_MASS}",
        style, "pair_coeff * *",
        f"neighbor {0.25 * DIAMETER / 2} bin", "neigh_modify delay 0 every 1 check yes",
        "group ring id " + " ".join(str(i + 1) for i in edge), "group inner subtract all ring",
        "fix 1 inner nve/sphere disc", "fix 2 all enforce2d", f"timestep {DT}", "run 20",
    ):
        lmp.command(cmd)
    t0 = time.perf_counter()
    lmp.command(f"run {steps}")
    wall = time.perf_counter() - t0
    lmp.command("compute ke all ke")
    lmp.command("run 0")
    ke = lmp.extract_compute("ke", 0, 0)
    ranks, rank = lmp.extract_setting("world_size"), lmp.extract_setting("world_rank")
    lmp.close()
    out = {"code": "lammps", "law": law, "version": style.split()[1], "threads": ranks, "n_disks": n_disks,
           "steps": steps, "wall_s": wall, "particle_steps_per_s": n_disks * steps / wall, "translational_ke_J": ke}
    return out | ({"rank": rank} if ranks > 1 else {})


def _run_lammps_ranks(n_disks: int, steps: int, law: str, ranks: int) -> dict:
    import json
    import shutil
    import subprocess

    _check_law(law)
    mpirun = Path(sys.prefix) / "bin" / "mpirun"
    mpirun = str(mpirun) if mpirun.exists() else shutil.which("mpirun")
    if mpirun is None:
        raise RuntimeError("LAMMPS on several ranks needs mpirun: pip install 'granwave[bench]' (lammps[mpi])")
    p = subprocess.run([mpirun, "-np", str(ranks), sys.executable, "-c", _RANK_CHILD, str(n_disks), str(steps), law],
                       capture_output=True, text=True)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    if p.returncode or not lines:
        raise RuntimeError(f"LAMMPS on {ranks} ranks failed (rc {p.returncode}): {p.stderr.strip()[-500:]}")
    return json.loads(lines[0][len("RESULT "):])

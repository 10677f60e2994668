"""LAMMPS at 10^6 disks through granwave: export, a run on MPI ranks, the streaming import; peaks at 10^5 against
granwave's own run of the same export.

    nice -n 10 env NUMBA_NUM_THREADS=1 python benchmarks/lammps_million.py --disks 1000000 --steps 50 \\
        --compare 100000 --json lammps_million.json

The scenario is examples/hcp_pulse.toml (Homalite HCP block in its steel frame, 1 kN 60 us pulse on the top
centre disk, K_n = K_t = 6.4e6 N/m, mu = 0.5, C_n = 32 N s/m, dt = 2 us) with rows x cols near --disks, and a
[record] that names the contacts within 8 diameters of the charge (histories every step) and no disk frames:
the deck then dumps those contacts and, for every contact's peak, (i, j, F_n) at the stride the pulse sets.
LAMMPS runs the exported deck under `mpirun -np R lmp` at 1 and 2 ranks (strong scaling from its own
`Loop time`); the import streams the 2-rank run's dumps, in a child process whose peak RSS is reported.  With
--compare N, the same is done at N disks for the whole 400 us and granwave runs the scenario itself: every
contact above 1 % of the largest peak, LAMMPS against granwave.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

ROOT = Path(__file__).parents[1]


def scenario(folder: Path, disks: int, duration_us: float) -> Path:
    """examples/hcp_pulse.toml at about ``disks`` disks, recording the contacts near the charge."""
    from granwave import assembly as asm
    from granwave import materials as mat

    rows = int(round(np.sqrt(disks / 1.1)))
    cols = int(round(disks / rows))
    a = asm.hcp(rows, cols, 25.4e-3, 6.35e-3, mat.LIBRARY["homalite100"])
    charge = a.index_of(a.tags["charge"])[0]
    tree = cKDTree(a.positions)
    near = tree.query_ball_point(a.positions[charge], 8 * 25.4e-3)
    pairs = sorted({(int(min(a.ids[i], a.ids[j])), int(max(a.ids[i], a.ids[j])))
                    for i in near for j in tree.query_ball_point(a.positions[i], 1.01 * 25.4e-3) if j != i})
    text = (ROOT / "examples" / "hcp_pulse.toml").read_text()
    text = re.sub(r"rows = \d+", f"rows = {rows}", text)
    text = re.sub(r"cols = \d+", f"cols = {cols}", text)
    text = text.replace('duration = "400 us"', f'duration = "{duration_us} us"')
    text = text[:text.index("[record]")] + (f"[record]\ncontacts = {json.dumps([list(p) for p in pairs])}\n"
                                            'contact_stride = 1\ndisks = "none"\n')
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"hcp_{rows}x{cols}.toml"
    path.write_text(text)
    return path


def loop_time(folder: Path) -> dict:
    """LAMMPS's own Loop time of the run, and of it the Output section (the dumps, written by rank 0)."""
    log = (folder / "log.lammps").read_text()
    loop = float(re.findall(r"Loop time of ([0-9.eE+-]+) on", log)[-1])
    output = float(re.findall(r"^Output\s*\|\s*[0-9.eE+-]+\s*\|\s*([0-9.eE+-]+)", log, re.M)[-1])
    return {"loop_s": loop, "output_s": output, "compute_s": loop - output}


def sizes(folder: Path, patterns) -> dict:
    return {pat: sum(p.stat().st_size for p in folder.glob(pat)) for pat in patterns}


def import_child(folder: Path, out: Path) -> dict:
    """The streaming import in a child process: its wall time and its own peak resident memory (VmHWM: the
    child's ru_maxrss would start from this process's size at the fork)."""
    code = ("import re, sys, time; from granwave.io import lammps as L; t = time.perf_counter(); "
            "L.import_run(sys.argv[1], sys.argv[2]); "
            "hwm = re.search(r'VmHWM:\\s*(\\d+)', open('/proc/self/status').read()).group(1); "
            "print(time.perf_counter() - t, hwm)")
    p = subprocess.run([sys.executable, "-c", code, str(folder), str(out)], capture_output=True, text=True)
    if p.returncode:
        raise SystemExit(p.stderr)
    wall, rss = p.stdout.split()[-2:]
    return {"wall_s": float(wall), "peak_rss_MB": float(rss) / 1024,
            "results_nc_MB": (out / "results.nc").stat().st_size / 1e6}


def one_size(base: Path, disks: int, steps: int, ranks: list[int]) -> dict:
    from granwave.io import lammps as L

    dt_us = 2.0
    toml = scenario(base, disks, steps * dt_us)
    out = {"scenario": toml.name}
    t = time.perf_counter()
    L.export(toml, base / "deck")
    out["export_s"] = time.perf_counter() - t
    meta = json.loads((base / "deck" / L.META).read_text())
    out["disks"] = meta["n_disks"]
    out["dumps"] = [{k: d[k] for k in ("kind", "stride", "columns")} for d in meta["dumps"]]
    out["named_contacts"] = int(np.load(base / "deck" / L.ASSEMBLY)["history"].shape[0])
    out["deck_MB"] = sizes(base / "deck", ["data.granwave", "assembly.npz", "granwave.json"])
    runs = {}
    for r in ranks:                                  # the last rank count's dumps stay for the import
        for stale in [*(base / "deck").glob("*.dump.gz"), *(base / "deck").glob("restart.*"),
                      base / "deck" / L.DONE]:
            stale.unlink(missing_ok=True)
        wall = L.run_deck(base / "deck", r)
        runs[r] = {"wall_s": wall} | loop_time(base / "deck")
    out["lammps"] = runs
    out["files_MB"] = {k: v / 1e6 for k, v in sizes(base / "deck", ["peaks.*.dump.gz", "contacts.*.dump.gz",
                                                                       "restart.*.granwave"]).items()}
    out["import"] = import_child(base / "deck", base / "imported")
    return out


def extrapolate(res: dict, steps: int) -> dict:
    """EXTRAPOLATION to the report's 400 us (200 steps of 2 us) and to 64 ranks, from LAMMPS's own compute time
    (Loop time less Output) at 1 and 2 ranks here: each doubling of ranks assumed to keep the efficiency
    measured from 1 to 2 (no better than ideal); the dumps, written by rank 0, taken as they cost here."""
    c1, c2 = res["lammps"][1]["compute_s"], res["lammps"][2]["compute_s"]
    eff = c1 / (2 * c2)
    full = 400 / 2 / steps
    output = res["lammps"][2]["output_s"] * full
    return {"label": "EXTRAPOLATION, not a measurement", "efficiency_1_to_2_ranks": eff,
            "run_400us_2_ranks_s": res["lammps"][2]["loop_s"] * full,
            "compute_400us_64_ranks_s_ideal": c1 * full / 64,
            "compute_400us_64_ranks_s_at_measured_efficiency": c1 * full / 64 / min(eff, 1.0) ** 5,
            "output_400us_s": output,
            "dumps_400us_MB": {k: v * full for k, v in res["files_MB"].items() if "restart" not in k}}


def compare(base: Path, disks: int) -> dict:
    """At ``disks`` disks over the full 400 us: LAMMPS (2 ranks) against granwave's own run, per contact."""
    from granwave.io import lammps as L
    from granwave.io import scenario as scn
    from granwave.results import SimulationResult

    res = one_size(base, disks, 200, [2])
    toml = next(base.glob("hcp_*.toml"))
    sc, b = scn.load(toml)
    sim = scn.build_simulation(sc, b)
    t = time.perf_counter()
    sim.run(steps=scn.n_steps(sim, sc))
    res["granwave_run_s"] = time.perf_counter() - t
    ours = sim.result()
    theirs = SimulationResult.open(base / "imported")
    big = ours.peak_normal > 0.01 * ours.peak_normal.max()
    lmp = {tuple(p): (f, tt) for p, f, tt in zip(theirs.peak_pairs.tolist(), theirs.peak_normal, theirs.peak_time)}
    d = np.array([(lmp[tuple(p)][0] / f - 1, lmp[tuple(p)][1] - tt) if tuple(p) in lmp else (np.nan, np.nan)
                  for p, f, tt in zip(ours.peak_pairs[big].tolist(), ours.peak_normal[big], ours.peak_time[big])])
    rel = np.abs(d[:, 0])
    res["peaks"] = {"contacts_compared": int(big.sum()), "missing_in_lammps": int(np.isnan(rel).sum()),
                    "rel_max": float(np.nanmax(rel)), "rel_median": float(np.nanmedian(rel)),
                    "rel_p99": float(np.nanpercentile(rel, 99)), "dt_max_s": float(np.nanmax(np.abs(d[:, 1])))}
    return res


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--disks", type=int, default=1_000_000)
    ap.add_argument("--steps", type=int, default=50)
    ap.add_argument("--compare", type=int, default=100_000, help="disks of the comparison with granwave (0: none)")
    ap.add_argument("--work", type=Path, default=Path("lammps_million_work"))
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--import-only", type=Path, default=None, help="only the import of a deck folder already run")
    args = ap.parse_args()
    if args.import_only:
        print(json.dumps(import_child(args.import_only, args.import_only.parent / "reimported")))
        return
    out = {"date": time.strftime("%Y-%m-%d %H:%M %Z"), "machine": platform.processor() or platform.machine()}
    out["million"] = one_size(args.work / "million", args.disks, args.steps, [1, 2])
    out["million"]["extrapolation"] = extrapolate(out["million"], args.steps)
    print(json.dumps(out, indent=1), flush=True)
    if args.compare:
        out["compare"] = compare(args.work / "compare", args.compare)
    text = json.dumps(out, indent=1)
    print(text)
    if args.json:
        args.json.write_text(text)


if __name__ == "__main__":
    main()

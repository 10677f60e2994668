"""Where the report's users live: the 20-disk chain and the 10 x 11 HCP block, beside LAMMPS on one core.

    python benchmarks/small_assemblies.py [--steps 40000] [--repeat 3] [--busy] [--json out.json]

The cases and how each side runs them are in ``granwave.bench`` (the same as
``granwave bench --case chain|hcp``).  granwave is timed in three ways: with no
recorder (as the LAMMPS deck without dumps), with every contact recorded at
every step and the energy every 10 (what the report's studies keep), and with
the default threads against one thread.

``--busy`` starts a second process that spins on one core for the whole run,
as on a shared machine, and times granwave with the default thread count and
with one thread beside it.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import statistics
import sys
import time
from pathlib import Path

from granwave.bench import granwave_case, lammps_case


def _spin(stop):
    while not stop.is_set():
        pass


def spread(values) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "runs": len(values)}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=40000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--busy", action="store_true", help="also time beside a process spinning on one core")
    ap.add_argument("--cases", default="chain,hcp")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    out = {"date": time.strftime("%Y-%m-%d"), "steps": args.steps, "cases": {}}
    for case in args.cases.split(","):
        row = {}
        runs = {"lammps_1rank": lambda: lammps_case(case, args.steps),
                "granwave_1thread": lambda: granwave_case(case, args.steps, 1),
                "granwave_default": lambda: granwave_case(case, args.steps, None),
                "granwave_1thread_recording": lambda: granwave_case(case, args.steps, 1, record=True)}
        for name, fn in runs.items():
            row[name] = spread([fn() * 1e6 for _ in range(args.repeat)])
        if args.busy:
            stop = mp.Event()
            spinner = mp.Process(target=_spin, args=(stop,))
            spinner.start()
            try:
                row["busy_granwave_default"] = spread([granwave_case(case, args.steps, None) * 1e6
                                                       for _ in range(args.repeat)])
                row["busy_granwave_2threads"] = spread([granwave_case(case, args.steps, 2) * 1e6
                                                        for _ in range(args.repeat)])
                row["busy_granwave_1thread"] = spread([granwave_case(case, args.steps, 1) * 1e6
                                                       for _ in range(args.repeat)])
            finally:
                stop.set()
                spinner.join()
        lam = row["lammps_1rank"]["median"]
        row["ratio_vs_lammps_1core"] = lam / row["granwave_1thread"]["median"]
        row["ratio_vs_lammps_recording"] = lam / row["granwave_1thread_recording"]["median"]
        out["cases"][case] = row
        print(f"{case}: us/step (median, min-max over {args.repeat} runs of {args.steps} steps)")
        for name, v in row.items():
            if isinstance(v, dict):
                print(f"  {name:28s} {v['median']:8.2f}  ({v['min']:.2f}-{v['max']:.2f})")
        print(f"  granwave / LAMMPS speed, one core: {row['ratio_vs_lammps_1core']:.2f}x "
              f"(recording every contact every step: {row['ratio_vs_lammps_recording']:.2f}x)")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    sys.exit(main() and 0)

"""Fuzz every command's files and options with many generated inputs (tests/cli/test_fuzz.py).

    python benchmarks/fuzz.py                  # 3334 examples per property (three properties): 10,000 inputs
    python benchmarks/fuzz.py --examples 200 --seed 3 --deadline 30
    nice -n 10 python benchmarks/fuzz.py --examples 3334 --minutes 20    # what fits in 20 minutes

Each property runs --examples inputs from a fresh random seed (printed, so a failure can be
replayed with --seed); hypothesis shrinks any failure to a minimal input.  Prints the wall time
and the counts of inputs per command that were answered (exit 0) and refused (exit 2), and any other
outcome; with --minutes the run stops there and reports the inputs it got through.
"""

import argparse
import os
import random
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PROPERTIES = ("test_every_command_answers_any_file_and_number_in_one_line",
              "test_any_scenario_runs_cleanly_or_is_refused_in_one_line",
              "test_dbt_options_are_answered_or_refused_in_one_line")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=3334, help="inputs per property (three properties)")
    ap.add_argument("--minutes", type=float, default=None, help="stop after this long and count what ran")
    ap.add_argument("--deadline", type=float, default=60.0, help="seconds one input may take before it fails as "
                                                                 "a slow input")
    ap.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: a random one)")
    args = ap.parse_args()
    seed = random.randrange(2 ** 31) if args.seed is None else args.seed
    log = Path(tempfile.mkdtemp()) / "inputs.tsv"
    env = dict(os.environ, GRANWAVE_FUZZ_EXAMPLES=str(args.examples), GRANWAVE_FUZZ_SEED=str(seed),
               GRANWAVE_FUZZ_DEADLINE_S=str(args.deadline), GRANWAVE_FUZZ_LOG=str(log))
    print(f"up to {3 * args.examples} generated inputs, seed {seed}", flush=True)
    t0 = time.perf_counter()
    rcs = []
    for prop in PROPERTIES:          # one after the other, each with its share of --minutes
        proc = subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                                 f"{ROOT / 'tests' / 'cli' / 'test_fuzz.py'}::{prop}", f"--hypothesis-seed={seed}",
                                 "--hypothesis-show-statistics"], cwd=ROOT, env=env)
        try:
            rcs.append(proc.wait(timeout=None if args.minutes is None else 60 * args.minutes / len(PROPERTIES)))
        except subprocess.TimeoutExpired:
            proc.terminate()
            proc.wait()
            rcs.append(None)
    rc = max((r for r in rcs if r is not None), default=None)
    rows = [line.split("\t") for line in log.read_text().splitlines()] if log.exists() else []
    counts = Counter((c, {"0": "answered", "2": "refused"}.get(code, f"exit {code} {exc}")) for c, code, exc in rows)
    for (command, outcome), n in sorted(counts.items()):
        print(f"{command:14s} {outcome:10s} {n}")
    print(f"{len(rows)} inputs in {time.perf_counter() - t0:.0f} s; "
          + ", ".join(f"{p}: " + ("stopped at its share of --minutes" if r is None else f"pytest exit code {r}")
                      for p, r in zip(PROPERTIES, rcs)))
    sys.exit(1 if any(o.startswith("exit") for _, o in counts) else rc or 0)


if __name__ == "__main__":
    main()

"""Fuzz every command's files and options with many generated inputs (tests/cli/test_fuzz.py).

    python benchmarks/fuzz.py                  # 3334 examples per property (three properties): 10,000 inputs
    python benchmarks/fuzz.py --examples 200 --seed 3 --deadline 30

Each property runs --examples inputs from a fresh random seed (printed, so a failure can be
replayed with --seed); hypothesis shrinks any failure to a minimal input.  Prints the wall time
and the counts of inputs that ran and that were refused.
"""

import argparse
import os
import random
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=3334, help="inputs per property (three properties)")
    ap.add_argument("--deadline", type=float, default=60.0, help="seconds one input may take before it fails as "
                                                                 "a slow input")
    ap.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: a random one)")
    args = ap.parse_args()
    seed = random.randrange(2 ** 31) if args.seed is None else args.seed
    env = dict(os.environ, GRANWAVE_FUZZ_EXAMPLES=str(args.examples), GRANWAVE_FUZZ_SEED=str(seed),
               GRANWAVE_FUZZ_DEADLINE_S=str(args.deadline))
    print(f"{3 * args.examples} generated inputs, seed {seed}", flush=True)
    t0 = time.perf_counter()
    rc = subprocess.call([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(ROOT / "tests" / "cli" /
                          "test_fuzz.py"), f"--hypothesis-seed={seed}", "--hypothesis-show-statistics"],
                         cwd=ROOT, env=env)
    print(f"{time.perf_counter() - t0:.0f} s; pytest exit code {rc}")
    sys.exit(rc)


if __name__ == "__main__":
    main()

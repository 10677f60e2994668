"""Fuzz the scenario files and the CLI's options with many generated inputs (tests/cli/test_fuzz.py).

    python benchmarks/fuzz.py                  # 5000 examples per property: 10,000 inputs
    python benchmarks/fuzz.py --examples 200 --seed 3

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
    ap.add_argument("--examples", type=int, default=5000, help="inputs per property (two properties)")
    ap.add_argument("--seed", type=int, default=None, help="hypothesis seed (default: a random one)")
    args = ap.parse_args()
    seed = random.randrange(2 ** 31) if args.seed is None else args.seed
    env = dict(os.environ, GRANWAVE_FUZZ_EXAMPLES=str(args.examples), GRANWAVE_FUZZ_SEED=str(seed))
    print(f"{2 * args.examples} generated inputs, seed {seed}", flush=True)
    t0 = time.perf_counter()
    rc = subprocess.call([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(ROOT / "tests" /
                          "test_fuzz.py"), f"--hypothesis-seed={seed}", "--hypothesis-show-statistics"],
                         cwd=ROOT, env=env)
    print(f"{time.perf_counter() - t0:.0f} s; pytest exit code {rc}")
    sys.exit(rc)


if __name__ == "__main__":
    main()

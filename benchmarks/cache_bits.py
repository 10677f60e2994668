"""A parallel-path run's bits in a process that compiles the kernels and in processes that load them from cache.

    python benchmarks/cache_bits.py [--disks 5000] [--steps 300] [--laws linear,hertz] [--threads 1,2]

For each law and thread count, three fresh processes share a new, empty ``NUMBA_CACHE_DIR``: the first
compiles the kernels, the other two load them from numba's disk cache.  Each runs ``granwave bench``'s
dense packing (granwave/dem/benchmark.py) for ``--steps`` steps and prints the SHA-256 of its final
packed state.  A run resumed in a new process goes on as the first would only if all three agree; the
exit status is 1 where they do not.  Not in the test suite: it compiles the parallel kernels from
scratch, about 30 s a law.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import hashlib, sys
import numpy as np
from granwave.dem import benchmark as B, simulation as S
S.set_threads(int(sys.argv[3]))
sim = B.build(int(sys.argv[1]), sys.argv[4])
sim.run(steps=int(sys.argv[2]))
print(hashlib.sha256(np.ascontiguousarray(sim.state).tobytes()).hexdigest())
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--disks", type=int, default=5000)
    ap.add_argument("--steps", type=int, default=300)
    ap.add_argument("--laws", default="linear,hertz")
    ap.add_argument("--threads", default="1,2")
    args = ap.parse_args()
    ok = True
    for law in args.laws.split(","):
        for threads in args.threads.split(","):
            with tempfile.TemporaryDirectory() as cache:
                env = dict(os.environ, NUMBA_CACHE_DIR=cache)
                digests = [subprocess.run([sys.executable, "-c", CHILD, str(args.disks), str(args.steps), threads,
                                           law], env=env, capture_output=True, text=True, check=True).stdout.split()[-1]
                           for _ in range(3)]
            same = len(set(digests)) == 1
            ok &= same
            print(f"{law}, {threads} thread(s): compiled {digests[0][:16]}, loaded {digests[1][:16]} and "
                  f"{digests[2][:16]}: {'the same' if same else 'DIFFERENT'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

"""Time of one evaluation of the contact kernel (disk-disk forces) on the `granwave bench` problem.

    NUMBA_NUM_THREADS=1 PYTHONPATH=src python benchmarks/contact_kernel.py [linear|hertz] [disks]

Prints the fastest and the median of 15 timings of 5 evaluations each, in ms per evaluation: the
fastest is the one least disturbed by other work on a shared machine.  Run it on two checkouts back
to back to compare kernels.
"""

import sys
import time

import numpy as np

from granwave.dem import benchmark as B


def main(law: str = "linear", disks: int = 20000) -> None:
    sim = B.build(disks, law)
    sim.run(steps=5)                       # compile and warm up outside the timing
    times = []
    for _ in range(15):
        t0 = time.perf_counter()
        for _ in range(5):
            sim._evaluate(sim.dt)
        times.append((time.perf_counter() - t0) / 5)
    print(f"{law}, {disks} disks: fastest {1e3 * min(times):.3g} ms, median {1e3 * np.median(times):.3g} ms")


if __name__ == "__main__":
    main(*(sys.argv[1:2] or ["linear"]), *[int(a) for a in sys.argv[2:3]])

"""Wall time of the transfer-coefficient predictor (Paper D, eqs. 3-4, Fig. 7) on an HCP block of ~10^5 disks.

    python benchmarks/transfer_predictor.py                 # 317 x 316 HCP = 100,014 disks, 5 repeats

One warm-up call (numba's cached kernels load, numpy warms up), then ``--repeats``
timed calls of ``predict`` from the assembly to the Prediction, contact search
included; prints median, min and max for superposition in space (the report's
scheme, target under 1 s) and in time, and the share of fabric's contact search.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from granwave.analysis.fabric import touching_pairs
from granwave.assembly import hcp
from granwave.transfer.predict import predict


def coefficient(j, t1, t2, t3):
    """A vectorised stand-in: C_j = 0.5 cos(theta_j), so loads decay with depth."""
    return 0.5 * np.cos(np.radians(np.choose(j - 1, [t1, t2, t3])))


def duration(theta):
    """Contact-load duration growing with the branch angle (Paper F, Fig. 12: about doubling by 75 degrees)."""
    return 60e-6 * (1.0 + theta / 75.0)


def timed(f, repeats: int) -> np.ndarray:
    f()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return np.array(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, default=317)
    ap.add_argument("--cols", type=int, default=316)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    a = hcp(args.rows, args.cols)
    src = a.tags["charge"][0]
    print(f"HCP {args.rows} x {args.cols}: {a.n} disks, {len(touching_pairs(a))} contacts, "
          f"{args.repeats} repeats after a warm-up")
    runs = {
        "predict, superpose='space'": lambda: predict(a, src, 1000.0, coefficient),
        "predict, superpose='time'": lambda: predict(a, src, 1000.0, coefficient, superpose="time",
                                                     duration=duration),
        "  of which fabric.touching_pairs": lambda: touching_pairs(a),
    }
    for name, f in runs.items():
        t = timed(f, args.repeats)
        print(f"{name:34s} median {np.median(t):.3f} s   min {t.min():.3f}   max {t.max():.3f}")


if __name__ == "__main__":
    main()

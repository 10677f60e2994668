"""Calibrating the DEM on a 20-frame sequence of a 20-disk chain at 50 px disk radius (issue 27).

    NUMBA_NUM_THREADS=2 PYTHONPATH=src python benchmarks/calibrate_frames.py [--repeats 3] [--json out.json]

A linear-law DEM run (the report's K_n = 6.4e6 N/m, C_n = 32 N s/m, a 1 kN triangular 60 us pulse) is drawn by
the camera at 20 frame times over 10..600 us, photographed with 0.8 px blur, 2 % noise and light falling by 20 %
across the frame, and calibrated from (K_n, C_n, peak) = (3e6, 10, 600) with K_n, C_n and the peak free: the
inversion of every frame, the force fit (with a 20-resample bootstrap and 4 leave-out folds) and the image fit
timed apart (wall and CPU seconds, and the machine's load average at the end: the machine is shared).  Prints each
phase's seconds per repeat and the fitted values.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from granwave import assembly as asm
from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import network
from granwave.sequence import forcefit, frames, imagefit, model, render
from granwave.sequence.layout import disks_in_frame


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--disks", type=int, default=20)
    ap.add_argument("--frames", type=int, default=20)
    ap.add_argument("--radius-px", type=float, default=50.0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    a = asm.lattices.chain(args.disks)
    ppm = args.radius_px / (asm.lattices.DIAMETER / 2)
    times = np.linspace(10e-6, 600e-6, args.frames)
    truth = model.Spec("linear", ("kn", "cn", "peak"), {"kn": 6.4e6, "cn": 32.0, "peak": 1000.0}, load_on=(0,))
    m0 = model.Model(a, truth, times)
    res, start = m0.run(truth.values)
    view = render.View.around(a, ppm)
    orders = render.dem_frames(render.snapshot(res, start, times, m0.loading(truth.values)), view, H.youngs_modulus,
                               H.poisson_ratio)
    fr, pa = render.photographs(orders, times, view, noise=0.02, blur_px=0.8, illumination=0.2)
    seq = frames.from_arrays(fr, pa, times)
    opt = network.Optics(ppm, float(a.thickness[0]), H.fringe_value, H.youngs_modulus, H.poisson_ratio, H.density,
                         "dark", 0.8)
    spec = model.Spec("linear", ("kn", "cn", "peak"), {"kn": 3e6, "cn": 10.0, "peak": 600.0}, load_on=(0,))
    runs = []
    for rep in range(args.repeats):
        m = model.Model(a, spec, times)
        t0, c0 = time.perf_counter(), time.process_time()
        samples = forcefit.invert(seq, disks_in_frame(a, view.place), m.contacts, opt)
        t1, c1 = time.perf_counter(), time.process_time()
        ff = forcefit.fit(m, samples)
        stats = forcefit.statistics(m, samples, ff, n_boot=20, folds=4)
        t2, c2 = time.perf_counter(), time.process_time()
        im = imagefit.ImageModel(m, seq, view, opt)
        fi = imagefit.fit(im, ff.values)
        t3, c3 = time.perf_counter(), time.process_time()
        row = {"invert_s": t1 - t0, "force_fit_s": t2 - t1, "image_fit_s": t3 - t2, "total_s": t3 - t0,
               "cpu_s": {"invert": c1 - c0, "force_fit": c2 - c1, "image_fit": c3 - c2},
               "load_average": os.getloadavg()[0],
               "force": {n: ff.values[n] for n in spec.free}, "image": {n: fi.values[n] for n in spec.free},
               "force_reduced_chi2": ff.reduced_chi2, "image_evaluations": fi.evaluations,
               "sigma_kn_jacobian": stats["parameters"]["kn"]["sigma_jacobian"],
               "sigma_kn_bootstrap": stats["parameters"]["kn"]["sigma_bootstrap"]}
        runs.append(row)
        print(f"repeat {rep + 1}: invert {row['invert_s']:.1f} s, force fit (with bootstrap and leave-out) "
              f"{row['force_fit_s']:.1f} s, image fit {row['image_fit_s']:.1f} s, total {row['total_s']:.1f} s "
              f"(CPU {c1 - c0:.0f}, {c2 - c1:.0f}, {c3 - c2:.0f} s; 1-min load average {row['load_average']:.1f}); "
              f"force fit {row['force']}, image fit {row['image']}", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"disks": args.disks, "frames": args.frames, "radius_px": args.radius_px, "runs": runs}, fh,
                      indent=1)


if __name__ == "__main__":
    main()

"""granwave's photoelastic forward model and image inversion beside pepe's, in one run.

    pip install ".[bench-pepe]" numba && python benchmarks/photoelastic_vs_pepe.py --json pe.json

Forward model: one disk (radius 100 px) with four forces, serial (one numba
thread for both), microseconds per pixel; then a whole 20 x 20 HCP frame on
both cores.  Inversion: synthetic images of a disk with four balanced forces and
Gaussian noise (std 0.05); each solver fits images made by its own forward model
from the same forces, and we report the force error and the time per disk.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "2")

import numba  # noqa: E402
import numpy as np  # noqa: E402

from granwave import materials  # noqa: E402
from granwave.photoelastic import disk as pdisk  # noqa: E402
from granwave.photoelastic import inversion, kernels  # noqa: E402

H = materials.HOMALITE_100
R, T = 0.0127, 6.35e-3
RADIUS_PX = 100
PPM = RADIUS_PX / R


def balanced_forces():
    """Four contacts, normal and tangential loads in force and moment balance (N)."""
    ang = np.array([0.3, 2.0, 3.6, 5.0])
    return (ang, *pdisk.balanced(ang, [300.0, 250.0, 280.0, 0.0], [40.0, -30.0, 0.0, 0.0]))


def best_of(f, n=5):
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        f()
        out.append(time.perf_counter() - t0)
    return min(out)


def ours_forward():
    ang, fn, ft = balanced_forces()
    size = 2 * RADIUS_PX + 4
    buf = np.full((size, size), np.nan)
    cx = cy = size / 2 / PPM
    pos, fvec = pdisk.forces_at_angles(R, ang, fn, ft, (cx, cy))
    breg = pdisk.hertz_widths(fvec, pos, np.array([cx, cy]), R, T, H.youngs_modulus, H.poisson_ratio)

    def run():
        kernels.one_disk_fringe(buf, 0.0, size / PPM, PPM, cx, cy, R, T, H.fringe_value, pos, fvec, breg)
        return np.sin(np.pi * buf) ** 2
    run()
    sec = best_of(run)
    return sec, int(np.isfinite(buf).sum())


def pepe_forward():
    from pepe.simulate import genSyntheticResponse
    ang, fn, ft = balanced_forces()
    mag = np.hypot(fn, ft)
    alpha = np.arctan2(ft, fn)
    size = 2 * RADIUS_PX + 5
    args = (mag / 100, alpha, ang, 100.0, float(RADIUS_PX), PPM, False, (size, size), np.array([size // 2, size // 2], float))
    img = genSyntheticResponse(*args)
    sec = best_of(lambda: genSyntheticResponse(*args))
    return sec, int((img != 0).sum()), args


def ours_frame():
    from granwave import assembly as asm
    from granwave.photoelastic import camera
    a = asm.hcp(20, 21)
    rng = np.random.default_rng(0)
    centres = a.positions
    per = []
    for k in range(a.n):
        ang, fn, ft = balanced_forces()
        per.append(pdisk.forces_at_angles(a.radii[k], ang + rng.uniform(0, 2 * np.pi), fn, ft, centres[k]))
    ptr = np.arange(a.n + 1) * 4
    fpos = np.concatenate([p for p, _ in per])
    fvec = np.concatenate([f for _, f in per])
    frame = camera.render_forces(centres, a.radii, ptr, fpos, fvec, T, H.fringe_value, H.youngs_modulus,
                                 H.poisson_ratio, PPM / 4)
    sec = best_of(lambda: camera.render_forces(centres, a.radii, ptr, fpos, fvec, T, H.fringe_value,
                                               H.youngs_modulus, H.poisson_ratio, PPM / 4), 3)
    return sec, int(np.isfinite(frame.fringe_order).sum())


def inversion_ours(n_images=6):
    ang, fn, ft = balanced_forces()
    kw = dict(px_per_m=60 / R, thickness=T, fringe_value=H.fringe_value, youngs=H.youngs_modulus,
              poisson=H.poisson_ratio)
    errs, secs = [], []
    for s in range(n_images):
        d = inversion.synthetic_image(60, ang, fn, ft, noise=0.05, seed=s, **kw)
        f = inversion.fit_disk(d, **kw)
        errs.append(np.hypot(f.normal - fn, f.tangential - ft).mean() / np.hypot(fn, ft).mean())
        secs.append(f.seconds)
    return float(np.mean(errs)), float(np.mean(secs))


def inversion_pepe(n_images=6):
    from pepe.analysis import forceOptimize
    from pepe.simulate import genSyntheticResponse
    ang, fn, ft = balanced_forces()
    mag = np.hypot(fn, ft) / 100
    alpha = np.arctan2(ft, fn)
    size = 2 * 60 + 5
    c = np.array([size // 2, size // 2], float)
    errs, secs = [], []
    rng = np.random.default_rng(0)
    for s in range(n_images):
        img = genSyntheticResponse(mag, alpha, ang, 100.0, 60.0, 60 / R, False, (size, size), c)
        img = img + np.random.default_rng(s).normal(0, 0.05, img.shape)
        guess = mag * rng.uniform(0.8, 1.2, mag.size)
        t0 = time.perf_counter()
        out = forceOptimize(guess, ang, np.zeros_like(ang), 60, c, img, 100.0, 60 / R, False,
                            parametersToFit=["f", "a"], allowAddForces=False, allowRemoveForces=False)
        secs.append(time.perf_counter() - t0)
        f_fit, a_fit = np.asarray(out[0]), np.asarray(out[2])
        got_n, got_t = f_fit * np.cos(a_fit), f_fit * np.sin(a_fit)
        errs.append(np.hypot(got_n - mag * np.cos(alpha), got_t - mag * np.sin(alpha)).mean() / mag.mean())
    return float(np.mean(errs)), float(np.mean(secs))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json")
    args = ap.parse_args()
    numba.set_num_threads(1)
    o_sec, o_px = ours_forward()
    out = {"ours_us_per_pixel_serial": o_sec / o_px * 1e6, "ours_pixels": o_px}
    try:
        p_sec, p_px, _ = pepe_forward()
        out.update(pepe_us_per_pixel_serial=p_sec / p_px * 1e6, pepe_pixels=p_px)
        out["forward_speedup_vs_pepe"] = out["pepe_us_per_pixel_serial"] / out["ours_us_per_pixel_serial"]
    except ImportError:
        out["pepe"] = "not installed (pip install '.[bench-pepe]')"
    numba.set_num_threads(2)
    f_sec, f_px = ours_frame()
    out.update(ours_frame_us_per_pixel_2_threads=f_sec / f_px * 1e6, ours_frame_pixels=f_px)
    numba.set_num_threads(1)
    e, s = inversion_ours()
    out.update(ours_inversion_force_error=e, ours_inversion_s_per_disk=s)
    if "pepe_pixels" in out:
        try:
            e, s = inversion_pepe()
            out.update(pepe_inversion_force_error=e, pepe_inversion_s_per_disk=s)
        except Exception as exc:  # pepe's solver signature varies between releases
            out["pepe_inversion"] = f"failed: {exc!r}"
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()

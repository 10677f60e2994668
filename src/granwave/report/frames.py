"""The ``frames`` parameter set: K_n and C_n from the report's chain experiment as its camera would have seen it.

The report calibrated K_n and C_n by hand, matching peak loads read off a few photographs of a chain to DEM runs
(Papers B, C: 6.4e6 N/m and 32 N s/m).  Here the chain is issue 25's finite element model of elastic Homalite 100
disks under the report's 60 us triangular pulse, drawn from its own stress field at the report's camera times
(the 20 frames of the line through the frame times printed for the chain's photographs, Paper F Fig. 2 in
``report.photoelastic.PRINTED_FRAMES``), photographed with blur, noise and uneven light, and calibrated with
``granwave.sequence`` -- the linear law, K_n, C_n and the pulse's peak free -- from the frames alone.

The finite elements are elastic: nothing in them dissipates, so C_n from their frames is near zero where the
report's 32 N s/m stood for the real Homalite's loss.  Run only when asked for (``granwave reproduce --frames``):
the finite element chain and the inversion of its 20 frames take about half a minute.
"""

from __future__ import annotations

import numpy as np

from granwave import assembly as asm
from granwave.materials import HOMALITE_100
from granwave.photoelastic import network
from granwave.report.photoelastic import PRINTED_FRAMES
from granwave.sequence import calibrate, frames, model, render

CAMERA = "Paper F"       # the frame times printed with the chain's photographs
DISKS = 6
RADIUS_PX = 12.0


def camera_times(n: int = 20) -> np.ndarray:
    """The report camera's ``n`` frame times for the chain: the least-squares line of its printed (frame, time)."""
    slope, t0 = np.polyfit(*np.array(PRINTED_FRAMES[CAMERA]).T, 1)
    return t0 + slope * np.arange(1, n + 1)


def chain_frames(n_disks: int = DISKS, radius_px: float = RADIUS_PX, seed: int = 0):
    """The finite element chain (a small mesh) drawn at :func:`camera_times`, as a degraded sequence: returns
    (assembly, view, optics, sequence, the finite element run)."""
    from granwave.elastodynamics.chain import run_chain

    times = camera_times()
    run = run_chain(n=n_disks, t_end=float(times[-1]) + 1e-6, frame_times=times, size=4e-3, fine=0.5e-3)
    a = asm.lattices.chain(n_disks)
    h = HOMALITE_100
    ppm = radius_px / float(a.radii[0])
    view = render.View.around(a, ppm)
    orders = render.field_frames(view, lambda p, t: run.stress_at(p, [t])[0], times, a.positions, a.radii,
                                 float(a.thickness[0]), h.fringe_value)
    fr, pa = render.photographs(orders, times, view, noise=0.02, blur_px=0.7, illumination=0.2, seed=seed)
    opt = network.Optics(ppm, float(a.thickness[0]), h.fringe_value, h.youngs_modulus, h.poisson_ratio, h.density,
                         "dark", 0.7)
    return a, view, opt, frames.from_arrays(fr, pa, times), run


def calibration(progress=None) -> calibrate.Calibration:
    """The linear law's K_n, C_n and the pulse peak from :func:`chain_frames`."""
    a, view, opt, seq, _ = chain_frames()
    spec = model.Spec("linear", ("kn", "cn", "peak"), {"kn": 3e6, "cn": 10.0, "peak": 600.0}, load_on=(0,))
    return calibrate.calibrate(seq, a, view, spec, opt, image=False, n_boot=10, folds=4, progress=progress)


def parameter_set(table) -> tuple[dict, str]:
    """The ``frames`` parameter set (the report's set with K_n = K_t and C_n from the frames, through
    ``table``: ``granular.parameter_table`` of a ``DemParameters``) and its note."""
    cal = calibration()
    p = cal.stats["parameters"]
    kn, cn, peak = (p[n]["value"] for n in ("kn", "cn", "peak"))
    note = (f"the frames set: K_n = {kn:.3g} +- {p['kn']['sigma_jacobian']:.2g} N/m and C_n = {cn:.3g} +- "
            f"{p['cn']['sigma_jacobian']:.2g} N s/m (report: 6.4e6 and 32), pulse peak {peak:.4g} N (drawn: 1000), "
            f"calibrated by granwave.sequence from 20 frames of issue 25's finite element chain of {DISKS} elastic "
            f"Homalite disks at the report camera's times ({camera_times()[0] * 1e6:.0f}-"
            f"{camera_times()[-1] * 1e6:.0f} us); the elastic disks dissipate nothing, so C_n near 0 is theirs, not "
            f"Homalite's; residual test {'passed' if cal.force.passes else 'failed'} (reduced chi^2 "
            f"{cal.force.reduced_chi2:.3g})")
    return table(kn, cn), note

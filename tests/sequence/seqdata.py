"""Sequences for the tests, each made once per test process (``lru_cache``): the frames, how they were drawn, and
their inversion into contact forces (the costly part, shared by the tests that fit them)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from granwave import assembly as asm
from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import network
from granwave.sequence import forcefit, frames, model, render

RADIUS_PX = 12
PX_PER_M = RADIUS_PX / (asm.lattices.DIAMETER / 2)
BLUR = 0.7


@dataclass
class Drawn:
    assembly: object
    truth: model.Spec
    model: model.Model
    view: render.View
    optics: network.Optics
    seq: frames.Sequence
    samples: forcefit.Samples
    forces: np.ndarray            # the drawing run's contact forces at the frames


def optics_for(a) -> network.Optics:
    return network.Optics(PX_PER_M, float(a.thickness[0]), H.fringe_value, H.youngs_modulus, H.poisson_ratio,
                          H.density, "dark", BLUR)


@lru_cache(maxsize=None)
def hertz_chain(n_disks: int = 5, n_frames: int = 12) -> Drawn:
    """A DEM chain with Hertz contacts (no damping) under the report's 60 us pulse of 1 kN, drawn by the camera
    and photographed with blur, 2 % noise and light falling by 20 % across the frame; then inverted."""
    a = asm.lattices.chain(n_disks)
    times = np.linspace(10e-6, 330e-6, n_frames)
    truth = model.Spec("hertz", ("modulus", "peak"), {"modulus": H.youngs_modulus, "cn": 0.0, "peak": 1000.0},
                       load_on=(0,))
    m = model.Model(a, truth, times)
    res, start = m.run(truth.values)
    view = render.View.around(a, PX_PER_M)
    orders = render.dem_frames(render.snapshot(res, start, times, m.loading(truth.values)), view, H.youngs_modulus,
                               H.poisson_ratio)
    fr, pa = render.photographs(orders, times, view, noise=0.02, blur_px=BLUR, illumination=0.2)
    seq = frames.from_arrays(fr, pa, times)
    from granwave.sequence.layout import disks_in_frame
    samples = forcefit.invert(seq, disks_in_frame(a, view.place), m.contacts, optics_for(a))
    return Drawn(a, truth, m, view, optics_for(a), seq, samples, m.forces(truth.values, result=(res, start)))

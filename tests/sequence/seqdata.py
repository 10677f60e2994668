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


def write_frames(d: Drawn, folder, frames=None, fmt: str = "png"):
    """The sequence's frames as colour image files (red: particles, green: fringes) and times.csv."""
    from pathlib import Path

    from PIL import Image

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    k = np.arange(d.seq.n) if frames is None else np.asarray(frames)
    paths = []
    for i in k:
        rgb = np.zeros(d.seq.shape + (3,), np.uint8)
        rgb[..., 0] = np.round(255 * d.seq.particles[i])
        rgb[..., 1] = np.round(255 * d.seq.fringes[i])
        paths.append(folder / f"frame_{i + 1:02d}.{fmt}")
        Image.fromarray(rgb).save(paths[-1])
    times = folder / "times.csv"
    times.write_text("frame,time_s\n" + "".join(f"{i + 1},{float(d.seq.times[i])!r}\n" for i in k))
    return paths, times


def scenario(folder, n_disks: int = 5, shift=None) -> "Path":
    """The scenario TOML of the drawn chain; ``shift`` = (disk id, dx m) moves one disk (as a CSV assembly), for
    the mismatch test."""
    from pathlib import Path

    folder = Path(folder)
    toml = folder / "chain.toml"
    if shift is None:
        toml.write_text(f'[assembly]\nkind = "chain"\nn = {n_disks}\n')
        return toml
    a = asm.lattices.chain(n_disks)
    pos = a.positions.copy()
    pos[shift[0], 0] += shift[1]
    (folder / "disks.csv").write_text("id,x_m,y_m,radius_m\n" + "".join(
        f"{i},{float(x)!r},{float(y)!r},{float(r)!r}\n" for i, ((x, y), r) in enumerate(zip(pos, a.radii))))
    toml.write_text('[assembly]\nkind = "csv"\nfile = "disks.csv"\n')
    return toml


@dataclass
class FiniteElement:
    assembly: object
    view: render.View
    optics: network.Optics
    seq: frames.Sequence
    samples: forcefit.Samples
    contacts: list
    run: object                   # the finite element run (issue 25's chain)


@lru_cache(maxsize=None)
def fe_chain(n_disks: int = 5, n_frames: int = 20) -> FiniteElement:
    """Sequence 1: issue 25's finite element chain of elastic Homalite disks under the report's 60 us, 1 kN
    triangular pulse (a small mesh: 4 mm elements, 0.5 mm at the contacts), drawn to frames from its own stress
    field (``render.stress_frame``), photographed with blur, 2 % noise and 20 % uneven light; then inverted."""
    from granwave.elastodynamics.chain import run_chain
    from granwave.sequence.layout import disks_in_frame

    times = np.linspace(10e-6, 200e-6, n_frames)
    run = run_chain(n=n_disks, t_end=times[-1] + 1e-6, frame_times=times, size=4e-3, fine=0.5e-3)
    a = asm.lattices.chain(n_disks)
    assert np.allclose([b.centre for b in run.model.bodies], a.positions)
    view = render.View.around(a, PX_PER_M)
    orders = render.field_frames(view, lambda p, t: run.stress_at(p, [t])[0], times, a.positions, a.radii,
                                 float(a.thickness[0]), H.fringe_value)
    fr, pa = render.photographs(orders, times, view, noise=0.02, blur_px=BLUR, illumination=0.2, seed=7)
    seq = frames.from_arrays(fr, pa, times)
    m = model.Model(a, model.Spec(load_on=(0,)), times)
    samples = forcefit.invert(seq, disks_in_frame(a, view.place), m.contacts, optics_for(a))
    return FiniteElement(a, view, optics_for(a), seq, samples, m.contacts, run)

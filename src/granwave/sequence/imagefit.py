"""The image fit: the DEM run drawn through the camera at the frame times, fitted to the frames' pixels.

Each evaluation runs the DEM, interpolates it to the frame times (``render.snapshot``), draws every frame's
fringe orders (``render.dem_frames``) and its dark- or light-field intensity with the frames' blur, and fits
each frame's light and background linearly (the photometry is not a parameter).  The pixels compared are those
inside the disks of the flattened frames (``network.flatten``: the particle image divides out uneven light).

The distance is multi-scale, so that fringe aliasing does not trap the fit: it is first taken on both images
smoothed over a large share of a disk's radius (:data:`LEVELS`), where a dense fringe field is a grey level
that grows smoothly with the load instead of an oscillation whose phase jumps, then on finer scales, each
started where the coarser one ended; the first is started from the contact-force fit.  Residuals are in units
of the frames' pixel noise (Immerkaer's estimate, ``network.noise_signal``).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from scipy.optimize import least_squares

from granwave.photoelastic import network, optics as popt
from granwave.sequence.forcefit import Fit, check_count
from granwave.sequence.frames import Sequence
from granwave.sequence.model import Model
from granwave.sequence.render import View, dem_frames, snapshot

LEVELS = (0.3, 0.1, 0.0)       # smoothing of each stage, in disk radii (0: the frames' own blur only)


class ImageModel:
    """The frames' pixels and the DEM drawn as the camera saw it (module docstring)."""

    def __init__(self, model: Model, seq: Sequence, view: View, opt: network.Optics):
        self.model, self.view, self.optics = model, view, opt
        a = model.assembly
        disks = network.Disks(view.place.to_px(a.positions), a.radii * view.place.px_per_m, np.ones(a.n))
        self.inside = view.inside(a.positions, a.radii) >= 0
        owner = view.inside(a.positions, 0.97 * a.radii, shrink_px=0.5)
        self.mask = owner >= 0
        self.observed = np.stack([network.flatten(seq.fringes[k], seq.particles[k], disks) for k in range(seq.n)])
        self.noise = np.array([np.sqrt(network.noise_signal(f)) for f in seq.fringes])
        self.noise = np.maximum(self.noise, 1e-3)
        self.radius_px = float(np.median(a.radii)) * view.place.px_per_m
        self.evaluations = 0

    def smooth(self, img: np.ndarray, sigma: float) -> np.ndarray:
        """Gaussian smoothing within the disks (normalised by the smoothed disk area: the gap around them does not
        darken their rims)."""
        if sigma <= 0:
            return img
        w = ndimage.gaussian_filter(self.inside.astype(float), sigma)
        return ndimage.gaussian_filter(np.where(self.inside, img, 0.0), sigma) / np.maximum(w, 1e-9)

    def draw(self, values: dict, frames=None) -> np.ndarray:
        """(frame, row, col) model intensities (before photometry), blurred by the lens."""
        k = np.arange(self.model.times.size) if frames is None else np.asarray(frames, int)
        res, start = self.model.run(values)
        snap = snapshot(res, start, self.model.times[k], self.model.loading(values))
        orders = dem_frames(snap, self.view, self.optics.youngs, self.optics.poisson)
        shade = popt.intensity(np.nan_to_num(orders), self.optics.field)
        self.evaluations += 1
        return np.stack([self.smooth(s, self.optics.blur_px) for s in shade])

    def residual(self, values: dict, level: float = 0.0, frames=None, stride: int = 1) -> np.ndarray:
        """(frame, pixel) residuals in noise units at smoothing ``level`` (disk radii), after each frame's best
        light and background."""
        k = np.arange(self.model.times.size) if frames is None else np.asarray(frames, int)
        sigma = level * self.radius_px
        model = self.draw(values, k)
        pick = self.mask.copy()
        if stride > 1:
            sub = np.zeros_like(pick)
            sub[::stride, ::stride] = True
            pick &= sub
        out = []
        for i, kk in enumerate(k):
            m = self.smooth(model[i], sigma)[pick]
            o = self.smooth(self.observed[kk], sigma)[pick]
            a = np.column_stack([m, np.ones_like(m)])
            coef = np.linalg.lstsq(a, o, rcond=None)[0]
            out.append((a @ coef - o) / (self.noise[kk] / max(1.0, sigma)))
        return np.stack(out)


def fit(im: ImageModel, start: dict, frames=None, levels=LEVELS, max_nfev: int | None = None) -> Fit:
    """The free parameters fitted to the pixels, stage by stage over ``levels`` (module docstring), from
    ``start`` (the contact-force fit's values)."""
    spec = im.model.spec
    k = np.arange(im.model.times.size) if frames is None else np.asarray(frames, int)
    check_count(np.unique(k).size, spec.free)
    lo, hi = spec.bounds()
    x = np.clip(np.array([spec.with_values(start).x0()]).ravel(), lo + 1e-9, hi - 1e-9)
    r = None
    nfev = max_nfev or 30 * (len(spec.free) + 1)
    total = 0
    for level in levels:
        stride = max(1, int(level * im.radius_px / 2))

        def fun(xx, level=level, stride=stride):
            return im.residual(spec.at(xx), level, k, stride).ravel()
        r = least_squares(fun, x, bounds=(lo, hi), diff_step=1e-4, max_nfev=nfev)
        x = r.x
        total += r.nfev
    conv = bool(r.success and r.status > 0)
    vals = spec.at(x)
    chi2 = float(r.fun @ r.fun)
    msg = "" if conv else (f"the image fit did not converge after {total} evaluations ({r.message}): last "
                           "parameters " + ", ".join(f"{n} = {vals[n]:.4g}" for n in spec.free) +
                           f", chi^2 {chi2:.4g}")
    return Fit(x, vals, r.fun, chi2, int(r.fun.size - len(spec.free)), r.jac, conv, msg, total, spec.shape,
               np.zeros(0, int))


def per_frame_rms(im: ImageModel, values: dict) -> np.ndarray:
    """Each frame's rms residual (noise units) at full resolution."""
    return np.sqrt(np.mean(im.residual(values) ** 2, axis=1))

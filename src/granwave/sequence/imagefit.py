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
from skimage.transform import downscale_local_mean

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
        self._weights: dict = {}
        self._obs: dict = {}

    def smooth(self, img: np.ndarray, sigma: float) -> np.ndarray:
        """Gaussian smoothing within the disks (normalised by the smoothed disk area: the gap around them does not
        darken their rims); a smoothing of several pixels is done on the image reduced by local means to about
        half its sigma per pixel (what it smooths away needs no pixels)."""
        if sigma <= 0:
            return img
        f = self._factor(sigma)
        w = self._weight(sigma)
        x = np.where(self.inside, img, 0.0)
        if f > 1:
            x = downscale_local_mean(x[:self._rows(f), :self._cols(f)], (f, f))
        return ndimage.gaussian_filter(x, sigma / f) / np.maximum(w, 1e-9)

    def _factor(self, sigma: float) -> int:
        return max(1, int(sigma / 2))

    def _rows(self, f: int) -> int:
        return self.inside.shape[0] // f * f

    def _cols(self, f: int) -> int:
        return self.inside.shape[1] // f * f

    def _weight(self, sigma: float) -> np.ndarray:
        if sigma not in self._weights:
            f = self._factor(sigma)
            x = self.inside.astype(float)
            if f > 1:
                x = downscale_local_mean(x[:self._rows(f), :self._cols(f)], (f, f))
            self._weights[sigma] = ndimage.gaussian_filter(x, sigma / f)
        return self._weights[sigma]

    def _mask(self, sigma: float) -> np.ndarray:
        """The compared pixels at this smoothing: those wholly inside the fitted disk area."""
        f = self._factor(sigma) if sigma > 0 else 1
        if f == 1:
            return self.mask
        return downscale_local_mean(self.mask[:self._rows(f), :self._cols(f)].astype(float), (f, f)) > 0.999

    def _observed(self, k: int, sigma: float) -> np.ndarray:
        key = (k, sigma)
        if key not in self._obs:
            self._obs[key] = self.smooth(self.observed[k], sigma)[self._mask(sigma)]
        return self._obs[key]

    def draw(self, values: dict, frames=None) -> np.ndarray:
        """(frame, row, col) model intensities (before photometry), blurred by the lens."""
        k = np.arange(self.model.times.size) if frames is None else np.asarray(frames, int)
        res, start = self.model.run(values)
        snap = snapshot(res, start, self.model.times[k], self.model.loading(values))
        orders = dem_frames(snap, self.view, self.optics.youngs, self.optics.poisson)
        shade = popt.intensity(np.nan_to_num(orders), self.optics.field)
        self.evaluations += 1
        return np.stack([self.smooth(s, self.optics.blur_px) for s in shade])

    def residual(self, values: dict, level: float = 0.0, frames=None) -> np.ndarray:
        """(frame, pixel) residuals in noise units at smoothing ``level`` (disk radii), after each frame's best
        light and background."""
        k = np.arange(self.model.times.size) if frames is None else np.asarray(frames, int)
        sigma = level * self.radius_px
        model = self.draw(values, k)
        pick = self._mask(sigma)
        out = []
        for i, kk in enumerate(k):
            m = self.smooth(model[i], sigma)[pick]
            o = self._observed(int(kk), sigma)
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
    lo, hi = im.model.bounds()
    x = np.clip(np.array([spec.with_values(start).x0()]).ravel(), lo + 1e-9, hi - 1e-9)
    r = None
    nfev = max_nfev or 30 * (len(spec.free) + 1)
    total = 0
    for level in levels:
        def fun(xx, level=level):
            return im.residual(spec.at(xx), level, k).ravel()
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

"""Paper G's measurements on a simulated plate: isochromatic frames, front speeds, hole fringe orders, k.

* Frames: the fringe order N = h (sigma_1 - sigma_2) / f_sigma (Paper B eq. 9) of
  the whole plate (the half model mirrored) at the run's frame times (the report's
  camera: ``granwave.report.photoelastic.paper_g_camera_times``), as
  ``photoelastic.camera.Frame`` images (nan in holes and water), so
  ``camera.save_sequence`` draws them and ``analysis.fringes`` reads them.
* Speed: the leading edge of the first visible (half-order) fringe along a ray at
  angle theta from the charge, its position against frame time fitted by a
  least-squares line over the stretch inside the porous zone (Paper G,
  "Analysis" and Fig. 3: the part between X and Y).
* Attenuation: the peak fringe order around each hole of the column below the
  charge (read at the rim, ``solver.rim``) against its distance y from the charge, normalised by the first hole,
  and k of N_max = N0 exp(-k y) / sqrt(y) from a straight line through
  ln(N_max sqrt(y)) against y (Paper G, "Analysis" and Table 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.tri import Triangulation

from granwave.analysis import fringes
from granwave.photoelastic import optics
from granwave.photoelastic.camera import Frame
from granwave.porous.solver import Result

PX_PER_M = 2000.0       # 0.5 mm pixels: four across a 2 mm element, several across the thinnest ligament's fringes


def _nodal(pm, weight: np.ndarray, n_el: np.ndarray) -> np.ndarray:
    """Element field to nodes: the ``weight``-ed (area, 0 in the water) mean over the elements around each node."""
    num = np.bincount(pm.t.ravel(), np.tile(weight * n_el, 3), pm.p.shape[1])
    den = np.bincount(pm.t.ravel(), np.tile(weight, 3), pm.p.shape[1])
    return np.divide(num, den, out=np.zeros_like(num), where=den > 0)


@dataclass
class Raster:
    """Pixels of the half plate and the triangle holding each (-1 off the material)."""

    tri: Triangulation
    which: np.ndarray
    x: np.ndarray
    y: np.ndarray
    extent: tuple[float, float, float, float]


def raster(result: Result, px_per_m: float = PX_PER_M) -> Raster:
    pm, plate = result.model.pm, result.model.plate
    tri = Triangulation(pm.p[0], pm.p[1], pm.t.T, mask=pm.fluid)
    cols = int(round(plate.width / 2 * px_per_m))
    rows = int(round(plate.height * px_per_m))
    x = (np.arange(cols) + 0.5) / px_per_m
    y = -(np.arange(rows) + 0.5) / px_per_m
    X, Y = np.meshgrid(x, y)
    which = tri.get_trifinder()(X, Y)
    return Raster(tri, which, X, Y, (-plate.width / 2, plate.width / 2, -plate.height, 0.0))


def _frames(result: Result, px_per_m: float):
    """The frames one at a time (a fine raster of 20 whole frames would not fit in memory at once)."""
    ras = raster(result, px_per_m)
    inside = ras.which >= 0
    pm = result.model.pm
    weight = np.where(pm.fluid, 0.0, result.model.model.area)   # solid areas
    for t, s in zip(result.frame_times, result.frame_stress):
        coef = ras.tri.calculate_plane_coefficients(_nodal(pm, weight, result.model.fringe_order(s)))
        half = np.full(ras.x.shape, np.nan)
        c = coef[ras.which[inside]]
        half[inside] = c[:, 0] * ras.x[inside] + c[:, 1] * ras.y[inside] + c[:, 2]
        yield Frame(float(t), np.concatenate([half[:, ::-1], half], axis=1), ras.extent)


def frame_images(result: Result, px_per_m: float = PX_PER_M) -> list[Frame]:
    """Whole-plate isochromatic fringe-order images at the frame times (the half model mirrored about x = 0)."""
    return list(_frames(result, px_per_m))


def frame_pictures(result: Result, px_per_m: float = PX_PER_M, supersample: int = 4, field: str = "dark"):
    """Anti-aliased polariscope pictures (rows, cols) in [0, 1] of the frames, one at a time: each pixel the mean
    intensity (Paper B eq. 9 through ``optics.intensity``) of ``supersample`` x ``supersample`` samples of the
    solid in it, mid grey where none is solid.  Behind the front the fringes are closer than a 0.5 mm pixel;
    sampled once a pixel they alias into false coarse fringes, averaged they read as the grey they are."""
    s = int(supersample)
    for f in _frames(result, px_per_m * s):
        n = f.fringe_order
        rows, cols = n.shape[0] // s, n.shape[1] // s
        blocks = n[:rows * s, :cols * s].reshape(rows, s, cols, s)
        solid = np.isfinite(blocks)
        light = np.where(solid, optics.intensity(np.nan_to_num(blocks), field), 0.0).sum(axis=(1, 3))
        count = solid.sum(axis=(1, 3))
        yield f.time, np.divide(light, count, out=np.full(light.shape, 0.5), where=count > 0)


def ray(theta_deg: float) -> np.ndarray:
    """Unit vector at theta from the downward vertical (Paper G's theta), towards +x."""
    th = np.radians(theta_deg)
    return np.array([np.sin(th), -np.cos(th)])


def zone_window(result: Result, theta_deg: float) -> tuple[float, float]:
    """(near, far) distances along the ray at theta inside the porous zone (Paper G, Fig. 3, X to Y).

    With no holes, the same stretch of the same plate's zone outline, so unflawed
    and porous speeds are read over the same path.
    """
    plate = result.model.plate
    u = ray(theta_deg)
    near = plate.zone_top / -u[1]
    far = (plate.zone_top + plate.zone_depth) / -u[1]
    if u[0] > 0:
        far = min(far, plate.zone_width / 2 / u[0])
    return near, far


def front_speed(result: Result, frames: list[Frame], theta_deg: float = 0.0, order: float = 0.5) -> float:
    """Speed (m/s) of the half-order fringe front along theta over the porous zone (Paper G, Fig. 3)."""
    plate = result.model.plate
    band = max(3e-3, 0.5 * plate.holes.pitch) if plate.holes is not None else 3e-3
    return fringes.fringe_front_speed(frames, ray(theta_deg), (0.0, 0.0), order=order, window=zone_window(
        result, theta_deg), band=band, edge=band).speed


@dataclass
class Attenuation:
    """Paper G, Figs. 20-23 and Table 4: peak fringe order around each hole below the charge, and k."""

    y: np.ndarray            # distance of each hole centre from the charge (m)
    n_max: np.ndarray        # peak fringe order on its rim
    k: float                 # 1/m
    n0: float

    @property
    def normalised(self) -> np.ndarray:
        return self.n_max / self.n_max[0]


def fit_attenuation(y, n_max) -> tuple[float, float]:
    """k and N0 of N_max = N0 exp(-k y) / sqrt(y): the least-squares line ln(N_max sqrt(y)) = ln N0 - k y."""
    y, n = np.asarray(y, float), np.asarray(n_max, float)
    ok = (n > 0) & (y > 0)
    if ok.sum() < 2:
        raise ValueError(f"attenuation: k needs peak fringe orders > 0 at two or more holes down theta = 0; this "
                         f"plate has {int(ok.sum())}: widen zone_depth or shorten holes.pitch for a k")
    slope, c = np.polyfit(y[ok], np.log(n[ok] * np.sqrt(y[ok])), 1)
    return float(-slope), float(np.exp(c))


def hole_attenuation(result: Result, last: int | None = None) -> Attenuation:
    """Peak rim fringe order of each hole on theta = 0 against its depth, and the fit of k.

    ``last``: how many holes down the column to use (default: all in the zone).
    """
    pm, rim = result.model.pm, result.rim
    if pm.holes.shape[0] == 0:
        raise ValueError("hole_attenuation: the plate has no holes")
    col = np.unique(rim.hole)
    col = col[np.argsort(-pm.holes[col, 1])][:last]
    peak = dict(zip(rim.hole[rim.starts].tolist(), np.maximum.reduceat(result.rim_order, rim.starts)))
    y = -pm.holes[col, 1]
    n = np.array([peak[h] for h in col])
    k, n0 = fit_attenuation(y, n)
    return Attenuation(y, n, k, n0)


def peak_along(result: Result, y) -> np.ndarray:
    """Peak fringe order of the element at each depth y on theta = 0 (the unflawed plate's geometric decay)."""
    pm = result.model.pm
    tri = Triangulation(pm.p[0], pm.p[1], pm.t.T)
    k = tri.get_trifinder()(np.full(len(y), 1e-4), -np.asarray(y, float))
    return result.peak_order[k]

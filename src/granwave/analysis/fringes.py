"""Wave speed the way the report measured it: from the position of the fringe front in successive frames.

The front is the leading edge of the first visible fringe, the half-order
isochromatic (Paper G, Figs. 3 and 6: "position of the half order fringe as a
function of time"); its position along a direction in each frame, against the
frame's time, gives the speed by a least-squares line (Papers E and G plot the
front position against time; Paper I fits the least-squares line).  Works on
any frames with a fringe-order image (``photoelastic.camera.Frame``: ``time``,
``fringe_order`` with nan off the material, ``extent``), simulated or measured.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
from scipy import ndimage

from granwave.analysis.waves import SpeedFit, wave_speed

_EIGHT = np.ones((3, 3), bool)


def _pixel_centres(frame):
    """x, y (m) of every pixel centre of a frame, and its pixels per metre."""
    return _grid(frame.fringe_order.shape, tuple(map(float, frame.extent)))


@functools.lru_cache(maxsize=8)
def _grid(shape, extent):
    """The pixel grid of a frame (a camera's frames share theirs); read-only, as it is shared."""
    rows, cols = shape
    x0, x1, _, y1 = extent
    ppm = cols / (x1 - x0)
    x = x0 + (np.arange(cols) + 0.5) / ppm
    y = y1 - (np.arange(rows) + 0.5) / ppm
    grid = np.meshgrid(x, y)
    for g in grid:
        g.flags.writeable = False
    return grid, ppm


def _unit(direction) -> np.ndarray:
    u = np.asarray(direction, float)
    norm = np.hypot(*u)
    if u.shape != (2,) or not norm > 0:
        raise ValueError(f"direction = {direction!r}: give a non-zero 2D vector, e.g. (0, -1)")
    return u / norm


def _in_band(x, y, origin, u, band):
    """Pixels within ``band`` of the line through ``origin`` along the unit vector ``u``."""
    return np.abs((x - origin[0]) * u[1] - (y - origin[1]) * u[0]) <= band


class _Path:
    """A frame grid's travel along ``u`` from ``origin`` and its band mask, made once for frames that share the
    grid (a camera's do), not once a frame and an order."""

    def __init__(self, origin, u, band):
        self.origin, self.u, self.band = origin, u, band
        self._key = None

    def of(self, frame):
        (x, y), ppm = _pixel_centres(frame)
        if self._key is not x:
            self._key = x
            self.ppm = ppm
            self.travel = (x - self.origin[0]) * self.u[0] + (y - self.origin[1]) * self.u[1]
            self.strip = None if self.band is None else _in_band(x, y, self.origin, self.u, self.band)
        return self


def _front(fo, path, order, min_pixels) -> float:
    """:func:`front_position` on a frame's fringe orders ``fo``, over the lit pixels' bounding box only."""
    lit = fo >= order                                # nan (off the material) compares False
    if path.strip is not None:
        lit &= path.strip
    rows = np.flatnonzero(lit.any(axis=1))
    if rows.size == 0:
        return float("nan")
    cols = np.flatnonzero(lit.any(axis=0))
    box = np.s_[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]
    labels, n = ndimage.label(lit[box], structure=_EIGHT)
    big = np.bincount(labels.ravel(), minlength=n + 1) >= min_pixels
    big[0] = False                                   # label 0 is the background
    if not big.any():
        return float("nan")
    return float(np.max(path.travel[box], where=big[labels], initial=-np.inf))


def front_position(frame, direction=(0.0, -1.0), origin=(0.0, 0.0), order: float = 0.5,
                   min_pixels: int = 9, band: float | None = None) -> float:
    """Distance (m) along ``direction`` from ``origin`` of the front of the first visible fringe; nan if none.

    The front is the farthest pixel along the direction whose fringe order is at
    least ``order`` (0.5: the half-order isochromatic, Paper G; the first bright
    fringe of a dark field).  A pixel counts only inside an 8-connected patch of
    at least ``min_pixels`` such pixels (default 9, a 3 x 3 block's worth), so a
    lone noisy pixel or a speck ahead of the front does not move it.  ``band``:
    only pixels within that distance (m) of the line through ``origin`` along
    ``direction`` count, to follow the front along one path (a chain, a row).
    """
    return _front(frame.fringe_order, _Path(origin, _unit(direction), band).of(frame), order, min_pixels)


def fringe_front_speed(frames, direction=(0.0, -1.0), origin=None, order: float = 0.5, min_pixels: int = 9,
                       edge: float | None = None, window: tuple[float, float] | None = None,
                       band: float | None = None) -> SpeedFit:
    """Speed of the fringe front: least-squares line of front position vs frame time (Papers E, G, I).

    ``origin`` None: the material pixel farthest back along ``direction`` in the
    first frame (the near edge of the assembly), so positions are travel from
    there.  Frames with no front are skipped.  The line follows the first
    arrival only: it ends at the first saturated frame, where the front is within
    ``edge`` of the far edge of the material (its farthest pixel along the
    direction in that frame), since after that the fringes are reflections and
    fading pulses, not the front.  ``edge`` None: the largest inscribed radius of
    the material region, one disk radius for a disk assembly.  ``window`` = (near,
    far) keeps only the fronts that far (m) from ``origin`` (a stretch of the
    path, as Paper E read the chain's first four inches apart from the rest); the
    line ends at the first front past ``far``.  ``band``: follow the front along
    one path only (see :func:`front_position`).
    """
    return fringe_front_speeds(frames, [order], direction, origin, min_pixels, edge, window, band)[0]


def fringe_front_speeds(frames, orders, direction=(0.0, -1.0), origin=None, min_pixels: int = 9,
                        edge: float | None = None, window: tuple[float, float] | None = None,
                        band: float | None = None) -> list[SpeedFit]:
    """:func:`fringe_front_speed` at each of ``orders``, from one pass over the frames: the path, the material's
    far edge and its inscribed radius are found once a frame for all of them, and the frames are read until the
    last order's front has left."""
    frames = iter(frames)             # drawn lazily: the frames after the front has left are never made
    first = next(frames, None)
    if first is None:
        raise ValueError("fringe_front_speed: no frames")
    orders = [float(q) for q in orders]
    u = _unit(direction)
    if origin is None:
        (x, y), _ = _pixel_centres(first)
        s = np.where(np.isfinite(first.fringe_order), x * u[0] + y * u[1], np.inf)
        k = np.unravel_index(np.argmin(s), s.shape)
        origin = (x[k], y[k])
    path = _Path(origin, u, band)
    lo, hi = (-np.inf, np.inf) if window is None else window
    times, dist = [[] for _ in orders], [[] for _ in orders]
    live = list(range(len(orders)))
    seen, inscribed = None, 0.0
    for fr in itertools.chain([first], frames):
        p = path.of(fr)
        material = np.isfinite(fr.fringe_order)
        if p.strip is not None:            # the path ends where its strip leaves the material
            material &= p.strip
        end = np.max(p.travel, where=material, initial=-np.inf)
        if edge is None and (seen is None or not np.array_equal(material, seen)):
            # padded, so material cut by the image border counts as ending there
            seen, inscribed = material, ndimage.distance_transform_edt(np.pad(material, 1)).max()
        margin = inscribed / p.ppm if edge is None else edge
        for q in list(live):
            d = _front(fr.fringe_order, p, orders[q], min_pixels)
            if not np.isfinite(d):
                continue
            if d >= end - margin or d > hi:
                live.remove(q)
            elif d >= lo:
                times[q].append(fr.time)
                dist[q].append(d)
        if not live:
            break
    for d in dist:
        if len(d) < 2:
            raise ValueError(f"fringe_front_speed: the front was seen in {len(d)} frame(s) before it left the "
                             "window or the material; take frames closer together or widen the window")
    return [wave_speed(np.array(d), np.array(t)) for d, t in zip(dist, times)]

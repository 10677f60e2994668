"""Disks in a photograph: reading the image, its channels, and finding the disks (what PeGS and pepe do first).

Detection runs on the *particle* image (the disks under unpolarised light, or a
channel that shows their outlines), not on the fringes: Canny edges, then a
circular Hough transform over the given radius range (scikit-image), then each
circle refined to sub-pixel accuracy by a least-squares circle through its own
edge pixels.  Circles that overlap a stronger one by more than ``overlap`` of
their radius are dropped: real disks touch but do not overlap.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

CHANNELS = {"red": 0, "green": 1, "blue": 2}


@dataclass
class Disks:
    """Disks found in an image: centres (col, row) and radii in pixels, and each one's Hough score."""

    centres: np.ndarray
    radii: np.ndarray
    score: np.ndarray

    @property
    def n(self) -> int:
        return int(self.radii.size)


def channel(image: np.ndarray, which: str = "grey") -> np.ndarray:
    """One channel of an image as floats in [0, 1]: ``grey`` (the mean of R, G, B), ``red``, ``green`` or ``blue``;
    ``raw`` keeps every channel."""
    img = np.asarray(image)
    scale = 255.0 if img.dtype == np.uint8 else (65535.0 if img.dtype == np.uint16 else 1.0)
    img = img.astype(float) / scale
    if img.ndim == 2 or which == "raw":
        return img
    if which == "grey":
        return img[..., :3].mean(axis=2)
    if which not in CHANNELS:
        raise ValueError(f"channel {which!r}: use grey, red, green or blue")
    if img.shape[2] <= CHANNELS[which]:
        raise ValueError(f"channel {which!r}: the image has {img.shape[2]} channels")
    return img[..., CHANNELS[which]]


RAW_SUFFIXES = (".dng", ".cr2", ".nef", ".arw", ".raf", ".orf", ".rw2")   # camera raw, read through rawpy


def read_image(path: str | Path, which: str = "grey") -> np.ndarray:
    """A PNG, JPEG or TIFF photograph (colour or grey), or a camera raw file (``RAW_SUFFIXES``, through the
    optional rawpy, demosaiced by its default ``postprocess``), as one channel of floats in [0, 1]."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"image {str(path)!r} does not exist")
    if path.suffix.lower() in RAW_SUFFIXES:
        try:
            import rawpy
        except ImportError:
            raise ValueError(f"image {str(path)!r} is a camera raw file, which needs rawpy: pip install rawpy "
                             "(or pip install granwave[raw]), or convert it to TIFF") from None
        try:
            with rawpy.imread(str(path)) as raw:
                img = raw.postprocess()
        except (OSError, ValueError, rawpy.LibRawError) as exc:
            raise ValueError(f"image {str(path)!r} cannot be read as camera raw: {exc}") from None
        return channel(img, which)
    from skimage import io

    try:
        img = io.imread(path)
    except (OSError, ValueError) as exc:
        raise ValueError(f"image {str(path)!r} cannot be read as PNG, JPEG or TIFF: {exc}") from None
    return channel(img, which)


def detect_disks(image: np.ndarray, radius_px: tuple[float, float], sigma: float = 2.0, threshold: float = 0.4,
                 overlap: float = 0.1, max_disks: int = 10000) -> Disks:
    """Disks of radii within ``radius_px = (min, max)`` pixels in a particle image.

    ``threshold`` is the least Hough score (the fraction of a circle's rim found
    as edges) a disk must reach.  Raises ValueError with what to change when no
    disk is found.
    """
    from skimage.feature import canny
    from skimage.measure import CircleModel
    from skimage.transform import hough_circle, hough_circle_peaks

    img = np.asarray(image, float)
    lo, hi = (float(r) for r in radius_px)
    if not 2 <= lo <= hi:
        raise ValueError(f"radius range ({lo:g}, {hi:g}) px: give 2 <= min <= max, in pixels")
    if hi > 0.5 * min(img.shape):
        raise ValueError(f"radius range up to {hi:g} px does not fit a {img.shape[1]} x {img.shape[0]} image; "
                         "check the range or the pixel scale")
    if not np.ptp(img) > 0:
        raise ValueError("no disks found: the image is uniform (all black or all one grey); check the file and "
                         "the channel chosen for the particles")
    edges = canny(img, sigma=sigma)
    step = max(1.0, (hi - lo) / 40)
    radii = np.arange(lo, hi + 0.5 * step, step)
    acc = hough_circle(edges, radii)
    score, cx, cy, r = hough_circle_peaks(acc, radii, min_xdistance=max(1, int(lo / 2)),
                                          min_ydistance=max(1, int(lo / 2)), threshold=threshold,
                                          total_num_peaks=max_disks)
    keep: list[int] = []
    for k in np.argsort(-score):
        if all(np.hypot(cx[k] - cx[j], cy[k] - cy[j]) > r[k] + r[j] - overlap * min(r[k], r[j]) for j in keep):
            keep.append(int(k))
    if not keep:
        raise ValueError(f"no disks found with radii {lo:g}..{hi:g} px (Hough score >= {threshold:g}); check the "
                         "radius range, the particle channel, or lower the threshold")
    ey, ex = np.nonzero(edges)
    centres, rad = [], []
    for k in keep:
        near = np.abs(np.hypot(ex - cx[k], ey - cy[k]) - r[k]) < max(2.0, 1.5 * step)
        model = CircleModel.from_estimate(np.column_stack([ex[near], ey[near]]).astype(float)) \
            if near.sum() >= 8 else None
        if model:
            (x0, y0), r0 = model.center, model.radius
            if np.hypot(x0 - cx[k], y0 - cy[k]) < 2 * step + 2 and lo - step <= r0 <= hi + step:
                centres.append((x0, y0))
                rad.append(r0)
                continue
        centres.append((float(cx[k]), float(cy[k])))
        rad.append(float(r[k]))
    return Disks(np.array(centres, float), np.array(rad, float), score[keep])


def read_disks_csv(path: str | Path) -> Disks:
    """Disks from a CSV with columns ``x_px,y_px,r_px`` (column, row, radius in pixels), one disk a row."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"disk file {str(path)!r} does not exist")
    rows = []
    with path.open() as fh:
        head = fh.readline().strip().split(",")
        if [h.strip() for h in head] != ["x_px", "y_px", "r_px"]:
            raise ValueError(f"{path.name}, line 1: the header must be x_px,y_px,r_px (got {','.join(head)})")
        for line_no, line in enumerate(fh, start=2):
            if not line.strip():
                continue
            cells = line.strip().split(",")
            if len(cells) != 3:
                raise ValueError(f"{path.name}, line {line_no}: {len(cells)} values; give x_px,y_px,r_px")
            vals = []
            for name, cell in zip(head, cells):
                try:
                    vals.append(float(cell))
                except ValueError:
                    raise ValueError(f"{path.name}, line {line_no}, column {name.strip()}: {cell!r} is not a "
                                     "number") from None
            if not (np.isfinite(vals).all() and vals[2] > 0):
                raise ValueError(f"{path.name}, line {line_no}: give finite pixel positions and a radius > 0")
            rows.append(vals)
    if not rows:
        raise ValueError(f"{path.name}: no disks")
    a = np.array(rows)
    return Disks(a[:, :2], a[:, 2], np.ones(len(a)))

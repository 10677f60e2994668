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
from scipy import ndimage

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


def channel(image: np.ndarray, which: str = "grey", field: str = "channel") -> np.ndarray:
    """One channel of an image as floats in [0, 1]: ``grey`` (the mean of R, G, B), ``red``, ``green`` or ``blue``;
    ``raw`` keeps every channel.  A colour channel of a grey image (or of a colour file whose channels are all
    the same picture) is refused, naming ``field``."""
    img = np.asarray(image)
    scale = 255.0 if img.dtype == np.uint8 else (65535.0 if img.dtype == np.uint16 else 1.0)
    img = img.astype(float) / scale
    if which == "raw" or (img.ndim == 2 and which == "grey"):
        return img
    if which not in CHANNELS and which != "grey":
        raise ValueError(f"{field} {which!r}: use grey, red, green or blue")
    grey = img.ndim == 2 or img.shape[2] == 1 or (img.shape[2] >= 3 and np.array_equal(img[..., 0], img[..., 1])
                                                   and np.array_equal(img[..., 1], img[..., 2]))
    if which == "grey":
        return img[..., :3].mean(axis=2) if img.ndim == 3 else img
    if grey and np.ptp(img) > 0:           # (a uniform image is refused by detection, as uniform)
        raise ValueError(f"{field} {which}: the image is grey, it has no {which} channel; give {field} grey, "
                         "or a colour photograph (or the fringes as a second image, --fringes)")
    if img.shape[2] <= CHANNELS[which]:
        raise ValueError(f"{field} {which}: the image has {img.shape[2]} channels")
    return img[..., CHANNELS[which]]


RAW_SUFFIXES = (".dng", ".cr2", ".nef", ".arw", ".raf", ".orf", ".rw2")   # camera raw, read through rawpy


def read_image(path: str | Path, which: str = "grey", field: str = "channel") -> np.ndarray:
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
        return channel(img, which, field)
    from skimage import io

    try:
        img = io.imread(path)
    except Exception as exc:        # the decoders raise what they like on a broken file (struct.error, EOFError...)
        raise ValueError(f"image {str(path)!r} cannot be read as PNG, JPEG or TIFF: {exc}") from None
    return channel(img, which, field)


def detect_disks(image: np.ndarray, radius_px: tuple[float, float], sigma: float = 2.0, threshold: float = 0.3,
                 overlap: float = 0.1, max_disks: int = 10000, min_score: float = 0.35) -> Disks:
    """Disks of radii within ``radius_px = (min, max)`` pixels in a particle image, also where the image edge
    or a frame cuts them.

    A circular Hough transform (scikit-image) on Canny edges, on the image reduced
    so that the smallest disk is about 15 px (its accumulators stay small however
    wide the radius range), with centres allowed outside the image; candidates
    down to ``threshold`` (the fraction of a circle's rim found as edges) are
    kept if their inside is bright (the particle image's Otsu foreground over 85 %
    of the disk seen) -- which fringes crossing the rim, bright or many, do not
    change.  Circles that overlap a stronger one by more than ``overlap`` of their
    radius are dropped (real disks touch but do not overlap); each is refined to
    sub-pixel accuracy by a least-squares circle through its own full-resolution
    edge pixels.  Each disk's score is the fraction of its rim inside the image
    found as edges; below ``min_score`` it is dropped.  Raises ValueError naming
    --radius when no disk is found.
    """
    from skimage.feature import canny
    from skimage.filters import threshold_otsu
    from skimage.measure import CircleModel, ransac
    from skimage.transform import downscale_local_mean, hough_circle, hough_circle_peaks

    img = np.asarray(image, float)
    lo, hi = (float(r) for r in radius_px)
    if not 2 <= lo <= hi:
        raise ValueError(f"--radius {lo:g},{hi:g}: give the radius range in pixels, 2 <= min <= max")
    if hi > 0.5 * max(img.shape):
        raise ValueError(f"--radius {lo:g},{hi:g}: a disk of {hi:g} px does not fit a {img.shape[1]} x "
                         f"{img.shape[0]} image; give the radius range in pixels")
    if not np.ptp(img) > 0:
        raise ValueError("no disks found: the image is uniform (all black or all one grey); check the file and "
                         "the channel chosen for the particles")
    f = max(1, int(lo // 15))
    small = downscale_local_mean(img, (f, f)) if f > 1 else img
    edges_small = canny(small, sigma=max(1.0, sigma / f))
    radii = np.arange(np.floor(lo / f), np.ceil(hi / f) + 1).astype(int)
    acc = hough_circle(edges_small, radii, full_output=True)
    pad = int(radii.max())
    score, cx, cy, r = hough_circle_peaks(acc, radii, min_xdistance=max(1, int(lo / (2 * f))),
                                          min_ydistance=max(1, int(lo / (2 * f))), threshold=threshold,
                                          total_num_peaks=max_disks)
    cx, cy, r = (cx - pad + 0.5) * f - 0.5, (cy - pad + 0.5) * f - 0.5, r * f
    fg = img > threshold_otsu(img)
    rows, cols = img.shape
    edges = canny(img, sigma=sigma)
    ey, ex = np.nonzero(edges)

    def bright(x0, y0, rad):
        r0, r1 = max(0, int(y0 - rad)), min(rows, int(y0 + rad) + 1)
        c0, c1 = max(0, int(x0 - rad)), min(cols, int(x0 + rad) + 1)
        if r1 <= r0 or c1 <= c0:
            return 0.0
        yy, xx = np.mgrid[r0:r1, c0:c1]
        inside = np.hypot(xx - x0, yy - y0) < 0.85 * rad
        return float(fg[r0:r1, c0:c1][inside].mean()) if inside.sum() > 0.1 * np.pi * rad ** 2 else 0.0
    cand = [k for k in np.argsort(-score) if bright(cx[k], cy[k], r[k]) >= 0.85]
    rng = np.random.default_rng(0)
    step = float(f)
    found = []
    for k in cand:
        x0, y0, r0 = float(cx[k]), float(cy[k]), float(r[k])
        # RANSAC circle through the edge pixels about the coarse one: blind to a neighbour's rim, a frame's edge
        # or a fringe crossing the band; then the band narrowed about the fit
        for band in (3.0 * step + 1.0, 3.0, 1.5):
            near = np.abs(np.hypot(ex - x0, ey - y0) - r0) < band
            if near.sum() < 8:
                break
            pts = np.column_stack([ex[near], ey[near]]).astype(float)
            model, inl = ransac(pts, CircleModel, min_samples=3, residual_threshold=1.0, max_trials=200, rng=rng)
            if model is None or inl is None or inl.sum() < 8:
                break
            model = CircleModel.from_estimate(pts[inl])
            (x1, y1), r1 = model.center, model.radius
            if not (np.hypot(x1 - x0, y1 - y0) < 2 * step + 3 and lo - step <= r1 <= hi + step):
                break
            x0, y0, r0 = float(x1), float(y1), float(r1)
        found.append((rim_score(edges, x0, y0, r0), x0, y0, r0))
    # the overlap test on the refined circles: coarse ones err by a pixel or two, and touching disks would clash
    centres, rad, scores = [], [], []
    for sc, x0, y0, r0 in sorted(found, reverse=True):
        if sc < min_score:
            break
        if all(np.hypot(x0 - x1, y0 - y1) > r0 + r1 - overlap * min(r0, r1) for (x1, y1), r1 in zip(centres, rad)):
            centres.append((x0, y0))
            rad.append(r0)
            scores.append(sc)
    if not centres:
        raise ValueError(f"--radius {lo:g},{hi:g}: no disks found with radii in this range; measure a disk's "
                         "radius in pixels and give a range around it, or check the particle channel")
    return Disks(np.array(centres, float), np.array(rad, float), np.array(scores))


def rim_score(edges: np.ndarray, x0: float, y0: float, r: float, tol: float = 1.5) -> float:
    """The fraction of a circle's rim, where it lies inside the image, that has an edge pixel within ``tol`` px."""
    rows, cols = edges.shape
    a = np.linspace(0, 2 * np.pi, max(32, int(2 * np.pi * r)), endpoint=False)
    x, y = x0 + r * np.cos(a), y0 + r * np.sin(a)
    seen = (x >= 0) & (x <= cols - 1) & (y >= 0) & (y <= rows - 1)
    if not seen.any():
        return 0.0
    near = ndimage.binary_dilation(edges, iterations=int(np.ceil(tol)))
    return float(near[np.round(y[seen]).astype(int), np.round(x[seen]).astype(int)].mean())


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


@dataclass
class Wall:
    """A straight wall seen in a photograph: the segment ``p0`` -> ``p1`` (col, row px) and its unit normal
    (col, row) pointing into the packing."""

    p0: np.ndarray
    p1: np.ndarray
    normal: np.ndarray

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.p1 - self.p0)))

    def distance(self, points) -> np.ndarray:
        """Signed distance (px) of points from the wall's line, > 0 on the packing's side."""
        return (np.asarray(points, float) - self.p0) @ self.normal

    def along(self, points) -> np.ndarray:
        """Position (px) of the points' feet along the segment, from ``p0``."""
        return (np.asarray(points, float) - self.p0) @ ((self.p1 - self.p0) / self.length)


def covered(shape, disks: Disks, grow: float = 0.0) -> np.ndarray:
    """Pixels within ``grow`` px of a disk (boolean image of ``shape``)."""
    out = np.zeros(shape[:2], bool)
    for (cx, cy), r in zip(disks.centres, disks.radii):
        r0, r1 = max(0, int(cy - r - grow) - 1), min(shape[0], int(cy + r + grow) + 2)
        c0, c1 = max(0, int(cx - r - grow) - 1), min(shape[1], int(cx + r + grow) + 2)
        rows, cols = np.mgrid[r0:r1, c0:c1]
        out[r0:r1, c0:c1] |= np.hypot(cols - cx, rows - cy) <= r + grow
    return out


def detect_walls(image: np.ndarray, disks: Disks, sigma: float = 2.0, min_votes: float | None = None) -> list[Wall]:
    """The frame's straight edges (sides, floor, platen) that face the packing, from the particle image.

    Canny edges, then a straight-line Hough transform (scikit-image's
    ``hough_line``): a line collects the votes of all its edge pixels however often
    the disks that touch it break it, and a rim's arc or a fringe gives few.  A
    line is a wall when the disks' centres all lie on one side of it and one disk
    comes within half a radius of it; of parallel walls on the same side (a frame
    bar's two edges), the nearest the disks is kept.  ``min_votes`` (edge pixels on
    the line) defaults to three of the largest disk's radii.
    """
    from skimage.feature import canny
    from skimage.transform import hough_line, hough_line_peaks

    img = np.asarray(image, float)
    if disks.n == 0:
        return []
    rmax = float(disks.radii.max())
    votes = 3 * rmax if min_votes is None else float(min_votes)
    edges = canny(img, sigma=sigma)
    acc, thetas, rhos = hough_line(edges, theta=np.linspace(-np.pi / 2, np.pi / 2, 720, endpoint=False))
    _, peak_t, peak_r = hough_line_peaks(acc, thetas, rhos, min_distance=3, min_angle=3, threshold=votes,
                                         num_peaks=40)
    ey, ex = np.nonzero(edges)
    pts = np.column_stack([ex, ey]).astype(float)
    walls = []
    for th, rho in zip(peak_t, peak_r):
        n = np.array([np.cos(th), np.sin(th)])
        dist = disks.centres @ n - rho
        side = 1.0 if np.median(dist) > 0 else -1.0
        dist = side * dist
        if np.mean(dist > 0) < 0.95 or not np.any(dist - disks.radii < 0.5 * disks.radii):
            continue
        on = np.abs(pts @ n - rho) < 1.5
        along = pts[on] @ np.array([-n[1], n[0]])
        lo, hi = np.percentile(along, [1, 99])
        foot = rho * n
        tang = np.array([-n[1], n[0]])
        walls.append((float(np.median(dist)), Wall(foot + lo * tang, foot + hi * tang, side * n)))
    kept: list[Wall] = []
    for _, w in sorted(walls, key=lambda x: x[0]):
        if all(w.normal @ k.normal < np.cos(np.radians(10.0)) for k in kept):
            kept.append(w)
    return kept


def missed(image: np.ndarray, disks: Disks, walls: list[Wall] | None = None, min_area: float | None = None):
    """Bright regions of the particle image that no detected disk covers: what detection may have missed.

    The image less its background (a wide median), thresholded by Otsu's method;
    parts outside every disk (grown by 3 px) and beyond no wall, larger than
    ``min_area`` px (default a quarter of the smallest disk's area), are listed as
    (col, row, area px)."""
    from skimage.filters import threshold_otsu

    img = np.asarray(image, float)
    if disks.n == 0 or not np.ptp(img) > 0:
        return []
    rmin = float(disks.radii.min())
    fg = img > threshold_otsu(img)
    fg &= ~covered(img.shape, disks, grow=3.0)
    rows, cols = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    pts = np.stack([cols, rows], -1).reshape(-1, 2)
    for w in walls or []:
        fg &= (w.distance(pts) > 2.0).reshape(img.shape)
    fg = ndimage.binary_opening(fg, iterations=max(1, int(rmin / 8)))
    labels, n = ndimage.label(fg)
    area = np.pi * rmin ** 2 / 4 if min_area is None else float(min_area)
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        m = labels[sl] == k
        if m.sum() >= area:
            r, c = ndimage.center_of_mass(m)
            out.append((float(c + sl[1].start), float(r + sl[0].start), int(m.sum())))
    return out

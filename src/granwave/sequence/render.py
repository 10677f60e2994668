"""Frames drawn at a fixed field of view: of a DEM run (through the camera's model of each disk) or of any
stress field (a finite element model's, a closed form) -- so the fits can be tested on frames no DEM drew.

A stress field is turned into isochromatics pixel by pixel: sigma_1 - sigma_2 from the stress tensor
(``optics.principal_difference``), the fringe order N = h (sigma_1 - sigma_2) / f_sigma (Paper B eq. 9), then a
dark- or light-field intensity (``optics.intensity``); ``camera.photograph`` degrades it as a photograph (blur,
noise, uneven light).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave.assembly.core import Assembly
from granwave.photoelastic import camera, optics
from granwave.photoelastic import disk as pdisk
from granwave.sequence.layout import Placement


@dataclass(frozen=True)
class View:
    """A camera's field of view: ``rows`` x ``cols`` pixels placed by ``place``."""

    place: Placement
    rows: int
    cols: int

    @classmethod
    def around(cls, assembly: Assembly, px_per_m: float, margin_px: int = 6) -> "View":
        """The view that holds the assembly with ``margin_px`` pixels around it."""
        lo = (assembly.positions - assembly.radii[:, None]).min(axis=0)
        hi = (assembly.positions + assembly.radii[:, None]).max(axis=0)
        pad = margin_px / px_per_m
        cols = int(np.ceil((hi[0] - lo[0]) * px_per_m)) + 2 * margin_px
        rows = int(np.ceil((hi[1] - lo[1]) * px_per_m)) + 2 * margin_px
        return cls(Placement(px_per_m, lo[0] - pad, hi[1] + pad), rows, cols)

    def points(self) -> np.ndarray:
        """(rows * cols, 2) pixel centres in metres, row by row."""
        rr, cc = np.mgrid[0:self.rows, 0:self.cols]
        return self.place.to_m(np.column_stack([cc.ravel(), rr.ravel()]))

    def inside(self, centres, radii, shrink_px: float = 0.5) -> np.ndarray:
        """(rows, cols) index of the disk each pixel lies strictly inside (-1 outside every disk)."""
        p = self.points()
        out = np.full(p.shape[0], -1)
        for d, (c, r) in enumerate(zip(np.asarray(centres, float), np.asarray(radii, float))):
            out[np.hypot(*(p - c).T) < r - shrink_px / self.place.px_per_m] = d
        return out.reshape(self.rows, self.cols)


def fringe_of_stress(sxx, syy, sxy, thickness: float, fringe_value: float):
    """Fringe order of a plane stress field, N = h (sigma_1 - sigma_2) / f_sigma (Paper B eq. 9)."""
    return optics.fringe_order(optics.principal_difference(sxx, syy, sxy), fringe_value, thickness)


def stress_frame(view: View, stress, centres, radii, thickness: float, fringe_value: float, t: float = 0.0):
    """The frame of a stress field: ``stress(points (n, 2) m, disk index (n,)) -> (sxx, syy, sxy)`` (Pa) at the
    pixel centres strictly inside each disk; nan outside the disks (``camera.Frame``)."""
    owner = view.inside(centres, radii).ravel()
    n = np.full(owner.size, np.nan)
    on = owner >= 0
    if on.any():
        sxx, syy, sxy = stress(view.points()[on], owner[on])
        n[on] = fringe_of_stress(np.asarray(sxx), np.asarray(syy), np.asarray(sxy), thickness, fringe_value)
    x0, y0 = view.place.x0, view.place.y0
    ppm = view.place.px_per_m
    return camera.Frame(float(t), n.reshape(view.rows, view.cols), (x0, x0 + view.cols / ppm, y0 - view.rows / ppm, y0))


def field_frames(view: View, stress_at, times, centres, radii, thickness: float, fringe_value: float) -> list:
    """Fringe-order frames of a time-dependent field: ``stress_at(points (n, 2) m, t) -> (n, 3)`` (sxx, syy, sxy
    Pa) -- a finite element run's recovered stress, for one (:func:`stress_frame` at each of ``times``)."""
    def at(t):
        def stress(points, owner):
            s = np.asarray(stress_at(points, t))
            return s[:, 0], s[:, 1], s[:, 2]
        return stress
    return [stress_frame(view, at(t), centres, radii, thickness, fringe_value, t).fringe_order for t in times]


def point_force_stress(centres, radii, thickness: float, loads, youngs: float, poisson: float):
    """A stress callable (for :func:`stress_frame`) of disks under boundary point forces: per disk, the points and
    force vectors ``loads[d] = (pos (k, 2), fvec (k, 2))``, through ``disk.stress`` (Flamant sums), each disk
    accelerating under its net force."""
    def stress(points, owner):
        out = np.zeros((3, points.shape[0]))
        for d in np.unique(owner):
            pos, fvec = loads[d]
            if len(pos) == 0:
                continue
            sel = owner == d
            out[:, sel] = pdisk.stress(points[sel], centres[d], float(radii[d]), thickness, pos, fvec,
                                       regularize=(youngs, poisson), accelerating=True)
        return out
    return stress


@dataclass
class Snapshot:
    """A DEM result interpolated to given times, in the shape ``camera.disk_forces_at`` reads (its nearest
    sample is then the interpolated one): what the image fit draws, smooth in the parameters."""

    assembly: Assembly
    disk_time: np.ndarray
    disk_ids: np.ndarray
    disk_position: np.ndarray
    contact_time: np.ndarray
    contact_pairs: np.ndarray
    contact_normal: np.ndarray
    contact_tangential: np.ndarray
    wall_contact_pairs: np.ndarray
    wall_contact_normal: np.ndarray
    wall_contact_tangential: np.ndarray
    wall_contact_direction: np.ndarray
    loading: object


def snapshot(res, start: float, times, loading) -> Snapshot:
    """``res`` (run clock = frame clock - ``start``) at frame ``times``; ``loading`` on the frame clock."""
    t = np.asarray(times, float) - start

    def interp(tt, a):
        a = np.asarray(a, float)
        flat = a.reshape(a.shape[0], -1)
        out = np.column_stack([np.interp(t, tt, flat[:, j]) for j in range(flat.shape[1])]) if flat.shape[1] else \
            np.zeros((t.size, 0))
        return out.reshape((t.size,) + a.shape[1:])
    ct = res.contact_time
    dpos = interp(res.disk_time, res.disk_position) if res.disk_time.size else np.zeros((t.size, 0, 2))
    return Snapshot(res.assembly, np.asarray(times, float), res.disk_ids, dpos, np.asarray(times, float),
                    res.contact_pairs, interp(ct, res.contact_normal), interp(ct, res.contact_tangential),
                    res.wall_contact_pairs, interp(ct, res.wall_contact_normal),
                    interp(ct, res.wall_contact_tangential), interp(ct, res.wall_contact_direction), loading)


def dem_frames(snap: Snapshot, view: View, youngs: float, poisson: float) -> np.ndarray:
    """(frame, row, col) fringe orders of a DEM snapshot in the view (nan outside the disks): each disk the
    camera's elastostatic field of its contact forces, accelerating under their net force."""
    from granwave.photoelastic import kernels

    a = snap.assembly
    m = a.materials[a.material[0]]
    if m.fringe_value is None:
        raise ValueError(f"camera: material {m.name!r} has no fringe value; it is not birefringent")
    out = np.full((snap.contact_time.size, view.rows, view.cols), np.nan)
    h = float(a.thickness[0])
    for k, t in enumerate(snap.contact_time):
        centres, ptr, fpos, fvec = camera.disk_forces_at(snap, t)
        owner = np.repeat(np.arange(a.n), np.diff(ptr))
        breg = pdisk.hertz_widths(fvec, fpos, centres[owner], a.radii[owner], h, youngs, poisson)
        kernels.fringe_field(out[k], view.place.x0, view.place.y0, float(view.place.px_per_m), centres, a.radii, h,
                             m.fringe_value, ptr, fpos, fvec, breg)
    return out


def photographs(orders, times, view: View, field: str = "dark", noise: float = 0.0, blur_px: float = 0.0,
                illumination: float = 0.0, seed: int = 0):
    """Fringe-order frames as a colour camera records them (``camera.photograph``: red the particles, green the
    fringes), as (fringes, particles) stacks in [0, 1]."""
    x0, y0, ppm = view.place.x0, view.place.y0, view.place.px_per_m
    ext = (x0, x0 + view.cols / ppm, y0 - view.rows / ppm, y0)
    rgb = [camera.photograph(camera.Frame(float(t), n, ext), field, noise, blur_px, illumination, seed=seed + k)
           / 255.0 for k, (n, t) in enumerate(zip(orders, times))]
    return np.stack([c[..., 1] for c in rgb]), np.stack([c[..., 0] for c in rgb])

"""Isochromatic frames of a finite-element stress field, as the camera module's :class:`Frame`.

The recovered stress (``probes``) on a pixel grid gives the fringe order
N = h (sigma_1 - sigma_2) / f_sigma (Paper B, eq. 9) in each body; pixels
outside every body are NaN.  The frames then go through
``photoelastic.camera`` (``to_rgb``, ``photograph``, ``save_sequence``) like the
DEM's.
"""

from __future__ import annotations

import numpy as np

from granwave.elastodynamics import probes
from granwave.elastodynamics.integrate import Run
from granwave.photoelastic import optics
from granwave.photoelastic.camera import Frame


def frames(run: Run, times, extent=None, px_per_m: float = 4000.0, mirror: bool = False) -> list[Frame]:
    """Fringe-order frames at kept frame ``times`` over ``extent`` (x0, x1, y0, y1) m (default: every body);
    ``mirror``: the run is the half x >= 0 of a symmetric problem, drawn whole (reflected about x = 0)."""
    if not (np.isfinite(px_per_m) and px_per_m > 0):
        raise ValueError(f"px_per_m = {px_per_m!r}: give a positive resolution in pixels per m")
    m = run.model
    if extent is None:
        extent = (m.p[0].min(), m.p[0].max(), m.p[1].min(), m.p[1].max())
    x0, x1, y0, y1 = map(float, extent)
    if mirror:
        x0 = 0.0
    if not (x1 > x0 and y1 > y0):
        raise ValueError(f"extent = {extent!r}: give (x0, x1, y0, y1) with x1 > x0 and y1 > y0 in m")
    xs = np.arange(x0, x1, 1.0 / px_per_m) + 0.5 / px_per_m
    ys = np.arange(y1, y0, -1.0 / px_per_m) - 0.5 / px_per_m          # image rows top down
    gx, gy = np.meshgrid(xs, ys)
    q = np.stack([gx.ravel(), gy.ravel()], axis=1)
    inside = probes.inside(m, q)
    ops = probes.stress_operator(m, q[inside]) if inside.any() else None
    el, _ = probes.locate(m, q[inside]) if inside.any() else (np.zeros(0, int), None)
    h, fv = m.thickness[el], np.array([_fringe_value(run, b) for b in range(len(m.bodies))])[_body_of(m, el)]
    out = []
    for i in run.frame_index(times):
        n = np.full(q.shape[0], np.nan)
        if ops is not None:
            s = [op @ run.frame_u[i] for op in ops]
            n[inside] = optics.principal_difference(*s) * h / fv
        img = n.reshape(gx.shape)
        if mirror:
            img = np.hstack([img[:, ::-1], img])
        out.append(Frame(float(run.frame_times[i]), img, (-x1 if mirror else x0, x1, y0, y1)))
    return out


def _body_of(m, el: np.ndarray) -> np.ndarray:
    return np.searchsorted(m.first_element, el, side="right") - 1


def _fringe_value(run: Run, b: int) -> float:
    fv = run.model.bodies[b].material.fringe_value
    if fv is None:
        raise ValueError(f"material of body {run.model.bodies[b].name!r} is not birefringent (no fringe_value)")
    return fv

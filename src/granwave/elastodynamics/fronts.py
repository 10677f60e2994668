"""Wave fronts in a finite element run: arrival onsets, the head wave's angle, the depth of a shear front, and a
contact's impulse split by the windows of the waves arriving at it.

Shear waves (S, head) are told from P waves by the rotation duy/dx - dux/dy
(``probes.rotation_operator``), which a P wave does not carry: its first
arrival at a point between the direct P and S times is a head wave's, and its
outermost occurrence along a ray from a source is the S front.
"""

from __future__ import annotations

import numpy as np

from granwave.elastodynamics import probes
from granwave.elastodynamics.model import Model


def onset(t: np.ndarray, sig: np.ndarray, t0: float, t1: float, frac: float = 0.1) -> float:
    """When |sig| first reaches ``frac`` of its largest value in [t0, t1] s (linear between samples)."""
    w = (t >= t0) & (t <= t1)
    if w.sum() < 2:
        raise ValueError(f"onset: the window {t0:.4g} .. {t1:.4g} s holds fewer than two samples; widen it")
    a, tt = np.abs(sig[w]), t[w]
    level = frac * a.max()
    k = int(np.flatnonzero(a >= level)[0])
    return float(tt[0] if k == 0 else np.interp(level, a[k - 1:k + 1], tt[k - 1:k + 1]))


def plane_front(x, depth, t) -> tuple[float, float, float]:
    """A straight front t = a x + b z + c fitted to arrival times ``t`` (s) at points (x, depth z) m by least
    squares: (its speed along the surface 1/a, m/s; its angle with the surface, atan(a / b) rad; the RMS residual,
    s).  Each point's pick may lag the front by the same delay: c absorbs it."""
    x, z, t = (np.asarray(v, float).ravel() for v in (x, depth, t))
    A = np.column_stack([x, z, np.ones_like(x)])
    (a, b, c), *_ = np.linalg.lstsq(A, t, rcond=None)
    return float(1 / a), float(np.arctan2(a, b)), float(np.sqrt(np.mean((A @ [a, b, c] - t) ** 2)))


def head_wave(model: Model, times, u: np.ndarray, points, source, cp: float, cs: float, frac: float = 0.2,
              margin: float = 2e-6) -> dict:
    """The head (von Schmidt) wave of a source on a straight free surface: at each point below it the first
    arrival of rotation between the direct P (r / c_p) and the direct S (r / c_s - ``margin``) times, at ``frac``
    of its largest value there, and the straight front fitted through those picks (:func:`plane_front`).

    Its angle theta with the surface obeys sin theta = c_s / c_p: the S wave the P wave sheds as it runs along
    the surface (Paper H, section 4.1: the von Schmidt wave V2P1).  ``times`` (s) and ``u`` (len(times), dofs) the
    run's kept frames; ``points`` (n, 2) m below the surface y = source y.  Returns the picks, the angle (rad),
    the speed along the surface (m/s) and the RMS residual of the fit (s)."""
    t = np.asarray(times, float)
    q = np.atleast_2d(np.asarray(points, float))
    rel = q - np.asarray(source, float)
    r = np.hypot(*rel.T)
    rot = probes.rotation_operator(model, q) @ np.asarray(u).T          # (points, times)
    picks = np.array([onset(t, rot[i], r[i] / cp, r[i] / cs - margin, frac) for i in range(q.shape[0])])
    speed, angle, rms = plane_front(np.abs(rel[:, 0]), -rel[:, 1], picks)
    return {"picks": picks, "angle": angle, "speed": speed, "rms": rms}


def shear_front(model: Model, u: np.ndarray, origin, angles, reach: float, step: float, frac: float = 0.2) -> dict:
    """How far the S front has come from ``origin`` along rays at ``angles`` (rad from straight down, positive
    towards +x): the largest distance along each ray, up to ``reach`` m sampled every ``step`` m, where the
    rotation reaches ``frac`` of its largest value on that ray.  Points outside every body end the ray.  Returns
    the distance per ray and their mean (m)."""
    o = np.asarray(origin, float)
    s = np.arange(step, reach + step / 2, step)
    out = []
    for ang in np.atleast_1d(np.asarray(angles, float)):
        pts = o + s[:, None] * np.array([np.sin(ang), -np.cos(ang)])
        inside = probes.inside(model, pts)
        keep = np.flatnonzero(~inside)
        n = keep[0] if keep.size else s.size
        if n < 2:
            raise ValueError(f"shear_front: the ray at {np.degrees(ang):.4g} deg leaves the bodies at once; aim "
                             "it into a body")
        a = np.abs(probes.rotation_operator(model, pts[:n]) @ u)
        out.append(float(s[np.flatnonzero(a >= frac * a.max())[-1]]))
    return {"distance": np.array(out), "mean": float(np.mean(out))}


def impulse_windows(t: np.ndarray, force: np.ndarray, edges) -> np.ndarray:
    """The impulse (N s) of a force history in each window [edges[i], edges[i + 1]) s: the trapezoid rule on the
    samples, its running sum interpolated at the windows' ends."""
    e = np.asarray(edges, float)
    if e.size < 2 or np.any(np.diff(e) <= 0):
        raise ValueError(f"edges = {e.tolist()}: give at least two increasing times in s")
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (force[1:] + force[:-1]) * np.diff(t))])
    return np.diff(np.interp(e, t, cum))

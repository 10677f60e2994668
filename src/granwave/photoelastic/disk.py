"""Whole disks under boundary point forces, and the closed-form Brazil disk."""

from __future__ import annotations

import numpy as np

from granwave.photoelastic import contact, kernels


def forces_at_angles(radius: float, angles, normal, tangential=None, centre=(0.0, 0.0)):
    """Boundary points and force vectors on a disk from contact angles (radians, from +x) and loads (N).

    ``normal`` > 0 presses into the disk; ``tangential`` acts along the rim,
    counter-clockwise positive.
    """
    a = np.asarray(angles, float)
    fn = np.broadcast_to(np.asarray(normal, float), a.shape)
    ft = np.zeros_like(a) if tangential is None else np.broadcast_to(np.asarray(tangential, float), a.shape)
    u = np.stack([np.cos(a), np.sin(a)], axis=1)
    t = np.stack([-np.sin(a), np.cos(a)], axis=1)
    pos = np.asarray(centre, float) + radius * u
    return pos, -fn[:, None] * u + ft[:, None] * t


def balanced(angles, normal, tangential):
    """Complete a set of contact loads to equilibrium: the last normal load and the last two
    tangential loads are solved from force and moment balance (at least 3 contacts)."""
    a = np.asarray(angles, float)
    fn = np.array(normal, float)
    ft = np.array(tangential, float)
    if a.size < 3:
        raise ValueError("balanced: give at least three contacts")
    u = np.stack([np.cos(a), np.sin(a)], 1)
    t = np.stack([-np.sin(a), np.cos(a)], 1)
    fixed_n, fixed_t = fn.copy(), ft.copy()
    fixed_n[-1] = 0.0
    fixed_t[-2:] = 0.0
    rest = (-fixed_n[:, None] * u + fixed_t[:, None] * t).sum(axis=0)
    m = np.vstack([np.column_stack([-u[-1], t[-2], t[-1]]), [0.0, 1.0, 1.0]])
    fn[-1], ft[-2], ft[-1] = np.linalg.solve(m, np.concatenate([-rest, [-fixed_t.sum()]]))
    return fn, ft


def check_equilibrium(pos, fvec, centre, tol: float = 1e-6):
    """Refuse forces that are not in equilibrium (net force or moment above ``tol`` of their size)."""
    f = np.asarray(fvec, float)
    scale = np.abs(f).sum() + 1e-300
    net = f.sum(axis=0)
    r = np.asarray(pos, float) - centre
    moment = np.sum(r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]) / np.hypot(*r[0])
    if np.hypot(*net) > tol * scale or abs(moment) > tol * scale:
        raise ValueError(f"disk forces are not in equilibrium: net force ({net[0]:.3g}, {net[1]:.3g}) N, "
                         f"net moment / R {moment:.3g} N; a whole-disk solution needs balanced forces")


def stress(points, centre, radius: float, thickness: float, pos, fvec, regularize: tuple | None = None,
           accelerating: bool = False):
    """(sxx, syy, sxy) at ``points`` of a disk under boundary forces (superposed Flamant + isotropic term).

    ``regularize``: (E, nu) of the disk to round each point force over its Hertz
    half-length; None keeps exact point forces (singular at the load points).
    Forces that do not balance are refused unless ``accelerating``: the disk is
    then drawn accelerating rigidly under them, with its d'Alembert body force
    (``kernels`` docstring; the stress does not depend on the density).
    """
    pos = np.asarray(pos, float).reshape(-1, 2)
    fvec = np.asarray(fvec, float).reshape(-1, 2)
    if not accelerating:
        check_equilibrium(pos, fvec, np.asarray(centre, float))
    breg = np.zeros(pos.shape[0]) if regularize is None else hertz_widths(fvec, pos, centre, radius, thickness,
                                                                           *regularize)
    out = kernels.disk_stress(np.asarray(points, float).reshape(-1, 2), float(centre[0]), float(centre[1]),
                              radius, thickness, pos, fvec, breg)
    return out[:, 0], out[:, 1], out[:, 2]


def hertz_widths(fvec, pos, centre, radius, thickness, e, nu):
    """Hertz half-length b of each contact against an equal disk, from its normal load (``centre``, ``radius``:
    the disk's, or one per force)."""
    r = np.asarray(radius, float)
    u = (np.asarray(pos) - centre) / (r[:, None] if r.ndim else r)
    fn = np.maximum(-(np.asarray(fvec) * u).sum(axis=1), 0.0)
    d = contact.delta(r, r, e, nu, e, nu)
    return np.sqrt(2 * fn * d / (np.pi * thickness))


def brazil(x, y, load: float, radius: float, thickness: float):
    """Closed-form stresses of a disk in diametral compression by ``load`` at (0, +-R) (Frocht)."""
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    d = 2 * radius
    r1 = x ** 2 + (radius - y) ** 2
    r2 = x ** 2 + (radius + y) ** 2
    k = -2 * load / (np.pi * thickness)
    sxx = k * ((radius - y) * x ** 2 / r1 ** 2 + (radius + y) * x ** 2 / r2 ** 2 - 1 / d)
    syy = k * ((radius - y) ** 3 / r1 ** 2 + (radius + y) ** 3 / r2 ** 2 - 1 / d)
    sxy = -k * ((radius - y) ** 2 * x / r1 ** 2 - (radius + y) ** 2 * x / r2 ** 2)
    return sxx, syy, sxy

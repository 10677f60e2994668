"""The rim fringe order Paper G reads, against closed forms: Kirsch's concentration 3 on a dry hole under uniaxial
tension, and the pressure a water-filled hole takes under equal biaxial tension.

The plate's mesh and its rim reading (``solver.rim``) are the porous plates' own; the far field's exact tractions
are put on the half plate's outer edges, so the exact solution on the finite plate is the infinite plate's.
Statics: K u = f through the same assembly as the runs."""

import numpy as np
import pytest
from scipy.sparse.linalg import spsolve

from granwave.elastodynamics import loads
from granwave.photoelastic import optics
from granwave.porous import geometry as G
from granwave.porous import mesh as M
from granwave.porous import solver as S

A = 5e-3                     # hole radius
S0 = 1e6                     # far-field stress, Pa


def plate(saturated=False):
    """A 80 x 80 mm plate, one 10 mm hole at (0, -40 mm) in the column below the charge."""
    return G.Plate(width=80e-3, height=80e-3, zone_top=35e-3, zone_width=10.0001e-3, zone_depth=10.0001e-3,
                   holes=G.HoleArray("A", 20e-3, 2 * A), saturated=saturated)


def uniaxial(x, y):
    """Kirsch: sigma_0 along y, the hole at the origin (Cartesian components)."""
    r2 = x * x + y * y
    q = A * A / r2
    th = np.arctan2(y, x) - np.pi / 2                 # from the load's axis
    srr = S0 / 2 * (1 - q) + S0 / 2 * (1 - 4 * q + 3 * q * q) * np.cos(2 * th)
    stt = S0 / 2 * (1 + q) - S0 / 2 * (1 + 3 * q * q) * np.cos(2 * th)
    srt = -S0 / 2 * (1 + 2 * q - 3 * q * q) * np.sin(2 * th)
    return polar_to_xy(x, y, srr, stt, srt)


def water_pressure():
    """The filled hole under equal biaxial S0: uniform pressure p inside, sigma_rr = -p and sigma_tt = 2 S0 + p at
    the rim; p from the radial displacement's continuity, the plate in plane stress (u_r = a (s_tt - nu s_rr)/E)
    and the 2D fluid of bulk modulus K_w (tr eps = -p / K_w)."""
    mat = G.homalite_plate()
    E, nu = mat.youngs_modulus, mat.poisson_ratio
    return -2 * S0 / E / (1 / (2 * G.WATER_BULK_MODULUS) + (1 + nu) / E)


def biaxial(p):
    def field(x, y):
        b = (-p - S0) * A * A / (x * x + y * y)          # sigma_rr = S0 + b, sigma_tt = S0 - b
        return polar_to_xy(x, y, S0 + b, S0 - b, 0.0)
    return field


def polar_to_xy(x, y, srr, stt, srt):
    ph = np.arctan2(y, x)
    c, s = np.cos(ph), np.sin(ph)
    return (srr * c * c + stt * s * s - 2 * srt * s * c, srr * s * s + stt * c * c + 2 * srt * s * c,
            (srr - stt) * s * c + srt * (c * c - s * s))


def solve(pl, field, rim_size=None):
    """Rim reading (max sigma_1 - sigma_2 over the rim chords) and the rim elements' own largest value."""
    pm = M.build(pl, 2e-3, rim_size=rim_size)
    pmod = S.assemble(pm, pl)
    yc = pm.holes[0, 1]
    f = 0.0
    for edge, n in (("top", (0, 1)), ("bottom", (0, -1)), ("right", (1, 0))):
        def traction(x, y, n=n):
            sxx, syy, sxy = field(x, y - yc)
            return sxx * n[0] + sxy * n[1], sxy * n[0] + syy * n[1]
        f = f + loads.edge_traction(pmod.model, "plate", edge, traction, loads.Pulse()).vector
    free = pmod.supports.free.copy()
    free[2 * int(np.argmin(pm.p[0] ** 2 + pm.p[1] ** 2)) + 1] = False      # the rigid drift along y
    k = pmod.model.K.tocsr()[free][:, free]
    u = np.zeros(free.size)
    u[free] = spsolve(k.tocsc(), f[free])
    on_rim = np.abs(np.hypot(pm.p[0], pm.p[1] - yc) - A) < 1e-3 * A
    el = on_rim[pm.t].any(axis=0) & ~pm.fluid
    element = optics.principal_difference(*pmod.stress(u))[el].max()
    return np.abs(S.rim(pmod).op @ u), element, pm.rim_size


def test_rim_peak_converges_to_kirsch_and_the_default_rim_is_within_one_percent():
    pl = plate()
    err = {}
    for label, size in (("a/5", A / 5), ("a/10", A / 10), ("default", None)):
        rim, element, used = solve(pl, uniaxial, size)
        err[label] = rim.max() / (3 * S0) - 1
    assert used == pytest.approx(A / 20)                       # the default is a/20
    assert abs(err["default"]) < 0.01
    assert abs(err["a/5"]) > 2 * abs(err["a/10"]) and abs(err["a/10"]) > abs(err["default"])
    # the rim elements' own (centroid) stress lags the rim's: further off at the same mesh
    assert abs(element / (3 * S0) - 1) > 1.5 * abs(err["default"])


def test_water_filled_rim_carries_the_closed_form_pressure():
    p = water_pressure()
    assert -0.9 * S0 < p < -0.7 * S0                           # the water takes most of the load: 2 (S0 + p) << 2 S0
    # the field is the same all round the rim: its mean is the closed form's, its peak within the chords' scatter
    for pl, exact in ((plate(saturated=True), 2 * (S0 + p)), (plate(), 2 * S0)):
        rim, _, _ = solve(pl, biaxial(p if pl.saturated else 0.0))
        assert rim.mean() == pytest.approx(exact, rel=0.01)
        assert rim.max() == pytest.approx(exact, rel=0.025)

"""Marble chains in the DEM (Paper I): materials, calibration to a speed, the repeated-loading scenario."""

import numpy as np
import pytest

from granwave.dem import dynamic_stiffness
from granwave.rock import calcite, gauges, marble


def isotropic(e, nu):
    lam, mu = e * nu / ((1 + nu) * (1 - 2 * nu)), e / (2 * (1 + nu))
    c = np.zeros((6, 6))
    c[:3, :3] = lam
    c[np.arange(3), np.arange(3)] += 2 * mu
    c[np.arange(3, 6), np.arange(3, 6)] = mu
    return c


def test_hill_average_of_an_isotropic_crystal_is_itself():
    assert calcite.hill_average(isotropic(70e9, 0.28)) == pytest.approx((70e9, 0.28), rel=1e-12)


def test_hill_average_of_a_cubic_crystal():
    # copper: K = (C11 + 2 C12) / 3; G_V = (C11 - C12 + 3 C44) / 5; G_R = 5 (C11 - C12) C44 / (4 C44 + 3 (C11 - C12))
    c11, c12, c44 = 168.4e9, 121.4e9, 75.4e9
    c = np.zeros((6, 6))
    c[:3, :3] = c12
    c[np.arange(3), np.arange(3)] = c11
    c[np.arange(3, 6), np.arange(3, 6)] = c44
    k = (c11 + 2 * c12) / 3
    g = ((c11 - c12 + 3 * c44) / 5 + 5 * (c11 - c12) * c44 / (4 * c44 + 3 * (c11 - c12))) / 2
    assert calcite.hill_average(c) == pytest.approx((9 * k * g / (3 * k + g), (3 * k - 2 * g) / (2 * (3 * k + g))))


VOIGT = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]


def rotate_voigt(c, angle):
    """The 6x6 stiffness rotated about z (through the 4th-order tensor, engineering shear strains)."""
    t = np.zeros((3, 3, 3, 3))
    for i, (a, b) in enumerate(VOIGT):
        for j, (p, q) in enumerate(VOIGT):
            for x, y in {(a, b), (b, a)}:
                for u, v in {(p, q), (q, p)}:
                    t[x, y, u, v] = c[i, j]
    r = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    t = np.einsum("ai,bj,ck,dl,ijkl->abcd", r, r, r, r, t)
    return np.array([[t[a, b, p, q] for p, q in VOIGT] for a, b in VOIGT])


def test_trigonal_stiffness_has_the_three_fold_axis():
    c = calcite.trigonal_stiffness(**{k: v * 1e9 for k, v in calcite.CALCITE_CIJ.items()})
    assert rotate_voigt(c, 2 * np.pi / 3) == pytest.approx(c, abs=1e-6 * np.abs(c).max())


def test_calcite_aggregate_lies_between_its_bounds():
    c = calcite.trigonal_stiffness(**{k: v * 1e9 for k, v in calcite.CALCITE_CIJ.items()})
    assert np.all(np.linalg.eigvalsh(c) > 0)                 # a stable crystal: the C14 signs are right
    e, nu = calcite.hill_average(c)
    assert 60e9 < e < 100e9 and 0.25 < nu < 0.35
    assert (e, nu) == pytest.approx((marble.CALCITE.youngs_modulus, marble.CALCITE.poisson_ratio))


def test_alpha_is_eq_2_10_inverted():
    kn = 3e7
    e = marble.CALCITE.youngs_modulus
    assert dynamic_stiffness(e, e, marble.THICKNESS, marble.alpha_of(kn)) == pytest.approx(kn)


def test_gauge_record_of_the_dem_follows_the_contact_force():
    kn = marble.long_wave_stiffness(1210.0)
    res = marble.simulate(kn, 800.0)
    rec = marble.gauge_record(res, [0, 3])
    f = res.history(3, 4)
    k = int(np.argmax(f))
    # the gauge strain at the force peak is the Hertz gauge strain of that load
    from granwave.rock import hertz_gauge
    assert rec.strain[k, 1] == pytest.approx(hertz_gauge.gauge_strain(f[k], 7e-3, marble.CALCITE, marble.RADIUS,
                                                                      marble.THICKNESS), rel=1e-9)
    assert rec.positions == pytest.approx([0.0, 3 * marble.DIAMETER])


def test_calibration_to_marble_a():
    kn, cn, cal = marble.calibrate_chain(1210.0, 0.75)
    assert cal.speed == pytest.approx(1210.0, rel=2e-3)
    assert cal.drop == pytest.approx(0.75, rel=2e-3)
    speed, drop = marble.chain_measure(kn, cn)
    assert speed == pytest.approx(1210.0, rel=2e-3)
    # the fitted chain's long-wave speed D sqrt(K/m) is of the order of the measured one
    assert 0.8 < np.sqrt(kn / marble.long_wave_stiffness(1.0)) / 1210.0 < 1.2


def test_repeated_loading_scenario_follows_the_law():
    law = marble.CompactionLaw(k0=marble.long_wave_stiffness(1080.0), a=0.8, kc=0.5, damping=800.0)
    assert law.stiffness(0) == pytest.approx(law.k0)
    assert law.stiffness(50) == pytest.approx(law.k0 * 1.8)
    s = marble.repeated_loading(law, loadings=3)
    assert np.all(np.diff(s) > 0)                            # stiffer contacts, faster waves
    assert s[3] / s[0] == pytest.approx(np.sqrt(float(law.stiffness(3) / law.k0)), rel=0.08)
    rec = marble.gauge_record(marble.simulate(float(law.stiffness(1)), 800.0))
    assert gauges.analyse(rec).speed == pytest.approx(s[1], rel=1e-9)

"""Paper H: dynamic contact size (eqs. 1-2), the plane-wave edge displacement, and the Rayleigh speed."""

import numpy as np
import pytest

from granwave.materials import HOMALITE_100, Material
from granwave.rock import contact_size as cs

R = 76.2e-3


@pytest.mark.parametrize("r2", [R, 2 * R, 0.5 * R])
def test_half_length_is_the_intersection_of_the_two_circles(r2):
    u = 2e-4
    a = float(cs.half_length(u, R, r2))
    x0 = R * float(cs.eps(u, R, r2))
    assert x0 ** 2 + a ** 2 == pytest.approx((R + u) ** 2, rel=1e-12)
    assert (x0 - R - r2) ** 2 + a ** 2 == pytest.approx(r2 ** 2, rel=1e-12)


def test_half_plane_and_the_one_over_root_two_ratio():
    u = 1e-6
    assert float(cs.half_length(u, R)) == pytest.approx(np.sqrt(2 * R * u + u * u), rel=1e-9)
    assert float(cs.half_length(u, R, R) / cs.half_length(u, R)) == pytest.approx(1 / np.sqrt(2), rel=1e-3)
    assert float(cs.half_length(0.0, R, R)) == 0.0


def test_edge_displacement_obeys_the_plane_wave_relation():
    sigma, lam, rho, c1 = 1e6, 12.5e-3, 1200.0, 2120.0
    t = np.linspace(0, lam / c1, 2001)
    u = cs.edge_displacement(t, sigma, lam, rho, c1)
    v = np.gradient(u, t)
    expect = sigma * np.sin(np.pi * t / (lam / c1)) / (rho * c1)
    assert v[5:-5] == pytest.approx(expect[5:-5], abs=1e-4 * expect.max())
    assert float(cs.edge_displacement(1.0, sigma, lam, rho, c1)) == pytest.approx(u[-1])   # it stays


def test_rayleigh_poisson_solid():
    # nu = 1/4 in plane strain: c1/c2 = sqrt(3), c_R/c2 = sqrt(2 - 2/sqrt(3)) = 0.9194
    assert cs.rayleigh_ratio(np.sqrt(3.0), 1.0) == pytest.approx(np.sqrt(2 - 2 / np.sqrt(3)), rel=1e-10)


@pytest.mark.parametrize("nu", [0.0, 0.2, 0.35, 0.45])
def test_rayleigh_against_the_cubic(nu):
    k2 = (1 - 2 * nu) / (2 * (1 - nu))                 # (c2/c1)^2, plane strain
    roots = np.roots([1, -8, 24 - 16 * k2, -16 * (1 - k2)])
    eta = min(r.real for r in roots if abs(r.imag) < 1e-12 and 0 < r.real < 1)
    assert cs.rayleigh_ratio(1 / np.sqrt(k2), 1.0) == pytest.approx(np.sqrt(eta), rel=1e-10)


def test_homalite_rayleigh_speed_is_about_1100_not_110():
    c_r = cs.rayleigh_speed(HOMALITE_100)
    c1, c2 = HOMALITE_100.plate_wave_speeds()
    assert 0.9 * c2 < c_r < c2
    assert 1050 < c_r < 1150
    soft = Material("x", 1e9, 0.3, 1000.0)
    assert cs.rayleigh_speed(soft) < cs.rayleigh_speed(Material("y", 4e9, 0.3, 1000.0))


def test_paper_h_inputs():
    hp = cs.contact_bounds(30, 12.5e-3, HOMALITE_100, 6.35e-3, R, np.inf, c1=2120.0)
    dd = cs.contact_bounds(30, 12.5e-3, HOMALITE_100, 6.35e-3, R, R, c1=2120.0)
    assert hp["contact_time"] == pytest.approx(2 * 12.5e-3 / 2120.0)
    assert hp["peak_stress"] == pytest.approx(30 * 21.9e3 / (6.35e-3 * 0.65))
    assert dd["a_over_R"] / hp["a_over_R"] == pytest.approx(1 / np.sqrt(2), rel=0.01)
    u = cs.displacement_for(0.007, R)
    assert float(cs.half_length(u, R)) / R == pytest.approx(0.007, rel=1e-9)


def test_bad_radii_and_speeds():
    with pytest.raises(ValueError, match="radii"):
        cs.half_length(1e-6, -R)
    with pytest.raises(ValueError, match="0 < c2 < c1"):
        cs.rayleigh_ratio(1000.0, 1200.0)

"""Gauge strain of the Hertz contact (Paper I eqs. 1-4): Flamant far field, load round trips, conditioning, Fig. 5."""

import numpy as np
import pytest
from scipy import integrate

from granwave.rock import hertz_gauge as hg
from granwave.rock.marble import CALCITE, RADIUS, THICKNESS

M = CALCITE


def test_far_field_is_the_flamant_line_load():
    load, z = 2000.0, 7e-3
    eps = hg.gauge_strain(load, z, M, RADIUS, THICKNESS)
    # on the axis far from a narrow contact: sigma_zz = -2 (P/h) / (pi z), sigma_xx -> 0
    assert eps == pytest.approx(-2 * load / (np.pi * z * THICKNESS * M.youngs_modulus), rel=2e-3)


def test_surface_strain_under_the_contact():
    b = 1e-3
    # at z -> 0 on the axis sigma_zz = sigma_xx = -p0, so eps = -p0 (1 - nu) / E
    p0 = b / hg.chain_delta(M, RADIUS)
    assert float(hg.strain(1e-9, b, M, RADIUS)) == pytest.approx(-p0 * (1 - M.poisson_ratio) / M.youngs_modulus,
                                                                  rel=1e-5)


@pytest.mark.parametrize("z", [7e-3, 1e-3, 1e-4, 2e-5])
def test_load_strain_load_round_trip(z):
    for load in (50.0, 3000.0, 40000.0):
        inv = hg.invert(hg.gauge_strain(load, z, M, RADIUS, THICKNESS), z, M, RADIUS, THICKNESS)
        assert inv.load == pytest.approx(load, rel=1e-8)
        assert 1.0 - 1e-3 < inv.condition < 2.2


def test_condition_number_limits():
    load = 3000.0
    b = hg.half_width_of(load, M, RADIUS, THICKNESS)
    far = hg.invert(hg.gauge_strain(load, 7e-3, M, RADIUS, THICKNESS), 7e-3, M, RADIUS, THICKNESS)
    inside = hg.invert(hg.gauge_strain(load, 1e-3 * b, M, RADIUS, THICKNESS), 1e-3 * b, M, RADIUS, THICKNESS)
    assert far.condition == pytest.approx(1.0, abs=0.01)          # eps ~ F: relative errors pass through
    assert inside.condition == pytest.approx(2.0, abs=0.01)       # eps ~ b ~ sqrt(F): they double
    assert far.position_sensitivity == pytest.approx(1.0, abs=0.01)


def test_peak_height_against_a_grid():
    b = 0.8e-3
    z = np.linspace(1e-6, 4 * b, 20001)
    brute = z[np.argmax(np.abs(hg.strain(z, b, M, RADIUS)))]
    assert hg.peak_height(b, M, RADIUS) == pytest.approx(brute, rel=1e-3)
    assert 0.2 < brute / b < 0.5


def test_averaging_error_against_quadrature():
    b, z, L = 0.3e-3, 2e-3, 1.5e-3
    mean = integrate.dblquad(lambda zz, x: float(hg.strain(zz, b, M, RADIUS, x=x)), -L / 2, L / 2,
                             z - L / 2, z + L / 2, epsabs=0, epsrel=1e-8)[0] / L ** 2
    exact = mean / float(hg.strain(z, b, M, RADIUS)) - 1
    assert hg.averaging_error(z, L, b, M, RADIUS) == pytest.approx(exact, rel=1e-3)


def test_averaging_error_grows_with_size_and_near_the_contact():
    b = 0.3e-3
    e = [abs(hg.averaging_error(7e-3, L, b, M, RADIUS)) for L in (1e-3, 2e-3, 4e-3)]
    assert e[0] < e[1] < e[2]
    assert abs(hg.averaging_error(2e-3, 1e-3, b, M, RADIUS)) > 5 * e[0]
    # far field: the error depends on L / z only
    assert hg.averaging_error(7e-3, 2e-3, 1e-5, M, RADIUS) == pytest.approx(
        hg.averaging_error(14e-3, 4e-3, 1e-5, M, RADIUS), rel=1e-3)


def test_two_percent_implies_a_three_millimetre_gauge_at_seven_millimetres():
    b = hg.half_width_of(5000.0, M, RADIUS, THICKNESS)
    L = hg.length_for_error(0.02, 7e-3, b, M, RADIUS)
    assert abs(hg.averaging_error(7e-3, L, b, M, RADIUS)) == pytest.approx(0.02, rel=1e-6)
    assert 2.5e-3 < L < 3.3e-3


def test_ill_posed_flag_near_the_strain_peak_only():
    load = 5000.0
    ok = hg.invert(hg.gauge_strain(load, 7e-3, M, RADIUS, THICKNESS), 7e-3, M, RADIUS, THICKNESS, gauge_length=1.5e-3)
    assert not ok.ill_posed
    b = hg.half_width_of(load, M, RADIUS, THICKNESS)
    z = hg.peak_height(b, M, RADIUS)
    near = hg.invert(hg.gauge_strain(load, z, M, RADIUS, THICKNESS), z, M, RADIUS, THICKNESS, gauge_length=1.5 * z)
    assert near.ill_posed
    assert near.peak_height == pytest.approx(z, rel=1e-6)


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="z = -0.001"):
        hg.invert(1e-4, -1e-3, M, RADIUS, THICKNESS)
    with pytest.raises(ValueError, match="gauge length"):
        hg.averaging_error(1e-3, 3e-3, 1e-4, M, RADIUS)
    with pytest.raises(ValueError, match="strain unit"):
        hg.invert(0.5, 7e-3, M, RADIUS, THICKNESS)              # 0.5 strain: microstrain given as strain?


def test_chain_delta_and_half_width_are_the_closed_forms_of_two_equal_cylinders():
    """Delta of two equal disks is 2 R (1 - nu^2) / E (Paper I after eq. 3); the Hertz half-width is Johnson's
    (Contact Mechanics, 4.2): b = sqrt(4 P R* / (pi E*)), P = F / h, R* = R / 2, 1 / E* = 2 (1 - nu^2) / E."""
    E, nu = M.youngs_modulus, M.poisson_ratio
    assert hg.chain_delta(M, RADIUS) == pytest.approx(2 * RADIUS * (1 - nu ** 2) / E, rel=1e-12)
    r_star, e_star = RADIUS / 2, E / (2 * (1 - nu ** 2))
    for load in (10.0, 1e3, 2e4):
        johnson = np.sqrt(4 * (load / THICKNESS) * r_star / (np.pi * e_star))
        assert hg.half_width_of(load, M, RADIUS, THICKNESS) == pytest.approx(johnson, rel=1e-12)

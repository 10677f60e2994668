"""The DEM laws fitted to contact histories: recovered from a different model's data (two masses on a spring)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granwave.elastodynamics import chain
from granwave.elastodynamics.loads import Pulse


def two_masses(k, c, power=1.0, mass=3.86e-3, peak=1000.0):
    """Two rigid disks, a force pulse on the first, a contact F = k delta^power + c delta' (pushing only)."""
    pulse = Pulse("triangular", 60e-6)

    def rhs(t, y):
        x1, x2, v1, v2 = y
        d, dd = x1 - x2, v1 - v2
        f = max(k * max(d, 0.0) ** power + c * dd, 0.0) if d > 0 else 0.0
        return [v1, v2, (peak * pulse(t) - f) / mass, f / mass]

    t = np.linspace(0, 120e-6, 2401)
    y = solve_ivp(rhs, (0, t[-1]), [0, 0, 0, 0], t_eval=t, rtol=1e-10, atol=1e-16, max_step=1e-7).y
    d = y[0] - y[1]
    f = np.where(d > 0, np.maximum(k * np.maximum(d, 0) ** power + c * (y[2] - y[3]), 0), 0)
    return t, f, d


def test_linear_fit_recovers_stiffness_and_damping():
    t, f, d = two_masses(6.4e6, 32.0)
    fit = chain.fit_linear(t, f, d)
    assert fit.stiffness == pytest.approx(6.4e6, rel=0.01)
    assert fit.damping == pytest.approx(32.0, rel=0.05)
    assert fit.rms < 0.01 * fit.peak


def test_hertz_fit_recovers_its_stiffness():
    t, f, d = two_masses(7e8, 0.0, power=1.5)
    fit = chain.fit_hertz(t, f, d)
    assert fit.stiffness == pytest.approx(7e8, rel=0.01)
    assert chain.fit_linear(t, f, d).rms > 3 * fit.rms         # the linear law fits a Hertz contact worse


def test_contact_duration_and_refusals():
    t = np.linspace(0, 10, 101)
    f = np.where((t > 2) & (t < 6), 1.0, 0.0)
    assert chain.contact_duration(t, f) == pytest.approx(3.8)
    with pytest.raises(ValueError, match="force"):
        chain.fit_linear(t, 0 * t, t)

"""Pulses and loads against their closed forms: impulses, resultants, a borehole's pressure."""

import numpy as np
import pytest
from scipy.integrate import quad

from granwave.elastodynamics import bodies, loads, model
from granwave.materials import HOMALITE_100 as H


@pytest.mark.parametrize("shape, impulse", [("sin2", 0.5), ("half-sine", 2 / np.pi), ("triangular", 0.5)])
def test_pulse_impulses(shape, impulse):
    p = loads.Pulse(shape, 6e-6)
    assert quad(p, 0, 6e-6, points=[3e-6], limit=200)[0] / 6e-6 == pytest.approx(impulse, rel=1e-6)
    assert p(-1e-9) == p(6e-6 + 1e-9) == 0.0


def test_table_pulse_and_refusals():
    p = loads.Pulse("table", table=([0.0, 1e-6, 3e-6], [0.0, 2.0, 0.0]))
    assert p(0.5e-6) == pytest.approx(1.0) and p(4e-6) == 0.0 and p.length == 3e-6
    with pytest.raises(ValueError, match="pulse.shape"):
        loads.Pulse("square")
    with pytest.raises(ValueError, match="pulse.duration"):
        loads.Pulse("sin2", -1.0)


def test_patch_resultant_and_borehole_pressure():
    d = bodies.disk("d", (0, 0), 10e-3, H, 6.35e-3, 1e-3, hole_radius=2e-3)
    m = model.assemble([d])
    f = loads.edge_patch(m, "d", (0, 10e-3), 3e-3, 500.0, loads.Pulse()).vector.reshape(-1, 2)
    assert f.sum(axis=0) == pytest.approx([0.0, -500.0], abs=0.5)          # down, into the disk, 500 N
    g = loads.borehole(m, "d", 1e6, loads.Pulse()).vector.reshape(-1, 2)
    assert np.abs(g.sum(axis=0)).max() < 1e-6 * np.abs(g).sum()             # a pressure has no resultant
    # sum of f . x = p h (closed integral of n . x over the wall) = 2 p h (the hole polygon's area)
    pairs = m.edge("d", "hole")
    a, b = m.p[:, pairs[0]], m.p[:, pairs[1]]
    area = 0.5 * abs(np.sum(a[0] * b[1] - b[0] * a[1]))
    assert np.sum(g * m.p.T) == pytest.approx(2 * 1e6 * 6.35e-3 * area, rel=1e-9)
    assert area == pytest.approx(np.pi * 2e-3 ** 2, rel=0.05)

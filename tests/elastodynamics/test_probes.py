"""Point stresses: the recovered field of a uniform stress is that stress everywhere, rims and corners included."""

import numpy as np
import pytest
from scipy.sparse.linalg import spsolve

from granwave.elastodynamics import bodies, boundaries, loads, model, probes
from granwave.materials import HOMALITE_100 as H


def test_uniform_tension_is_recovered_exactly_at_inner_edge_and_corner_points():
    k = bodies.block("b", (0, 0), 20e-3, 10e-3, H, 6.35e-3, 2e-3)
    m = model.assemble([k])
    sup = boundaries.supports(m, rollers=[("b", "left"), ("b", "bottom")])
    f = loads.edge_traction(m, "b", "right", (5e6, 0.0), loads.Pulse()).vector
    f += loads.edge_traction(m, "b", "top", (0.0, -2e6), loads.Pulse()).vector
    free = np.flatnonzero(sup.free)
    u = np.zeros(m.n_dofs)
    u[free] = spsolve(m.K.tocsc()[free][:, free], f[free])
    pts = [[7e-3, 3e-3], [20e-3, 5e-3], [0.0, 0.0], [20e-3, 10e-3]]
    s = np.stack([op @ u for op in probes.stress_operator(m, pts)], axis=-1)
    assert s == pytest.approx(np.tile([5e6, -2e6, 0.0], (4, 1)), abs=1e-3 * 5e6)
    ux, uy = (op @ u for op in probes.displacement_operator(m, [[20e-3, 10e-3]]))
    e = H.youngs_modulus
    assert ux[0] == pytest.approx(20e-3 * (5e6 + H.poisson_ratio * 2e6) / e, rel=1e-6)    # plane stress Hooke
    assert uy[0] == pytest.approx(-10e-3 * (2e6 + H.poisson_ratio * 5e6) / e, rel=1e-6)


def test_a_point_outside_every_body_is_refused():
    m = model.assemble([bodies.disk("d", (0, 0), 5e-3, H, 6.35e-3, 1e-3)])
    assert probes.inside(m, [[0, 4.99e-3], [0, 5.2e-3]]).tolist() == [True, False]
    with pytest.raises(ValueError, match="outside every body"):
        probes.locate(m, [[6e-3, 0.0]])


def test_dashpots_absorb_a_plane_p_wave_at_normal_incidence():
    """A column on rollers (a plane wave), loaded on its top, with Lysmer-Kuhlemeyer dashpots at its foot: the
    pulse leaves through them (they are exact at normal incidence); without them it would stay."""
    from granwave.elastodynamics import integrate

    k = bodies.block("col", (0, -60e-3), 4e-3, 60e-3, H, 6.35e-3, 1e-3)
    m = model.assemble([k])
    sup = boundaries.supports(m, rollers=[("col", "left"), ("col", "right")], dashpots=[("col", "bottom")])
    ld = loads.edge_traction(m, "col", "top", (0.0, -1e6), loads.Pulse("sin2", 5e-6))
    run = integrate.march(m, sup, [ld], 60e-3 / H.plate_wave_speeds()[0] + 15e-6, every=10)
    e = run.energy
    assert e["total"][-1] < 0.01 * e["work"][-1]
    assert e["dashpots"][-1] == pytest.approx(e["work"][-1], rel=0.01)

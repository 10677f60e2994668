"""Validation of the porous-plate solver (granwave.porous): wave speeds, Lamb's problem, convergence, energy, dt."""

import numpy as np
import pytest
from scipy.optimize import brentq

from granwave.analysis.waves import arrival_time, wave_speed
from granwave.elastodynamics import boundaries
from granwave.errors import GranwaveError
from granwave.porous import geometry as G
from granwave.porous import mesh as M
from granwave.porous import solver as S

MAT = G.homalite_plate()
CP, CS = MAT.plate_wave_speeds()


def rayleigh_speed(cp, cs):
    """Root of the Rayleigh equation (2 - c^2/cs^2)^2 = 4 sqrt(1 - c^2/cp^2) sqrt(1 - c^2/cs^2)."""
    f = lambda c: (2 - c**2 / cs**2) ** 2 - 4 * np.sqrt(1 - c**2 / cp**2) * np.sqrt(1 - c**2 / cs**2)  # noqa: E731
    return brentq(f, 0.5 * cs, 0.999 * cs)


def nearest(p, x, y):
    return int(np.argmin((p[0] - x) ** 2 + (p[1] - y) ** 2))


def test_material_reproduces_paper_g_speeds():
    assert CP == pytest.approx(2140.0, rel=1e-12) and CS == pytest.approx(1220.0, rel=1e-12)
    assert MAT.poisson_ratio == pytest.approx(0.35, abs=1e-3)          # Paper F's nu
    assert MAT.youngs_modulus == pytest.approx(4.8e9, rel=0.01)       # Paper F's E


def test_p_speed_unflawed_plate():
    plate = G.Plate(width=160e-3, height=120e-3)
    pm = M.build(plate, 2e-3)
    model = S.assemble(pm, plate)
    depths = np.arange(30e-3, 91e-3, 10e-3)
    nodes = [nearest(pm.p, 0.0, -d) for d in depths]
    r = S.run(model, S.Charge(), 60e-6, probes=pm.p[:, nodes].T)
    arrivals = [arrival_time(r.probe_time, -r.probe_u[:, i, 1]) for i in range(len(nodes))]
    c = wave_speed(-pm.p[1, nodes], np.array(arrivals)).speed
    assert c == pytest.approx(CP, rel=0.02)


def test_s_speed_unflawed_plate():
    # a tangential line load radiates S waves straight down and no P wave along theta = 0; the half plate with
    # u_y = 0 on x = 0 is the mirror image of a load that shears the edge along +x
    plate = G.Plate(width=160e-3, height=120e-3)
    pm = M.build(plate, 1.5e-3)
    model = S.assemble(pm, plate, symmetry="antimirror")
    depths = np.arange(30e-3, 91e-3, 10e-3)
    nodes = [nearest(pm.p, 0.0, -d) for d in depths]
    r = S.run(model, S.Charge(direction="tangential"), 90e-6, probes=pm.p[:, nodes].T)
    arrivals = [arrival_time(r.probe_time, np.abs(r.probe_u[:, i, 0])) for i in range(len(nodes))]
    assert wave_speed(depths, np.array(arrivals)).speed == pytest.approx(CS, rel=0.02)


def test_lambs_problem_rayleigh_wave_and_p_arrival():
    """Lamb (1904), line load on a half-plane: the surface is still until x / c_p, and its big pulse is the
    Rayleigh wave, travelling at the root of the Rayleigh equation (0.92 c_s here), not at c_s."""
    plate = G.Plate(width=260e-3, height=100e-3)
    pm = M.build(plate, 1.5e-3)
    model = S.assemble(pm, plate)
    xs = np.arange(30e-3, 101e-3, 10e-3)
    nodes = [nearest(pm.p, x, 0.0) for x in xs]
    r = S.run(model, S.Charge(duration=6e-6, width=3e-3), 100e-6, probes=pm.p[:, nodes].T)
    uy = np.abs(r.probe_u[:, :, 1])
    arrivals = [arrival_time(r.probe_time, uy[:, i]) for i in range(len(nodes))]
    cr = wave_speed(xs, np.array(arrivals)).speed
    exact = rayleigh_speed(CP, CS)
    assert cr == pytest.approx(exact, rel=0.02)
    assert abs(cr - CS) / CS > 0.05
    for i, x in enumerate(xs):
        before = r.probe_time < 0.9 * x / CP
        assert uy[before, i].max() < 1e-3 * uy[:, i].max()


def strip_error(size, fluid=False):
    """RMS error of u_y at 60 mm depth in a strip loaded over its whole top, rollers on the sides: a 1D wave
    with the closed form u_y = -sigma/(rho c) * int_0^(t - y/c) sin^2(pi s / tau) ds."""
    plate = G.Plate(width=16e-3, height=150e-3)
    pm = M.build(plate, size)
    pm.fluid[:] = fluid
    model = S.assemble(pm, plate)
    model.supports = boundaries.supports(model.model, rollers=[("plate", "mirror"), ("plate", "right")])
    node = nearest(pm.p, 4e-3, -60e-3)
    charge = S.Charge(width=16e-3)
    r = S.run(model, charge, 50e-6, probes=pm.p[:, [node]].T)
    rho = G.WATER_DENSITY if fluid else MAT.density
    c = np.sqrt(G.WATER_BULK_MODULUS / rho) if fluid else CP
    tau = charge.duration
    T = np.clip(r.probe_time + pm.p[1, node] / c, 0, tau)
    sigma = charge.peak_force / (charge.width * plate.thickness)
    exact = -sigma / (rho * c) * (T / 2 - tau / (4 * np.pi) * np.sin(2 * np.pi * T / tau))
    return np.sqrt(np.mean((r.probe_u[:, 0, 1] - exact) ** 2)) / np.abs(exact).max()


def test_error_falls_under_mesh_refinement():
    errors = [strip_error(h) for h in (4e-3, 2e-3, 1e-3)]
    assert errors[2] < 0.005
    # second order: each halving of the element cuts the error by ~4
    assert errors[0] / errors[1] > 3.0 and errors[1] / errors[2] > 3.0


def test_water_is_an_acoustic_fluid():
    # a strip of water carries the 1D wave at sqrt(K_w / rho_w) = 1485 m/s
    assert strip_error(1e-3, fluid=True) < 0.01


def test_energy_conserved_and_equals_work():
    # march's books: E = the charge's work to round-off while it acts, and constant after it (no damping)
    plate = G.Plate(width=100e-3, height=80e-3)
    pm = M.build(plate, 2.5e-3)
    model = S.assemble(pm, plate)
    charge = S.Charge()
    r = S.run(model, charge, 40e-6, every=2)
    e, work, t = r.run.energy["total"], r.run.energy["work"], r.run.time
    after = e[t > charge.duration]
    assert np.ptp(after) < 1e-9 * after.mean()
    np.testing.assert_allclose(e, work, rtol=0, atol=1e-9 * after.mean())


def test_unstable_dt_refused_and_critical_value_is_real(monkeypatch):
    plate = G.Plate(width=40e-3, height=40e-3)
    pm = M.build(plate, 3e-3)
    model = S.assemble(pm, plate)
    crit = model.dt_critical
    with pytest.raises(ValueError, match="critical time step"):
        S.run(model, S.Charge(), 20e-6, dt=1.05 * crit)
    S.run(model, S.Charge(), 200 * crit, dt=0.99 * crit)           # stable just below
    # let the run accept a step 10 % too long
    monkeypatch.setattr(type(model.model), "critical_step", lambda self, free=None: 1.5 * crit)
    with pytest.raises(GranwaveError, match="left double precision.*critical"):
        S.run(model, S.Charge(), 1500 * crit, dt=1.1 * crit)


def test_a_run_that_leaves_double_precision_stops_in_one_line_naming_the_charge(monkeypatch):
    """It raised 'RuntimeError: the run diverged ... this should not happen' after RuntimeWarnings."""
    import warnings

    from granwave.elastodynamics import loads

    plate = G.Plate(width=60e-3, height=60e-3, zone_top=5e-3, zone_width=40e-3, zone_depth=40e-3)
    model = S.assemble(M.build(plate, 5e-3), plate)
    monkeypatch.setattr(loads.Pulse, "__call__", lambda self, t: np.inf)      # what an overflowing charge gives
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(GranwaveError, match="charge.peak_force") as e:
            S.run(model, S.Charge(), 2e-6)
    assert "\n" not in str(e.value) and "double precision" in str(e.value)

"""Distributed body theory (Paper A) against closed forms, convergence and limits."""

import numpy as np
import pytest

from granwave.continuum import dbt
from granwave.continuum.probabilistic import monte_carlo
from granwave.units import from_si, to_si

LB = to_si("1 lbf", "N")
PSI = to_si("1 psi", "Pa")
INCH = to_si("1 in", "m")
PERIODIC = dbt.Constitutive(-450 * LB, 1e9 * LB, 3e5 * PSI, -1e8 * PSI)
EXPONENTIAL = dbt.Constitutive(-8e6 * LB, 4.8e8 * LB, 3e5 * PSI, -1.0 * PSI)


def test_units_round_trip():
    assert to_si("0.1 in", "m") == pytest.approx(0.00254)
    assert from_si(to_si("5e3 in/s^2", "m/s**2"), "in/s**2") == pytest.approx(5e3)
    assert to_si("3e5 lbf/in^2", "Pa") == pytest.approx(3e5 * 6894.757, rel=1e-6)
    with pytest.raises(ValueError, match="takes m"):
        to_si("3 s", "m")


def test_uniform_medium_limit():
    """v = 1 everywhere: mu = 0, U_F = sqrt(Lambda_e / gamma), a = a0 / (1 - a0 kappa X)."""
    d = dbt.periodic(1.0, 0.1 * INCH)
    x = np.linspace(0, 0.05, 101)
    u = dbt.fast_speed(PERIODIC, d, x)
    assert np.allclose(u, np.sqrt(PERIODIC.lambda_e / PERIODIC.granule_density))
    mu, kappa = dbt.coefficients(PERIODIC, d, x)
    assert np.allclose(mu, 0.0)
    u4 = u[0] ** 4
    assert np.allclose(kappa, -PERIODIC.lambda_ee / (2 * PERIODIC.granule_density * u4))
    a0 = 1e4 * INCH
    xx, a = dbt.amplitude_rk4(PERIODIC, d, a0, 0.05, 200)
    assert np.allclose(a, a0 / (1 - a0 * kappa[0] * xx), rtol=1e-10)


@pytest.mark.parametrize("dist", [dbt.periodic(0.7, 0.1 * INCH), dbt.exponential(0.75, 0.72 / INCH)])
def test_rk4_matches_closed_form_bernoulli_solution(dist):
    c = PERIODIC if "periodic" in dist.name else EXPONENTIAL
    a0 = np.array([5e3, 1e4, 5e4]) * INCH
    x, a = dbt.amplitude_rk4(c, dist, a0, 2 * INCH, 4000)
    ref = dbt.amplitude_closed_form(c, dist, a0, x)
    assert np.max(np.abs(a - ref) / a0) < 1e-5


def test_rk4_is_fourth_order():
    d = dbt.periodic(0.7, 0.1 * INCH)
    a0 = 1e4 * INCH
    x_end = 0.5 * INCH
    _, fine = dbt.amplitude_rk4(PERIODIC, d, a0, x_end, 16384)
    errs = []
    for n in (256, 512, 1024):
        _, a = dbt.amplitude_rk4(PERIODIC, d, a0, x_end, n)
        errs.append(abs(a[-1] - fine[-1]))
    order = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(order - 4) < 0.3)


def test_growth_and_shock_distance_for_constant_coefficients():
    """kappa > 0 and mu = 0: the wave steepens and a shock forms at X = 1 / (a0 kappa)."""
    c = dbt.Constitutive(0.0, 0.0, 3e5 * PSI, -1e8 * PSI)
    d = dbt.periodic(1.0, 0.1 * INCH)
    _, kappa = dbt.coefficients(c, d, np.array([0.0]))
    assert kappa[0] > 0
    a0 = 1e5
    xs = dbt.shock_distance(c, d, a0, 10.0 / (a0 * kappa[0]))
    assert xs == pytest.approx(1 / (a0 * kappa[0]), rel=1e-3)
    assert dbt.critical_amplitude(c, d, np.array([0.0]))[0] == 0.0   # mu = 0: any compressive wave grows


def test_eq13_violation_is_reported_with_depth():
    c = dbt.Constitutive(-1e9 * LB, 0.0, 3e5 * PSI, -1.0 * PSI)
    with pytest.raises(ValueError, match="eq. 13 fails at X"):
        dbt.fast_speed(c, dbt.periodic(0.7, 0.1 * INCH), np.linspace(0, 0.01, 50))


def test_table_derivatives_from_noisy_data():
    d0 = dbt.periodic(0.8, 0.1 * INCH)
    x = np.linspace(0, 0.5 * INCH, 400)
    rng = np.random.default_rng(1)
    d = dbt.from_table(x, d0.v(x) + rng.normal(0, 1e-4, x.size))
    mid = x[20:-20]
    assert np.max(np.abs(d.dv(mid) - d0.dv(mid))) < 0.05 * np.max(np.abs(d0.dv(mid)))
    f = dbt.from_function(d0.v, 0.1 * INCH)
    assert np.allclose(f.d2v(mid), d0.d2v(mid), rtol=1e-5, atol=1e-3 * np.abs(d0.d2v(mid)).max())


def test_general_speeds_reduce_to_eq12():
    d = dbt.exponential(0.75, 0.72 / INCH)
    x = np.linspace(0, 2 * INCH, 50)
    fast, slow = dbt.general_speeds(EXPONENTIAL, d, x, k=1e-6, h_vx=0.0)
    assert np.allclose(fast, dbt.fast_speed(EXPONENTIAL, d, x))
    assert np.allclose(slow, 0.0)


def test_average_speed_is_distance_over_travel_time():
    d = dbt.exponential(0.65, 0.72 / INCH)
    x = np.array([0.5, 1.0, 3.0]) * INCH
    fine = np.linspace(0, 3 * INCH, 200001)
    t = np.concatenate([[0], np.cumsum(np.diff(fine) / dbt.fast_speed(EXPONENTIAL, d, 0.5 * (fine[1:] + fine[:-1])))])
    assert np.allclose(dbt.average_speed(EXPONENTIAL, d, x), x / np.interp(x, fine, t), rtol=1e-6)


def test_periodic_exponential_derivatives_are_those_of_v():
    """Eq. 16's dv and d2v (product rule) against 4th-order differences of v itself."""
    d = dbt.periodic_exponential(0.9, 0.1 * INCH, 0.65, 2.16 / INCH)
    num = dbt.from_function(d.v, d.scale)
    x = np.linspace(0.01 * INCH, 2 * INCH, 301)
    assert np.allclose(d.dv(x), num.dv(x), rtol=0, atol=1e-7 * np.abs(d.dv(x)).max())
    assert np.allclose(d.d2v(x), num.d2v(x), rtol=0, atol=1e-5 * np.abs(d.d2v(x)).max())


def test_amplitude_without_nonlinearity_follows_the_energy_flux():
    """kappa = 0 (Lambda_ee = alpha_ee = 0): eq. 10 is linear and eq. 11's mu integrates in closed form.

    mu = v'/(2v) + alpha_e v' v'' / (4 (Lambda_e + alpha_e v'^2 / 2)) = [ln sqrt(v) + ln (gamma U^2)^(1/4)]',
    so a / a0 = sqrt(v(0) U(0) / (v(X) U(X))): the flux v U a^2 is carried unchanged.  alpha_e moves U
    by about a quarter here, so a lost alpha_e term or a flipped sign of mu shows.
    """
    c = dbt.Constitutive(-450 * LB, 0.0, 3e5 * PSI, 0.0)
    d = dbt.periodic(0.7, 0.1 * INCH)
    x = np.linspace(0.0, 0.35 * INCH, 57)
    u = dbt.fast_speed(c, d, x)
    assert np.ptp(u) / u.max() > 0.1
    expect = np.sqrt(d.v(x[0]) * u[0] / (d.v(x) * u))
    a0 = 1e4 * INCH
    assert np.allclose(dbt.amplitude(c, d, a0, x) / a0, expect, rtol=1e-7)
    assert np.allclose(dbt.amplitude_closed_form(c, d, a0, x) / a0, expect, rtol=1e-7)


@pytest.mark.parametrize("dist, c", [
    (dbt.periodic(0.7, 0.1 * INCH), PERIODIC),
    (dbt.exponential(0.65, 0.72 / INCH), EXPONENTIAL),
    (dbt.periodic_exponential(0.992, 0.1 * INCH, 0.65, 2.16 / INCH),
     dbt.Constitutive(7.3e6 * LB, 5e8 * LB, 3e5 * PSI, -750 * PSI)),
])
def test_amplitude_does_not_depend_on_how_many_depths_are_asked_for(dist, c):
    a0 = np.array([5e3, 1e4, 5e4]) * INCH
    few = np.array([0.5, 1.0, 1.5, 2.0]) * INCH
    many = np.linspace(0, 2 * INCH, 4001)
    for solve in (dbt.amplitude, dbt.amplitude_closed_form):
        assert np.allclose(solve(c, dist, a0, few), solve(c, dist, a0, many)[1000::1000], rtol=1e-8, atol=0)


def test_dbt_cli_points_are_output_depths_not_solver_steps(tmp_path):
    from typer.testing import CliRunner
    from granwave.cli.main import app
    ends = []
    for points in (20, 4000):
        r = CliRunner().invoke(app, ["dbt", "--kind", "periodic", "--v-a", "0.7", "--points", str(points),
                                     "--out", str(tmp_path / str(points))])
        assert r.exit_code == 0, r.output
        ends.append(np.loadtxt(tmp_path / str(points) / "profile.csv", delimiter=",", skiprows=1)[-1, 3])
    assert ends[0] / to_si("1e4 in/s^2", "m/s**2") == pytest.approx(0.1663, abs=5e-4)
    assert ends[0] == pytest.approx(ends[1], rel=1e-8)


def test_monte_carlo_is_reproducible_and_degenerates_to_deterministic():
    kw = dict(a0=1e4 * INCH, x_end=1 * INCH, n_depth=200)
    r1 = monte_carlo(PERIODIC, 0.8, 0.02, 0.1 * INCH, 0.01 * INCH, n_samples=500, seed=7, **kw)
    r2 = monte_carlo(PERIODIC, 0.8, 0.02, 0.1 * INCH, 0.01 * INCH, n_samples=500, seed=7, **kw)
    assert np.array_equal(r1.speed_mean, r2.speed_mean)
    assert np.all(r1.speed_std > 0)
    det = monte_carlo(PERIODIC, 0.8, 0.0, 0.1 * INCH, 0.0, n_samples=4, seed=1, **kw)
    assert np.allclose(det.speed_std, 0, atol=1e-9)
    ref = dbt.average_speed(PERIODIC, dbt.periodic(0.8, 0.1 * INCH), det.depth)
    assert np.allclose(det.speed_mean, ref, rtol=2e-4)
    a = dbt.amplitude(PERIODIC, dbt.periodic(0.8, 0.1 * INCH), 1e4 * INCH, det.depth)
    assert np.allclose(det.amplitude_mean, a, rtol=1e-7)


def test_reproduce_computes_every_dbt_id(tmp_path):
    import json
    from typer.testing import CliRunner
    from granwave.report.reproduce import reference_values
    from granwave.cli.main import app
    r = CliRunner().invoke(app, ["reproduce", "--only", "dbt.", "--out", str(tmp_path), "--no-figures"])
    assert r.exit_code == 0, r.output
    rows = {x["id"]: x for x in json.loads((tmp_path / "reproduce.json").read_text())}
    ids = {v["id"] for v in reference_values() if v["id"].startswith("dbt.")}
    assert ids == set(rows)
    for x in rows.values():
        assert x["status"] == "computed" and isinstance(x["computed"], bool) and x["measure"]
        if x["agrees"] is False:
            assert x["reason"]


def test_dbt_cli_profile(tmp_path):
    from typer.testing import CliRunner
    from granwave.cli.main import app
    r = CliRunner().invoke(app, ["dbt", "--kind", "exponential", "--v-b", "0.65", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    data = np.loadtxt(tmp_path / "profile.csv", delimiter=",", skiprows=1)
    assert np.all(np.diff(data[:, 1]) > 0)       # exponential: local speed rises with depth
    bad = CliRunner().invoke(app, ["dbt", "--l", "3 s", "--out", str(tmp_path)])
    assert bad.exit_code == 2 and "--l" in bad.output


def test_monte_carlo_on_a_dask_cluster_matches_local(tmp_path):
    from dask.distributed import Client
    kw = dict(a0=1e4 * INCH, x_end=1 * INCH, n_depth=100, n_samples=400, seed=2, chunk=100)
    local = monte_carlo(PERIODIC, 0.8, 0.02, 0.1 * INCH, 0.01 * INCH, **kw)
    with Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None) as client:
        dist = monte_carlo(PERIODIC, 0.8, 0.02, 0.1 * INCH, 0.01 * INCH, client=client, **kw)
    assert np.allclose(local.speed_mean, dist.speed_mean) and np.allclose(local.amplitude_std, dist.amplitude_std)
    from typer.testing import CliRunner
    from granwave.cli.main import app
    r = CliRunner().invoke(app, ["dbt", "--samples", "200", "--points", "100", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    mc = np.loadtxt(tmp_path / "monte_carlo.csv", delimiter=",", skiprows=1)
    assert np.all(mc[:, 2] > 0)


def test_dbt_cli_writes_the_users_units(tmp_path):
    from typer.testing import CliRunner
    from granwave.cli.main import app
    run = CliRunner().invoke
    assert run(app, ["dbt", "--out", str(tmp_path / "si")]).exit_code == 0
    r = run(app, ["dbt", "--length-unit", "in", "--speed-unit", "in/s", "--accel-unit", "in/s^2",
                  "--out", str(tmp_path / "us")])
    assert r.exit_code == 0, r.output
    si = np.loadtxt(tmp_path / "si" / "profile.csv", delimiter=",", skiprows=1)
    us = np.loadtxt(tmp_path / "us" / "profile.csv", delimiter=",", skiprows=1)
    assert np.allclose(us, si / INCH)
    assert run(app, ["dbt", "--speed-unit", "kg", "--out", str(tmp_path / "x")]).exit_code == 2

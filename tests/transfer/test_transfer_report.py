"""Paper D's load-transfer study: the virtual calibration on dask, and the hybrid against the full DEM."""

import csv

import pytest

from granwave.report import granular as G
from granwave.report import transfer as T
from granwave.transfer import calibration, predict


def test_virtual_calibration_runs_on_dask_and_keeps_finished_points(tmp_path):
    from dask.distributed import Client, LocalCluster
    test = T.virtual_test(G.REPORT)
    points = calibration.series("two", step=30.0)                # theta2 = 0, 30, 60
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        table = calibration.sweep(test, points, tmp_path, client=client)
        rows = list(csv.reader((tmp_path / "points.csv").open()))
        again = calibration.sweep(test, points, tmp_path, client=client)      # nothing left to run
    assert list(csv.reader((tmp_path / "points.csv").open())) == rows and len(rows) == 1 + len(points)
    assert again.coefficient(2, 90.0, 30.0, 90.0) == table.coefficient(2, 90.0, 30.0, 90.0)
    # the DEM's straight chain loses a few per cent per disk; a bent one loses more (Paper D, Fig. 4)
    straight, bent = table.coefficient(2, 90.0, 0.0, 90.0), table.coefficient(2, 90.0, 60.0, 90.0)
    assert 0.85 < straight < 1.0 and bent < straight
    assert table.parameters["contact.normal_damping"] == G.REPORT.normal_damping
    assert (tmp_path / "table.csv").exists()


def test_hybrid_on_a_chain_is_eq_4_and_follows_the_dem():
    """P_n = C^(n-1) P_1 with C measured on the isolated two-contact model; within 20 % of the full DEM."""
    dem, chain = G.chain_run(G.REPORT)
    a = dem.assembly
    table = T.on_demand_table(G.REPORT, a, 0)
    c = table.coefficient(2, 90.0, 0.0, 90.0)
    hybrid = predict.predict(a, 0, 1.0, T.rounded(table))
    n = len(chain) - 1
    assert [hybrid.peak(k, k + 1) for k in range(n)] == pytest.approx([c ** (k + 1) for k in range(n)], rel=1e-12)
    assert T.mean_error(hybrid, dem, 0, G.REPORT.peak) < 0.2


def test_pulse_curve_speed_is_the_chains_long_wave_speed_and_durations_are_the_dems():
    """The straight model's peak travels at about c = D sqrt(K/m) (the damping keeps the 60 us pulse from
    ringing behind its peak); the durations are those of the output contact's own force history."""
    from granwave.analysis import waves
    from granwave.materials import HOMALITE_100
    from granwave.transfer import geometry

    q = G.REPORT
    curve = calibration.pulse_curve(T.virtual_test(q), thetas=(0.0, 45.0))
    m = HOMALITE_100.density * 3.141592653589793 * G.R ** 2 * geometry.THICKNESS
    assert curve.speed == pytest.approx(G.D * (q.normal_stiffness / m) ** 0.5, rel=0.03)
    a = geometry.two_contact_model(45.0)
    res = calibration._run(T.virtual_test(q), a)
    d45 = waves.pulse_duration(res.contact_time, res.history(*a.tags["output2"]))
    assert curve(45.0) == pytest.approx(d45, rel=1e-12) and curve(22.5) == pytest.approx(0.5 * (curve(0) + d45))
    with pytest.raises(ValueError, match="include 0"):
        calibration.pulse_curve(T.virtual_test(q), thetas=(30.0,))


def test_stated_pulse_curve_doubles_from_15_to_75_degrees():
    c = T.stated_pulse_curve(1000.0)
    assert c(0.0) == pytest.approx(110e-6) and c(75.0) / c(15.0) == pytest.approx(2.0) and c(89.0) == c(75.0)


def test_dem_arrival_runs_down_the_chain_and_every_loaded_contact_has_one_cause():
    dem, chain = G.chain_run(G.REPORT)
    seen = T.dem_arrival(dem, G.REPORT.peak)
    times = [seen[d] for d in chain[1:] if d in seen]     # the charge disk arrives with its first contact
    assert len(times) > 10 and all(b > a for a, b in zip(times, times[1:]))
    table = T.on_demand_table(G.REPORT, dem.assembly, 0)
    hybrid = predict.predict(dem.assembly, 0, 1.0, T.rounded(table))
    split = T.error_by_cause(hybrid, dem, 0, G.REPORT.peak)
    loaded = sum(f >= T.LOADED * G.REPORT.peak and 0 not in (int(x), int(y))
                 for (x, y), f in zip(dem.peak_pairs, dem.peak_normal))
    assert sum(v for k, v in split.items() if k.startswith("contacts, ")) == loaded
    assert split["contacts, one input"] == loaded and T.bias(hybrid, dem, 0, G.REPORT.peak) != 0


def test_reproduce_gives_the_transfer_ids():
    out = T.reproduce().rows
    assert out["transfer.lagrange_example"]["computed"] == pytest.approx(0.2855, abs=1e-9)
    assert "0.273" in out["transfer.lagrange_example"]["reason"]        # the text's two readings are flagged
    for name in ("chain", "hcp", "hhcp", "random"):
        row = out[f"transfer.{name}_mean_error"]           # Paper D compares with the experiment: not in the text
        assert row["computed"] is None and row["status"] == "not_reproduced" and "experiment" in row["reason"]
        assert 0 <= row["variants"]["hybrid vs DEM, report set"] < 1
    # the chain has no superposition: every disk has one input, and the split says so
    split = out["transfer.chain_mean_error"]["measure_value"]
    chain = out["transfer.chain_mean_error"]["variants"]
    assert split["contacts, several inputs"] == 0 and split["one input"] == chain["hybrid vs DEM, report set"]
    hcp = out["transfer.hcp_mean_error"]
    assert hcp["measure_value"]["contacts, several inputs"] > 0
    # on a chain there is nothing to superpose and no tangential load: every variant is the same hybrid
    for k in ("time superposition, DEM durations", "time superposition, Paper F durations", "frictional set"):
        assert chain[k] == pytest.approx(chain["hybrid vs DEM, report set"], rel=1e-9)
    # on HCP, inputs reach a disk at different times, so superposition in time lowers the peaks it sums
    assert hcp["variants"]["time superposition, DEM durations"] != hcp["variants"]["hybrid vs DEM, report set"]
    assert set(out["transfer.lagrange_example"]["measure_value"]["C1(60, 0, 60)"]) == \
        {"stated", "DEM, report set", "DEM, frictional set"}


def test_transfer_commands_build_a_table_and_predict_a_chain(tmp_path):
    from typer.testing import CliRunner
    from granwave.cli.main import app
    r = CliRunner().invoke(app, ["transfer", "table", "--out", str(tmp_path / "t"), "--series", "two", "--step", "30"])
    assert r.exit_code == 0, r.output
    sc = tmp_path / "chain.toml"
    sc.write_text('[assembly]\nkind = "chain"\nn = 6\n\n[[load]]\ndisks = [0]\npeak = "1 kN"\nduration = "60 us"\n')
    r = CliRunner().invoke(app, ["transfer", "predict", str(sc), "--table", str(tmp_path / "t" / "table.csv"),
                                 "--out", str(tmp_path / "p")])
    assert r.exit_code == 0, r.output
    rows = [line.split(",") for line in (tmp_path / "p" / "peaks.csv").read_text().splitlines()[1:]]
    c = calibration.measure(T.virtual_test(G.REPORT), 90.0, 0.0, 90.0)[2]
    assert [float(x[2]) for x in rows] == pytest.approx([1000 * c ** (k + 1) for k in range(5)], rel=1e-5)
    r = CliRunner().invoke(app, ["transfer", "predict", str(sc), "--table", str(tmp_path / "t" / "table.csv"),
                                 "--out", str(tmp_path / "pt"), "--superpose", "time"])
    assert r.exit_code == 0, r.output               # one input per disk: pulses add up to what peaks do
    timed = [line.split(",") for line in (tmp_path / "pt" / "peaks.csv").read_text().splitlines()[1:]]
    assert [float(x[2]) for x in timed] == pytest.approx([float(x[2]) for x in rows], rel=1e-9)
    bad = CliRunner().invoke(app, ["transfer", "table", "--out", str(tmp_path / "x"), "--set", "mine"])
    assert bad.exit_code == 2 and "--set" in bad.output
    (tmp_path / "broken.csv").write_text("j,theta1_deg,theta2_deg,theta3_deg,C\n2,90,zero,90,0.9\n")
    bad = CliRunner().invoke(app, ["transfer", "predict", str(sc), "--table", str(tmp_path / "broken.csv"),
                                   "--out", str(tmp_path / "q")])
    said = " ".join(bad.output.split())
    assert bad.exit_code == 2 and "theta2_deg" in said and "line 2" in said, said

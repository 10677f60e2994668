"""`granwave sweep`: a real two-worker LocalCluster, the gathered table, skipping completed points on rerun."""

import copy
import json

import numpy as np
import pytest
import typer
import xarray as xr
from typer.testing import CliRunner

from granwave import sweep as S
from granwave.cli.sweep import sweep as sweep_cmd
from granwave.io.results import load as load_results

SWEEP = """
[base.assembly]
kind = "branch"
[base.contact]
normal_stiffness = "6.4e6 N/m"
normal_damping = "32 N*s/m"
[[base.load]]
peak = "1 kN"
duration = "60 us"
[base.run]
duration = "300 us"
dt = "2 us"
[base.record]
disks = "none"
energy_stride = 1000

[grid]
"assembly.theta1" = [20, 60]     # 20 + 30 < 60: the branches overlap, the point is refused
"assembly.theta2" = [30]

[sample]
n = 2
seed = 3
"contact.friction" = { low = 0.2, high = 0.8 }

[measure]
contacts = { stem = "stem", b1 = "branch1" }
ratios = { t1 = ["b1", "stem"] }
paths = { b1 = "branch1_disks" }
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    d = tmp_path_factory.mktemp("sweep")
    (d / "s.toml").write_text(SWEEP)
    sw = S.load(d / "s.toml")
    # one point finished before, as by a sweep that was stopped: run here, in this process
    k = next(k for k, p in enumerate(sw.points) if p["index"] == (1, 0, 1))
    early = d / "out" / "points" / S.point_key(sw, sw.points[k])
    data = copy.deepcopy(sw.base_data)
    for f, v in sw.points[k]["values"].items():
        S.set_field(data, f, v)
    S.run_point(data, str(d), sw.spec.measure.model_dump_json(), str(early))
    stamp = (early / "measurements.json").stat().st_mtime_ns
    # another point's folder left by a worker that crashed: results begun, no measurements.json
    crashed = d / "out" / "points" / S.point_key(sw, next(p for p in sw.points if p["index"] == (1, 0, 0)))
    crashed.mkdir(parents=True)
    (crashed / "results.nc").write_bytes(b"half")
    links = []
    table, ran = S.run(sw, d / "out", workers=2, on_start=links.append)     # its own 2-worker LocalCluster
    return d, sw, table, ran, links, (early, stamp)


def test_table_has_parameters_as_coordinates_and_measurements_as_variables(swept):
    d, sw, table, ran, links, early = swept
    disk = xr.load_dataset(d / "out" / "table.nc", engine="h5netcdf")
    assert disk["ratio_t1"].dims == ("assembly.theta1", "assembly.theta2", "sample")
    np.testing.assert_array_equal(disk["assembly.theta1"].values, [20.0, 60.0])
    draws = np.random.default_rng(3).uniform(0.2, 0.8, 2)
    np.testing.assert_allclose(disk["contact.friction"].values, draws)
    # the refused points are NaN and say why; the others ran
    np.testing.assert_array_equal(disk["completed"].values[:, 0, :], [[False, False], [True, True]])
    assert np.isnan(disk["ratio_t1"].values[0]).all()
    assert "60 degrees" in json.loads(disk.attrs["errors"])[f"assembly.theta1=20, assembly.theta2=30, "
                                                            f"contact.friction={draws[0]}"]
    # each number comes from the point's own results.nc, with that point's sampled friction
    for s in range(2):
        folder = d / "out" / str(disk["point_folder"].values[1, 0, s])
        res = load_results(folder)
        assert res.parameters["friction"] == pytest.approx(draws[s])
        stem, b1 = res.peak(3, 4)[0], res.peak(4, 5)[0]
        assert disk["peak_stem"].values[1, 0, s] == pytest.approx(stem)
        assert disk["ratio_t1"].values[1, 0, s] == pytest.approx(b1 / stem)
        np.testing.assert_allclose(disk["path_peaks_b1"].values[1, 0, s, :6],
                                   [res.peak(a, b)[0] for a, b in [(4, 5), (5, 6), (6, 7), (7, 8), (8, 9), (9, 10)]])
        assert 800 < disk["path_speed_b1"].values[1, 0, s] < 1400
        assert (folder / "waves.json").is_file() and (folder / "summary.json").is_file()
    assert 0.2 < disk["ratio_t1"].values[1, 0, 0] < 0.9


def test_completed_points_are_kept_and_skipped(swept):
    d, sw, table, ran, links, (early, stamp) = swept
    assert ran == 3 and len(links) == 1                         # the point finished before was not run again
    assert (early / "measurements.json").stat().st_mtime_ns == stamp
    assert str(table["point_folder"].values[1, 0, 1]) == f"points/{early.name}"
    kept = json.loads((early / "measurements.json").read_text())
    assert table["ratio_t1"].values[1, 0, 1] == kept["ratio_t1"]
    assert len(list((d / "out" / "points").iterdir())) == 4
    again = []
    table2, ran2 = S.run(sw, d / "out", on_start=again.append)
    assert ran2 == 0 and again == []                             # nothing to do: no cluster started
    xr.testing.assert_identical(table2, table)


def test_a_point_folder_without_measurements_is_run_again(swept):
    d, sw, table, ran, links, early = swept
    k = next(k for k, p in enumerate(sw.points) if p["index"] == (1, 0, 0))
    crashed = d / "out" / "points" / S.point_key(sw, sw.points[k])
    assert (crashed / "measurements.json").is_file()                      # it ran (one of the 3 run now)
    assert table["completed"].values[1, 0, 0]
    assert load_results(crashed).peak(3, 4)[0] == pytest.approx(table["peak_stem"].values[1, 0, 0])


def test_points_are_keyed_on_their_measures(swept):
    d, sw, table, ran, links, early = swept
    (d / "s3.toml").write_text(SWEEP.replace('ratios = { t1 = ["b1", "stem"] }', 'ratios = { t1 = ["stem", "b1"] }'))
    sw3 = S.load(d / "s3.toml")
    assert {S.point_key(sw3, p) for p in sw3.points}.isdisjoint({S.point_key(sw, p) for p in sw.points})


def test_changed_base_is_not_taken_for_a_completed_point(swept):
    d, sw, table, ran, links, early = swept
    (d / "s2.toml").write_text(SWEEP.replace('peak = "1 kN"', 'peak = "2 kN"'))
    sw2 = S.load(d / "s2.toml")
    assert {S.point_key(sw2, p) for p in sw2.points}.isdisjoint({S.point_key(sw, p) for p in sw.points})


app = typer.Typer()
app.command()(sweep_cmd)


@pytest.mark.parametrize("text, words", [
    (SWEEP.replace('"assembly.theta2"', '"assembly.thetaX"'), ["assembly.thetaX", "not a known field"]),
    (SWEEP.replace('[20, 60]', '["20 m", 60]'), ["assembly.theta1", "20 m"]),
    (SWEEP.replace('ratios = { t1 = ["b1", "stem"] }', 'ratios = { t1 = ["b9", "stem"] }'), ["ratios.t1", "b9"]),
    (SWEEP.replace('high = 0.8', 'high = 0.1'), ["sample", "high"]),
    ("[base]\n", ["nothing to sweep", "[grid]"]),
])
def test_bad_sweep_files_are_refused_with_the_field(tmp_path, text, words):
    (tmp_path / "s.toml").write_text(text)
    r = CliRunner().invoke(app, [str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: ") and "Traceback" not in r.output
    for w in words:
        assert w in r.output


def test_cli_reports_progress_and_dashboard(swept):
    d, sw, table, ran, links, early = swept
    r = CliRunner().invoke(app, [str(d / "s.toml"), "--out", str(d / "out")])
    assert r.exit_code == 0, r.output
    assert "4 points (0 run now, 4 already complete, 2 refused" in r.output
    assert "4/4" in r.output
    assert links[0].startswith("http") or links[0].startswith("none (install bokeh")

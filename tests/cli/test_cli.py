"""The command line: `granwave run` writes its outputs, and bad scenarios get one clear message."""

import json

import pytest

import xarray as xr
from typer.testing import CliRunner

from granwave.cli.main import app

runner = CliRunner()

SMALL = """
[assembly]
kind = "hcp"
rows = 4
cols = 5
[contact]
normal_stiffness = "6.4e6 N/m"
normal_damping = "32 N*s/m"
[[load]]
disks = ["charge"]
peak = "500 N"
duration = "60 us"
[supports]
frame = true
[run]
duration = "100 us"
dt = "2 us"
checkpoint_every = 20
"""


def test_run_writes_results_summary_vtk_and_plot(tmp_path):
    sc = tmp_path / "s.toml"
    sc.write_text(SMALL)
    out = tmp_path / "out"
    r = runner.invoke(app, ["run", str(sc), "--out", str(out)])
    assert r.exit_code == 0, r.output
    summ = json.loads((out / "summary.json").read_text())
    c = summ["contacts"][0]
    assert set(c) == {"disk_a", "disk_b", "peak_normal_force_N", "time_of_peak_s"}
    assert summ["parameters"]["dt_s"] == 2e-6
    best = max(x["peak_normal_force_N"] for x in summ["contacts"])
    assert 0 < best < 500.0 * 1.5
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    assert ds.normal_force.attrs["units"] == "N"
    assert ds.normal_force.shape[0] == 51
    assert float(ds.normal_force.max()) == best
    assert (out / "vtk" / "disks.pvd").exists() and (out / "contact_forces.png").stat().st_size > 1000
    # resume from the last checkpoint gives the same summary
    r2 = runner.invoke(app, ["run", str(sc), "--out", str(out), "--resume"])
    assert r2.exit_code == 0, r2.output
    assert json.loads((out / "summary.json").read_text())["contacts"] == summ["contacts"]


def bad(tmp_path, text):
    sc = tmp_path / "bad.toml"
    sc.write_text(text)
    r = runner.invoke(app, ["run", str(sc), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert "Traceback" not in r.output
    return " ".join(r.output.split())


@pytest.mark.parametrize("old, new, words", [
    ("normal_damping", "normal_dampng", ["contact.normal_dampng", "not a known field"]),
    ('"32 N*s/m"', '"32 N"', ["contact.normal_damping", "N*s/m"]),
    ('dt = "2 us"', 'dt = "100 us"', ["run.dt", "critical time step"]),
    ('disks = ["charge"]', 'disks = ["charj"]', ["load.0.disks", "charj"]),
])
def test_bad_scenarios_name_the_field(tmp_path, old, new, words):
    out = bad(tmp_path, SMALL.replace(old, new))
    assert all(w in out for w in words), out


def test_readme_tour_runs():
    """The README's Python tour is real code: run it as written."""
    from pathlib import Path
    text = (Path(__file__).parents[2] / "README.md").read_text()
    code = text.split("```python", 1)[1].split("```", 1)[0]
    env = {}
    exec(code, env)
    peak, when = env["res"].peak(5, 16)
    assert peak > 100.0 and 0 < when < 400e-6
    assert 0 < env["waves"].arrival_time(env["res"].contact_time, env["f"]) < 400e-6


def test_demo_runs_and_reports(tmp_path):
    r = runner.invoke(app, ["demo", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    summ = json.loads((tmp_path / "summary.json").read_text())
    speed = summ["demo"]["wave_speed_m_per_s"]
    assert 800 < speed < 1300


@pytest.mark.parametrize("kind", ["hhcp", "geometry1b", "branch", "random"])
def test_scenario_assembly_kinds(tmp_path, kind):
    from granwave.io import scenario as scn
    sc = scn.parse({"assembly": {"kind": kind, "n": 20 if kind == "random" else 3, "theta1": 45, "theta2": 30,
                                 "inclusions": [1], "voids": [2]}})
    a = scn.build_assembly(sc)
    assert 2 not in set(a.ids.tolist())
    assert a.materials[a.material[a.index_of([1])[0]]].name == "steel"


def test_prestressed_scenario_settles_before_the_pulse(tmp_path):
    sc = tmp_path / "pre.toml"
    sc.write_text("""
[assembly]
kind = "square"
rows = 4
cols = 3
[contact]
normal_stiffness = "6.4e6 N/m"
[[static_load]]
disks = [0, 1, 2]
force = ["0 N", "-250 N"]
[supports]
fixed = [9, 10, 11]
[[load]]
disks = [1]
peak = "100 N"
[run]
duration = "60 us"
dt = "2 us"
settle = true
[record]
contacts = [[1, 4], [0, 1]]
""")
    out = tmp_path / "out"
    r = runner.invoke(app, ["run", str(sc), "--out", str(out)])
    assert r.exit_code == 0, r.output
    import xarray as xr
    ds = xr.open_dataset(out / "results.nc", engine="h5netcdf")
    # contacts come in the documented order, (disk_a, disk_b) ascending: (0, 1) then (1, 4)
    assert ds.disk_a.values.tolist() == [0, 1] and ds.disk_b.values.tolist() == [1, 4]
    # at t = 0 the column carries the prestress, the row contact nothing
    assert float(ds.normal_force[0, 1]) == pytest.approx(250.0, rel=5e-3)
    assert float(ds.normal_force[0, 0]) == pytest.approx(0.0, abs=1e-3)
    assert float(ds.normal_force[:, 1].max()) > 250.0 + 50.0


def test_reproduce_refuses_a_file_as_its_folder_before_any_work(tmp_path, monkeypatch):
    from granwave.report import reproduce as rp

    def computed(*a, **k):
        raise AssertionError("reproduce computed before checking --out")
    monkeypatch.setattr(rp, "run", computed)
    f = tmp_path / "taken"
    f.write_text("")
    r = CliRunner().invoke(app, ["reproduce", "--out", str(f), "--only", "chain."])
    assert r.exit_code == 2 and "is a file, not a folder" in " ".join(r.output.split()), r.output

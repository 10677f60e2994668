"""Issue 26, the edges: every input file read by its role, every number checked before work, no answer that
is not finite, records that say what they cost, tables that wrap when redirected."""

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from granwave.cli.main import app

runner = CliRunner()
ROOT = Path(__file__).parents[2]
BINARY = bytes(range(256)) * 16          # what `head -c 4000 /bin/ls` gives: NUL bytes and invalid UTF-8

CHAIN = """[assembly]
kind = "chain"
n = 6
[contact]
normal_stiffness = "6.4e6 N/m"
[[load]]
disks = [0]
peak = "1 kN"
duration = "60 us"
[run]
duration = "100 us"
dt = "2 us"
[record]
disks = "none"
"""


def refused(r, *words):
    """Exit 2, the error alone on stderr on one line (no warning, no traceback), naming every word."""
    assert r.exit_code == 2, (r.exit_code, r.output, r.exception)
    err = r.stderr
    assert err.startswith("error: ") and err.count("\n") == 1, err
    assert "Traceback" not in r.output
    for w in words:
        assert w in err, err
    return err


@pytest.fixture
def binary(tmp_path):
    p = tmp_path / "ls.bin"
    p.write_bytes(BINARY)
    return p


@pytest.mark.parametrize("args, role", [
    (["gauges", "FILE"], "gauge CSV"),
    (["brazil", "FILE"], "Brazilian-test CSV"),
    (["sweep", "FILE"], "sweep file"),
    (["run", "FILE"], "scenario"),
    (["export-lammps", "FILE"], "scenario"),
    (["porous", "FILE"], "plate file"),
    (["fit-contact", "FILE", "--radius", "12.7 mm"], "fringe CSV"),
    (["transfer", "predict", str(ROOT / "examples" / "hcp_pulse.toml"), "--table", "FILE"], "coefficient CSV"),
])
def test_a_binary_file_is_refused_naming_the_file_and_its_role(tmp_path, binary, args, role):
    args = [str(binary) if a == "FILE" else a for a in args] + ([] if "fit-contact" in args else ["--out",
                                                                                                str(tmp_path / "o")])
    err = refused(runner.invoke(app, args), role, str(binary))
    assert "is a binary file" in err.replace(str(binary), "")


@pytest.mark.parametrize("content, words", [(b"", ["empty"]), (b"# only a comment\n", ["no field"]),
                                            (b"\xff\xfe[run]\n", ["not UTF-8"])])
def test_an_empty_or_undecodable_scenario_is_refused(tmp_path, content, words):
    (tmp_path / "s.toml").write_bytes(content)
    refused(runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]), "scenario", *words)


def test_an_empty_fringe_csv_is_refused(tmp_path):
    (tmp_path / "e.csv").write_bytes(b"")
    refused(runner.invoke(app, ["fit-contact", str(tmp_path / "e.csv"), "--radius", "12.7 mm"]), "fringe CSV", "empty")


def test_a_binary_checkpoint_is_refused_without_numpy_advice(tmp_path, binary):
    (tmp_path / "s.toml").write_text(CHAIN)
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "checkpoint.npz").write_bytes(BINARY)
    err = refused(runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"), "--resume"]),
                  "checkpoint", "not an npz archive")
    assert "pickle" not in err


@pytest.mark.parametrize("old, new, words", [
    ('normal_stiffness = "6.4e6 N/m"', 'normal_stiffness = "1e308 N/m"', ["contact.normal_stiffness", "beyond"]),
    ('peak = "1 kN"', 'peak = "1e308 N"', ["load.0.peak", "beyond"]),
    ('peak = "1 kN"', 'peak = "1e20 N"', ["load.0.peak", "fling"]),
])
def test_numbers_beyond_any_physical_value_are_refused_before_the_run(tmp_path, old, new, words):
    """1e308 N/m gave a RuntimeWarning with its source line, then 'use dt <= 0 s'."""
    (tmp_path / "s.toml").write_text(CHAIN.replace(old, new))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        err = refused(runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]), *words)
    assert "dt <= 0" not in err
    # the deck is refused as the run is: export-lammps wrote one for a pulse run refuses
    refused(runner.invoke(app, ["export-lammps", str(tmp_path / "s.toml"), "--out", str(tmp_path / "l")]), *words)
    assert not (tmp_path / "l" / "in.granwave").exists()


@pytest.mark.parametrize("rows, words", [
    ("101,0,-0.0254,0.0127,steel\n102,0,0,0.0127\n", ["line 2", "5 values for the 4 columns"]),
    ("101,1e308,-0.0254,0.0127\n102,0,0,0.0127\n", ["line 2", "x_m = 1e308"]),
    ("101,0,nan,0.0127\n102,0,0,0.0127\n", ["line 2", "y_m = nan"]),
    ("", ["no disks"]),
])
def test_an_assembly_csv_that_no_packing_has_is_refused_naming_its_line(tmp_path, rows, words):
    (tmp_path / "d.csv").write_text("id,x_m,y_m,radius_m\n" + rows)
    (tmp_path / "s.toml").write_text(CHAIN.replace('kind = "chain"\nn = 6', 'kind = "csv"\nfile = "d.csv"')
                                     .replace("disks = [0]", "disks = [102]"))
    refused(runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")]), "assembly CSV",
            *words)


def test_the_porous_plate_refuses_an_overflowing_charge_and_a_mesh_too_fine(tmp_path):
    text = (ROOT / "examples" / "porous_plate_A_12_7.toml").read_text()
    (tmp_path / "p.toml").write_text(text.replace('peak_force = "20 kN"', 'peak_force = "1e308 N"'))
    refused(runner.invoke(app, ["porous", str(tmp_path / "p.toml"), "--out", str(tmp_path / "o")]),
            "charge.peak_force")
    (tmp_path / "p.toml").write_text(text.replace('mesh_size = "2 mm"', 'mesh_size = "1 um"'))
    refused(runner.invoke(app, ["porous", str(tmp_path / "p.toml"), "--out", str(tmp_path / "o")]),
            "run.mesh_size", "nodes")


def test_porous_help_points_at_the_docs_page():
    r = runner.invoke(app, ["porous", "--help"])
    assert "docs/porous.md" in r.output and "granwave.cli.porous" not in r.output
    assert "## The plate file" in (ROOT / "docs" / "porous.md").read_text()


def test_dbt_refuses_an_amplitude_that_overflows():
    """a0 = 1e308 in/s^2 printed 'amplitude a/a0 = nan' with rc 0."""
    r = runner.invoke(app, ["dbt", "--kind", "exponential", "--v-b", "0.65", "--b", "0.72 1/in", "--a0",
                            "1e308 in/s^2", "--out", "/tmp/never-written"])
    refused(r, "--a0")


def test_solve_image_refuses_a_pixel_size_beyond_any_model_before_reading_bounds(tmp_path):
    """'--pixel-size 1e308 mm' gave 'Initial guess is outside of provided bounds'."""
    photo = next((ROOT / "tests" / "data" / "photographs").rglob("photo.png"))
    r = runner.invoke(app, ["solve-image", str(photo), "--out", str(tmp_path / "o"), "--pixel-size", "1e308 mm",
                            "--radius", "20,40"])
    refused(r, "--pixel-size")


def test_a_broken_image_is_refused_without_reader_warnings(tmp_path, binary):
    """imageio's plugins warned on stderr about the header of a file that is no image."""
    r = runner.invoke(app, ["solve-image", str(binary), "--out", str(tmp_path / "o"), "--pixel-size", "0.5 mm",
                            "--radius", "20,40"])
    refused(r)


# ----------------------------------------------------------------- results that would not be finite


@pytest.fixture(scope="module")
def chain_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("chain")
    (d / "s.toml").write_text(CHAIN)
    r = runner.invoke(app, ["run", str(d / "s.toml"), "--out", str(d / "run")])
    assert r.exit_code == 0, r.output
    return d


@pytest.mark.parametrize("px, words", [("0", ["--px-per-m 0", "finite number above 0"]),
                                       ("nan", ["--px-per-m nan", "finite"]),
                                       ("1e308", ["--px-per-m 1e+308", "pixels per metre"])])
def test_render_checks_its_scale_before_any_work(chain_run, px, words):
    err = refused(runner.invoke(app, ["render", str(chain_run / "run"), "--out", str(chain_run / "f"),
                                      "--px-per-m", px]), *words)
    assert len(err) < 300                 # no 300-digit pixel count


def test_transfer_predict_refuses_peaks_that_overflow(chain_run):
    """One coefficient of 1e308 gave 'largest predicted peak inf N' and 109 inf rows, rc 0."""
    (chain_run / "t.csv").write_text("j,theta1_deg,theta2_deg,theta3_deg,C\n2,90,0,90,1e308\n")
    r = runner.invoke(app, ["transfer", "predict", str(chain_run / "s.toml"), "--table", str(chain_run / "t.csv"),
                            "--out", str(chain_run / "p")])
    refused(r, "predicted peaks", "not finite", "t.csv")
    assert not (chain_run / "p" / "peaks.csv").exists()


# ----------------------------------------------------------------- records that say what they cost


FRAMED = CHAIN.replace('kind = "chain"\nn = 6', 'kind = "hcp"\nrows = 3\ncols = 3') \
    .replace("disks = [0]", 'disks = ["charge"]').replace("[run]", "[supports]\nframe = true\n[run]")


@pytest.mark.parametrize("record, walls", [('contacts = "all"', True), ("contacts = [[0, 1], [1, 2]]", False),
                                           ("contacts = [[0, 1], [1, 2]]\nwalls = true", True)])
def test_named_contacts_record_no_wall_contacts_unless_asked(tmp_path, record, walls):
    import xarray as xr

    (tmp_path / "s.toml").write_text(FRAMED.replace('disks = "none"', f'disks = "none"\n{record}'))
    r = runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    ds = xr.load_dataset(tmp_path / "o" / "results.nc", engine="h5netcdf")
    assert (ds.sizes["recorded_wall_contact"] > 0) == walls
    assert ds.sizes["contact"] == (2 if "[[0, 1]" in record else ds.sizes["contact"])
    assert ds.sizes.get("wall_peak_contact", 1) > 0          # wall peaks are kept whatever is recorded


def test_the_expected_record_size_matches_what_the_run_writes(tmp_path):
    """scenario.record_bytes against the arrays of the results.nc the run then writes."""
    import xarray as xr

    from granwave import pipeline
    from granwave.io import scenario as scn

    (tmp_path / "s.toml").write_text(FRAMED.replace('disks = "none"', 'disks = "all"\ndisk_stride = 5'))
    sc, base = scn.load(tmp_path / "s.toml")
    sim = pipeline.prepare(sc, base)
    size = scn.record_bytes(sim, scn.n_steps(sim, sc))
    r = runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    ds = xr.load_dataset(tmp_path / "o" / "results.nc", engine="h5netcdf")
    recorded = sum(ds[v].nbytes for v in ds.data_vars if {"time", "disk_time"} & set(ds[v].dims)
                   and {"contact", "recorded_wall_contact", "recorded_disk"} & set(ds[v].dims))
    # the wall contacts that close are those of the disks near a wall at the start: an estimate within 2x
    assert 0.5 * recorded <= size["results.nc"] <= 2.0 * recorded


def test_run_prints_the_expected_size_before_it_starts_when_above_100_mb(tmp_path, monkeypatch):
    import granwave.dem.simulation as S

    def never(*a, **k):
        raise ValueError("stopped before the first step")
    monkeypatch.setattr(S.Simulation, "run", never)
    (tmp_path / "s.toml").write_text(FRAMED.replace('duration = "100 us"', 'duration = "2 s"'))
    r = runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")])
    assert "expected size: results.nc" in r.stdout and "stopped before the first step" in r.stderr
    (tmp_path / "s.toml").write_text(FRAMED)
    r = runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o2")])
    assert "expected size" not in r.stdout


def test_a_scenario_that_loads_nothing_is_said_to(tmp_path):
    """An empty block ran silently and printed 'the 10 largest contact peaks' of 1e-10 N."""
    (tmp_path / "s.toml").write_text('[assembly]\nkind = "chain"\nn = 3\n[run]\nduration = "10 us"\n')
    r = runner.invoke(app, ["run", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 0 and "nothing drives the assembly" in r.stderr


# ----------------------------------------------------------------- terminal tables


def test_tables_wrap_whole_when_the_output_is_redirected():
    """reproduce's table was cut to 'me...' with its output in a file: rich took 80 columns."""
    from rich.table import Table

    from granwave.cli import main

    assert not main.console.is_terminal
    t = Table(title="report vs granwave")
    t.add_column("id", no_wrap=True)
    for col in ("measured", "computed", "relative difference", "verdict"):
        t.add_column(col, no_wrap=col == "verdict")
    t.add_row("photoelastic.paper_c.hcp_wave_speed_from_peak_arrivals", "995 m/s", "1,064 m/s", "+6.9 %",
              "agrees within 10 %")
    with main.console.capture() as cap:
        main.console.print(t)
    text = cap.get()
    assert "…" not in text and "measured" in text and "relative difference" in text

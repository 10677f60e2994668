"""`granwave gauges` and `granwave brazil` as plain typer commands: outputs, and clear errors without tracebacks."""

import json
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from granwave.cli.rock import brazil, gauges

DATA = Path(str(resources.files("granwave").joinpath("data/rock")))
app = typer.Typer()
app.command("gauges")(gauges)
app.command("brazil")(brazil)
runner = CliRunner()


def test_gauges_command(tmp_path):
    r = runner.invoke(app, ["gauges", str(DATA / "marble_A_gauge_record.csv"), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "summary.json").read_text())
    assert abs(s["speed_m_per_s"] - 1210) < 2 * s["speed_error_m_per_s"]
    assert s["gauge_height_m"] == 0.007 and s["gauges"][0]["peak_load_N"] > 0
    assert (tmp_path / "gauges_strain.png").exists() and (tmp_path / "gauges_front.png").exists()


def test_gauges_bad_file_names_line_and_column(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("# position: 0 mm, 1 mm\ntime_us,a,b\n" + "".join(f"{k},1,2\n" for k in range(9)) + "9,1,oops\n")
    r = runner.invoke(app, ["gauges", str(p), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2
    assert "line 12" in r.output and "'b'" in r.output and "Traceback" not in r.output


def test_gauges_bad_units(tmp_path):
    r = runner.invoke(app, ["gauges", str(DATA / "marble_A_gauge_record.csv"), "--height", "7 kg",
                            "--out", str(tmp_path)])
    assert r.exit_code == 2 and "--height" in r.output


def test_brazil_command(tmp_path):
    r = runner.invoke(app, ["brazil", str(DATA / "table_a_virgin_strength.csv"), "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "A: the printed average 1114 is not the mean of its entries, 1132.5" in r.output
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["groups"]["C"]["mean"] == 1441.25


def test_brazil_from_loads(tmp_path):
    p = tmp_path / "loads.csv"
    p.write_text("grade,load_1,load_2\nX,4000,5000\n")
    r = runner.invoke(app, ["brazil", str(p), "--diameter", "1.25 in", "--thickness", "0.5 in", "--out",
                            str(tmp_path / "o")])
    assert r.exit_code == 0, r.output
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    expect = np.mean([2 * f / (np.pi * 0.03175 * 0.0127) for f in (4000, 5000)])
    assert s["groups"]["X"]["mean"] == pytest.approx(expect)


def test_brazil_bad_cell(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("grade,test_1\nA,1x\n")
    r = runner.invoke(app, ["brazil", str(p), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "line 2" in r.output and "'test_1'" in r.output and "Traceback" not in r.output


def test_brazil_refuses_entries_whose_mean_overflows(tmp_path):
    """Found by the fuzz: strengths near 1e308 wrote Infinity into summary.json with exit code 0."""
    from typer.testing import CliRunner

    from granwave.cli.main import app

    (tmp_path / "b.csv").write_text("grade,test_1,test_2\nA,1e308,1.5e308\n")
    r = CliRunner().invoke(app, ["brazil", str(tmp_path / "b.csv"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and r.stderr.startswith("error: ") and r.stderr.count("\n") == 1
    assert "not finite" in r.stderr and not (tmp_path / "o" / "summary.json").exists()

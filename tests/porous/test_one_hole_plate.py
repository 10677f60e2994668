"""Issue 25: a plate with one hole down its column has no attenuation k to fit; the run still writes what it measured."""

import json

from typer.testing import CliRunner

from granwave.cli.main import app

PLATE = """
[plate]
width = "110 mm"
height = "109 mm"
thickness = "6.4 mm"
zone_top = "25.4 mm"
zone_width = "10.0001 mm"
zone_depth = "10.0001 mm"
saturated = false

[holes]
geometry = "A"
pitch = "20 mm"
diameter = "10 mm"

[charge]
peak_force = "20 kN"
duration = "10 us"
width = "110 mm"

[run]
mesh_size = "3 mm"
rim_size = "1 mm"
angles = [0]
"""


def test_one_hole_plate_writes_its_outputs_and_says_why_it_has_no_k(tmp_path):
    f = tmp_path / "plate.toml"
    f.write_text(PLATE)
    r = CliRunner().invoke(app, ["porous", str(f), "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    assert "Traceback" not in r.output and "two or more holes" in r.output
    m = json.loads((tmp_path / "out" / "measurements.json").read_text())
    assert "two or more holes" in m["attenuation_error"] and "attenuation_k_per_mm" not in m
    assert (tmp_path / "out" / "frames" / "sequence.gif").is_file()

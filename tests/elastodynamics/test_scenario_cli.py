"""`granwave contact`: a scenario's bad fields are refused in one line that names them; a good one writes its files."""

import copy
import json

import pytest
from typer.testing import CliRunner

from granwave.cli.main import app
from granwave.elastodynamics import scenario

runner = CliRunner()

BASE = {
    "bodies": [dict(name="disc", shape="disk", centre=["0 mm", "10 mm"], radius="10 mm", thickness="6.35 mm",
                    size="1 mm", fine="0.5 mm"),
               dict(name="plane", shape="half-plane", corner=["-20 mm", "-10 mm"], width="40 mm", height="10 mm",
                    thickness="6.35 mm", size="1 mm", fine="0.5 mm")],
    "charge": dict(body="disc", kind="patch", at=["0 mm", "20 mm"], width="2 mm", force="500 N", pulse="half-sine",
                   duration="8 us"),
    "contact": [dict(slave="disc", master="plane")],
    "frames": dict(start="5 us", rate=200000, count=3, px_per_m=1000),
    "probes": [dict(at=["0 mm", "2 mm"])],
    "run": dict(t_end="16 us", mirror=True),
}


def _toml(spec) -> str:
    def val(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        return repr(v)
    out = []
    for key, table in spec.items():
        for t in (table if isinstance(table, list) else [table]):
            out.append(f"[[{key}]]" if isinstance(table, list) else f"[{key}]")
            out += [f"{k} = {val(v)}" for k, v in t.items()]
    return "\n".join(out) + "\n"


def _refused(tmp_path, spec, *words):
    f = tmp_path / "s.toml"
    f.write_text(_toml(spec))
    r = runner.invoke(app, ["contact", str(f), "--out", str(tmp_path / "out")])
    assert r.exit_code == 2, r.output
    line = r.output.strip()
    assert "\n" not in line and line.startswith("error:") and "Traceback" not in line
    for w in words:
        assert w in line, line
    return line


def test_overlapping_bodies_are_refused(tmp_path):
    s = copy.deepcopy(BASE)
    s["bodies"][0]["centre"] = ["0 mm", "9 mm"]
    _refused(tmp_path, s, "bodies[0] (disc) and bodies[1] (plane) overlap by 1 mm")


def test_a_negative_size_is_refused(tmp_path):
    s = copy.deepcopy(BASE)
    s["bodies"][1]["width"] = "-40 mm"
    _refused(tmp_path, s, "bodies[1].width")


def test_a_probe_outside_every_body_is_refused(tmp_path):
    s = copy.deepcopy(BASE)
    s["probes"] = [dict(at=["15 mm", "15 mm"])]
    _refused(tmp_path, s, "probes[0].at", "outside every body")


def test_a_mesh_too_coarse_for_the_pulse_is_refused_with_its_elements_per_wavelength(tmp_path):
    s = copy.deepcopy(BASE)
    s["bodies"][0]["size"] = "3 mm"
    line = _refused(tmp_path, s, "bodies[0].size", "elements per wavelength")
    assert "3.25 elements" in line           # the S wave's 8 us pulse is 9.74 mm long at 1217 m/s


def test_a_good_scenario_writes_its_histories_frames_and_summary(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(_toml(BASE))
    r = runner.invoke(app, ["contact", str(f), "--out", str(tmp_path / "out")])
    assert r.exit_code == 0, r.output
    out = tmp_path / "out"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["peak_normal_force_N"]["disc/plane"] > 20
    assert (out / "frames" / "sequence.gif").is_file() and len(summary["frames"]) == 4
    lines = (out / "contact.csv").read_text().splitlines()
    assert lines[0] == "time_s,disc/plane normal_N,disc/plane tangential_N,disc/plane length_m"
    rows = [list(map(float, x.split(","))) for x in lines[1:]]
    first = next(t for t, fn, *_ in rows if fn > 1.0)
    assert first > 0.9 * 20e-3 / 2135.0                  # no force before the P wave crosses the disc


def test_scenario_refuses_a_charge_on_no_body():
    s = copy.deepcopy(BASE)
    s["charge"]["body"] = "moon"
    with pytest.raises(ValueError, match="charge.body"):
        scenario.build(s)


def test_frames_at_adds_a_photographs_time_and_a_negative_one_is_refused(tmp_path):
    s = copy.deepcopy(BASE)
    s["frames"]["at"] = ["7.5 us"]
    assert 7.5e-6 in scenario.build(s).frame_times.round(12).tolist()
    s["frames"]["at"] = ["-5 us"]
    _refused(tmp_path, s, "frames.at")

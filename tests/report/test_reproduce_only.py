"""`granwave reproduce --only`: each id runs only what it needs (issue 14, item 5).

The experiments are replaced by fakes that count their calls, or raise when an id that does not need them
runs them, so each test takes seconds.
"""

from concurrent.futures import ThreadPoolExecutor

import pytest
from typer.testing import CliRunner

from granwave.cli.main import app
from granwave.dem.simulation import Simulation
from granwave.report import contact, granular, porous, rock, transfer
from granwave.report import reproduce as rp


def _refuse(what):
    def refuse(*a, **k):
        raise AssertionError(f"{what} ran for ids that do not need it")
    return refuse


@pytest.fixture
def no_dem(monkeypatch):
    """Every DEM run, in any report module, fails the test."""
    monkeypatch.setattr(Simulation, "__init__", _refuse("the DEM"))


def test_a_dbt_id_runs_no_dem_and_draws_only_its_kind(no_dem, monkeypatch, tmp_path):
    monkeypatch.setattr(porous, "start", _refuse("the porous plates"))
    rep = rp.run(["dbt.exponential.speed_rises_with_depth"])
    rows = rep.rows
    assert [r.id for r in rows] == ["dbt.exponential.speed_rises_with_depth"] and rows[0].status == "computed"
    assert list(rep.parts) == ["dbt"] and rep.parts["dbt"].figures == {"exponential"} and rep.notes == []
    paths = rep.write_figures(tmp_path)
    assert sorted(p.name for p in paths) == ["paperA_fig5.png", "paperA_fig6a.png", "paperA_fig6b.png"]


HCP = {"speed_vertical": 1000.0, "speeds": {}, "speed_leading_front": 900.0, "lead_speeds": {},
       "primary_drop_5D": 0.3, "C1 in block": 0.2, "C2 in block": 0.7, "primary_tangential_ratio": 0.0,
       "acute_ratio": 0.0, "inside_outside_ratio": 2.0}
CHAIN = {"speed": 1000.0, "initial_speed": 1100.0, "pulse_duration": 6e-5, "pulse_duration_middle": 7e-5,
         "wavelength": 0.06, "drop_5D": 0.2, "drops": {"entry of disc 2": 0.2, "exit of disc 2": 0.2},
         "transfer_coefficient": 0.95, "speeds": {granular.FRINGE: 1100.0}, "initial_speeds": {},
         "support_ratio": 0.0}


@pytest.fixture
def fake_granular(monkeypatch):
    """The HCP and chain experiments as fakes that count their runs; every other granular experiment refused."""
    calls = {"hcp": [], "chain": [], "calibrated": []}
    monkeypatch.setattr(granular, "hcp_run", lambda p, a=None: calls["hcp"].append(p) or f"HCP under {p}")
    monkeypatch.setattr(granular, "hcp_measures", lambda res: dict(HCP))
    monkeypatch.setattr(granular, "chain_run", lambda p, n=16: calls["chain"].append(p) or ("chain", list(range(n))))
    monkeypatch.setattr(granular, "chain_measures", lambda res, chain, p: dict(CHAIN))
    monkeypatch.setattr(granular, "chain_drops", lambda res, chain: dict(CHAIN["drops"]))

    def calibrated(speed, drop):
        calls["calibrated"].append((speed, drop))
        return granular.REPORT, "the fit"
    monkeypatch.setattr(granular, "calibrated", calibrated)
    monkeypatch.setattr(contact, "continuum", lambda: granular.REPORT)     # its fit runs the finite elements
    for name in ("geometry_1b_measures", "square_column", "square_centre", "hhcp_measures", "branch_measures",
                 "defect_measures", "random_measures"):
        monkeypatch.setattr(granular, name, _refuse(name))
    return calls


def test_a_granular_id_runs_its_experiment_and_calibrates_only_when_asked(fake_granular, tmp_path):
    rep = rp.run(["hcp.wave_speed_vertical"])
    rows = rep.rows
    assert [r.id for r in rows] == ["hcp.wave_speed_vertical"]
    assert fake_granular["calibrated"] == [] and fake_granular["chain"] == []
    # the report set and the three choices that touch the HCP ("supports off" does not)
    assert len(fake_granular["hcp"]) == 4
    assert rows[0].variants == {"report": 1000.0} and rows[0].sensitivity["supports off"] is None
    figs = rep.parts["granular"].figures
    assert set(figs.report) == {"hcp"} and figs.calibrated == {} and figs.calibration is None
    assert set(rep.parameter_sets) == {"report"}
    assert any("calibrated set was not run" in n for n in rep.notes)

    # an id the calibration is fitted to asks for it, once, and says so
    rep = rp.run(["chain.wave_speed_steady"])
    rows = rep.rows
    assert [r.id for r in rows] == ["chain.wave_speed_steady"] and len(fake_granular["calibrated"]) == 1
    assert set(rows[0].variants) == {"report", "calibrated", "continuum"}
    assert any("ran its calibration" in n for n in rep.notes)
    assert rep.parts["granular"].figures.calibration == "the fit" and set(rep.parameter_sets) == {
        "report", "calibrated", "continuum"}

    # the terminal and reproduce.md say what was left out
    r = CliRunner().invoke(app, ["reproduce", "--only", "hcp.wave_speed_vertical", "--out", str(tmp_path),
                                 "--no-figures"])
    assert r.exit_code == 0, r.output
    assert "--only: the calibrated set was not run" in " ".join(r.output.split())
    assert "the calibrated set was not run" in (tmp_path / "reproduce.md").read_text()


def test_a_bcc_id_runs_only_its_own_experiment_of_the_two(fake_granular, monkeypatch):
    columns = []
    monkeypatch.setattr(granular, "square_column", lambda p: columns.append(p) or {"off_column_ratio": 0.0})
    rows = rp.run(["bcc.single_column_only"]).rows          # the centre charge (square_centre) is refused
    assert [r.id for r in rows] == ["bcc.single_column_only"] and rows[0].computed is True
    assert len(columns) == 4                           # report, tangential on, large blocks, Hertz


def test_rows_are_exactly_the_ids_asked_and_only_their_parts_run(no_dem, monkeypatch):
    # the worked example's coefficients without their isolated DEM models; no packing may run
    monkeypatch.setattr(transfer.calibration, "measure", lambda test, t1, t2, t3: {1: 0.3, 2: 0.6, 3: 0.3})
    monkeypatch.setattr(transfer.calibration, "pulse_curve", _refuse("the pulse curve"))
    monkeypatch.setattr(rock, "_chains", _refuse("the marble chains"))
    rep = rp.run(["rock.brazilian_average_marble_C", "contact.", "transfer.lagrange_example",
                  "dbt.periodic.speed_settles"])
    rows = rep.rows
    want = [v["id"] for v in rp.reference_values() if v["id"].startswith("contact.") or v["id"] in (
        "rock.brazilian_average_marble_C", "transfer.lagrange_example", "dbt.periodic.speed_settles")]
    # Paper H's photographed observations are simulated (report.contact), the S2 front and the impulse split too
    computed = {"rock.brazilian_average_marble_C", "transfer.lagrange_example", "dbt.periodic.speed_settles",
                "contact.disc_halfplane_a_over_R", "contact.disc_disc_a_over_R", "contact.length_exp1_56us",
                "contact.length_exp3_84us", "contact.length_exp3_155us", "contact.lost_exp4_215us",
                "contact.reestablished_exp4_232us", "contact.s2s1_depth_exp1_113us", "contact.little_transfer_s_wave"}
    assert [r.id for r in rows] == want and computed < set(want)
    assert all(r.status != "not_reproduced" for r in rows if r.id in computed)
    assert not rep.parts["transfer"].figures                    # no packing ran: no transfer figures
    assert {k for k, p in rep.parts.items() if p.figures} == {"dbt", "rock", "contact"}
    assert set(rep.parts["rock"].figures) == {"brazil"}
    assert set(rep.parts["contact"].figures) == {"bounds", "simulated"}


def test_rock_figures_draw_only_the_parts_that_ran(tmp_path):
    out, figs = {}, {}
    rock._brazil(out, figs)
    assert [p.name for p in rock.figures(figs, tmp_path)] == ["rock_residual_strength.png"]


def test_a_plate_id_runs_only_its_plates(monkeypatch):
    ran = []

    def simulate(spec, keep_frames=False):
        ran.append(spec.name)
        # holes slow the front the less the steeper the ray, as the claim has it
        return {"spec": spec, "speeds": {th: 1000.0 if spec.geometry is None else 900.0 + th for th in porous.ANGLES}}
    monkeypatch.setattr(porous, "ProcessPoolExecutor", ThreadPoolExecutor)   # the fakes need no pickling
    monkeypatch.setattr(porous, "simulate", simulate)
    monkeypatch.setattr(porous, "shear_speed", _refuse("the shear run"))
    rows = rp.run(["porous.geomB_speed_rises_with_angle"]).rows
    assert [r.id for r in rows] == ["porous.geomB_speed_rises_with_angle"] and rows[0].computed is True
    assert sorted(ran) == ["B_12.7_6.3", "B_12.7_9.5", "unflawed"]
    monkeypatch.setattr(porous, "shear_speed", lambda: 1200.0)
    monkeypatch.setattr(porous, "simulate", _refuse("a plate"))
    assert [r.computed for r in rp.run(["homalite.plate_s_wave_speed"]).rows] == [1200.0]


def test_an_unknown_id_is_a_clear_value_error():
    with pytest.raises(ValueError, match=r"--only 'dbt.fig4a': no reference id is or starts with it; "
                                         r"the ids start with .*dbt\..*hcp\."):
        rp.run(["dbt.periodic.", "dbt.fig4a"])
    r = CliRunner().invoke(app, ["reproduce", "--only", "nope"])
    assert r.exit_code == 2 and "error: --only 'nope': no reference id" in r.output


def test_every_reference_id_belongs_to_exactly_one_family():
    """The registry (report.families, and the handlers' prefixes built on it) claims each id once."""
    handlers = rp._handlers()
    for v in rp.reference_values():
        owners = [name for name, (prefixes, _) in handlers.items() if v["id"].startswith(prefixes)]
        assert len(owners) == 1, (v["id"], owners)
    assert set(granular.AFFECTS["supports off"]) | set(granular.AFFECTS["large blocks"]) == {
        p.rstrip(".") for p in rp.GRANULAR_PREFIXES}


def test_the_frames_set_runs_only_when_asked(fake_granular, monkeypatch, tmp_path):
    """``--frames`` adds the parameter set calibrated from photographs (issue 27); without it, no id, prefix or
    full run calibrates on frames (half a minute of finite elements and inversions)."""
    from granwave.report import frames as report_frames

    asked = []

    def parameter_set(table):
        asked.append(1)
        return table(7e6, 1.0), "the frames set: a stand-in"
    monkeypatch.setattr(report_frames, "parameter_set", parameter_set)
    assert set(rp.run(["chain.wave_speed_steady"]).parameter_sets) == {"report", "calibrated", "continuum"}
    assert asked == []
    r = CliRunner().invoke(app, ["reproduce", "--only", "chain.wave_speed_steady", "--frames", "--out",
                                 str(tmp_path), "--no-figures"])
    assert r.exit_code == 0, r.output
    assert asked == [1]
    md = (tmp_path / "reproduce.md").read_text()
    assert "the frames set: a stand-in" in md and "| frames | " in md

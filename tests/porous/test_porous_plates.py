"""Paper G's plates in granwave.porous: porosity, the tables' data check, bad geometry, measurements, CLI."""

import json

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from granwave.porous import geometry as G
from granwave.porous import measure as Me
from granwave.porous import mesh as M
from granwave.porous import solver as S


@pytest.mark.parametrize("geometry", ["A", "B"])
def test_porosity_formula_matches_counted_hole_area(geometry):
    arr = G.HoleArray(geometry, 12.7e-3, 9.5e-3)
    c = arr.centres(0.5, 0.0, -1.0)
    inside = np.hypot(c[:, 0], c[:, 1] + 0.5) < 0.4      # count centres in a 0.4 m circle: ~3000 holes
    counted = inside.sum() * np.pi * arr.diameter ** 2 / 4 / (np.pi * 0.4 ** 2)
    assert arr.porosity == pytest.approx(counted, rel=0.015)
    assert G.porosity("B", 1.0, 0.5) / G.porosity("A", 1.0, 0.5) == pytest.approx(2 / np.sqrt(3))


def test_table_1_porosities_follow_the_report_formula_except_row_4():
    bad = [k for k, (g, p, d, eta, _) in enumerate(G.TABLES["Table 1"], 1)
           if abs(100 * G.porosity(g, p * 1e-3, d * 1e-3) - eta) > G.ROUNDING]
    assert bad == [4]


def test_data_check_lists_the_inconsistencies():
    text = " ".join(f["where"] + " " + f["what"] for f in G.data_check())
    assert "Table 1, row 4" in text and "22.5 %" in text
    assert "6.25" in text and "6.4" in text and "6.3" in text
    missing = [f for f in G.data_check() if f["where"] == "Table 4 vs Tables 1-3" and "lack" in f["what"]]
    assert {("12.7 mm" in f["what"] and "11 %" in f["what"]) for f in missing} == {True}
    assert len(missing) == 2                                  # dry and saturated


@pytest.mark.parametrize("pitch, diameter, word", [(12.7e-3, 13e-3, "overlap"), (12.7e-3, 12.7e-3, "touch"),
                                                   (6.3e-3, 6.2e-3, "too thin")])
def test_impossible_geometry_names_field_and_fix(pitch, diameter, word):
    with pytest.raises(ValueError, match=word) as e:
        G.HoleArray("A", pitch, diameter)
    assert "holes.diameter" in str(e.value) and "at most" in str(e.value)


def test_bad_inputs_are_refused():
    with pytest.raises(ValueError, match="geometry"):
        G.HoleArray("C", 12.7e-3, 6e-3)
    with pytest.raises(ValueError, match="saturated"):
        G.Plate(saturated=True)
    with pytest.raises(ValueError, match="zone"):
        G.Plate(width=100e-3, holes=G.HoleArray("A", 12.7e-3, 6e-3))
    with pytest.raises(ValueError, match="charge.duration"):
        S.Charge(duration=float("nan"))


def small(holes=None, saturated=False):
    return G.Plate(width=100e-3, height=110e-3, holes=holes, saturated=saturated, zone_top=12.7e-3,
                   zone_width=76.2e-3, zone_depth=63.5e-3)


def simulate(plate, size=2.5e-3):
    # the reproduction's a/10 on the column's rims, not the default a/20: half the steps
    pm = M.build(plate, size, rim_size=None if plate.holes is None else plate.holes.diameter / 20)
    model = S.assemble(pm, plate)
    times = np.arange(6e-6, 60e-6, 4e-6)
    r = S.run(model, S.Charge(), times[-1] + 1e-7, frame_times=times)
    return r, Me.frame_images(r, px_per_m=1000.0)


@pytest.fixture(scope="module")
def runs():
    return {"flat": simulate(small()), "A": simulate(small(G.HoleArray("A", 12.7e-3, 11.1e-3))),
            "wet": simulate(small(G.HoleArray("A", 12.7e-3, 11.1e-3), True))}


def test_fringe_front_speed_of_unflawed_plate_is_c_p(runs):
    r, frames = runs["flat"]
    assert Me.front_speed(r, frames, 0.0) == pytest.approx(G.P_SPEED, rel=0.02)


def test_holes_slow_the_front_and_water_fills_them(runs):
    v0 = Me.front_speed(*runs["flat"], 0.0)
    dry = Me.front_speed(*runs["A"], 0.0) / v0
    assert dry < 0.9                                            # 60 % porous: the front is clearly slower
    assert runs["wet"][0].model.pm.fluid.any() and not runs["A"][0].model.pm.fluid.any()
    assert np.isnan(runs["A"][1][5].fringe_order).mean() > 0.1  # the holes show as no material


def test_attenuation_fit_recovers_k_and_spreading():
    y = np.linspace(0.02, 0.2, 8)
    k, n0 = Me.fit_attenuation(y, 3.0 * np.exp(-7.0 * y) / np.sqrt(y))
    assert k == pytest.approx(7.0) and n0 == pytest.approx(3.0)


def test_unflawed_plate_has_no_material_attenuation(runs):
    # the peak fringe order below the charge falls mostly as 1/sqrt(y): k is small once the spreading is
    # removed, while a fit without the sqrt(y) finds ~ 1/(2 y) more
    r, _ = runs["flat"]
    y = np.linspace(30e-3, 90e-3, 7)
    n = Me.peak_along(r, y)
    k, _ = Me.fit_attenuation(y, n)
    naive = -np.polyfit(y, np.log(n), 1)[0]                   # the same fit without the sqrt(y) spreading
    assert abs(k) < 8.0                                        # 1/m: below 0.008/mm (near field, coarse mesh)
    assert naive > k + 5.0


def test_hole_fringe_orders_fall_down_the_column(runs):
    a = Me.hole_attenuation(runs["A"][0])
    assert a.y.size >= 4 and a.normalised[0] == 1.0 and a.normalised[-1] < 0.7
    assert np.isfinite(a.k)


def test_camera_times_follow_paper_g_captions():
    from granwave.report.photoelastic import paper_g_camera_times
    t = paper_g_camera_times()
    assert t.size == 20
    assert t[6] == pytest.approx(51e-6, abs=2e-6) and t[9] == pytest.approx(68.6e-6, abs=6e-6)


def test_cli_writes_outputs_and_refuses_bad_files(tmp_path):
    from granwave.cli.porous import porous
    app = typer.Typer()
    app.command("porous")(porous)
    app.command("other")(lambda: None)
    bad = tmp_path / "bad.toml"
    bad.write_text('[holes]\npitch = "12.7 mm"\ndiameter = "13 mm"\n')
    res = CliRunner().invoke(app, ["porous", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "holes.diameter" in res.output and "at most" in res.output
    bad.write_text('[holes]\npitch = "12.7 s"\ndiameter = "3 mm"\n')
    res = CliRunner().invoke(app, ["porous", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "holes.pitch" in res.output
    good = tmp_path / "p.toml"
    good.write_text('[plate]\nwidth = "100 mm"\nheight = "110 mm"\nzone_top = "12.7 mm"\nzone_width = "76.2 mm"\n'
                    'zone_depth = "63.5 mm"\n[holes]\ngeometry = "B"\npitch = "25.4 mm"\ndiameter = "12.7 mm"\n'
                    '[run]\nmesh_size = "3 mm"\nrim_size = "1.5 mm"\nangles = [0]\n')
    res = CliRunner().invoke(app, ["porous", str(good), "--out", str(tmp_path / "o"), "--no-gif"])
    assert res.exit_code == 0, res.output
    m = json.loads((tmp_path / "o" / "measurements.json").read_text())
    assert m["porosity"] == pytest.approx(G.porosity("B", 25.4e-3, 12.7e-3))
    assert m["rim_element_m"] == pytest.approx(1.5e-3)
    assert (tmp_path / "o" / "fields.nc").exists() and (tmp_path / "o" / "frames" / "frame_20.png").exists()


def test_data_check_flags_table_4_against_its_text():
    found = [f for f in G.data_check() if f["where"] == "Table 4 vs Paper G text, 'Attenuation'"]
    assert len(found) == 1 and "0.078" in found[0]["what"] and "0.107" in found[0]["what"]


def test_reproduction_plates_follow_the_tables():
    from granwave.report import porous as R
    names = {s.name for s in R.specs()}
    assert "A_12.7_6.8" not in names                           # Table 1 row 4 is left out
    assert {"A_12.7_4.75", "A_12.7_4.75_wet", "A_12.7_6.8_wet", "B_12.7_9.5"} <= names
    assert R.table4_spec("A", 12.7, False, 11).diameter_mm == pytest.approx(4.75, abs=0.01)


def test_plate_file_reader_converts_units_and_names_the_bad_field():
    from granwave.errors import GranwaveError
    from granwave.porous import plate_file

    s = plate_file.parse({"holes": {"pitch": "0.5 in", "diameter": "6.3 mm"}, "charge": {"duration": "0.01 ms"}})
    assert s.plate.holes.pitch == pytest.approx(12.7e-3) and s.charge.duration == pytest.approx(10e-6)
    assert s.mesh_size == 2e-3 and s.angles == [0.0, 15.0, 30.0] and s.plate.width == pytest.approx(254e-3)
    with pytest.raises(GranwaveError) as e:
        plate_file.parse({"holes": {"pitch": "12.7 mm"}})
    assert e.value.field == "holes.diameter" and str(e.value).startswith("plate file field holes.diameter:")
    with pytest.raises(GranwaveError, match="run.mesh_size") as e:
        plate_file.parse({"run": {"mesh_size": "2 s"}})
    assert "\n" not in str(e.value)
    with pytest.raises(GranwaveError, match="run.angles.0"):
        plate_file.parse({"run": {"angles": [95]}})
    assert s.rim_size is None
    assert plate_file.parse({"holes": {"pitch": "12.7 mm", "diameter": "6 mm"},
                             "run": {"rim_size": "0.1 mm"}}).rim_size == pytest.approx(1e-4)
    with pytest.raises(GranwaveError, match="run.rim_size: .* radius / 200") as e:
        plate_file.parse({"holes": {"pitch": "12.7 mm", "diameter": "6 mm"}, "run": {"rim_size": "1 um"}})
    assert "\n" not in str(e.value)


@pytest.mark.parametrize("theta", [0.0, 15.0, 30.0, 60.0])
def test_zone_window_is_where_the_ray_runs_inside_the_porous_zone(theta):
    """The ray from the charge at theta against the zone's rectangle, found by walking along it (not by the
    formula): at 30 and 60 deg the zone's side (half its width), not its bottom, ends the window."""
    from types import SimpleNamespace

    plate = G.Plate()                                  # zone 152.4 x 152.4 mm, 25.4 mm below the charge
    near, far = Me.zone_window(SimpleNamespace(model=SimpleNamespace(plate=plate)), theta)
    s = np.linspace(0, 0.5, 500_001)
    x, y = np.outer(s, Me.ray(theta)).T
    inside = (np.abs(x) <= plate.zone_width / 2) & (y <= -plate.zone_top) & (y >= -plate.zone_top - plate.zone_depth)
    assert near == pytest.approx(s[inside][0], abs=2e-6) and far == pytest.approx(s[inside][-1], abs=2e-6)
    if theta >= 30:
        assert far == pytest.approx(plate.zone_width / 2 / np.sin(np.radians(theta)))


def test_frame_pictures_are_anti_aliased_towards_the_converged_picture(runs):
    """The mean intensity over s x s samples of a pixel converges as s grows; one sample a pixel (aliasing)
    is further from the converged picture than the 4 x 4 mean the CLI writes."""
    r, _ = runs["A"]
    k = 8                                               # a frame with the front inside the plate
    pic = {s: list(Me.frame_pictures(r, 1000.0, s))[k][1] for s in (1, 4, 8)}
    err = {s: np.abs(pic[s] - pic[8]).mean() for s in (1, 4)}
    assert err[4] < 0.5 * err[1]
    assert pic[4].min() >= 0 and pic[4].max() <= 1 and np.isfinite(pic[4]).all()


def test_frame_labels_are_white_on_black(tmp_path):
    from PIL import Image

    from granwave.cli.porous import save_pictures

    grey = np.full((200, 300), 0.9)                     # a bright plate, where a yellow label did not read
    (png,) = save_pictures([(51e-6, grey)], tmp_path, gif=False)
    img = np.asarray(Image.open(png).convert("L")).astype(int)
    box = img[:20, :150]
    assert (box == 0).mean() > 0.5 and (box == 255).any()           # text on a black box

"""Bad input gets one line naming it: frames of different sizes, times not increasing, fewer frames than free
parameters, an assembly that does not match the detected disks (by how much), and a fit that does not converge
(its last parameters and residual, never a silent result)."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from granwave.cli.main import app
from granwave.photoelastic import detect
from granwave.sequence import forcefit, frames, layout, model
from seqdata import PX_PER_M, hertz_chain, scenario, write_frames

runner = CliRunner()


def one_line(result) -> str:
    text = result.output.strip()
    assert result.exit_code != 0 and "Traceback" not in text
    assert len(text.splitlines()) == 1, text
    return text


def test_frames_of_different_sizes(tmp_path):
    from PIL import Image
    d = hertz_chain()
    paths, times = write_frames(d, tmp_path, [0, 1])
    Image.open(paths[1]).crop((0, 0, 20, 30)).save(paths[1])
    with pytest.raises(ValueError, match="same size"):
        frames.read_frames(paths, frames.read_times(times, 2))
    r = runner.invoke(app, ["calibrate-frames", *map(str, paths), "--out", str(tmp_path / "o"), "--times", str(times),
                            "--pixel-size", f"{1e3 / PX_PER_M} mm", "--radius", "10,14"])
    assert "frame_02.png is 20 x 30 px" in one_line(r)


def test_times_not_increasing(tmp_path):
    t = tmp_path / "t.csv"
    t.write_text("time_s\n1e-5\n3e-5\n2e-5\n")
    with pytest.raises(ValueError, match="frame 3 at 2e-05 s comes at or before frame 2"):
        frames.read_times(t)
    with pytest.raises(ValueError, match="not increasing"):
        frames.check_times([0.0, 0.0])
    with pytest.raises(ValueError, match="frame rate"):
        frames.times_from_rate(3, -1e5)


def test_fewer_frames_than_free_parameters():
    d = hertz_chain()
    m = model.Model(d.assembly, model.Spec("hertz", ("modulus", "cn", "peak"), load_on=(0,)), d.seq.times[:2])
    two = forcefit.Samples(d.samples.force[:2], d.samples.sigma[:2], d.samples.rms[:2])
    with pytest.raises(ValueError, match=r"2 frames for 3 free parameters \(modulus, cn, peak\)"):
        forcefit.fit(m, two)


def test_assembly_that_does_not_match_says_by_how_much(tmp_path):
    d = hertz_chain()
    found = detect.detect_disks(d.seq.particles[0], (10, 14))
    assert found.n == 5
    from granwave.io import scenario as scn
    good = scn.build_assembly(scn.load(scenario(tmp_path))[0])
    place = layout.match(good, found, PX_PER_M)
    assert np.allclose(place.to_px(good.positions), layout.disks_in_frame(d.assembly, d.view.place).centres, atol=0.5)
    shifted = scn.build_assembly(*scn.load(scenario(tmp_path, shift=(2, 0.006))))
    px = 0.006 * PX_PER_M
    with pytest.raises(ValueError, match=rf"disk 2 of the scenario lies {px:.1f} px \({px / 12:.0%} of its radius\)"):
        layout.match(shifted, found, PX_PER_M)


def test_a_fit_that_does_not_converge_says_so_with_its_last_parameters():
    d = hertz_chain()
    m = model.Model(d.assembly, model.Spec("hertz", ("modulus", "peak"), {"modulus": 2e9, "peak": 500.0},
                                           load_on=(0,)), d.seq.times)
    f = forcefit.fit(m, d.samples, max_nfev=2)
    assert not f.converged
    assert "did not converge after 2 evaluations" in f.message
    assert "modulus = 2" in f.message and "chi^2" in f.message


def test_cli_end_to_end_and_its_outputs(tmp_path):
    import xarray as xr
    d = hertz_chain()
    paths, times = write_frames(d, tmp_path / "frames", range(6))      # six frames keep it quick
    out = tmp_path / "out"
    r = runner.invoke(app, ["calibrate-frames", *map(str, paths), "--out", str(out), "--times", str(times),
                            "--pixel-size", f"{1e3 / PX_PER_M} mm", "--scenario", str(scenario(tmp_path)),
                            "--law", "hertz", "--free", "modulus,peak", "--start", "modulus=3 GPa,cn=0,peak=0.8 kN",
                            "--blur", "0.7", "--no-image", "--bootstrap", "0", "--folds", "0"])
    assert r.exit_code == 0, r.output
    cal = json.loads((out / "calibration.json").read_text())
    v = cal["force_fit"]["values"]
    assert abs(v["modulus"] / 4.8e9 - 1) < 0.05 and abs(v["peak"] / 1e3 - 1) < 0.05
    assert cal["force_fit"]["passes_residual_test"] and len(cal["residual_per_frame"]["force_fit_forces"]) == 6
    ds = xr.open_dataset(out / "histories.nc", engine="h5netcdf")
    assert ds.sizes["frame"] == 6 and ds.sizes["contact"] == len(d.model.contacts)
    k = int(np.argmax(ds.sample.values[:, 0]))
    assert abs(ds.fitted_at_frame.values[k, 0] / ds.sample.values[k, 0] - 1) < 0.1
    for name in ("histories.png", "frames.png", "residuals.png"):
        assert (out / name).stat().st_size > 1000
    # the same frames with too many free parameters for two of them
    r = runner.invoke(app, ["calibrate-frames", *map(str, paths[:2]), "--out", str(out), "--frame-rate", "50000",
                            "--pixel-size", f"{1e3 / PX_PER_M} mm", "--scenario", str(scenario(tmp_path)),
                            "--free", "kn,cn,peak"])
    assert "2 frames for 3 free parameters" in one_line(r)


def test_the_assembly_detected_in_the_first_frame_is_the_drawn_one_with_its_contacts_closed():
    d = hertz_chain()
    found = detect.detect_disks(d.seq.particles[0], (10, 14))
    a, place = layout.from_disks(found, PX_PER_M, 6.35e-3, d.assembly.materials[0])
    drawn = layout.disks_in_frame(d.assembly, d.view.place).centres
    assert np.allclose(place.to_px(a.positions), drawn, atol=0.5)          # within half a pixel
    pairs = layout.touching(a.positions, a.radii)
    assert len(pairs) == 4
    gap = np.hypot(*(a.positions[pairs[:, 1]] - a.positions[pairs[:, 0]]).T) - a.radii[pairs].sum(axis=1)
    assert np.all(np.abs(gap) < 1e-6 * a.radii[0])          # touching: 1e-8 m, 0.1 N of prestress at 6.4e6 N/m
    assert a.tags["charge"] == [int(a.ids[np.argmax(a.positions[:, 1])])]   # the top disk
    # the radius from the touching disks' spacing, not from their blurred rims (a pixel short at 12 px)
    assert abs(a.radii[0] / d.assembly.radii[0] - 1) < 0.02 and abs(found.radii.mean() / 12 - 1) > 0.05

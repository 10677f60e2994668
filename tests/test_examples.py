"""Every file in examples/ is loaded and run, through the library's own pipelines, each pinned to physics.

Where the full example is long, the test runs it small by an override (a coarser mesh, a smaller grid), never by
editing the file.  ``test_every_example_is_covered`` fails when a file is added to examples/ without a test here.
"""

import copy
import json
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from granwave import materials as mat

EXAMPLES = Path(__file__).parents[1] / "examples"
COVERED = {
    "hcp_pulse.toml": "test_hcp_pulse_scenario_runs_at_the_chain_speed_and_mirror_symmetric",
    "branch_sweep.toml": "test_branch_sweep_transfers_less_round_a_sharper_turn",
    "branch_sweep_figure.py": "test_branch_sweep_transfers_less_round_a_sharper_turn",
    "branch_sweep.png": "test_branch_sweep_transfers_less_round_a_sharper_turn",
    "porous_plate_A_12_7.toml": "test_porous_plate_file_front_is_slower_than_the_solid_and_fades_down_the_holes",
    "make_fit_examples.py": "test_fit_examples_are_what_the_script_makes_and_fit_back_to_their_loads",
    "fringes_400N.csv": "test_fit_examples_are_what_the_script_makes_and_fit_back_to_their_loads",
    "disk_four_contacts.png": "test_fit_examples_are_what_the_script_makes_and_fit_back_to_their_loads",
    "disk_four_contacts.txt": "test_fit_examples_are_what_the_script_makes_and_fit_back_to_their_loads",
    "make_marble_gauge_record.py": "test_marble_gauge_record_script_writes_a_record_at_the_calibrated_speed",
    "contact_disc_halfplane.toml": "test_contact_example_touches_when_the_p_wave_arrives",
}


def test_every_example_is_covered():
    assert sorted(p.name for p in EXAMPLES.iterdir() if p.is_file()) == sorted(COVERED)
    assert set(COVERED.values()) <= set(globals())


def _disk_mass(diameter=25.4e-3, thickness=6.35e-3, m=mat.HOMALITE_100):
    return m.density * np.pi * (diameter / 2) ** 2 * thickness


def _run_example(name: str, tmp_path, replace: tuple[str, str] | None = None):
    """A scenario example through the run pipeline (``replace``: one line of it overridden)."""
    from granwave import pipeline
    from granwave.io import scenario as scn

    path = EXAMPLES / name
    if replace:
        text = path.read_text()
        assert replace[0] in text
        path = tmp_path / name
        path.write_text(text.replace(*replace))
    sc, base = scn.load(path)
    sim = pipeline.prepare(sc, base)
    sim.run(steps=scn.n_steps(sim, sc))
    return sim.result()


def _budget_error(res) -> float:
    """Largest |work of the loads - (kinetic + elastic + dissipated)| over the run, relative to the work."""
    e = res.energy
    held = e["kinetic"] + e["elastic"] + e["local_damping"] + e["friction"] + e["global_damping"]
    assert e["work_of_loads"][-1] > 0
    return float(np.max(np.abs(held - e["work_of_loads"])) / e["work_of_loads"][-1])


def test_hcp_pulse_scenario_runs_at_the_chain_speed_and_mirror_symmetric(tmp_path):
    from granwave import pipeline

    res = _run_example("hcp_pulse.toml", tmp_path)
    paths, waves = pipeline.write_run(res, tmp_path)
    assert all(Path(p).exists() for p in paths.values())
    assert json.loads(paths["waves"].read_text()) == json.loads(json.dumps(waves))
    # the primary chains carry the pulse at about the long-wave speed of a chain, D sqrt(K_n / m) (Paper C)
    bar = 25.4e-3 * np.sqrt(6.4e6 / _disk_mass())
    speeds = [p["peak_arrival"]["speed_m_per_s"] for ld in waves["loads"] for p in ld["paths"]
              if "speed_m_per_s" in p.get("peak_arrival", {})]
    assert speeds and all(0.75 * bar < s < 1.1 * bar for s in speeds), (speeds, bar)
    # the block, its frame and its charge are mirror-symmetric about the vertical through the charge
    a = res.assembly
    x0 = a.positions[a.index_of(a.tags["charge"])[0], 0]

    def place(d, mirrored=False):
        x, y = a.positions[a.index_of([d])[0]]
        return (round(2 * x0 - x if mirrored else x, 6), round(y, 6))
    peaks = {frozenset((place(i), place(j))): f for (i, j), f in zip(res.peak_pairs, res.peak_normal)}
    loaded = [(i, j, f) for (i, j), f in zip(res.peak_pairs, res.peak_normal) if f > 50.0]
    assert len(loaded) > 20
    for i, j, f in loaded:
        assert peaks[frozenset((place(i, True), place(j, True)))] == pytest.approx(f, rel=1e-6)


def test_hcp_pulse_without_friction_balances_its_energy(tmp_path):
    """The example with its tangential springs off (an override): the pulse's work is what the block holds plus
    what its dashpots took, to 1 %."""
    res = _run_example("hcp_pulse.toml", tmp_path, ("tangential_stiffness_ratio = 1.0", "tangential_stiffness_ratio = 0"))
    assert _budget_error(res) < 0.01


@pytest.mark.xfail(strict=True, reason="with tangential springs and friction on, kinetic + elastic + dissipated "
                                       "exceeds the work of the loads by 5-7 % (the engine's friction or tangential "
                                       "energy; its owner's to fix)")
def test_hcp_pulse_with_friction_balances_its_energy(tmp_path):
    assert _budget_error(_run_example("hcp_pulse.toml", tmp_path)) < 0.01


def test_branch_sweep_transfers_less_round_a_sharper_turn(tmp_path):
    """The sweep file as given parses at every point; two of its angle pairs, one replicate (a smaller grid passed
    as an override), run through the sweep's own point pipeline into a table that the figure script draws."""
    from granwave import sweep

    full = sweep.load(EXAMPLES / "branch_sweep.toml")
    assert len(full.points) == 4 * 2 * 4
    text = (EXAMPLES / "branch_sweep.toml").read_text()
    grid = ('[grid]\n"assembly.theta1" = [30, 75]\n"assembly.theta2" = [60]\n\n'
            '[sample]\nn = 1\nseed = 1\n"contact.friction" = { low = 0.3, high = 0.7 }\n\n')
    small = tmp_path / "small.toml"
    small.write_text(text[:text.index("[grid]")] + grid + text[text.index("[measure]"):])
    sw = sweep.load(small)
    assert sw.base_data == full.base_data
    folders = []
    for p in sw.points:
        data = copy.deepcopy(sw.base_data)
        for f, v in p["values"].items():
            sweep.set_field(data, f, v)
        folders.append(tmp_path / "points" / sweep.point_key(sw, p))
        got = sweep.run_point(data, str(sw.base_dir), sw.spec.measure.model_dump_json(), str(folders[-1]))
        assert "error" not in got, got
    table = sweep.gather(sw, folders)
    r = table["ratio_branch1"].values.ravel()
    # Paper F: the sharper the turn into a branch, the less of the stem's load it takes
    assert 0 < r[1] < r[0] < 1
    nc = tmp_path / "table.nc"
    table.to_netcdf(nc, engine="h5netcdf")
    out = subprocess.run([sys.executable, str(EXAMPLES / "branch_sweep_figure.py"), str(nc), str(tmp_path / "f.png")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    assert (EXAMPLES / "branch_sweep.png").read_bytes()[:4] == b"\x89PNG"      # the shipped figure of the full sweep


def test_porous_plate_file_front_is_slower_than_the_solid_and_fades_down_the_holes():
    """The plate file through the library reader and the report's plate pipeline, on a 4 mm mesh (an override of
    its 2 mm) and the theta = 0 ray only."""
    from granwave.porous import geometry as G
    from granwave.porous import plate_file
    from granwave.porous.experiment import run_plate
    from granwave.report.photoelastic import paper_g_camera_times

    setup = plate_file.load(EXAMPLES / "porous_plate_A_12_7.toml")
    assert setup.mesh_size == pytest.approx(2e-3) and setup.angles == [0, 15, 30]
    assert setup.plate.porosity == pytest.approx(np.pi * 6.3 ** 2 / 4 / 12.7 ** 2, rel=1e-9)   # square array A
    run = run_plate(setup.plate, setup.charge, paper_g_camera_times(), [0.0], mesh_size=4e-3)
    solid = run_plate(G.Plate(), setup.charge, paper_g_camera_times(), [0.0], mesh_size=4e-3)
    # the unflawed plate's front runs at its P speed; the holes slow it, the front keeping to the ligaments
    v0, v = solid.speeds[0.0], run.speeds[0.0]
    assert v0 == pytest.approx(G.P_SPEED, rel=0.03)
    assert 0.8 < v / v0 < 0.97, (v, v0)
    # the peak fringe order falls hole by hole down the column below the charge
    n = run.attenuation.normalised
    assert n[0] == 1.0 and n[-1] < 0.7 and run.attenuation.k > 0


def test_fit_examples_are_what_the_script_makes_and_fit_back_to_their_loads(tmp_path, monkeypatch):
    from matplotlib import image as mpimg

    from granwave.photoelastic import contact, fit, inversion

    script = runpy.run_path(str(EXAMPLES / "make_fit_examples.py"))      # not as __main__: writes nothing yet
    script["fringes"].__globals__["HERE"] = tmp_path
    csv, png = script["fringes"](), script["image"]()
    shipped = np.loadtxt(EXAMPLES / "fringes_400N.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(np.loadtxt(csv, delimiter=",", skiprows=1), shipped, rtol=1e-8)
    assert (tmp_path / "disk_four_contacts.txt").read_text() == (EXAMPLES / "disk_four_contacts.txt").read_text()
    np.testing.assert_allclose(mpimg.imread(png), mpimg.imread(EXAMPLES / "disk_four_contacts.png"), atol=1 / 255)
    # the Shukla-Nigam fit of the shipped fringes finds the 400 N that made them, and no tangential load
    h, r, t = mat.HOMALITE_100, 12.7e-3, 6.35e-3
    dl = contact.delta(r, r, h.youngs_modulus, h.poisson_ratio, h.youngs_modulus, h.poisson_ratio)
    f = fit.fit_contact(*shipped.T, dl, t, h.fringe_value)
    assert f.normal_load == pytest.approx(400.0, rel=1e-6) and abs(f.tangential_load) < 1e-6
    # the four shipped forces balance (the disk is in equilibrium): force and moment sums vanish
    info = dict(line.split(" ", 1) for line in (EXAMPLES / "disk_four_contacts.txt").read_text().splitlines())
    c = np.array(info["centre"].split(","), float)
    pts = np.array([p.split(",") for p in info["contacts"].split(";")], float)
    ang = inversion.contact_angles_from_points(tuple(c), float(info["radius_px"]), [tuple(p) for p in pts])
    fn, ft = (np.array(info[k].split(","), float) for k in ("normal_N", "tangential_N"))
    n = np.stack([np.cos(ang), np.sin(ang)], 1)               # outward normals at the contacts
    tvec = np.stack([-np.sin(ang), np.cos(ang)], 1)
    total = -(fn[:, None] * n).sum(0) + (ft[:, None] * tvec).sum(0)
    assert np.abs(total).max() < 1e-3 * fn.max() and abs(ft.sum()) < 1e-3 * fn.max()


def test_marble_gauge_record_script_writes_a_record_at_the_calibrated_speed(tmp_path):
    from granwave.report.rock import GRADES
    from granwave.rock import gauges

    script = runpy.run_path(str(EXAMPLES / "make_marble_gauge_record.py"))
    out = tmp_path / "record.csv"
    script["main"](out)
    an = gauges.analyse(gauges.read_csv(out))
    # the chain was calibrated to marble A's speed; its noisy gauges give it back within their own error
    assert abs(an.speed - GRADES["A"].target_speed) < max(3 * an.speed_error, 0.03 * GRADES["A"].target_speed)


def test_contact_example_touches_when_the_p_wave_arrives():
    """The disc's contact force rises as its centre charge's P wave reaches the half-plane (run to 30 us, no frames)."""
    import tomllib

    from granwave.elastodynamics import scenario

    spec = tomllib.loads((EXAMPLES / "contact_disc_halfplane.toml").read_text())
    spec["run"]["t_end"] = "30 us"
    del spec["frames"]
    run = scenario.run(scenario.build(spec))
    f, t = run.contact["disc/plane"]["normal"], run.time
    arrival = (25.4e-3 - 2e-3) / mat.HOMALITE_100.plate_wave_speeds()[0]      # the rim, from the borehole's wall
    assert t[np.flatnonzero(f > 0.01 * f.max())[0]] == pytest.approx(arrival, rel=0.05)
    assert t[np.argmax(f)] == pytest.approx(arrival + 5.9e-6 / 2, rel=0.05)    # the half-sine's peak follows

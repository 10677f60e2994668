"""The report's assemblies, the wave measurements, calibration and the granular reproduction."""

import json
from dataclasses import replace

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.dem.deposition import random_packing
from granwave.dem.supports import frame_walls
from granwave.analysis import calibration, fabric, waves
from granwave.report import granular as G

D = asm.lattices.DIAMETER


def test_lattice_coordination_and_contact_angles():
    assert set(fabric.coordination(asm.chain(6))) == {1, 2}
    sq = fabric.coordination(asm.square(5, 5))
    assert sq.max() == 4 and (sq == 4).sum() == 9
    h = asm.hcp(7, 9)
    c = fabric.coordination(h)
    assert c.max() == 6 and (c == 6).sum() > 0.4 * h.n
    # HCP contact angles: every branch vector is at a multiple of 60 degrees
    ang = np.degrees(np.arctan2(*fabric.branch_vectors(h)[:, ::-1].T)) % 60
    assert np.allclose(np.minimum(ang, 60 - ang), 0, atol=1e-6)


def test_geometry_1b_touches_three_and_spans_2_73_diameters():
    a = asm.geometry_1b(4)
    c = fabric.coordination(a)
    assert np.all(c[1:-1] == 3)
    p1 = a.positions[0] + [0, a.radii[0]]                  # the charge on top of X
    i, j = a.tags["point6"]
    p6 = (a.positions[i] + a.positions[j]) / 2
    assert (p1[1] - p6[1]) / D == pytest.approx(1 + np.sqrt(3), rel=1e-9)


def test_hhcp_coordination_four_and_five():
    c = fabric.coordination(asm.hhcp(8, 9))
    inner = c[c >= 4]
    assert set(np.unique(inner)) == {4, 5} and (inner == 5).sum() > (inner == 4).sum()


@pytest.mark.parametrize("t1, t2", [(30, 30), (45, 75), (90, 30)])
def test_branch_chain_angles(t1, t2):
    a = asm.branch_chain(t1, t2)
    j = a.index_of(a.tags["junction"])[0]
    stem_prev = a.index_of([a.tags["stem"][0]])[0]
    for tag, th in (("branch1", t1), ("branch2", t2)):
        nxt = a.index_of([a.tags[tag][1]])[0]
        assert fabric.branch_angle(a.positions[stem_prev], a.positions[j], a.positions[nxt]) == pytest.approx(th)
    assert fabric.coordination(a)[j] == 3


def test_branch_chain_refuses_overlapping_branches():
    with pytest.raises(ValueError, match="overlap"):
        asm.branch_chain(15, 15)


def test_random_packing_is_reproducible_and_settled():
    a = random_packing(40, seed=3, polydispersity=0.2)
    b = random_packing(40, seed=3, polydispersity=0.2)
    assert np.array_equal(a.positions, b.positions)
    # a deposit at rest: in its box, under gravity, it stays put (a surface disk may creep a little as its
    # friction history is rebuilt from zero in the new run)
    from granwave.dem import ContactLaw, Loading, Simulation
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6, friction=0.3, normal_damping=5.0),
                     Loading(walls=frame_walls(a), gravity=(0.0, -9.81)))
    sim.run(duration=0.02)
    moved = np.hypot(*(sim.pos[sim.rank] - a.positions).T)
    assert np.median(moved) < 5e-3 * D and moved.max() < 0.1 * D
    assert not np.array_equal(a.positions, random_packing(40, seed=4, polydispersity=0.2).positions)


def test_voids_and_inclusions():
    base = asm.hcp(6, 7)
    target = asm.centreline(base, below=1, count=2)
    assert all(abs(base.positions[base.index_of([t])[0], 0]) < 1e-12 for t in target)
    v = asm.with_voids(base, target)
    assert v.n == base.n - 2 and not set(target) & set(v.ids.tolist())
    inc = asm.with_inclusions(base, target)
    assert [inc.materials[inc.material[k]].name for k in inc.index_of(target)] == ["steel", "steel"]


def test_fabric_tensor_of_isotropic_and_square_packings():
    f = fabric.fabric_tensor(fabric.branch_vectors(asm.hcp(20, 21)))
    assert np.allclose(f, np.eye(2) / 2, atol=0.02)
    sq = fabric.fabric_tensor(fabric.branch_vectors(asm.square(6, 6)))
    assert np.allclose(sq, np.eye(2) / 2, atol=1e-12)
    col = fabric.fabric_tensor(fabric.branch_vectors(asm.chain(5)))
    assert np.allclose(col, [[0, 0], [0, 1]])


def test_analysis_recovers_known_speed_and_duration_from_synthetic_signals():
    c, dur = 950.0, 110e-6
    t = np.linspace(0, 2e-3, 4001)
    x = np.arange(8) * D
    pulse = lambda s: np.where((s > 0) & (s < dur), np.sin(np.pi * s / dur) ** 2, 0.0)
    forces = np.stack([800 * 0.9 ** k * pulse(t - x[k] / c - 1e-4) for k in range(8)], axis=1)
    arr = [waves.arrival_time(t, forces[:, k]) for k in range(8)]
    assert waves.wave_speed(x, arr).speed == pytest.approx(c, rel=1e-3)
    front = [waves.arrival_time(t, forces[:, k], 0.5) for k in range(8)]
    assert waves.wave_speed(x, front).speed == pytest.approx(c, rel=1e-3)
    # sin^2 pulse: above 5 % of the peak for dur * (1 - 2 asin(sqrt .05)/pi)
    expect = dur * (1 - 2 * np.arcsin(np.sqrt(0.05)) / np.pi)
    assert waves.pulse_duration(t, forces[:, 3]) == pytest.approx(expect, rel=2e-3)
    assert waves.peak_attenuation(x, forces.max(axis=0), 5 * D) == pytest.approx(1 - 0.9 ** 5, rel=1e-3)


def test_calibration_round_trip():
    """Chain data made with known (Kn, Cn) -> calibrate -> the same (Kn, Cn) back.  The fringe front moves in
    pixels and jumps from contact to contact, so its speed pins K_n to a few per cent, not better."""
    truth = replace(G.REPORT, normal_stiffness=5.5e6, tangential_stiffness=5.5e6, normal_damping=12.0)
    res, chain = G.chain_run(truth)
    m = G.chain_measures(res, chain, truth)
    p, cal = G.calibrated(m["speed"], m["drop_5D"])
    assert p.normal_stiffness == pytest.approx(5.5e6, rel=0.04) and p.tangential_stiffness == p.normal_stiffness
    assert p.normal_damping == pytest.approx(12.0, rel=0.15)
    assert cal.speed == pytest.approx(m["speed"], rel=5e-3) and cal.drop == pytest.approx(m["drop_5D"], rel=5e-3)
    # the user's-data entry point: speed and drop from the force histories themselves
    pairs = waves.chain_contacts(chain)

    def targets(sub):
        f = np.stack([res.history(*q) for q in sub], axis=1)
        return calibration.chain_targets(res.contact_time, f, np.arange(len(sub)) * D, start=0)
    speed = targets(pairs[G.FOUR:-2])[0]           # beyond four inches, two disks short of the free end
    drop = targets(pairs[1:-2])[1]                  # from the exit of disc 2
    assert speed == pytest.approx(m["peak arrival"], rel=1e-9) and drop == pytest.approx(m["drop_5D"], rel=1e-9)


def test_reproduce_has_every_granular_id(tmp_path):
    from typer.testing import CliRunner
    from granwave.report.reproduce import GRANULAR, STATUSES, reference_values
    from granwave.cli.main import app
    r = CliRunner().invoke(app, ["reproduce", "--only", *sum((["--only", g] for g in GRANULAR[1:]), [GRANULAR[0]]),
                                 "--out", str(tmp_path), "--no-figures"])
    assert r.exit_code == 0, r.output
    rows = {x["id"]: x for x in json.loads((tmp_path / "reproduce.json").read_text())}
    want = {v["id"] for v in reference_values() if v["id"].startswith(GRANULAR)}
    assert want == set(rows)
    for x in rows.values():
        assert x["status"] in STATUSES
        if x["status"] in ("not_reproduced", "input"):
            assert x["reason"] and x["computed"] is None
        else:
            # the chain's figures also run under the continuum set (K_n fitted on two elastic disks, report.contact)
            assert set(x["variants"]) == {"report", "calibrated"} | ({"continuum"} if x["id"].startswith("chain.")
                                                                      else set())
            # a row is the report set's, unless it can be tested only on a variant, and says so
            scored = "tangential on" if "'tangential on' variant" in x["measure"] else "report"
            assert x["computed"] == (x["sensitivity"] if scored != "report" else x["variants"])[scored], x["id"]
            assert set(x["sensitivity"]) == set(G.SENSITIVITY)
        if isinstance(x["measured"], bool) and x["computed"] is not None:
            assert isinstance(x["computed"], bool) and x["measure"]
    assert rows["geom1b.peak_contact_1"]["status"] == "input"
    assert rows["chain.peak_drop_5D"]["status"] == "calibration_target"
    tangential = rows["random.tangential_loads_noticeable"]
    assert tangential["variants"]["report"] is False and "'tangential on' variant" in tangential["measure"]
    assert rows["geom1b.drop_1_to_6"]["extra"]["same_figure_as"] == "geom1b.peak_contact_6"
    steady = rows["chain.wave_speed_steady"]
    assert steady["variants"]["calibrated"] == pytest.approx(steady["measured"], rel=5e-3)     # fitted to it
    assert steady["computed"] != steady["variants"]["calibrated"]
    hcp = rows["hcp.wave_speed_vertical"]
    assert set(hcp["extra"]["speeds"]) == {"fringe front, 1 kN", "fringe front, 1.3 kN", "fringe front, 5 kN",
                                           "half-peak front", "peak arrival"}
    assert hcp["computed"] == hcp["extra"]["speeds"]["fringe front, 1.3 kN"]            # read off photographs
    assert steady["computed"] == steady["extra"]["speeds"]["peak arrival"]              # the report's own DEM
    assert rows["homalite.dynamic_stiffness"]["computed"] == pytest.approx(6.4e6, rel=0.015)
    # no reason text carries a number the run did not compute: the report's own figures come from the table
    for x in rows.values():
        assert "(granwave demo)" not in x["reason"]
    md = (tmp_path / "reproduce.md").read_text()
    assert "## Sensitivity" in md and "Hertz contacts" in md


def test_load_paths_in_hcp_and_square():
    p = G.REPORT
    a = asm.hcp(8, 9)
    res = G.run(a, p, walls=frame_walls(a))
    paths = waves.load_paths(res, a.tags["charge"][0], p.peak, threshold=0.05)
    # two primary chains at +-30 degrees from the vertical, straight down the packing
    assert len(paths["primary"]) == 2
    for ch in paths["primary"]:
        d = np.diff(a.positions[a.index_of(ch)], axis=0)
        assert np.allclose(np.abs(np.degrees(np.arctan2(d[:, 0], -d[:, 1]))), 30, atol=1e-6) and len(ch) >= 4
    assert paths["secondary"]
    sq = asm.square(6, 5)
    res = G.run(sq, p, walls=frame_walls(sq))
    paths = waves.load_paths(res, sq.tags["charge"][0], p.peak, threshold=0.05)
    assert len(paths["primary"]) == 1 and not paths["secondary"]       # a BCC column carries it all

"""LAMMPS interop: the exported deck run by the PyPI `lammps` package against granwave's own run, per contact."""

import json
import os

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from granwave.cli.lammps import export_lammps, import_lammps
from granwave.io import lammps as L
from granwave.io import scenario as scn
from granwave.io.results import load as load_results

BLOCK = """
[assembly]
kind = "hcp"
rows = 4
cols = 5
[contact]
kind = "{law}"
{stiffness}
tangential_stiffness_ratio = {ratio}
friction = {mu}
normal_damping = "{cn}"
[[load]]
peak = "{peak}"
duration = "60 us"
[supports]
frame = true
[run]
duration = "150 us"
dt = "{dt}"
[record]
contacts = "all"
disks = "all"
disk_stride = 25
energy_stride = 1000
"""

app = typer.Typer()
app.command("export-lammps")(export_lammps)
app.command("import-lammps")(import_lammps)


def _lammps():
    """The PyPI lammps module, or skip saying how to get it."""
    try:
        from granwave.dem.benchmark import _preload_mpi
        _preload_mpi()
        from lammps import lammps
    except (ImportError, OSError) as exc:
        pytest.skip(f"the PyPI 'lammps' package is not importable ({exc}); pip install 'granwave[bench]'")
    return lammps


def _run_deck(folder):
    lmp = _lammps()(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        here = os.getcwd()
        os.chdir(folder)
        try:
            lmp.file(L.DECK)
        finally:
            os.chdir(here)
    finally:
        lmp.close()


def block(law="linear", cn="0 N*s/m", dt="1 us", ratio=0.0, mu=0.5, peak="1 kN"):
    """The test's scenario; the linear law with the report's stiffness, Hertz from Homalite's E and nu."""
    return BLOCK.format(law=law, cn=cn, dt=dt, ratio=ratio, mu=mu, peak=peak,
                        stiffness='normal_stiffness = "6.4e6 N/m"' if law == "linear" else "")


def _granwave(toml):
    sc, base = scn.load(toml)
    sim = scn.build_simulation(sc, base)
    scn.attach_recorders(sim, sc)
    sim.run(steps=scn.n_steps(sim, sc))
    return sim.result()


def _peak_differences(ours, theirs):
    """(relative peak difference, peak time difference) of every contact above 1 % of granwave's largest peak."""
    big = ours.peak_normal > 0.01 * ours.peak_normal.max()
    lmp = {tuple(p): (f, t) for p, f, t in zip(theirs.peak_pairs.tolist(), theirs.peak_normal, theirs.peak_time)}
    out = []
    for (a, b), f, t in zip(ours.peak_pairs[big].tolist(), ours.peak_normal[big], ours.peak_time[big]):
        assert (a, b) in lmp, f"contact {a}-{b} closed in granwave, not in LAMMPS"
        out.append((lmp[(a, b)][0] / f - 1.0, lmp[(a, b)][1] - t))
    return np.array(out).reshape(-1, 2)


@pytest.mark.parametrize("law, cn, dt, ratio", [("linear", "0 N*s/m", "1 us", 0.0), ("linear", "32 N*s/m", "0.25 us", 0.0),
                                                ("hertz", "0 N*s/m", "0.5 us", 0.0),
                                                ("linear", "0 N*s/m", "1 us", 1.0),
                                                ("linear", "32 N*s/m", "0.25 us", 1.0)])
def test_exported_deck_matches_granwave_per_contact(tmp_path, law, cn, dt, ratio):
    """Tangential springs (ratio 1, mu = 0.5) included: the linear law goes out as gran/hooke/history."""
    _lammps()
    (tmp_path / "s.toml").write_text(block(law, cn, dt, ratio=ratio))
    r = CliRunner().invoke(app, ["export-lammps", str(tmp_path / "s.toml"), "--out", str(tmp_path / "deck")])
    assert r.exit_code == 0, r.output
    _run_deck(tmp_path / "deck")
    r = CliRunner().invoke(app, ["import-lammps", str(tmp_path / "deck"), "--out", str(tmp_path / "lmp")])
    assert r.exit_code == 0, r.output
    theirs = load_results(tmp_path / "lmp")              # through granwave's own results file

    ours = _granwave(tmp_path / "s.toml")

    d = _peak_differences(ours, theirs)
    assert len(d) >= 18
    assert np.abs(d[:, 0]).max() < 5e-3 and np.abs(d[:, 1]).max() < 1e-6
    # the same motion, and the imported result works with the wave analysis
    np.testing.assert_allclose(theirs.disk_position[-1], ours.disk_position[-1], atol=1e-9)
    waves = json.loads((tmp_path / "lmp" / "waves.json").read_text())
    assert 500 < waves["loads"][0]["front"]["speed_m_per_s"] < 1500


def test_deck_carries_the_scenario(tmp_path):
    (tmp_path / "s.toml").write_text(block(cn="32 N*s/m").replace(
        "[supports]\n", '[supports]\nfixed = [0, 4]\ngravity = [0, "-9.81 m/s**2"]\n').replace(
        "tangential_stiffness_ratio = 0.0", "tangential_stiffness_ratio = 0.5\ntangential_damping = \"8 N*s/m\"")
        .replace('kind = "hcp"', 'kind = "hcp"\n'))
    L.export(tmp_path / "s.toml", tmp_path / "deck")
    deck = (tmp_path / "deck" / L.DECK).read_text()
    # one material, one mass: gran/hooke/history, with gamma = C / m_eff, m_eff = m / 2
    m = float(deck.split("set type 1 mass ")[1].split()[0])
    assert f"pair_style gran/hooke/history 6400000.0 3200000.0 {32.0 / (m / 2)!r} {8.0 / (m / 2)!r} 0.5 1 " \
           "limit_damping" in deck and "pair_coeff * *\n" in deck and "pair_style granular" not in deck
    sc, base = scn.load(tmp_path / "s.toml")
    sim = scn.build_simulation(sc, base)
    assert L._law_words(sim.contact, sim.pair_params[0, 0]) == "hooke 6400000.0 32.0 tangential linear_history " \
        "3200000.0 0.25 0.5 damping velocity limit_damping"      # the words of pair granular and the walls
    assert "group held id 1 5" in deck and "fix integrate free nve/sphere disc" in deck
    assert "fix gravity free gravity 9.81 vector 0.0 -9.81 0.0" in deck
    assert deck.count("wall/gran granular hooke") == 3 and "timestep 1e-06" in deck and "run 150" in deck
    assert "fix pulse0 pulse0 addforce v_p0x v_p0y 0.0" in deck
    data = (tmp_path / "deck" / L.DATA).read_text()
    assert "18 atoms" in data and "1 atom types" in data


def test_pair_granular_where_gran_hooke_history_cannot_say_the_law(tmp_path):
    (tmp_path / "h.toml").write_text(block("hertz", ratio=1.0))
    L.export(tmp_path / "h.toml", tmp_path / "h")
    deck = (tmp_path / "h" / L.DECK).read_text()
    assert "pair_style granular" in deck and "tangential mindlin/force" in deck and "gran/hooke" not in deck
    sc, base = scn.load(tmp_path / "h.toml")
    sim = scn.build_simulation(sc, base)
    assert L.pair_style_of(sim) == ("granular", None)
    # a dashpot between disks of unequal mass: LAMMPS's m_eff gamma is no constant C_n
    (tmp_path / "l.toml").write_text(block(cn="32 N*s/m", ratio=1.0))
    sc, base = scn.load(tmp_path / "l.toml")
    sim = scn.build_simulation(sc, base)
    assert L.pair_style_of(sim)[0] == "gran/hooke/history"
    sim.assembly.thickness[0] *= 2
    assert L.pair_style_of(sim) == ("granular", None)
    sim.pair_params[:, :, 2] = 0.0                                 # no dashpot: the masses do not matter
    assert L.pair_style_of(sim)[0] == "gran/hooke/history"


def _lammps_two_disks(pair_words, overlap, radius=0.0127):
    """The torque arm of each disk (torque over -n x F_t, n from J to I) of an oblique, spinning contact after
    3 steps, and the overlap."""
    lmp = _lammps()(cmdargs=["-log", "none", "-screen", "none", "-nocite"])
    try:
        d = 2 * radius - overlap
        for c in ["units si", "dimension 2", "atom_style sphere", "boundary f f p", "comm_modify vel yes",
                  "region box block -1 1 -1 1 -0.5 0.5", "create_box 1 box", "create_atoms 1 single 0 0 0",
                  f"create_atoms 1 single {d * 0.8} {d * 0.6} 0", f"set atom * diameter {2 * radius}",
                  "set atom * mass 0.01", *pair_words, "set atom 1 omega 0 0 30", "set atom 2 vx 0.1 vy -0.2",
                  "fix 1 all nve/sphere disc", "fix 2 all enforce2d", "timestep 1e-7",
                  "compute p all pair/local force p1 p2 dx dy cutoff radius", "run 3"]:
            lmp.command(c)
        fx, fy, dx, dy = lmp.numpy.extract_compute("p", 2, 2)[0, 1:]
        tq = lmp.numpy.extract_atom("torque")[:2, 2].copy()
    finally:
        lmp.close()
    r = np.hypot(dx, dy)
    return -tq / ((dx * fy - dy * fx) / r), 2 * radius - r              # torque = -arm n x F_t on both disks


def test_pair_granular_puts_the_tangential_torque_at_the_middle_of_the_overlap():
    """The cause of pair granular's tangential difference: its torque arm is R - delta/2, not R."""
    kn = 6.4e6
    gran = ["pair_style granular",
            f"pair_coeff * * hooke {kn} 0.0 tangential linear_history {kn} 0.0 0.5 damping velocity limit_damping"]
    classic = [f"pair_style gran/hooke/history {kn} {kn} 0.0 0.0 0.5 1 limit_damping", "pair_coeff * *"]
    for overlap in (2e-4, 2e-5):
        arm, delta = _lammps_two_disks(gran, overlap)
        np.testing.assert_allclose(arm, 0.0127 - delta / 2, rtol=1e-9)
        arm, delta = _lammps_two_disks(classic, overlap)
        np.testing.assert_allclose(arm, 0.0127, rtol=1e-9)


def test_pair_granular_tangential_difference_scales_with_the_overlap(tmp_path, monkeypatch):
    """The same block (tangential springs, mu = 0.5) through pair granular: the peaks differ by O(delta/2R)
    and, the law being linear, by ten times less at a tenth of the load; through gran/hooke/history they agree."""
    _lammps()
    worst = {}
    for peak in ("1 kN", "100 N"):
        (tmp_path / "s.toml").write_text(block(ratio=1.0, peak=peak))
        ours = _granwave(tmp_path / "s.toml")
        for style in ("classic", "granular"):
            folder = tmp_path / f"{style}-{peak.replace(' ', '')}"
            with monkeypatch.context() as mp:
                if style == "granular":
                    mp.setattr(L, "pair_style_of", lambda sim, classes=None: ("granular", None))
                L.export(tmp_path / "s.toml", folder)
            _run_deck(folder)
            worst[style, peak] = np.abs(_peak_differences(ours, L.read(folder))[:, 0]).max()
    assert worst["classic", "1 kN"] < 1e-6 and worst["classic", "100 N"] < 1e-7
    # delta / 2R = 1 kN-scale overlap 1.6e-4 m over 25.4 mm = 0.6 %: the difference is of that order
    assert 3e-3 < worst["granular", "1 kN"] < 2e-2
    assert worst["granular", "1 kN"] / worst["granular", "100 N"] == pytest.approx(10.0, rel=0.05)


@pytest.mark.parametrize("edit, words", [
    (lambda s: s.replace("[supports]", '[[wall]]\na = [-0.2, -0.2]\nb = [0.2, -0.1]\n[supports]'),
     ["wall 0", "planes, not segments"]),
    (lambda s: s.replace('normal_damping = "0 N*s/m"', 'global_damping = "1 N*s/m"'), ["contact.global_damping"]),
    (lambda s: s.replace('normal_damping = "0 N*s/m"', 'cohesion = "1 N"'), ["contact.cohesion"]),
    (lambda s: s.replace("[run]", "[run]\nsettle = true"), ["run.settle"]),
    (lambda s: s.replace('normal_damping = "0 N*s/m"', 'tangential_damping = "3 N*s/m"'),
     ["contact.tangential_damping", "normal_damping > 0"]),
    (lambda s: s.replace("cols = 5", "cols = 1"), ["assembly", "cols >= 2"]),
])
def test_what_lammps_cannot_say_is_refused(tmp_path, edit, words):
    (tmp_path / "s.toml").write_text(edit(block()))
    r = CliRunner().invoke(app, ["export-lammps", str(tmp_path / "s.toml"), "--out", str(tmp_path / "deck")])
    assert r.exit_code == 2 and r.output.startswith("error: ") and "Traceback" not in r.output
    for w in words:
        assert w in r.output
    assert not (tmp_path / "deck" / L.DECK).exists()


def test_import_refuses_a_folder_that_is_not_a_run_deck(tmp_path):
    r = CliRunner().invoke(app, ["import-lammps", str(tmp_path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "granwave.json" in r.output
    (tmp_path / "s.toml").write_text(block())
    L.export(tmp_path / "s.toml", tmp_path / "deck")
    r = CliRunner().invoke(app, ["import-lammps", str(tmp_path / "deck"), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "run the deck first" in r.output and "lmp -in in.granwave" in r.output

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
tangential_stiffness_ratio = 0.0
normal_damping = "{cn}"
[[load]]
peak = "1 kN"
duration = "60 us"
[supports]
frame = true
[run]
duration = "150 us"
dt = "{dt}"
[record]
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


def block(law="linear", cn="0 N*s/m", dt="1 us"):
    """The test's scenario; the linear law with the report's stiffness, Hertz from Homalite's E and nu."""
    return BLOCK.format(law=law, cn=cn, dt=dt, stiffness='normal_stiffness = "6.4e6 N/m"' if law == "linear" else "")


@pytest.mark.parametrize("law, cn, dt", [("linear", "0 N*s/m", "1 us"), ("linear", "32 N*s/m", "0.25 us"),
                                         ("hertz", "0 N*s/m", "0.5 us")])
def test_exported_deck_matches_granwave_per_contact(tmp_path, law, cn, dt):
    _lammps()
    (tmp_path / "s.toml").write_text(block(law, cn, dt))
    r = CliRunner().invoke(app, ["export-lammps", str(tmp_path / "s.toml"), "--out", str(tmp_path / "deck")])
    assert r.exit_code == 0, r.output
    _run_deck(tmp_path / "deck")
    r = CliRunner().invoke(app, ["import-lammps", str(tmp_path / "deck"), "--out", str(tmp_path / "lmp")])
    assert r.exit_code == 0, r.output
    theirs = load_results(tmp_path / "lmp")              # through granwave's own results file

    sc, base = scn.load(tmp_path / "s.toml")
    sim = scn.build_simulation(sc, base)
    scn.attach_recorders(sim, sc)
    sim.run(steps=scn.n_steps(sim, sc))
    ours = sim.result()

    top = ours.peak_normal.max()
    big = ours.peak_normal > 0.01 * top
    assert big.sum() >= 20
    lmp = {tuple(p): (f, t) for p, f, t in zip(theirs.peak_pairs.tolist(), theirs.peak_normal, theirs.peak_time)}
    for (a, b), f, t in zip(ours.peak_pairs[big].tolist(), ours.peak_normal[big], ours.peak_time[big]):
        assert (a, b) in lmp, f"contact {a}-{b} closed in granwave, not in LAMMPS"
        assert lmp[(a, b)][0] == pytest.approx(f, rel=5e-3), (a, b)
        assert abs(lmp[(a, b)][1] - t) < 1e-6, (a, b)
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
    assert "pair_coeff 1 1 hooke 6400000.0 32.0 tangential linear_history 3200000.0 0.25 0.5 damping velocity " \
           "limit_damping" in deck
    assert "group held id 1 5" in deck and "fix integrate free nve/sphere disc" in deck
    assert "fix gravity free gravity 9.81 vector 0.0 -9.81 0.0" in deck
    assert deck.count("wall/gran granular hooke") == 3 and "timestep 1e-06" in deck and "run 150" in deck
    assert "fix pulse0 pulse0 addforce v_p0x v_p0y 0.0" in deck
    data = (tmp_path / "deck" / L.DATA).read_text()
    assert "18 atoms" in data and "1 atom types" in data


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
    assert r.exit_code == 2 and "run the deck first" in r.output

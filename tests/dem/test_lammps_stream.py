"""LAMMPS decks that record what the scenario asks, peaks from a strided dump, restarts, and the streaming import.

Every run here is the exported deck run by the `lmp` of the `bench` extra, on the 18-disk block of
test_lammps.py."""

import gzip
import json
import shutil
import tracemalloc

import numpy as np
import pytest
import typer
import xarray as xr
from typer.testing import CliRunner

from granwave.cli.lammps import export_lammps, import_lammps
from granwave.io import lammps as L
from granwave.results import SimulationResult
from test_lammps import block

ALL = '[record]\ncontacts = "all"\ndisks = "all"\ndisk_stride = 25\nenergy_stride = 1000'
PULSE = 60e-6

app = typer.Typer()
app.command("export-lammps")(export_lammps)
app.command("import-lammps")(import_lammps)


def scenario(tmp_path, record=ALL, duration="150 us", name="s.toml", run=""):
    """test_lammps's block with tangential springs (K_t = K_n, mu = 0.5), undamped, dt = 1 us."""
    text = block(ratio=1.0)
    path = tmp_path / name
    path.write_text(text[:text.index("[run]")] + f'[run]\nduration = "{duration}"\ndt = "1 us"\n{run}\n{record}\n')
    return path


def lammps():
    if L._binary("lmp") is None:
        pytest.skip(f"no lmp: pip install 'granwave[{L.EXTRA}]'")


def exported_run(tmp_path, name, record=ALL, duration="150 us", **kw):
    lammps()
    folder = tmp_path / name
    L.export(scenario(tmp_path, record, duration, f"{name}.toml"), folder, **kw)
    L.run_deck(folder)
    return folder


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The block with every contact at every step and every disk every 25 steps, run once."""
    return exported_run(tmp_path_factory.mktemp("full"), "full")


def deck_of(folder):
    return (folder / L.DECK).read_text()


# ----------------------------------------------------------------- 1. what the deck dumps

def test_without_a_record_the_deck_dumps_only_what_peaks_need(tmp_path):
    L.export(scenario(tmp_path, record=""), tmp_path / "d")
    deck = deck_of(tmp_path / "d")
    meta = json.loads((tmp_path / "d" / L.META).read_text())
    # one dump: the two disks and F_n of each touching pair, every PULSE / 20 / dt = 3 steps, compressed
    assert [ln for ln in deck.splitlines() if ln.startswith("dump ")] == [
        "dump peaks all local/gz 3 peaks.0.dump.gz c_pairs[1] c_pairs[2] c_forces[1]"]
    assert [d["kind"] for d in meta["dumps"]] == ["peaks"]
    # restart files at the checkpoint cadence (a tenth of 150 steps), and the continuation reads the newest
    assert "restart 15 restart.*.granwave" in deck and "run 150 upto" in deck
    cont = (tmp_path / "d" / L.CONTINUE).read_text()
    assert "read_restart restart.*.granwave" in cont and "read_data" not in cont and "peaks.$(step).dump.gz" in cont


def test_named_contacts_and_strides_of_the_record_reach_the_deck(tmp_path):
    rec = '[record]\ncontacts = [[7, 12], [2, 7]]\ncontact_stride = 5\ndisks = [3, 12]\ndisk_stride = 10'
    L.export(scenario(tmp_path, rec, run="checkpoint_every = 40"), tmp_path / "d", peak_every=4, compress=False)
    deck = deck_of(tmp_path / "d")
    # the named contacts through a group of their disks (LAMMPS atom id = position + 1), at their stride
    assert "group recorded id 3 8 13" in deck and "group disks id 4 13" in deck
    assert "compute rforces recorded pair/local force p1 p2 dx dy cutoff radius" in deck
    assert ("dump contacts recorded local 5 contacts.0.dump c_rpairs[1] c_rpairs[2] c_rforces[1] c_rforces[2] "
            "c_rforces[3] c_rforces[4] c_rforces[5]") in deck
    assert "dump peaks all local 4 peaks.0.dump" in deck
    assert "dump disks disks custom 10 disks.0.bin id x y vx vy omegaz" in deck
    assert "restart 40 restart.*.granwave" in deck
    # every contact at every step serves the peaks too: one dump
    L.export(scenario(tmp_path, record=ALL), tmp_path / "a")
    dumps = [ln.split()[1] for ln in deck_of(tmp_path / "a").splitlines() if ln.startswith("dump ")]
    assert dumps == ["contacts", "disks"]


def test_peaks_from_a_strided_dump_are_within_the_strides_error(tmp_path):
    """Peaks from the default dump (every 3rd step) against a dump at every step of the same deck.

    The largest sample of a peak shaped like a half-sine of the pulse's duration T, sampled every h, lies
    up to B = (pi h / T)^2 / 8 below it; the parabola through the three samples around it must do better
    than half of that, and place the peak within a tenth of a dump interval."""
    every = exported_run(tmp_path, "every", record="", peak_every=1)
    strided = exported_run(tmp_path, "strided", record="")
    stride = json.loads((strided / L.META).read_text())["dumps"][0]["stride"]
    assert stride == 3
    a, b = L.read(every), L.read(strided)
    np.testing.assert_array_equal(a.peak_pairs, b.peak_pairs)
    big = a.peak_normal > 0.01 * a.peak_normal.max()
    assert big.sum() >= 18
    h = stride * 1e-6
    bound = (np.pi * h / PULSE) ** 2 / 8
    assert np.abs(b.peak_normal[big] / a.peak_normal[big] - 1).max() < bound / 2
    assert np.abs(b.peak_time[big] - a.peak_time[big]).max() < h / 10
    assert a.contact_time.size == 0 and b.disk_time.size == 0          # nothing recorded beyond the peaks


def test_a_run_continued_from_its_restart_gives_the_uninterrupted_result(tmp_path, full):
    """The deck stopped at step 70 (newest restart: 60), then in.continue: the same peaks and disk frames."""
    stopped = tmp_path / "stopped"
    shutil.copytree(full, stopped, ignore=shutil.ignore_patterns("*.dump*", "*.bin", "restart.*", L.DONE))
    deck = deck_of(stopped).replace("run 150 upto", "run 70 upto")
    (stopped / "in.stop").write_text("\n".join(ln for ln in deck.splitlines() if not ln.startswith("print")))
    L.run_deck(stopped, deck="in.stop")
    assert not (stopped / L.DONE).exists()
    r = CliRunner().invoke(app, ["import-lammps", str(stopped), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "did not finish" in r.output and "in.continue" in r.output
    L.run_deck(stopped, deck=L.CONTINUE)
    assert (stopped / "contacts.60.dump.gz").is_file()          # the continuation's own dumps, from step 60
    a, b = L.read(full), L.read(stopped)
    np.testing.assert_array_equal(a.contact_time, b.contact_time)
    np.testing.assert_allclose(b.contact_normal, a.contact_normal, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(b.peak_normal, a.peak_normal, rtol=1e-12)
    np.testing.assert_allclose(b.disk_position, a.disk_position, rtol=0, atol=1e-15)


def test_named_contact_histories_are_those_of_the_full_record(tmp_path, full):
    """The named contacts' histories, dumped through their group, equal the same contacts in the every-contact
    dump of the same deck; a named pair that never touches is recorded as zeros."""
    rec = '[record]\ncontacts = [[7, 12], [2, 7], [0, 17]]\ncontact_stride = 2\ndisks = "none"'
    named = L.read(exported_run(tmp_path, "named", record=rec))
    every = L.read(full)
    assert named.contact_pairs.tolist() == [[0, 17], [2, 7], [7, 12]]
    np.testing.assert_allclose(named.contact_time, every.contact_time[::2])
    full_pairs = [tuple(p) for p in every.contact_pairs.tolist()]
    assert (0, 17) not in full_pairs
    assert not named.contact_normal[:, 0].any() and not named.contact_tangential[:, 0].any()
    for k, (x, y) in list(enumerate(named.contact_pairs.tolist()))[1:]:
        col = full_pairs.index((x, y))
        np.testing.assert_allclose(named.contact_normal[:, k], every.contact_normal[::2, col], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(named.contact_tangential[:, k], every.contact_tangential[::2, col],
                                   rtol=1e-13, atol=1e-12)
    assert named.contact_normal[:, 2].max() > 100                      # the loaded one carries the pulse


# ----------------------------------------------------------------- 2. the streaming import

def _peak_memory(folder, out, **kw):
    tracemalloc.start()
    try:
        L.import_run(folder, out, **kw)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_import_memory_is_bounded_by_a_chunk_not_by_the_run(tmp_path):
    """Every contact of a 10 x 11 block at every step over 100 and 400 steps: the import's peak memory is the
    same, while holding the 400-step record at once would take 4 times the 100-step one."""
    lammps()
    runs = {}
    for steps in (100, 400):
        path = scenario(tmp_path, duration=f"{steps} us", name=f"m{steps}.toml")
        path.write_text(path.read_text().replace("rows = 4\ncols = 5", "rows = 10\ncols = 11"))
        L.export(path, tmp_path / f"m{steps}")
        L.run_deck(tmp_path / f"m{steps}")
        runs[steps] = tmp_path / f"m{steps}"
    kw = dict(chunk_rows=20000)
    L.import_run(runs[100], tmp_path / "warm", **kw)          # first-time imports and caches out of the measure
    m_short, m_long = _peak_memory(runs[100], tmp_path / "o1", **kw), _peak_memory(runs[400], tmp_path / "o4", **kw)
    res = SimulationResult.open(tmp_path / "o4")
    record = res.contact_normal.nbytes + res.contact_tangential.nbytes + res.disk_position.nbytes
    assert res.contact_time.size == 401 and record > 3 * m_long       # the record would not fit the bound
    assert m_long < 1.25 * m_short, (m_short, m_long)


def test_an_interrupted_import_resumes_to_the_same_results(tmp_path, full, monkeypatch):
    """The import stopped after 60 contact frames (an exception, as a Ctrl-C or SIGTERM raises), then run
    again: it goes on from its last saved state, not from the start, and writes the same results.nc."""
    L.import_run(full, tmp_path / "whole", chunk_rows=500)
    calls = []
    real = L._contact_rows

    def counted(*a):
        calls.append(1)
        if stop[0] and len(calls) == stop[0]:
            raise KeyboardInterrupt
        return real(*a)
    stop = [60]
    monkeypatch.setattr(L, "_contact_rows", counted)
    with pytest.raises(KeyboardInterrupt):
        L.import_run(full, tmp_path / "resumed", chunk_rows=500, state_every_s=0.0)
    assert (tmp_path / "resumed" / ".lammps-import.npz").is_file() and not (tmp_path / "resumed" / "results.nc").exists()
    calls.clear()
    stop[0] = 0
    L.import_run(full, tmp_path / "resumed", chunk_rows=500, state_every_s=0.0)
    assert 151 - 60 <= len(calls) < 151 - 40                            # resumed near frame 60, not from 0
    a = xr.load_dataset(tmp_path / "whole" / "results.nc", engine="h5netcdf")
    b = xr.load_dataset(tmp_path / "resumed" / "results.nc", engine="h5netcdf")
    xr.testing.assert_identical(a, b)
    assert not (tmp_path / "resumed" / ".lammps-import.npz").exists()


def test_imported_results_open_with_granwaves_readers(tmp_path, full):
    from granwave.cli.main import app as main

    r = CliRunner().invoke(app, ["import-lammps", str(full), "--out", str(tmp_path / "lmp")])
    assert r.exit_code == 0, r.output
    assert "151 frames" in r.output
    r = CliRunner().invoke(main, ["render", str(tmp_path / "lmp"), "--out", str(tmp_path / "frames"), "--frames", "2",
                                  "--px-per-m", "800"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "frames" / "frame_02.png").is_file()
    summary = json.loads((tmp_path / "lmp" / "summary.json").read_text())
    res = SimulationResult.open(tmp_path / "lmp")
    assert len(summary["contacts"]) == res.peak_pairs.shape[0] > 18


# ----------------------------------------------------------------- 3. bad input, in one line

def _one_line(r, *words):
    assert r.exit_code == 2, r.output
    assert r.output.startswith("error: ") and r.output.count("\n") == 1 and "Traceback" not in r.output
    for w in words:
        assert w in r.output, r.output


def _import(tmp_path, folder):
    return CliRunner().invoke(app, ["import-lammps", str(folder), "--out", str(tmp_path / "o")])


def test_a_truncated_dump_is_one_line_naming_the_file_and_where(tmp_path, full):
    cut = tmp_path / "cut"
    shutil.copytree(full, cut)
    text = gzip.decompress((cut / "contacts.0.dump.gz").read_bytes())
    at = text.index(b"ITEM: TIMESTEP\n100\n")
    (cut / "contacts.0.dump.gz").write_bytes(gzip.compress(text[:at + 200]))
    _one_line(_import(tmp_path, cut), "contacts.0.dump.gz", "step 100", f"byte {at}", "cut short")
    # a gzip stream cut mid-way
    (cut / "contacts.0.dump.gz").write_bytes(gzip.compress(text)[:5000])
    _one_line(_import(tmp_path, cut), "contacts.0.dump.gz", "byte", "cut short")
    shutil.copy(full / "contacts.0.dump.gz", cut / "contacts.0.dump.gz")
    data = (cut / "disks.0.bin").read_bytes()
    (cut / "disks.0.bin").write_bytes(data[:len(data) - 100])
    _one_line(_import(tmp_path, cut), "disks.0.bin", "byte", "cut short")


def test_a_dump_from_another_deck_is_one_line(tmp_path, full):
    other = exported_run(tmp_path, "other", record='[record]\ncontacts = [[7, 12]]\ndisks = "none"')
    mixed = tmp_path / "mixed"
    shutil.copytree(full, mixed)
    shutil.copy(other / "contacts.0.dump.gz", mixed / "contacts.0.dump.gz")     # another deck's columns
    _one_line(_import(tmp_path, mixed), "contacts.0.dump.gz", "another deck", "c_rpairs[1]")
    shutil.copy(full / "contacts.0.dump.gz", mixed / "contacts.0.dump.gz")
    shutil.copy(other / L.DONE, mixed / L.DONE)                                  # another export's run
    _one_line(_import(tmp_path, mixed), L.DONE, "another deck")
    # a dump of this deck's columns written every 3rd step, not every step
    shutil.copy(full / L.DONE, mixed / L.DONE)
    peaks = exported_run(tmp_path, "three", record='[record]\ncontacts = "all"\ncontact_stride = 3\ndisks = "all"\n'
                         "disk_stride = 25")
    shutil.copy(peaks / "contacts.0.dump.gz", mixed / "contacts.0.dump.gz")
    _one_line(_import(tmp_path, mixed), "contacts.0.dump.gz", "step 3 where step 1 was due")


def test_a_missing_lammps_is_one_line_naming_the_extra(tmp_path, monkeypatch):
    monkeypatch.setattr(L, "_binary", lambda name: None)
    r = CliRunner().invoke(app, ["export-lammps", str(scenario(tmp_path)), "--out", str(tmp_path / "d"), "--run"])
    _one_line(r, "LAMMPS is not installed", 'pip install "granwave[bench]"')
    assert (tmp_path / "d" / L.DECK).is_file()                               # the deck is written all the same


def test_a_feature_lammps_lacks_is_still_refused_naming_the_field(tmp_path):
    path = scenario(tmp_path, record="")
    path.write_text(path.read_text().replace("[supports]", '[[load]]\nshape = "table"\ntable = "p.csv"\n[supports]'))
    (tmp_path / "p.csv").write_text("time_s,force_N\n0,0\n1e-5,10\n2e-5,0\n")
    r = CliRunner().invoke(app, ["export-lammps", str(tmp_path / "s.toml"), "--out", str(tmp_path / "d")])
    _one_line(r, "load.1.shape = 'table'")
    assert not (tmp_path / "d" / L.DECK).exists()

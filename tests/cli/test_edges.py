"""granwave at its edges: output paths, impossible input, safe --resume, what `run` answers, fit examples."""

import json
import pickle
import re
import signal
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from granwave.cli.main import app

runner = CliRunner()
EXAMPLES = Path(__file__).parents[2] / "examples"

CHAIN = """
[assembly]
kind = "chain"
n = 12
[contact]
normal_stiffness = "6.4e6 N/m"
tangential_stiffness_ratio = 0
normal_damping = "2 N*s/m"
[[load]]
disks = [0]
peak = "1 kN"
duration = "60 us"
[run]
duration = "{duration}"
{dt}
checkpoint_every = 40
[record]
disks = "none"
"""


def chain(tmp_path, duration="300 us", dt='dt = "2 us"', name="chain.toml", **replace):
    text = CHAIN.format(duration=duration, dt=dt)
    for old, new in replace.items():
        text = text.replace(old, new)
    p = tmp_path / name
    p.write_text(text)
    return p


def refused(r, *words):
    """Exit 2, no traceback, the error alone on stderr on one line, naming every word."""
    assert r.exit_code == 2, r.output
    assert "Traceback" not in r.output and r.stdout.strip() == "", r.stdout
    err = r.stderr
    assert err.startswith("error: ") and err.count("\n") == 1, err
    for w in words:
        assert w in err, err
    return err


# ----------------------------------------------------------------- 2. one check of the output path


@pytest.mark.parametrize("args", [
    ["run", "SCENARIO"], ["render", "RUN"], ["demo"], ["dbt"], ["reproduce", "--only", "dbt."],
    ["transfer", "table"], ["transfer", "predict", "SCENARIO", "--table", "t.csv"],
])
def test_every_command_refuses_a_file_as_out_before_any_work(tmp_path, args, monkeypatch):
    import granwave.continuum.dbt as D
    import granwave.dem.simulation as S
    import granwave.report.reproduce as rp

    def work(*a, **k):
        raise AssertionError("worked before checking --out")
    monkeypatch.setattr(S.Simulation, "run", work)
    monkeypatch.setattr(D, "amplitude", work)
    monkeypatch.setattr(rp, "run", work)
    taken = tmp_path / "taken"
    taken.write_text("")
    args = [str(chain(tmp_path)) if a == "SCENARIO" else str(tmp_path) if a == "RUN" else a for a in args]
    refused(runner.invoke(app, args + ["--out", str(taken)]), "is a file, not a folder", str(taken))


def test_bench_json_must_be_a_file_and_counts_at_least_one(tmp_path):
    refused(runner.invoke(app, ["bench", "--disks", "100", "--steps", "1", "--peer", "none", "--json",
                                str(tmp_path)]), "--json", "is a folder")
    refused(runner.invoke(app, ["bench", "--steps", "0", "--peer", "none"]), "--steps 0", ">= 1")
    refused(runner.invoke(app, ["bench", "--disks", "0", "--peer", "none"]), "--disks 0", ">= 1")


def test_render_needs_one_frame_and_writes_frame_times(tmp_path):
    sc = chain(tmp_path, duration="100 us")
    assert runner.invoke(app, ["run", str(sc), "--out", str(tmp_path / "run")]).exit_code == 0
    refused(runner.invoke(app, ["render", str(tmp_path / "run"), "--out", str(tmp_path / "f0"), "--frames", "0"]),
            "--frames 0", ">= 1")
    r = runner.invoke(app, ["render", str(tmp_path / "run"), "--out", str(tmp_path / "f"), "--frames", "3",
                            "--px-per-m", "800"])
    assert r.exit_code == 0, r.output
    times = np.loadtxt(tmp_path / "f" / "frames.csv", delimiter=",", skiprows=1)
    assert times[:, 0].tolist() == [1, 2, 3]
    assert np.all(np.diff(times[:, 1]) > 0) and 0 <= times[0, 1] and times[-1, 1] <= 100e-6


# ----------------------------------------------------------------- 3. impossible input, refused before the run


def test_overlapping_disks_are_refused_with_the_worst_pair(tmp_path):
    (tmp_path / "disks.csv").write_text("id,x_m,y_m,radius_m\n1,0,0,0.0127\n2,0.0254,0,0.0127\n"
                                        "3,0.0354,0,0.0127\n")
    sc = tmp_path / "s.toml"
    sc.write_text('[assembly]\nkind = "csv"\nfile = "disks.csv"\n[[load]]\ndisks = [1]\ndirection = [1, 0]\n')
    err = refused(runner.invoke(app, ["run", str(sc), "--out", str(tmp_path / "o")]), "disks 2 and 3",
                  "15.4 mm", "move the disks apart")
    assert not (tmp_path / "o" / "results.nc").exists(), err


@pytest.mark.parametrize("old, new, words", [
    ('normal_stiffness = "6.4e6 N/m"', 'normal_stiffness = "0 N/m"', ["contact.normal_stiffness", "K_n > 0"]),
    ('duration = "60 us"', 'duration = "0 us"', ["load.0", "duration", "> 0"]),
    ('duration = "60 us"', 'duration = "3 us"', ["load.0.duration", "fewer than two time steps"]),
    ('[run]', '[[wall]]\na = ["-0.05 m", "-0.1 m"]\nb = ["0.05 m", "-0.1 m"]\n[run]',
     ["wall 0", "cuts through disk 4", "move the wall"]),
    ('duration = "300 us"', 'duration = "0 us"', ["run.duration", "greater than 0"]),
    # found by the fuzz run: 1e300 m disks have an infinite mass, and ran with an infinite critical step
    ('n = 12', 'n = 12\ndiameter = 1e300', ["assembly.diameter", "beyond any physical value"]),
    ('n = 12', 'n = 12\ndiameter = inf', ["assembly.diameter", "finite"]),
    ('n = 12', 'n = 12\nthickness = "0 mm"', ["assembly.thickness", "greater than 0"]),
])
def test_physically_impossible_scenarios_are_refused(tmp_path, old, new, words):
    sc = chain(tmp_path)
    sc.write_text(sc.read_text().replace(old, new, 1))
    refused(runner.invoke(app, ["run", str(sc), "--out", str(tmp_path / "o")]), "scenario field", *words)


@pytest.mark.parametrize("peak, words", [
    ("1e300", ["beyond any physical value"]),
    # 1e30 N: finite, but the disk's flight overflowed the neighbour grid ("negative dimensions not allowed")
    ("1e30", ["would fling a disk", "within run.duration"]),
])
def test_a_load_past_any_packing_is_refused_in_one_line_before_the_run(tmp_path, peak, words):
    """1e300 N on a disk overflowed its speed; the neighbour grid then raised a traceback (the fuzz run)."""
    out = tmp_path / "o"
    r = runner.invoke(app, ["run", str(chain(tmp_path, **{'peak = "1 kN"': f"peak = {peak}"})), "--out", str(out)])
    refused(r, "load.0.peak", *words)
    assert not (out / "results.nc").exists()


def test_a_nan_speed_is_not_hidden_by_the_largest_speed():
    from granwave.assembly.core import Assembly
    from granwave.dem.contact import ContactLaw
    from granwave.dem.simulation import Overflow, Simulation

    sim = Simulation(Assembly.from_arrays([[0.0, 0.0], [0.03, 0.0], [0.06, 0.0]], 0.0127),
                     ContactLaw(normal_stiffness=6.4e6))
    sim.step()
    sim.vel[1] = np.nan           # one disk of three, so the max over disks sees it between finite ones
    with pytest.raises(Overflow, match="overflowed"):
        sim.step()


def test_an_assembly_that_cannot_move_has_no_critical_step_and_no_inf_in_its_outputs(tmp_path):
    """Every disk fixed: nothing bounds the step, summary.json says null (JSON has no inf), and a run
    that asks the engine to pick dt is refused naming run.dt."""
    fixed = '[supports]\nfixed = [' + ", ".join(map(str, range(12))) + ']\n[run]'
    out = tmp_path / "o"
    r = runner.invoke(app, ["run", str(chain(tmp_path, duration="20 us", **{"[run]": fixed})), "--out", str(out)])
    assert r.exit_code == 0, r.output
    assert "nothing bounds the step" in r.stdout
    summary = json.loads((out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(c))
    assert summary["parameters"]["dt_critical_s"] is None and summary["parameters"]["dt_s"] == 2e-6
    refused(runner.invoke(app, ["run", str(chain(tmp_path, duration="20 us", dt="", name="nodt.toml",
                                                 **{"[run]": fixed})), "--out", str(tmp_path / "o2")]),
            "run.dt", "nothing bounds the time step", "give run.dt")


def test_fit_contact_refuses_a_malformed_row(tmp_path):
    text = (EXAMPLES / "fringes_400N.csv").read_text().splitlines()
    text[5] = "0.0011,oops,2.5"
    bad = tmp_path / "f.csv"
    bad.write_text("\n".join(text) + "\n")
    refused(runner.invoke(app, ["fit-contact", str(bad)]), "line 6", "x_m,z_m,N")


# ----------------------------------------------------------------- 5. the example inputs give their numbers


def _numbers(text):
    return [float(v) for v in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", text)]


def test_fit_contact_example_gives_its_400_newtons():
    r = runner.invoke(app, ["fit-contact", str(EXAMPLES / "fringes_400N.csv"), "--radius", "12.7 mm"])
    assert r.exit_code == 0, r.output
    normal = float(re.search(r"normal load (\S+) \+-", r.stdout).group(1))
    tangential = float(re.search(r"tangential (\S+) \+-", r.stdout).group(1))
    assert normal == pytest.approx(400.0, rel=1e-6) and abs(tangential) < 1e-6


def test_fit_image_example_gives_its_four_forces():
    info = dict(line.split(" ", 1) for line in (EXAMPLES / "disk_four_contacts.txt").read_text().splitlines())
    r = runner.invoke(app, ["fit-image", str(EXAMPLES / "disk_four_contacts.png"), "--centre", info["centre"],
                            "--radius-px", info["radius_px"], "--contacts", info["contacts"]])
    assert r.exit_code == 0, r.output
    rows = [_numbers(line) for line in r.stdout.splitlines() if re.match(r"^│ [1-4] ", line)]
    got = np.array(rows)[:, 2:4]
    want = np.stack([np.array(info[k].split(","), float) for k in ("normal_N", "tangential_N")], 1)
    assert got.shape == (4, 2)
    assert np.allclose(got, want, rtol=0, atol=0.01 * np.abs(want).max())


# ----------------------------------------------------------------- 4. --resume is safe


def test_resume_refuses_a_changed_scenario_naming_the_fields(tmp_path):
    out = tmp_path / "o"
    assert runner.invoke(app, ["run", str(chain(tmp_path, duration="100 us")), "--out", str(out)]).exit_code == 0
    changed = chain(tmp_path, duration="100 us", name="changed.toml", **{'peak = "1 kN"': 'peak = "3 kN"'})
    refused(runner.invoke(app, ["run", str(changed), "--out", str(out), "--resume"]),
            "load.0.peak: 1000.0 -> 3000.0", "not the scenario that wrote")


@pytest.mark.parametrize("content", [b"\x80\x04K\x01.", b"not a zip", None])
def test_resume_refuses_a_file_that_is_not_a_granwave_checkpoint(tmp_path, content):
    out = tmp_path / "o"
    out.mkdir()
    ck = out / "checkpoint.npz"
    if content is None:
        np.savez(ck, state=np.zeros(3))           # an npz, but not granwave's
    else:
        ck.write_bytes(content if content != b"\x80\x04K\x01." else pickle.dumps({"state": 1}))
    refused(runner.invoke(app, ["run", str(chain(tmp_path)), "--out", str(out), "--resume"]),
            "not a granwave checkpoint")


def test_a_signal_mid_run_checkpoints_and_resume_finishes_the_same_run(tmp_path, monkeypatch):
    from granwave.dem.simulation import Simulation

    sc = chain(tmp_path)
    full = tmp_path / "full"
    assert runner.invoke(app, ["run", str(sc), "--out", str(full)]).exit_code == 0
    advance = Simulation._advance
    calls = []

    def advancing(self, steps):                            # the compiled loop runs the steps in chunks
        calls.append(steps)
        before = self.step_count
        advance(self, steps)
        if before < 57 <= self.step_count:
            signal.raise_signal(signal.SIGTERM)
    monkeypatch.setattr(Simulation, "_advance", advancing)
    out = tmp_path / "cut"
    r = runner.invoke(app, ["run", str(sc), "--out", str(out)])
    assert r.exit_code == 130, r.output
    stopped = int(re.search(r"at step (\d+) of 150", r.stderr).group(1))
    assert 57 <= stopped < 80 and f"holds step {stopped}" in r.stderr
    assert f"granwave run {sc} --out {out} --resume" in r.stderr
    assert not (out / "results.nc").exists()
    calls.clear()
    r = runner.invoke(app, ["run", str(sc), "--out", str(out), "--resume"])
    assert r.exit_code == 0, r.output
    assert sum(calls) == 150 - stopped                     # it went on from the checkpoint, not from 0
    a = xr.load_dataset(full / "results.nc", engine="h5netcdf")
    b = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    for name in ("normal_force", "peak_normal_force", "time_of_peak", "energy_kinetic", "energy_local_damping"):
        assert np.array_equal(a[name].values, b[name].values), name
    assert json.loads((out / "summary.json").read_text())["contacts"] == \
        json.loads((full / "summary.json").read_text())["contacts"]


def test_checkpoint_is_written_atomically(tmp_path, monkeypatch):
    """A crash while writing leaves the previous checkpoint whole under its name, and no temporary file."""
    from granwave import assembly as asm
    from granwave.dem import ContactLaw, Simulation
    from granwave.dem.simulation import read_checkpoint

    sim = Simulation(asm.chain(3), ContactLaw(normal_stiffness=6.4e6), dt=1e-6)
    sim.record_contacts()
    sim.run(steps=5)
    ck = tmp_path / "c.npz"
    sim.save_checkpoint(ck, {"n": 1})

    def crash(fh, **arrays):
        fh.write(b"PK half")
        raise OSError("disk full")
    monkeypatch.setattr(np, "savez", crash)
    sim.run(steps=5)
    with pytest.raises(OSError):
        sim.save_checkpoint(ck, {"n": 2})
    monkeypatch.undo()
    data = read_checkpoint(ck)
    assert int(data["step_count"]) == 5 and data["metadata"] == {"n": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.npz", "c.npz.parts"]   # no temporary file left
    assert sorted(p.name for p in (tmp_path / "c.npz.parts").iterdir()) == ["000001.npz"]


def _coefficient_table(path):
    from granwave.transfer.tables import CoefficientTable, write_csv
    write_csv(CoefficientTable([(1, 30.0, 30.0, 0.0, 0.5)], source="test"), path)


def _gauge_record(path):
    from granwave.rock.gauges import GaugeRecord, write_csv
    write_csv(GaugeRecord(time=np.arange(8) * 1e-6, strain=np.ones((8, 1)) * 1e-6, names=["g1"],
                          positions=np.array([0.01])), path)


@pytest.mark.parametrize("write", [_coefficient_table, _gauge_record])
def test_library_writers_never_leave_a_half_written_file(tmp_path, monkeypatch, write):
    """A crash at the rename leaves the old file whole under its name, and no temporary file."""
    import granwave.files as F

    path = tmp_path / "out.csv"
    path.write_text("old\n")

    def crash(src, dst):
        raise OSError("disk full")
    monkeypatch.setattr(F.os, "replace", crash)
    with pytest.raises(OSError):
        write(path)
    monkeypatch.undo()
    assert path.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    write(path)
    assert path.read_text() != "old\n"


# ----------------------------------------------------------------- 1. what `granwave run` answers


def test_run_answers_wave_speed_peaks_and_ends_at_the_duration(tmp_path):
    sc = chain(tmp_path, duration="600 us", dt="")
    out = tmp_path / "o"
    r = runner.invoke(app, ["run", str(sc), "--out", str(out)])
    assert r.exit_code == 0, r.output
    summ = json.loads((out / "summary.json").read_text())
    assert summ["parameters"]["time_s"] == pytest.approx(600e-6, rel=1e-12)
    waves = json.loads((out / "waves.json").read_text())
    assert summ["waves"] == waves
    path = waves["loads"][0]["paths"][0]
    assert path["disks"] == list(range(12))
    # the chain's long-wave speed D sqrt(K/m) bounds the group velocity c cos(kD/2) the peak travels at; the
    # pulse still forming in a 12-disk chain travels a little slower
    from granwave import assembly as asm
    a = asm.chain(12)
    c = 2 * a.radii[0] * np.sqrt(6.4e6 / a.masses()[0])
    fit = path["peak_arrival"]
    assert 0.9 * c < fit["speed_m_per_s"] < c and 0 < fit["speed_std_m_per_s"] < 0.05 * c
    assert path["half_peak_front"]["speed_m_per_s"] > fit["speed_m_per_s"]      # the front runs ahead
    assert f"{fit['speed_m_per_s']:.0f} +- {fit['speed_std_m_per_s']:.0f} m/s" in r.stdout
    # the table of the largest peaks, in the order of summary.json's values
    top = max(summ["contacts"], key=lambda x: x["peak_normal_force_N"])
    assert re.search(rf"│\s+{top['disk_a']}\s+│\s+{top['disk_b']}\s+│\s+{top['peak_normal_force_N']:.4g}\s+│",
                     r.stdout), r.stdout
    # one order: results.nc's recorded contacts and peaks and summary.json's contacts
    ds = xr.load_dataset(out / "results.nc", engine="h5netcdf")
    pairs = [(x["disk_a"], x["disk_b"]) for x in summ["contacts"]]
    assert pairs == sorted(pairs)
    assert list(zip(ds.peak_disk_a.values.tolist(), ds.peak_disk_b.values.tolist())) == pairs
    assert list(zip(ds.disk_a.values.tolist(), ds.disk_b.values.tolist())) == pairs


def test_peak_times_are_refined_between_steps(tmp_path):
    """The parabola through three samples finds the peak time far closer than the step does."""
    from granwave.io import scenario as scn

    def peaks(dt):
        sc = scn.parse({"assembly": {"kind": "chain", "n": 12},
                        "contact": {"normal_stiffness": 6.4e6, "tangential_stiffness_ratio": 0},
                        "load": [{"disks": [0], "peak": 1000.0, "duration": 60e-6}],
                        "run": {"duration": 300e-6, "dt": dt}, "record": {"disks": "none"}})
        sim = scn.build_simulation(sc)
        scn.attach_recorders(sim, sc)
        sim.run(steps=scn.n_steps(sim, sc))
        res = sim.result()
        return res.peak_time, res
    coarse, res = peaks(5e-6)
    fine, _ = peaks(0.05e-6)
    snapped = np.array([res.contact_time[np.argmax(res.contact_normal[:, k])] for k in range(coarse.size)])
    assert np.any(np.abs(coarse / 5e-6 - np.round(coarse / 5e-6)) > 0.05)           # not on the steps
    inner = snapped < 290e-6           # the far contacts peak as the run ends: no sample after the maximum
    assert inner.sum() >= 8
    assert np.abs(coarse - fine)[inner].max() < 0.25 * np.abs(snapped - fine)[inner].max()


# ----------------------------------------------------------------- 5. reproduce explains itself


def test_reproduce_rows_are_honest_and_the_report_says_so(tmp_path):
    from granwave.report import reproduce as rp

    rows = rp.run(["homalite.dynamic_stiffness"]).rows
    assert {r.id for r in rows} >= {"homalite.dynamic_stiffness"}
    for r in rows:
        if r.status == "not_reproduced":
            assert r.computed is None and r.reason and r.verdict == "not reproduced"
        elif r.status == "computed" and not isinstance(r.measured, bool):
            assert r.difference == pytest.approx((r.computed - r.measured) / r.measured, rel=1e-12)
            assert r.agrees == (abs(r.difference) <= rp.AGREE_WITHIN)
            assert r.verdict == "agrees" if r.agrees else r.verdict.startswith("disagrees: ")
    k = next(r for r in rows if r.id == "homalite.dynamic_stiffness")
    assert k.verdict == "agrees" and k.difference == pytest.approx(6.4636e6 / 6.4e6 - 1, abs=2e-4)
    # a calibration target, an input and a failed claim are named as such
    extra = [rp.Row("x.cal", "a fitted figure", 1000.0, 1000.0, "m/s", 0.0, "calibration_target", "fitted",
                    agrees=True, verdict=rp.verdict("calibration_target", True)),
             rp.Row("x.claim", "a claim", True, False, "bool", None, "computed", "it fails", agrees=False,
                    verdict=rp.verdict("computed", False)),
             rp.Row("x.ratio", "a ratio", 0.2, 0.3, "1", 0.5, "computed", "", agrees=False,
                    verdict=rp.verdict("computed", False))]
    paths = rp.write(rows + extra, tmp_path)
    md = paths["report"].read_text()
    assert "| id | what | measured | computed | relative difference | verdict | status |" in md
    assert "| `x.cal` | a fitted figure | 1000 m/s | 1000 m/s | +0.0% | calibration target: met |" in md
    assert "| `x.claim` | a claim | true | false | — | **disagrees: unexplained** |" in md
    assert "| `x.ratio` | a ratio | 0.2 | 0.3 | +50.0% | **disagrees: unexplained** |" in md
    counts = rp.verdict_counts(rows + extra)
    assert counts["calibration target: met"] == 1 and counts["disagrees: unexplained"] == 2
    assert f"Verdicts: {counts['agrees']} agrees, 2 disagrees: unexplained, 1 calibration target: met" in md
    assert "value None" not in md and " bool |" not in md and " 1 |" not in md
    js = json.loads(paths["json"].read_text())
    assert [x["verdict"] for x in js[-3:]] == ["calibration target: met"] + 2 * ["disagrees: unexplained"]


def test_reproduce_only_a_constant_runs_no_dem(monkeypatch, tmp_path):
    from granwave.report import granular

    def dem(*a, **k):
        raise AssertionError("the DEM ran for an id that needs none")
    monkeypatch.setattr(granular, "calibrated", dem)
    monkeypatch.setattr(granular, "run", dem)
    r = runner.invoke(app, ["reproduce", "--only", "homalite.dynamic_stiffness", "--out", str(tmp_path)])
    assert r.exit_code == 0, r.output
    assert "1 agrees" in r.stdout and not (tmp_path / "figures").exists()


def test_error_text_is_printed_as_written(monkeypatch):
    """No markup eats brackets, no wrapping breaks the line: the bench hint keeps its [bench]."""
    from granwave.dem import benchmark as B

    def no_lammps(*a, **k):
        raise RuntimeError("the LAMMPS peer needs the bench extra: pip install 'granwave[bench]' " + "x" * 80)
    monkeypatch.setattr(B, "run_granwave", lambda n, s, t, law: {"code": "granwave", "threads": t,
                                                            "particle_steps_per_s": 1.0})
    monkeypatch.setattr(B, "run_lammps", no_lammps)
    r = runner.invoke(app, ["bench", "--disks", "100", "--steps", "1", "--threads", "1"])
    assert r.exit_code == 2
    assert r.stderr == "error: the LAMMPS peer needs the bench extra: pip install 'granwave[bench]' " + "x" * 80 + "\n"


def test_a_run_killed_with_sigkill_resumes_to_the_same_bits(tmp_path):
    """SIGKILL gives the run no chance to save: the resume starts from the last checkpoint it wrote, and the
    append-only pieces it names, and ends where the uninterrupted run ended."""
    import subprocess
    import sys
    import time

    sc = chain(tmp_path, duration="0.3 s", dt='dt = "1 us"', **{"checkpoint_every = 40": "checkpoint_every = 30000",
                                                                 'disks = "none"': 'disks = "none"\ncontact_stride = 5000'})
    full, cut = tmp_path / "full", tmp_path / "cut"
    assert runner.invoke(app, ["run", str(sc), "--out", str(full)]).exit_code == 0
    proc = subprocess.Popen([sys.executable, "-c", "from granwave.cli.main import app; app()", "run", str(sc),
                             "--out", str(cut)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parts = cut / "checkpoint.npz.parts"
    deadline = time.monotonic() + 120
    while not (len(list(parts.glob("*.npz"))) >= 2 and (cut / "checkpoint.npz").exists()):
        assert proc.poll() is None and time.monotonic() < deadline, "the run ended before two checkpoints"
        time.sleep(0.005)
    proc.kill()
    proc.wait()
    assert not (cut / "results.nc").exists()
    r = runner.invoke(app, ["run", str(sc), "--out", str(cut), "--resume"])
    assert r.exit_code == 0, r.output
    a = xr.load_dataset(full / "results.nc", engine="h5netcdf")
    b = xr.load_dataset(cut / "results.nc", engine="h5netcdf")
    for name in ("normal_force", "peak_normal_force", "time_of_peak", "energy_kinetic", "energy_work_of_loads"):
        assert np.array_equal(a[name].values, b[name].values), name

"""Property-based fuzzing of scenario files and CLI options (hypothesis).

Whatever the input: exit 0 with finite outputs and a possible result, or exit 2 with one line
on stderr.  Never a traceback, another exit code, a NaN in an output, or an impossible peak.
GRANWAVE_FUZZ_EXAMPLES sets the examples per property (CI: the default below;
benchmarks/fuzz.py runs 10,000 and more).
"""

import json
import math
import os
import re
import tempfile
from pathlib import Path

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402
from typer.testing import CliRunner  # noqa: E402

from granwave.cli.main import app  # noqa: E402

EXAMPLES = int(os.environ.get("GRANWAVE_FUZZ_EXAMPLES", "20"))
FUZZ = settings(max_examples=EXAMPLES, deadline=None, derandomize="GRANWAVE_FUZZ_SEED" not in os.environ,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
runner = CliRunner()


def number(lo, hi):
    """Mostly sensible, sometimes zero, negative, huge or not finite."""
    return st.one_of(st.floats(lo, hi), st.sampled_from([0.0, -1.0, 1e300, float("nan"), float("inf")]))


def quantity(lo, hi, unit, wrong="kg"):
    return st.one_of(number(lo, hi), st.builds(lambda v: f"{v:g} {unit}", st.floats(lo, hi)),
                     st.just(f"3 {wrong}"), st.just("lots"))


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else "-inf" if v == -math.inf else repr(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return str(v)


def to_toml(sc: dict) -> str:
    lines = []
    for section, body in sc.items():
        items = body if isinstance(body, list) else [body]
        for item in items:
            lines.append(f"[[{section}]]" if isinstance(body, list) else f"[{section}]")
            lines += [f"{k} = {toml_value(v)}" for k, v in item.items()]
    return "\n".join(lines) + "\n"


assembly = st.one_of(
    st.fixed_dictionaries({"kind": st.just("chain"), "n": st.integers(-1, 8)}),
    st.fixed_dictionaries({"kind": st.sampled_from(["square", "hcp", "hhcp"]), "rows": st.integers(0, 3),
                           "cols": st.integers(0, 4)}),
    st.fixed_dictionaries({"kind": st.just("hcp"), "rows": st.just(3), "cols": st.just(3),
                           "diameter": quantity(1e-3, 0.1, "mm"), "voids": st.lists(st.integers(-1, 12), max_size=2)}),
)
contact = st.fixed_dictionaries({}, optional={
    "kind": st.sampled_from(["linear", "hertz", "cubic"]),
    "normal_stiffness": quantity(1e3, 1e10, "N/m", "N"),
    "tangential_stiffness_ratio": number(0, 3),
    "friction": number(0, 2),
    "cohesion": quantity(0, 50, "N"),
    "normal_damping": quantity(0, 100, "N*s/m"),
    "global_damping": quantity(0, 5, "N*s/m"),
})
load = st.fixed_dictionaries({}, optional={
    "disks": st.one_of(st.just(["charge"]), st.lists(st.integers(-2, 12), min_size=0, max_size=2)),
    "peak": quantity(-1e3, 1e4, "N"),
    "duration": quantity(0, 2e-4, "s", "m"),
    "rise": quantity(0, 1e-4, "s"),
    "start": quantity(0, 5e-5, "s"),
    "shape": st.sampled_from(["triangular", "half-sine", "square"]),
    "direction": st.lists(st.floats(-1, 1, allow_nan=False), min_size=1, max_size=3),
})
run = st.fixed_dictionaries({"duration": quantity(1e-6, 4e-5, "s", "m")}, optional={
    "dt": quantity(1e-8, 1e-5, "s"),
    "checkpoint_every": st.integers(-1, 30),
})
wall = st.fixed_dictionaries({"a": st.tuples(st.floats(-0.1, 0.1), st.floats(-0.15, 0.05)),
                              "b": st.tuples(st.floats(-0.1, 0.1), st.floats(-0.15, 0.05))})
scenario = st.fixed_dictionaries({"assembly": assembly, "run": run}, optional={
    "contact": contact, "load": st.lists(load, max_size=2), "wall": st.lists(wall, max_size=1),
    "supports": st.fixed_dictionaries({"frame": st.booleans()}),
    "record": st.fixed_dictionaries({}, optional={"contact_stride": st.integers(-1, 5),
                                                  "disks": st.sampled_from(["all", "none", "some"])}),
    "typo": st.fixed_dictionaries({"x": st.just(1)}),
})


LOG = os.environ.get("GRANWAVE_FUZZ_LOG")      # benchmarks/fuzz.py: one line per input, so a run cut short counts


def check(r, command="run"):
    """The CLI's contract: exit 0, or exit 2 with one error line on stderr; never a traceback."""
    if LOG:
        with open(LOG, "a") as fh:
            fh.write(f"{command}\t{r.exit_code}\t{type(r.exception).__name__ if r.exception else ''}\n")
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert "Traceback" not in r.output
    assert r.exit_code in (0, 2), (r.exit_code, r.output)
    if r.exit_code == 2:
        err = r.stderr.strip()
        assert err.startswith("error: ") and "\n" not in err, r.stderr


def finite_json(path: Path):
    def bad(token):
        raise AssertionError(f"{path.name} holds {token}")
    return json.loads(path.read_text(), parse_constant=bad)


@FUZZ
@given(sc=scenario)
def test_any_scenario_runs_cleanly_or_is_refused_in_one_line(sc):
    import xarray as xr

    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "s.toml").write_text(to_toml(sc))
        r = runner.invoke(app, ["run", str(d / "s.toml"), "--out", str(d / "out")])
        check(r)
        hypothesis.event("refused" if r.exit_code else "ran")
        if r.exit_code:
            return
        summ = finite_json(d / "out" / "summary.json")
        finite_json(d / "out" / "waves.json")
        ds = xr.load_dataset(d / "out" / "results.nc", engine="h5netcdf")
        for name, v in ds.data_vars.items():
            if v.dtype.kind == "f":
                assert np.all(np.isfinite(v.values)), name
        pulses = sum(abs(p["peak"]) for p in json.loads(ds.attrs["pulses"]))
        top = max((c["peak_normal_force_N"] for c in summ["contacts"]), default=0.0)
        assert top <= 10 * pulses + 1e-6, (top, pulses)        # no force from nowhere (beyond round-off)
        assert summ["parameters"]["time_s"] == pytest.approx(sc_duration(ds), rel=1e-9)


def sc_duration(ds):
    p = json.loads(ds.attrs["parameters"])
    return p["steps"] * p["dt_s"]


text = st.one_of(st.text(max_size=12), st.sampled_from(["0.1 in", "-1 in", "0 in", "3 s", "1e9 in", "nan in",
                                                         "0.72 1/in", "1e4 in/s^2", "in"]))


@FUZZ
@given(kind=st.sampled_from(["periodic", "exponential", "periodic-exponential", "cubic"]),
       v_a=number(0.0, 1.2), v_b=number(0.0, 1.2), l=text, b=text, a0=text, depth=text,
       points=st.integers(-2, 60), unit=st.sampled_from(["m", "in", "s", "furlong", ""]))
def test_dbt_options_are_answered_or_refused_in_one_line(kind, v_a, v_b, l, b, a0, depth, points, unit):
    with tempfile.TemporaryDirectory() as d:
        r = runner.invoke(app, ["dbt", "--kind", kind, "--v-a", repr(v_a), "--v-b", repr(v_b), "--l", l, "--b", b,
                                "--a0", a0, "--depth", depth, "--points", str(points), "--length-unit", unit,
                                "--out", str(Path(d) / "o")])
        check(r, "dbt")
        if r.exit_code == 0:
            data = np.loadtxt(Path(d) / "o" / "profile.csv", delimiter=",", skiprows=1, ndmin=2)
            assert data.shape == (points, 4) and np.all(np.isfinite(data[:, :3]))


# ----------------------------------------------------------------- every command's files and numbers
# Each command gets its own valid file cut short, emptied, replaced by binary or with one number made extreme,
# and extreme numeric options.  An input slower than DEADLINE_S fails as "slow input", with the input shown,
# rather than stalling the run.  porous and sweep stop at the simulation (a plate runs minutes, a sweep starts a
# cluster), as contact does (a finite element run): what is fuzzed there is the reading, the checks and the mesh.

DEADLINE_S = float(os.environ.get("GRANWAVE_FUZZ_DEADLINE_S", "60"))
ROOT = Path(__file__).parents[2]
EX = ROOT / "examples"
ROCK = ROOT / "src" / "granwave" / "data" / "rock"
EXTREME = ["0", "-1", "1e308", "-1e308", "1e-308", "nan", "inf", "1e400", "", "x"]
CHAIN6 = ('[assembly]\nkind = "chain"\nn = 6\n[contact]\nnormal_stiffness = "6.4e6 N/m"\n[[load]]\ndisks = [0]\n'
          'peak = "1 kN"\nduration = "60 us"\n[run]\nduration = "100 us"\ndt = "2 us"\n[record]\ndisks = "none"\n')
SEEDS = {   # command -> its valid input file's bytes
    "gauges": (ROCK / "marble_A_gauge_record.csv").read_bytes(),
    "brazil": (ROCK / "table_a_virgin_strength.csv").read_bytes(),
    "fit-contact": (EX / "fringes_400N.csv").read_bytes()[:4000],
    "fit-image": (EX / "disk_four_contacts.png").read_bytes(),
    "solve-image": (EX / "disk_four_contacts.png").read_bytes(),
    "porous": (EX / "porous_plate_A_12_7.toml").read_bytes(),
    "contact": (EX / "contact_disc_halfplane.toml").read_bytes(),
    "sweep": (EX / "branch_sweep.toml").read_bytes(),
    "export-lammps": CHAIN6.encode(),
    "transfer": b"j,theta1_deg,theta2_deg,theta3_deg,C\n2,90,0,90,0.9\n",
    "render": b"",            # a results.nc, made once (below)
}


def _argv(command, path: Path, d: Path, option: str) -> list[str]:
    out = ["--out", str(d / "o")]
    return {
        "gauges": ["gauges", str(path), "--threshold", option] + out,
        "brazil": ["brazil", str(path), "--diameter", f"{option} mm"] + out,
        "fit-contact": ["fit-contact", str(path), "--radius", f"{option} mm"],
        "fit-image": ["fit-image", str(path), "--centre", "51.5,51.5", "--radius-px", option or "50", "--contacts",
                      "99.27,36.72;30.69,6.04;6.66,73.63;65.68,99.45"],
        "solve-image": ["solve-image", str(path), "--pixel-size", f"{option} mm",
                        "--radius", "45,55"] + out,
        "porous": ["porous", str(path)] + out,
        "contact": ["contact", str(path)] + out,
        "sweep": ["sweep", str(path)] + out,
        "export-lammps": ["export-lammps", str(path)] + out,
        "transfer": ["transfer", "predict", str(d / "chain.toml"), "--table", str(path), "--speed",
                     f"{option} m/s"] + out,
        "render": ["render", str(path), "--px-per-m", option, "--frames", "2"] + out,
    }[command]


@pytest.fixture(scope="module")
def a_run(tmp_path_factory):
    import granwave.cli.porous, granwave.cli.rock, granwave.cli.sweep, granwave.cli.image  # noqa: E401,F401
    import matplotlib.figure, PIL.Image, scipy.signal, skimage.io  # noqa: E401,F401  (imports before any deadline)

    d = tmp_path_factory.mktemp("run")
    (d / "s.toml").write_text(CHAIN6)
    assert runner.invoke(app, ["run", str(d / "s.toml"), "--out", str(d / "run")]).exit_code == 0
    return (d / "run" / "results.nc").read_bytes()


@st.composite
def with_an_extreme_number(draw, seed: bytes):
    text = seed.decode("utf-8", "replace")
    spans = [m.span() for m in re.finditer(r"\d+(\.\d+)?(e[-+]?\d+)?", text)]
    if not spans:
        return seed
    a, b = spans[draw(st.integers(0, len(spans) - 1))]
    return (text[:a] + draw(st.sampled_from(EXTREME)) + text[b:]).encode()


def mangled(seed: bytes):
    """The seed as it is, cut short, emptied, as binary, or with one number in it made extreme."""
    whole = st.one_of(st.just(seed), with_an_extreme_number(seed))         # half the inputs read as files
    return st.one_of(whole, st.one_of(st.just(b""), st.binary(min_size=1, max_size=600),
                                      st.integers(0, max(len(seed) - 1, 0)).map(lambda n: seed[:n])))


class Stalled(Exception):
    pass


def _alarm(signum, frame):
    raise Stalled(f"stalled input: over {5 * DEADLINE_S:g} s")


def invoke_within_deadline(argv):
    """An input slower than DEADLINE_S fails after it returns; one five times slower is interrupted (a stall).
    Interrupting earlier could land inside an import and leave a module half made for the inputs after."""
    import signal
    import time

    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, 5 * DEADLINE_S)
    t0 = time.perf_counter()
    try:
        r = runner.invoke(app, argv)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    took = time.perf_counter() - t0
    assert took <= DEADLINE_S, f"slow input: {took:.0f} s, over the {DEADLINE_S:g} s deadline: {argv}"
    return r


@pytest.fixture(scope="module")
def no_simulation():
    """porous, contact and sweep stop where their simulation would start; what came before is what is fuzzed."""
    import granwave.elastodynamics.scenario as C
    import granwave.porous.experiment as E
    import granwave.sweep as S

    def stop(*a, **k):
        raise SystemExit(0)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(E, "run_plate", stop)
        mp.setattr(C, "run", stop)
        mp.setattr(S, "run", stop)
        yield


# a few seconds in the suite; benchmarks/fuzz.py sets the count
FILES = settings(FUZZ, max_examples=int(os.environ.get("GRANWAVE_FUZZ_EXAMPLES", "4")))


@FILES
@given(command=st.sampled_from(sorted(SEEDS)), data=st.data(),
       option=st.one_of(st.sampled_from(["1", "0.5"]), st.sampled_from(EXTREME[:8])))
def test_every_command_answers_any_file_and_number_in_one_line(command, data, option, a_run, no_simulation):
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        (d / "chain.toml").write_text(CHAIN6)
        seed = a_run if command == "render" else SEEDS[command]
        content = data.draw(mangled(seed), label="file")
        suffix = {"render": ".nc", "fit-image": ".png", "solve-image": ".png", "porous": ".toml", "sweep": ".toml",
                  "export-lammps": ".toml", "contact": ".toml"}.get(command, ".csv")
        path = d / f"input{suffix}"
        path.write_bytes(content)
        r = invoke_within_deadline(_argv(command, path, d, option))
        hypothesis.event(f"{command}: {'refused' if r.exit_code else 'answered'}")
        check(r, command)
        for j in d.rglob("*.json"):
            finite_json(j)
        for c in d.rglob("*.csv"):
            if c.parent != d:
                assert "nan" not in c.read_text().lower() and "inf" not in c.read_text().lower(), c


def test_solve_image_pixel_size_zero_is_refused_in_one_line(tmp_path):
    r = runner.invoke(app, ["solve-image", str(EX / "disk_four_contacts.png"), "--pixel-size", "0 mm", "--radius",
                            "45,55", "--out", str(tmp_path / "o")])
    check(r)


def test_solve_image_short_file_is_refused_in_one_line(tmp_path):
    (tmp_path / "p.png").write_bytes(b"\x00")
    r = runner.invoke(app, ["solve-image", str(tmp_path / "p.png"), "--pixel-size", "1 mm", "--radius", "45,55",
                            "--out", str(tmp_path / "o")])
    check(r)


def test_fit_image_radius_below_a_pixel_is_refused_in_one_line():
    """Found by the fuzz: --radius-px 1e-308 overflowed in the contact angles before its refusal."""
    r = runner.invoke(app, ["fit-image", str(EX / "disk_four_contacts.png"), "--centre", "51.5,51.5",
                            "--radius-px", "1e-308", "--contacts", "99.27,36.72;30.69,6.04;6.66,73.63;65.68,99.45"])
    check(r)
    assert "--radius-px" in r.stderr


def test_a_run_shorter_than_one_step_is_refused_in_one_line(tmp_path):
    """Found by the fuzz: export-lammps divided by zero steps on a duration of 1e-38 us."""
    f = tmp_path / "short.toml"
    f.write_text(CHAIN6.replace('duration = "100 us"', 'duration = "1e-38 us"'))
    assert 'duration = "1e-38 us"' in f.read_text()
    for argv in (["export-lammps", str(f), "--out", str(tmp_path / "l")], ["run", str(f), "--out", str(tmp_path / "r")]):
        r = runner.invoke(app, argv)
        check(r)
        assert "run.duration" in r.stderr


def test_a_gauge_height_below_a_micrometre_is_refused_in_one_line(tmp_path):
    """Found by the fuzz: a record's height of 1e-308 mm made the Hertz gauge's solve go NaN, with a warning."""
    src = (Path(__file__).parents[2] / "src/granwave/data/rock/marble_A_gauge_record.csv").read_text()
    f = tmp_path / "g.csv"
    f.write_text("\n".join("# height: 1e-308 mm" if ln.startswith("# height") else ln for ln in src.splitlines()))
    r = runner.invoke(app, ["gauges", str(f), "--out", str(tmp_path / "o")])
    check(r)
    assert "height" in r.stderr


def test_a_sample_range_to_infinity_is_refused_in_one_line(tmp_path):
    """Found by the fuzz: a [sample] range with high = inf overflowed numpy's uniform draw."""
    f = tmp_path / "s.toml"
    f.write_text((EX / "branch_sweep.toml").read_text().replace('{ low = 0.3, high = 0.7 }', '{ low = 0.3, high = inf }'))
    assert "high = inf" in f.read_text()
    r = runner.invoke(app, ["sweep", str(f), "--out", str(tmp_path / "o")])
    check(r)
    assert "high" in r.stderr

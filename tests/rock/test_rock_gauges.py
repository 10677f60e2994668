"""Strain-gauge records: CSV parsing (bad input named by line and column), detection in noise, speed round trips."""

import numpy as np
import pytest

from granwave import units
from granwave.rock import brazil, gauges, marble

SHIPPED = brazil.shipped(marble.EXAMPLE_RECORD)


def synthetic(speed=1300.0, positions=(0.0, 0.03175, 0.0635, 0.127, 0.1905), noise=0.0, seed=1, dt=1e-6):
    """Half-sine strain pulses of 75 us, each gauge's starting at x / speed (a known speed in)."""
    t = np.arange(0, 600e-6, dt)
    x = np.asarray(positions)
    arg = (t[:, None] - x[None, :] / speed) / 75e-6
    amp = np.exp(-2.0 * x)                                  # attenuating peaks
    eps = -300e-6 * amp * np.where((arg > 0) & (arg < 1), np.sin(np.pi * np.clip(arg, 0, 1)), 0.0)
    eps = eps + np.random.default_rng(seed).normal(0, noise, eps.shape)
    return gauges.GaugeRecord(t, eps, x, [f"g{k}" for k in range(x.size)], 7e-3)


def test_speed_round_trip_in_noise():
    rec = synthetic(noise=10e-6)                            # 3 % of the first peak
    an = gauges.analyse(rec)
    assert abs(an.speed - 1300.0) < 3 * an.speed_error
    assert an.speed_error < 0.05 * 1300.0
    # the peak is mid-pulse: it arrives 37.5 us after the start at each gauge
    assert an.readings[0].peak_time == pytest.approx(37.5e-6, abs=2e-6)
    # time above the threshold: 10 % of the peak, or the fraction that clears 5 x the noise on every gauge
    level = max([0.1] + [5 * r.noise / abs(r.peak) for r in an.readings])
    assert level > 0.1
    for r in an.readings:
        assert r.duration == pytest.approx(75e-6 * (1 - 2 * np.arcsin(level) / np.pi), rel=0.05)
    assert an.wavelength == pytest.approx(an.speed * an.duration)
    assert an.normalized_peaks == pytest.approx(np.exp(-2.0 * rec.positions), rel=0.05)


def test_arrival_front_also_gives_the_speed_and_noise_does_not_trigger_it():
    rec = synthetic(noise=10e-6, seed=3)
    an = gauges.analyse(rec, front="arrival")
    assert abs(an.speed - 1300.0) < 3 * an.speed_error
    starts = rec.positions / 1300.0
    # the 10 % crossing of a half sine comes arcsin(0.1)/pi of the pulse after its start, never before it
    assert np.all(np.array([r.arrival for r in an.readings]) > starts)


def test_csv_round_trip(tmp_path):
    rec = synthetic(noise=5e-6)
    p = gauges.write_csv(rec, tmp_path / "r.csv")
    back = gauges.read_csv(p)
    assert back.positions == pytest.approx(rec.positions)
    assert back.strain == pytest.approx(rec.strain, rel=1e-5, abs=1e-12)   # 6 digits written
    assert back.height == pytest.approx(7e-3)


def test_shipped_dem_record_round_trip():
    """The example dataset: regenerate it from the constants in its metadata, and get the DEM's speed back."""
    rec = gauges.read_csv(SHIPPED)
    kn = units.to_si(rec.meta["normal_stiffness"], "N/m")
    cn = units.to_si(rec.meta["normal_damping"], "N*s/m")
    again, speed_in = marble.example_record(kn, cn, float(rec.meta["noise"]), int(rec.meta["seed"]))
    assert again.strain == pytest.approx(rec.strain, rel=1e-4, abs=1e-10)
    an = gauges.analyse(rec)
    assert abs(an.speed - speed_in) < 2 * an.speed_error
    from granwave.report.rock import GRADES
    assert speed_in == pytest.approx(GRADES["A"].target_speed, rel=0.02)


def write(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


GOOD_HEAD = "# position: 0 mm, 31.75 mm\ntime_us,g1,g2\n"
ROWS = "".join(f"{k},{0.1 * k},{0.2 * k}\n" for k in range(10))


@pytest.mark.parametrize("text, words", [
    ("# position: 0 mm, 31.75 mm\ntime_us,g1,g2\n0,1,2\n1,x,3\n" + ROWS.replace("0,0.0,0.0\n", ""),
     ["line 4", "'g1'", "'x'"]),
    ("# position: 0 mm, 31.75 mm\ntime_us,g1,g2\n0,1\n" + ROWS, ["line 3", "2 values for 3 columns"]),
    ("# position: 0 mm\ntime_us,g1,g2\n" + ROWS, ["line 1", "1 positions for 2 gauge columns"]),
    ("time_us,g1,g2\n" + ROWS, ["no gauge positions", "# position:"]),
    ("# position: 0 mm, 3 kg\ntime_us,g1,g2\n" + ROWS, ["line 1", "g2", "kg"]),
    ("# position: 0 mm, 31.75 mm\nseconds,g1,g2\n" + ROWS, ["line 2", "column 1", "time_s"]),
    (GOOD_HEAD + "0,1,1\n0,1,1\n" + ROWS, ["line 4", "'time_us'", "does not increase"]),
    (GOOD_HEAD + "0,nan,1\n" + ROWS, ["line 3", "'g1'", "not a finite"]),
    ("# position: 0 mm, 31.75 mm\n# strain_unit: furlongs\ntime_us,g1,g2\n" + ROWS, ["line 2", "microstrain"]),
])
def test_bad_csv_names_row_and_column(tmp_path, text, words):
    with pytest.raises(gauges.RecordError) as e:
        gauges.read_csv(write(tmp_path, text))
    for w in words:
        assert w in str(e.value)


def test_flat_gauge_is_refused_with_its_name():
    rec = synthetic()
    rec.strain[:, 2] = np.random.default_rng(0).normal(0, 1e-6, rec.time.size)
    with pytest.raises(gauges.RecordError, match="gauge 'g2'.*noise"):
        gauges.analyse(rec)


def test_arrivals_of_a_noise_free_record_are_x_over_c_plus_the_pulse_onset_offset():
    """The threshold crossing of a half-sine sin(pi s / T) at fraction f comes T asin(f) / pi after its onset at
    x / c: each arrival to 0.02 us (a crossing placed the wrong way within its step is off by up to 2 steps)."""
    speed, f, T = 1300.0, 0.1, 75e-6
    rec = synthetic(speed=speed, dt=0.1e-6)
    expected = rec.positions / speed + T * np.arcsin(f) / np.pi
    got = [gauges.read_gauge(rec.time, rec.strain[:, g], fraction=f).arrival for g in range(rec.positions.size)]
    np.testing.assert_allclose(got, expected, atol=0.02e-6, rtol=0)

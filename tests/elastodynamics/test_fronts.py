"""Front picking and impulse windows (elastodynamics.fronts) against closed forms."""

import numpy as np
import pytest

from granwave.elastodynamics import fronts


def test_impulse_windows_split_a_half_sine_at_its_peak_into_halves_of_2FT_over_pi():
    T, F = 6e-6, 1e3
    t = np.linspace(-T, 2 * T, 3001)
    f = np.where((t > 0) & (t < T), F * np.sin(np.pi * t / T), 0.0)
    j = fronts.impulse_windows(t, f, [-T, T / 2, T, 2 * T])
    assert j[:2] == pytest.approx([F * T / np.pi] * 2, rel=1e-5)
    assert j[2] == pytest.approx(0.0, abs=1e-12) and j.sum() == pytest.approx(2 * F * T / np.pi, rel=1e-5)
    with pytest.raises(ValueError, match="edges"):
        fronts.impulse_windows(t, f, [T, 0.0])


def test_onset_of_a_ramp_is_where_it_reaches_the_fraction():
    t = np.linspace(0, 10e-6, 101)
    sig = -np.clip((t - 3e-6) / 2e-6, 0, 1)                 # |sig| ramps 0 -> 1 over 3 .. 5 us
    assert fronts.onset(t, sig, 0, 10e-6, 0.25) == pytest.approx(3.5e-6, rel=1e-9)
    with pytest.raises(ValueError, match="window"):
        fronts.onset(t, sig, 4e-6, 4.05e-6)


def test_a_plane_front_is_recovered_from_its_arrival_times_and_a_common_pick_delay():
    cp, theta = 2135.0, np.radians(35.0)
    x, z = np.meshgrid(np.linspace(20e-3, 40e-3, 5), np.linspace(3e-3, 12e-3, 4))
    t = x / cp + z * np.cos(theta) / (cp * np.sin(theta)) + 0.7e-6
    speed, angle, rms = fronts.plane_front(x, z, t)
    assert speed == pytest.approx(cp, rel=1e-9) and angle == pytest.approx(theta, rel=1e-9) and rms < 1e-15

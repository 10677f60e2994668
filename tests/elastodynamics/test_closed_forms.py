"""The finite elements against closed forms: Hertz's static contact width, Lamb's arrivals and head wave on a
half-plane."""

import numpy as np
import pytest

from granwave.elastodynamics import bodies, boundaries, contact, fronts, integrate, loads, model
from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import contact as hertz
from granwave.rock.contact_size import rayleigh_speed

R, THICK, B = 10e-3, 6.35e-3, 1e-3


def hertz_width(fine: float) -> tuple[float, float, float]:
    """(FE half-width, Hertz's, total contact force / load) of a disk pressed on a block (half model)."""
    e = H.youngs_modulus
    delta = hertz.delta(R, np.inf, e, 0.0, e, 0.0)           # plane stress: 1/E, not (1 - nu^2)/E
    load = np.pi * B ** 2 * THICK / (2 * delta)               # the load that gives b = B
    d = bodies.disk("disk", (0, R), R, H, THICK, R / 8, fine, contacts=(-np.pi / 2, np.pi / 2), reach=6 * B,
                    mirror=True)
    k = bodies.block("block", (0, -2 * R), 2 * R, 2 * R, H, THICK, R / 8, fine, marks=(0.0,), reach=6 * B)
    m = model.assemble([d, k])
    sup = boundaries.supports(m, fixed=[("block", "bottom")], mirror=[("disk", "mirror"), ("block", "left")])
    f = loads.edge_patch(m, "disk", (0, 2 * R), 1e-3, load / 2, loads.Pulse()).vector
    s = contact.surface(m, contact.Pair("disk", "block", master_edge="top", reach=4 * B))
    st = contact.static_solve(m, sup.free, f, [s]).states[0]
    x = m.p[0, s.slave[st.active]]
    # Hertz's p ~ sqrt(1 - x^2 / b^2) has <x^2> = b^2 / 4 over the contact
    b = 2 * np.sqrt(np.sum(st.normal * x ** 2) / np.sum(st.normal))
    return b, hertz.half_length(load, delta, THICK), 2 * st.normal.sum() / load


def test_static_hertz_half_width_within_2_percent_at_two_meshes_and_converging():
    coarse, exact, balance = hertz_width(B / 4)
    fine, _, _ = hertz_width(B / 8)
    assert balance == pytest.approx(1.0, abs=1e-3)            # the contact carries the load
    assert coarse == pytest.approx(exact, rel=0.02)
    assert fine == pytest.approx(exact, rel=0.02)
    assert abs(fine - coarse) < 0.005 * exact                 # the two meshes agree: converged to 0.5 %


@pytest.fixture(scope="module")
def lamb():
    """A surface line load (sin^2, 3 us) on a half-plane: a block with dashpots below and beside, mirrored at x = 0;
    frames every 0.2 us for the head wave."""
    k = bodies.block("plane", (0, -40e-3), 55e-3, 40e-3, H, THICK, 0.6e-3)
    m = model.assemble([k])
    sup = boundaries.supports(m, mirror=[("plane", "left")], dashpots=[("plane", "right"), ("plane", "bottom")])
    ld = loads.edge_patch(m, "plane", (0, 0), 1.2e-3, 500.0, loads.Pulse("sin2", 3e-6), edge="top")
    th = np.radians(40)
    pts = [[20e-3, 0], [35e-3, 0]] + [[r * np.sin(th), -r * np.cos(th)] for r in (15e-3, 30e-3)]
    return integrate.march(m, sup, [ld], 36e-6, probe_points=pts, frame_times=np.arange(8e-6, 34e-6, 0.2e-6)), th


def _peak(t, sig, t0, t1):
    """Time of |sig|'s largest sample in [t0, t1], refined by a parabola through it and its neighbours."""
    i = np.flatnonzero((t >= t0) & (t <= t1))[np.argmax(np.abs(sig[(t >= t0) & (t <= t1)]))]
    y0, y1, y2 = np.abs(sig[i - 1:i + 2])
    return t[i] + 0.5 * (y0 - y2) / (y0 - 2 * y1 + y2) * (t[1] - t[0])


def test_lamb_arrivals_p_s_rayleigh_within_2_percent(lamb):
    run, th = lamb
    t, S, U = run.time, run.probe_stress, run.probe_displacement
    cp, cs = H.plate_wave_speeds()
    cr = rayleigh_speed(H)
    # P: the onset of sigma_xx at two surface stations 15 mm apart
    tp = [fronts.onset(t, S[:, j, 0], r / cp - 2e-6, r / cp + 4e-6) for j, r in ((0, 20e-3), (1, 35e-3))]
    assert 15e-3 / (tp[1] - tp[0]) == pytest.approx(cp, rel=0.02)
    # Rayleigh: the peak of the vertical surface displacement
    tr = [_peak(t, U[:, j, 1], r / cr - 1e-6, r / cr + 5e-6) for j, r in ((0, 20e-3), (1, 35e-3))]
    assert 15e-3 / (tr[1] - tr[0]) == pytest.approx(cr, rel=0.02)
    # S: the peak of the shear stress across a ray 40 degrees off the load's line, where S radiates strongly
    e = np.array([np.sin(th), -np.cos(th)])
    srt = (S[:, 2:, 1] - S[:, 2:, 0]) * e[0] * e[1] + S[:, 2:, 2] * (e[0] ** 2 - e[1] ** 2)
    ts = [_peak(t, srt[:, j], r / cs - 1e-6, r / cs + 5e-6) for j, r in ((0, 15e-3), (1, 30e-3))]
    assert 15e-3 / (ts[1] - ts[0]) == pytest.approx(cs, rel=0.02)


def test_head_wave_angle_sin_theta_is_cs_over_cp(lamb):
    """The von Schmidt wave: rotation (a P wave has none) first arrives between the direct P and S at 16 points
    beside and below the source; the straight front through those picks meets the surface at theta with
    sin theta = c_s / c_p (+1.6 % measured at 0.6 mm elements, six per S pulse length)."""
    run, _ = lamb
    cp, cs = H.plate_wave_speeds()
    pts = [(x * 1e-3, -z * 1e-3) for x in (27, 30, 33, 36) for z in (4, 6, 8, 10)]
    hw = fronts.head_wave(run.model, run.frame_times, run.frame_u, pts, (0, 0), cp, cs)
    assert hw["rms"] < 0.1e-6                                  # the picks lie on one straight front
    assert np.sin(hw["angle"]) == pytest.approx(cs / cp, rel=0.03)
    assert hw["speed"] == pytest.approx(cp, rel=0.03)          # it runs along the surface with the P wave


def test_the_s_front_from_a_surface_source_runs_at_c_s(lamb):
    """The farthest rotation along rays inside the critical angle is the S circle: radius c_s t (within 2 %)."""
    run, _ = lamb
    cs = H.plate_wave_speeds()[1]
    for t in (16e-6, 24e-6):
        u = run.frame_u[run.frame_index(t)[0]]
        f = fronts.shear_front(run.model, u, (0, 0), np.radians([10, 20, 30]), 0.1, 0.25e-3)
        assert f["mean"] == pytest.approx(cs * t, rel=0.02)

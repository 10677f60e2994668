"""The report's granular experiments: its printed parameter set, its supports, its way of measuring speed,
and a counter-case for every claim's measure."""

from dataclasses import replace

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.dem.supports import side_supports
from granwave.dem import ContactLaw
from granwave.materials import HOMALITE_100, STEEL
from granwave.report import granular as G
from granwave.report import photoelastic as P

D = asm.lattices.DIAMETER


def test_report_set_is_the_printed_numbers():
    p = G.REPORT
    # Paper B p. 482 and Paper C p. 609
    assert (p.normal_stiffness, p.tangential_stiffness, p.normal_damping) == (6.4e6, 6.4e6, 32.0)
    assert p.tangential_loading is False and p.global_damping == 0.0
    assert (p.pulse_shape, p.pulse_duration, p.dt, p.kind) == ("triangular", 60e-6, 2e-6, "linear")
    law = p.contact_law()
    assert law.tangential_stiffness_ratio == 0.0 and law.normal_damping == 32.0
    # K_n is the Homalite pair's; steel pairs follow eq. 2.10 with the same alpha (Paper C)
    table = law.pair_table([HOMALITE_100, STEEL], np.full(2, asm.lattices.THICKNESS))
    assert table[0, 0, 0] == pytest.approx(6.4e6, rel=1e-12)
    e1, e2 = HOMALITE_100.youngs_modulus, STEEL.youngs_modulus
    assert table[0, 1, 0] / table[0, 0, 0] == pytest.approx(2 * e2 / (e1 + e2), rel=1e-12)
    assert ContactLaw(alpha=p.alpha).pair_table([HOMALITE_100], np.full(1, 6.35e-3))[0, 0, 0] == \
        pytest.approx(6.4e6, rel=1e-12)
    on = replace(p, tangential_loading=True).contact_law()
    assert on.tangential_stiffness_ratio == 1.0


def test_frame_interval_comes_from_the_printed_frame_times():
    dt = P.frame_interval()
    assert 5e-6 < dt < 8e-6
    c = np.array(P.PRINTED_FRAMES["Paper C"])
    assert np.polyfit(c[:, 0], c[:, 1], 1)[0] == pytest.approx(5.6e-6, rel=0.05)


def test_fringe_front_speed_of_an_undamped_chain_follows_the_long_wave_speed():
    """c = D sqrt(K/m) for a linear chain.  A 4x stiffer chain with a pulse half as long is the same motion at twice
    the pace, so its front is exactly twice as fast; a low fixed-threshold front of a dispersive lattice runs a
    little ahead of c (its precursor spreads as t^(1/3)), never behind."""
    speeds = []
    for scale in (1.0, 2.0):
        k = 6.4e6 * scale ** 2
        p = replace(G.REPORT, normal_stiffness=k, tangential_stiffness=k, normal_damping=0.0,
                    pulse_duration=60e-6 / scale, dt=5e-7 / scale)
        res, chain = G.chain_run(p, 14)
        m = res.assembly.masses()[0]
        speeds.append(G.fringe_speed(res, window=(2 * D, 11 * D)))
        assert 0.99 < speeds[-1] / (D * np.sqrt(k / m)) < 1.12
    assert speeds[1] / speeds[0] == pytest.approx(2.0, rel=0.02)


def test_side_supports_touch_the_chain_and_clear_the_other_branch():
    a = asm.branch_chain(45, 30)
    walls = G.branch_supports(a)
    assert len(walls) == 6
    for w in walls:
        pa, pb = np.array(w.a), np.array(w.b)
        u = (pb - pa) / np.hypot(*(pb - pa))
        rel = a.positions - pa
        along = np.clip(rel @ u, 0, np.hypot(*(pb - pa)))
        dist = np.hypot(*(rel - np.outer(along, u)).T)
        assert dist.min() == pytest.approx(D / 2, rel=1e-6)          # touches, never cuts
        assert np.hypot(*(pb - pa)) > 2 * D
    with pytest.raises(ValueError, match="straight line"):
        side_supports(a, [a.tags["stem_disks"][-2], a.tags["junction"][0], a.tags["branch2_disks"][1]])


@pytest.mark.parametrize("tilt, loaded", [(0.0, False), (20.0, True)])
def test_support_load_measure_fails_on_an_off_axis_charge(tilt, loaded):
    a = asm.chain(8)
    t = np.radians(tilt)
    res = G.run(a, G.REPORT, duration=200e-6, walls=side_supports(a, list(range(8))),
                pulses=[([0], (np.sin(t), -np.cos(t)))])
    assert (G.support_ratio(res, G.REPORT.peak) >= 0.05) is loaded


@pytest.mark.parametrize("tilt, single", [(0.0, True), (30.0, False)])
def test_single_column_measure_fails_on_an_off_axis_charge(tilt, single):
    a = asm.square(6, 5)
    t = np.radians(tilt)
    res = G.run(a, G.REPORT, duration=250e-6, pulses=[(a.tags["charge"], (np.sin(t), -np.cos(t)))])
    col = np.abs(a.positions[:, 0]) < 1e-9
    assert (G.off_chain_ratio(res, lambda i, j: col[i] and col[j]) < 0.05) is single


def test_centre_charge_loads_the_two_normal_chains():
    a = asm.square(7, 7)
    c, pulses = G.centre_charge(a)
    assert len(pulses) == 4
    res = G.run(a, G.REPORT, duration=200e-6, pulses=pulses)
    x, y = a.positions.T
    row, col = np.abs(y - y[c]) < 1e-9, np.abs(x - x[c]) < 1e-9
    on = lambda i, j: (row[i] and row[j]) or (col[i] and col[j])   # noqa: E731
    assert G.off_chain_ratio(res, on) < 1e-6
    # counter-case: the same measure on the column alone sees the row's load
    assert G.off_chain_ratio(res, lambda i, j: col[i] and col[j]) > 0.5


def test_prestressed_block_is_read_on_the_increment():
    """Under the 250 N biaxial prestress every contact carries its static load: the peaks and the frames must be
    taken on the change since the pulse began, or the measure sees the prestress instead of the wave."""
    c = G.square_centre(G.REPORT)
    assert c["off_chain_ratio"] < 0.05                     # increments: only the two normal chains
    assert 0.7 < c["prestressed"] / c["free"] < 1.3        # a linear law: the front about as fast
    a = asm.square(9, 9)
    x, y = a.positions.T
    centre, pulses = G.centre_charge(a)
    from granwave.dem import StaticLoad, Wall
    r = G.R
    walls = [Wall((x.min() - r, y.min() - r), (x.max() + r, y.min() - r)),
             Wall((x.min() - r, y.min() - r), (x.min() - r, y.max() + r))]
    static = [StaticLoad([int(i) for i in a.ids[x > x.max() - 1e-9]], (-250.0, 0.0)),
              StaticLoad([int(i) for i in a.ids[y > y.max() - 1e-9]], (0.0, -250.0))]
    res = G.run(a, G.REPORT, walls=walls, static=static, settle=True, pulses=pulses, duration=150e-6)
    row, col = np.abs(y - y[centre]) < 1e-9, np.abs(x - x[centre]) < 1e-9
    on = lambda i, j: (row[i] and row[j]) or (col[i] and col[j])   # noqa: E731
    assert G.off_chain_ratio(res, on) > 0.05               # counter-case: totals include the prestress
    with pytest.raises(ValueError, match="front was seen"):
        P.fringe_speed(res, origin=a.positions[centre] - [0, r], window=(D, 3 * D))   # lit everywhere


def test_tangential_measure_holds_only_with_tangential_loading_off():
    a = asm.hcp(6, 7)
    chains = [G.primary_chain(a, s) for s in (-1.0, 1.0)]
    ratios = [G.tangential_ratio(G.run(a, p, duration=200e-6), chains)
              for p in (G.REPORT, replace(G.REPORT, tangential_loading=True))]
    assert ratios[0] == 0.0 and ratios[1] > 0.01


def test_inside_outside_and_acute_measures_fail_on_counter_cases():
    a = asm.hcp(8, 9)
    res = G.run(a, G.REPORT, duration=250e-6)
    chains = [G.primary_chain(a, s) for s in (-1.0, 1.0)]
    assert G.inside_outside_ratio(res, chains) > 1.0
    flat = res.replace(peak_normal=np.ones_like(res.peak_normal))
    assert G.inside_outside_ratio(flat, chains) == pytest.approx(1.0)       # uniform loads: no intense region
    assert G.acute_ratio(flat, chains[1]) == pytest.approx(1.0)             # backward contacts as loaded as A


def test_branch_trend_measures_fail_on_counter_grids():
    angles = (30, 60, 90)
    good = {(t1, t2): {"P2/P1": 0.9 - 0.3 * (t2 / 90) + 0.05 * (t1 / 90)} for t1 in angles for t2 in angles}
    assert G.falls_with_theta2(good, angles) and all(G.rises_with_theta1(good, angles))
    bad = dict(good)
    bad[(60, 90)] = {"P2/P1": 2.0}
    assert not G.falls_with_theta2(bad, angles)
    assert not all(G.rises_with_theta1({k: {"P2/P1": -v["P2/P1"]} for k, v in good.items()}, angles))


def test_no_frame_can_hold_the_junction_beside_a_right_angle_branch():
    """At theta1 = 90 the only wall that could hold the junction sideways would run through its contact with
    branch 1, so the supports touch only disks that move along their chains: the run is that without supports,
    and the 90-degree branch carries load (the junction's momentum balance, not a zero)."""
    loose = G.branch_measures(replace(G.REPORT, supports=False), 90, 30)["P3/P1"]
    framed = G.branch_measures(G.REPORT, 90, 30)["P3/P1"]
    held = G.branch_measures(replace(G.REPORT, junction_support=True), 90, 30)["P3/P1"]
    assert framed == pytest.approx(loose, rel=1e-3) and framed >= 0.05
    assert held == pytest.approx(framed, rel=1e-2)          # beside the 30-degree branch it pushes away from the wall


def test_inclusion_blocks_and_a_homalite_inclusion_does_not():
    assert G.blocks(1.5, 0.5) and not G.blocks(1.0, 1.0) and not G.blocks(1.5, 1.1)
    base = asm.hcp(8, 9)
    site = asm.centreline(base, below=1, count=1)
    first = site[0]
    up = [j for j in G.neighbours(base, first) if base.positions[base.index_of([j])[0], 1]
          > base.positions[base.index_of([first])[0], 1]]
    peaks = []
    for a in (base, asm.with_inclusions(base, site), asm.with_inclusions(base, site, HOMALITE_100)):
        r = G.hcp_run(G.REPORT, a)
        peaks.append(sum(r.peak(first, j)[0] for j in up))
    assert peaks[1] / peaks[0] > 1.2                                         # steel reflects
    assert peaks[2] / peaks[0] == pytest.approx(1.0, rel=1e-9)               # a Homalite "inclusion" does not


def test_random_packing_tangential_claim_needs_tangential_loading():
    small = replace(G.REPORT, large_blocks=False)
    off = G.random_measures(small)["tangential_ratio"]
    on = G.random_measures(replace(small, tangential_loading=True))["tangential_ratio"]
    assert off == 0.0 and on > off


def test_defect_measures_against_the_intact_block():
    one = G.defect_measures(G.REPORT, 1)
    assert G.attenuates_more(one["void"], one["intact"])            # a void on path A-B lets less through
    assert not G.attenuates_more(one["intact"], one["void"])        # counter-case: the intact block does not
    assert one["void"]["upper"] == 0.0 and one["inclusion"]["upper"] > one["intact"]["upper"]
    # counter-case of the centreline-attenuation measure: voids in the bottom corner, off path A-B
    base = G.hcp_block(G.REPORT)
    corner = [int(base.ids[k]) for k in np.argsort(base.positions[:, 0] - 3 * base.positions[:, 1])[:3]]
    off = G.defect_measures(G.REPORT, 3, sites=corner)
    assert off["void"]["below"] / off["intact"]["below"] == pytest.approx(1.0, abs=0.02)
    three = G.defect_measures(G.REPORT, 3)
    assert three["void"]["below"] / three["intact"]["below"] < 0.98


def test_the_random_deposit_is_settled_once_and_handed_out_as_a_copy():
    from granwave.dem.deposition import random_packing

    a = G.random_block(G.REPORT)
    b = G.random_block(replace(G.REPORT, tangential_loading=True))      # another set, the same deposit
    fresh = random_packing(120, width=10 * G.D, polydispersity=0.2, seed=0)
    np.testing.assert_array_equal(a.positions, fresh.positions)
    np.testing.assert_array_equal(a.radii, fresh.radii)
    a.positions[0] += 1.0                                                # a caller's change stays its own
    np.testing.assert_array_equal(b.positions, fresh.positions)
    assert G.random_block(replace(G.REPORT, large_blocks=True)).n == 240

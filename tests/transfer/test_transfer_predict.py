"""The transfer-coefficient predictor (Paper D, eqs. 3-4, Fig. 7): chain, superposition, order, numbering, time."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.assembly import Assembly
from granwave.transfer.predict import predict

D = asm.lattices.DIAMETER
R = D / 2


def constant(c):
    return lambda j, t1, t2, t3: np.full(np.shape(j), c)


def chain_only(j, t1, t2, t3):
    """C2(90, 0, 90) = 0.97 (Paper D, Fig. 4, the chain's value), zero for any other contact or angle."""
    return np.where((j == 2) & (np.abs(t2) < 1e-6) & (t1 == 90) & (t3 == 90), 0.97, 0.0)


def label_free(j, t1, t2, t3):
    """A coefficient of the angles alone (obeys C1(t1,t2,90) = C2(t2,t1,90) and the mirror C1 <-> C3)."""
    t = np.choose(j - 1, [t1, t2, t3])
    present = (np.stack([t1, t2, t3]) < 90).sum(axis=0)
    return 0.6 * np.cos(np.radians(t)) + 0.1 * present / 3


def test_chain_is_eq4_and_arrival_is_distance_over_speed():
    a = asm.chain(8)
    p = predict(a, 0, 100.0, chain_only)
    assert np.array_equal(p.pairs, np.stack([np.arange(7), np.arange(1, 8)], axis=1))
    np.testing.assert_allclose(p.peaks, 100.0 * 0.97 ** np.arange(1, 8), rtol=1e-14)   # P_n = C^(n-1) P_1
    np.testing.assert_allclose(p.arrival, np.arange(8) * D / 1000.0, rtol=1e-12)
    assert predict(a, 0, 100.0, chain_only, speed=500.0).arrival[-1] == pytest.approx(7 * D / 500.0)
    assert p.peak(3, 2) == p.peak(2, 3) == pytest.approx(100.0 * 0.97 ** 3)
    with pytest.raises(KeyError):
        p.peak(2, 4)


def _fork(with_a=True, with_b=True):
    """Charge disk S on top, A and B below it, X under both, E under X (an HCP fragment)."""
    h = D * np.sqrt(3) / 2
    pos = {0: (0, 0), 1: (-R, -h), 2: (R, -h), 3: (0, -2 * h), 4: (0, -2 * h - D)}
    keep = [k for k in pos if (k != 1 or with_a) and (k != 2 or with_b)]
    return Assembly.from_arrays([pos[k] for k in keep], R, ids=keep)


def test_two_earlier_disks_feeding_one_add_their_outputs():
    c = lambda j, t1, t2, t3: np.cos(np.radians(np.choose(j - 1, [t1, t2, t3])))
    both = predict(_fork(), 0, 1.0, c).peak(3, 4)
    # S -> A (30 deg), A -> X (60), X -> E (30), twice (Fig. 7)
    c30, c60 = np.cos(np.radians(30)), np.cos(np.radians(60))
    assert both == pytest.approx(2 * c30 * c60 * c30, rel=1e-12)
    only_a = predict(_fork(with_b=False), 0, 1.0, c).peak(3, 4)
    only_b = predict(_fork(with_a=False), 0, 1.0, c).peak(3, 4)
    assert both == pytest.approx(only_a + only_b, rel=1e-12)


def test_order_of_arrival_not_of_index():
    # the chain numbered from the bottom: the disk reached last has index 0
    a = asm.chain(6)
    rev = Assembly.from_arrays(a.positions[::-1], R, ids=np.arange(6)[::-1])
    p = predict(rev, 0, 100.0, chain_only)
    np.testing.assert_allclose([p.peak(k, k + 1) for k in range(5)], 100.0 * 0.97 ** np.arange(1, 6), rtol=1e-14)
    # the charge entering the bottom disk from below runs the chain upwards
    up = predict(a, 5, 100.0, chain_only, source_direction=(0.0, 1.0))
    np.testing.assert_allclose([up.peak(k, k + 1) for k in range(5)], 100.0 * 0.97 ** np.arange(5, 0, -1))


@pytest.mark.parametrize("together", [False, True])
def test_no_load_back_to_an_earlier_disk_nor_between_disks_reached_together(together):
    # S -> Z -> Y bends by 60 degrees; a big disk W touches S and Y, within 90 degrees
    # ahead of Y's input from Z, and is reached before Y (or, 2 D from S, with it)
    z = D * np.array([0.5, -np.sqrt(3) / 2])
    y = z + D * np.array([-0.5, -np.sqrt(3) / 2])
    w = np.array([-(np.sqrt(4 - 0.75) if together else 1.6) * D, y[1] / 2])   # equidistant from S and Y
    # turned by an angle whose rounding makes W's path a hair longer than Y's
    turn = np.radians(18.2)
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    a = Assembly.from_arrays(np.array([(0, 0), z, y, w]) @ rot.T, [R, R, R, np.hypot(*w) - R], ids=[0, 1, 2, 3])
    p = predict(a, 0, 1.0, constant(0.8), source_direction=rot @ z)
    assert p.arrival[3] == pytest.approx(p.arrival[2]) if together else p.arrival[3] < p.arrival[2]
    assert p.peak(1, 2) == pytest.approx(0.8 ** 2)             # S -> Z straight, Z -> Y at 60 degrees
    assert p.peak(0, 3) == 0.0                               # W beyond 90 degrees of S's input
    assert p.peak(2, 3) == 0.0                               # Y would pass C P(Z, Y) on to W


def test_side_contacts_at_90_degrees_carry_nothing_after_rounding():
    a = asm.square(5, 5)
    turn = np.radians(7.3)   # an angle whose rounding puts some side contacts just below 90 degrees
    rot = np.array([[np.cos(turn), -np.sin(turn)], [np.sin(turn), np.cos(turn)]])
    a.positions = a.positions @ rot.T
    p = predict(a, a.tags["charge"][0], 1.0, label_free, source_direction=rot @ [0.0, -1.0])
    column = np.isclose(a.positions @ rot[:, 0], 0.0, atol=1e-9 * D)   # the charge's column
    loaded = {tuple(pair) for pair, v in zip(p.pairs, p.peaks) if v != 0}
    assert loaded == {tuple(pair) for pair in p.pairs if column[pair].all()}


def test_symmetric_hcp_gives_mirror_symmetric_peaks():
    a = asm.hcp(9, 9)
    p = predict(a, a.tags["charge"][0], 1.0, label_free)
    where = {tuple(np.round(x / D, 6)): int(i) for x, i in zip(a.positions, a.ids)}
    mirror = {int(i): where[tuple(np.round(np.array([-x[0], x[1]]) / D, 6))] for x, i in zip(a.positions, a.ids)}
    got = [(p.peak(i, j), p.peak(mirror[i], mirror[j])) for i, j in p.pairs]
    np.testing.assert_allclose(*np.array(got).T, rtol=1e-12, atol=0)
    assert (p.peaks > 1e-6).sum() > 0.5 * p.peaks.size


def _star(phis):
    """Disk 0 under the charge and one disk at each signed angle phi (degrees, clockwise = the page's left)."""
    p = np.radians(phis)
    return Assembly.from_arrays([(0, 0)] + [(-D * np.sin(q), -D * np.cos(q)) for q in p], R,
                                ids=np.arange(len(phis) + 1))


@pytest.mark.parametrize("phis, numbers, angles", [
    ((-60, 0, 60), (1, 2, 3), (60, 0, 60)),      # left to right: 1, 2, 3
    ((0, 60), (1, 2), (0, 60, 90)),               # two: 1, 2 from left to right (theta3 = 90), as geometry.numbering
    ((-60, 10), (1, 2), (60, 10, 90)),
    ((-30, 30), (1, 2), (30, 30, 90)),
    ((45,), (2,), (90, 45, 90)),
])
def test_numbering_left_to_right_as_seen_by_the_wave(phis, numbers, angles):
    calls = []

    def coefficient(j, t1, t2, t3):
        calls.append(np.stack([j, t1, t2, t3], axis=1))
        return np.array([0.1, 0.5, 0.3])[j - 1]   # asymmetric: mirrored numbers swap 0.1 and 0.3

    p = predict(_star(phis), 0, 1.0, coefficient)
    assert len(calls) == 1
    np.testing.assert_allclose(calls[0][:, 1:], np.tile(angles, (len(phis), 1)), atol=1e-9)
    for k, n in enumerate(numbers, start=1):
        assert p.peak(0, k) == pytest.approx([0.1, 0.5, 0.3][n - 1])


def _fork_in_time(ra, rb):
    """S on top, X 3R below; A (radius ra, left) and B (rb, right) both touch S and X; E under X."""
    yx = 3 * R
    a, b = (np.sqrt((R + r) ** 2 - (yx / 2) ** 2) for r in (ra, rb))
    pos = [(0, 0), (-a, -yx / 2), (b, -yx / 2), (0, -yx), (0, -yx - D)]
    return Assembly.from_arrays(pos, [R, ra, rb, R, R], ids=np.arange(5))


def test_time_superposition_takes_the_peak_of_the_summed_pulses():
    late = _fork_in_time(0.55 * R, 0.95 * R)   # B's input reaches X 0.8 R / speed after A's
    lag = 0.8 * R / 1000.0
    space = predict(late, 0, 1.0, constant(0.5)).peak(3, 4)
    assert space == pytest.approx(0.25)  # two inputs of 0.25, each passed on at 0.5

    def in_time(assembly, tau):
        return predict(assembly, 0, 1.0, constant(0.5), superpose="time", duration=lambda t: np.full(t.shape, tau))

    assert in_time(late, 1e-3 * lag).peak(3, 4) == pytest.approx(0.125)           # far apart: the larger
    assert in_time(late, 4 * lag).peak(3, 4) == pytest.approx(0.125 * 1.5)        # triangles overlapping by half
    assert in_time(late, 4 * lag).peak(2, 3) == pytest.approx(0.25)               # one input: as in space
    simultaneous = _fork_in_time(0.55 * R, 0.55 * R)
    assert in_time(simultaneous, 1e-3 * lag).peak(3, 4) == pytest.approx(0.25)    # the sum
    with pytest.raises(ValueError, match="duration"):
        predict(late, 0, 1.0, constant(0.5), superpose="time")


def test_tangential_fraction_reaches_side_contacts():
    a = asm.chain(5)
    p = predict(a, 0, 1.0, chain_only, tangential=lambda t: np.full(t.shape, 0.01))
    np.testing.assert_allclose(p.peaks, 0.98 ** np.arange(1, 5), rtol=1e-14)
    h = asm.hcp(3, 5)
    s = h.tags["charge"][0]
    side = lambda t: np.where(t > 80, 0.05, 0.0)
    assert predict(h, s, 1.0, label_free).peak(s, s + 1) == 0.0           # at 90 degrees: no normal transfer
    assert predict(h, s, 1.0, label_free, tangential=side).peak(s, s + 1) == pytest.approx(0.05)


def test_more_than_three_outputs_is_an_error():
    small = Assembly.from_arrays([(0, 0)] + [(-1.1 * R * np.sin(q), -1.1 * R * np.cos(q))
                                             for q in np.radians([-75, -25, 25, 75])], [R] + [0.1 * R] * 4)
    with pytest.raises(ValueError, match="more than 3"):
        predict(small, 0, 1.0, constant(0.5))


def test_straight_line_arrival_is_a_circular_front_and_breaks_equal_path_ties():
    """In HCP a disk two hops to the side of the charge is as far along branch vectors as the disk below-side of
    it; their contact then carries nothing (a tie).  Straight-line distance tells them apart."""
    a = asm.hcp(6, 7)
    src = int(a.tags["charge"][0])
    path = predict(a, src, 1.0, label_free)
    line = predict(a, src, 1.0, label_free, arrival="straight")
    np.testing.assert_allclose(line.arrival, np.hypot(*(a.positions - a.positions[a.index_of([src])[0]]).T) / 1000.0,
                               rtol=1e-12)
    assert (path.peaks == 0).sum() > (line.peaks == 0).sum()
    with pytest.raises(ValueError, match="arrival"):
        predict(a, src, 1.0, label_free, arrival="euclid")


def _polydisperse(n=400, seed=7):
    """Disks on a jittered grid, radii varied, so some pairs touch, some nearly do and some overlap."""
    rng = np.random.default_rng(seed)
    g = int(np.ceil(np.sqrt(n)))
    xy = np.stack(np.meshgrid(np.arange(g), np.arange(g)), -1).reshape(-1, 2)[:n] * 0.02
    r = 0.01 * (1 + 0.1 * rng.uniform(-1, 1, n))
    xy = xy + rng.normal(0, 1e-3, xy.shape)
    xy[:20, 0] = xy[20:40, 0] + r[:20] + r[20:40]        # twenty pairs exactly at touching distance
    xy[:20, 1] = xy[20:40, 1]
    return Assembly.from_arrays(xy, r)


def test_touching_pairs_are_the_brute_force_pairs_in_ascending_order():
    from granwave.analysis.fabric import touching_pairs

    a = _polydisperse()
    for tol in (1e-6, 0.05):
        i, j = np.triu_indices(a.n, 1)
        d = np.hypot(*(a.positions[j] - a.positions[i]).T)
        keep = d <= (a.radii[i] + a.radii[j]) * (1 + tol)
        want = np.stack([i[keep], j[keep]], axis=1)        # triu_indices come in ascending (i, j) order
        got = touching_pairs(a, tol)
        assert got.dtype == np.int64 and len(want) > 20
        np.testing.assert_array_equal(got, want)


def test_prediction_does_not_depend_on_how_the_disks_are_numbered():
    """Renumbering the disks (ids out of order) gives each contact, named by ids, the same peak and arrival."""
    a = asm.hcp(9, 9)
    src = a.tags["charge"][0]
    c = lambda j, t1, t2, t3: 0.5 * np.cos(np.radians(np.choose(j - 1, [t1, t2, t3])))  # noqa: E731
    base = predict(a, src, 1000.0, c)
    ids = np.random.default_rng(3).permutation(a.n) + 100
    b = Assembly.from_arrays(a.positions, a.radii, ids=ids)
    got = predict(b, int(ids[list(a.ids).index(src)]), 1000.0, c)
    assert np.all(np.diff(got.pairs[:, 0]) >= 0) and np.all(got.pairs[:, 0] < got.pairs[:, 1])
    for (p, q), peak in zip(base.pairs, base.peaks):
        assert got.peak(ids[p], ids[q]) == peak
    np.testing.assert_array_equal(got.arrival, base.arrival)

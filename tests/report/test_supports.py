"""The loading frame's side supports (Papers E, F): they touch a chain's disks and never pass through a contact."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.analysis import fabric, waves
from granwave.dem.supports import side_supports
from granwave.report import granular as G

R = asm.lattices.DIAMETER / 2
# every Y-chain of Paper F: branch angles 30..90 (Fig. 11) and 15 (Fig. 12), where the branches do not overlap
ANGLES = (15, 30, 45, 60, 75, 90)
GEOMETRIES = [(t1, t2) for t1 in ANGLES for t2 in ANGLES if t1 + t2 >= 60]


def distance_to(wall, points) -> np.ndarray:
    """Distance from each point to the wall segment."""
    a, b = np.array(wall.a), np.array(wall.b)
    u = (b - a) / np.hypot(*(b - a))
    rel = np.asarray(points) - a
    along = np.clip(rel @ u, 0, np.hypot(*(b - a)))
    return np.hypot(*(rel - np.outer(along, u)).T)


def contact_points(a) -> np.ndarray:
    return np.array([waves.contact_point(a, *a.ids[[i, j]]) for i, j in fabric.touching_pairs(a)])


@pytest.mark.parametrize("junction", [False, True])
def test_no_support_within_a_radius_of_a_contact_on_any_branch_geometry(junction):
    for t1, t2 in GEOMETRIES:
        a = asm.branch_chain(t1, t2)
        points = contact_points(a)
        walls = G.branch_supports(a, junction)
        for w in walls:
            assert distance_to(w, points).min() >= R * (1 - 1e-9), (t1, t2, w)       # never through a contact
            gap = distance_to(w, a.positions) - a.radii
            assert gap.min() == pytest.approx(0.0, abs=1e-9 * R), (t1, t2, w)        # touches, never cuts
        j = a.index_of(a.tags["junction"])[0]
        held = sum(distance_to(w, a.positions[[j]])[0] < R * (1 + 1e-9) for w in walls)
        # a wall parallel to the stem can touch the junction only beside a branch at 30 degrees or less
        assert held == (junction * ((t1 <= 30) + (t2 <= 30))), (t1, t2)


def test_the_stem_support_stops_a_radius_short_of_a_right_angle_branch():
    """Closed form for theta1 = 90: branch 1's contact sits on the stem's left wall line, at the junction's height,
    so that wall ends one radius above it; beside branch 2 at 30 degrees the wall reaches the junction's side."""
    a = asm.branch_chain(90, 30)
    stem = a.tags["stem_disks"]
    top = a.positions[a.index_of([stem[0]])[0], 1] + R
    yj = a.positions[a.index_of(a.tags["junction"])[0], 1]
    walls = side_supports(a, stem)
    assert len(walls) == 2
    left, right = sorted(walls, key=lambda w: w.a[0])
    assert left.a[0] == pytest.approx(-R) and right.a[0] == pytest.approx(R)
    assert sorted([left.a[1], left.b[1]]) == pytest.approx([yj + R, top], abs=1e-12)
    assert sorted([right.a[1], right.b[1]]) == pytest.approx([yj, top], abs=1e-12)


def test_a_chain_alone_gets_two_full_length_walls():
    a = asm.chain(5)
    walls = side_supports(a, list(range(5)))
    assert len(walls) == 2
    for w in walls:
        assert abs(w.a[0]) == pytest.approx(R)
        assert sorted([w.a[1], w.b[1]]) == pytest.approx([-4 * 2 * R - R, R], abs=1e-12)

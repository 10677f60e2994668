"""A pulse on a named wall enters through the disks that touch it, along the wall's inward normal."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.dem import Wall
from granwave.sequence.model import wall_named


def test_a_pulse_on_the_floor_enters_the_bottom_row_upwards():
    a = asm.hcp(4, 5)
    floor = float((a.positions[:, 1] - a.radii).min())
    top = float((a.positions[:, 1] + a.radii).max())
    walls = [Wall((-1.0, top), (1.0, top)), Wall((-1.0, floor), (1.0, floor))]
    disks, normal = wall_named(a, walls, "1")
    bottom = a.ids[np.isclose(a.positions[:, 1] - a.radii, floor)]
    assert sorted(disks) == sorted(bottom.tolist()) and len(disks) > 0
    assert normal == pytest.approx((0.0, 1.0))
    disks, normal = wall_named(a, walls, "0")
    assert normal == pytest.approx((0.0, -1.0))
    with pytest.raises(ValueError, match="has 2 walls"):
        wall_named(a, walls, "2")

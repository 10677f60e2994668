"""Disk-wall contacts on an asymmetric case: a disk in a corner, a floor below it and a wall on its left only.
(A disk between two opposite walls is symmetric: a wall contact's direction reversed passes there.)"""

import numpy as np
import pytest

from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import detect, inversion, network

PPM = 2000.0


def test_a_disk_in_a_corner_touches_its_floor_below_and_its_wall_on_the_left():
    rad, load, pad = 40.0, 300.0, 6
    d = inversion.synthetic_image(rad, [-np.pi / 2, np.pi], load, 0.0, PPM, 6.35e-3, H.fringe_value,
                                  H.youngs_modulus, H.poisson_ratio, accelerating=True)
    fringe = np.pad(d.image, pad)
    cc, rr = d.centre_px[0] + pad, d.centre_px[1] + pad
    floor = np.zeros(fringe.shape, bool)
    floor[int(rr + rad) + 1:, :] = True                  # below the disk (image rows grow downwards)
    left = np.zeros(fringe.shape, bool)
    left[:int(rr + rad) - 2, :int(cc - rad)] = True       # on its left only, apart from the floor
    disks = detect.Disks(np.array([[cc, rr]]), np.array([rad]), np.ones(1))
    c = network.find_contacts(disks, fringe, walls=floor | left)
    assert c.n == 2
    seen = {c.walls[-1 - b]["kind"]: float(np.degrees(a)) % 360 for a, b in zip(c.angle_a, c.b)}
    assert seen["floor"] == pytest.approx(270.0, abs=3.0)          # -90 deg, y up: towards the floor
    assert seen["left"] == pytest.approx(180.0, abs=3.0)
    assert network.wall_kind(c.walls[-1 - c.b[np.argmax(np.cos(c.angle_a) < -0.5)]]["normal_xy"]) == "left"

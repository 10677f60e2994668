"""The stress-field renderer against closed forms: the Brazil disk's isochromatics, and a disk under point forces
drawn through the stress field as the camera draws it."""

import numpy as np

from granwave import assembly as asm
from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import disk as pdisk
from granwave.sequence import render
from granwave.sequence.layout import Placement

R = 0.0127
H_T = 6.35e-3


def test_brazil_disk_fringe_orders_match_the_closed_form():
    ppm = 60 / R
    view = render.View(Placement(ppm, -R - 3.5 / ppm, R + 3.5 / ppm), 127, 127)      # a pixel centre on y = 0
    p = 2000.0

    def stress(points, owner):
        return pdisk.brazil(points[:, 0], points[:, 1], p, R, H_T)
    fr = render.stress_frame(view, stress, np.zeros((1, 2)), np.array([R]), H_T, H.fringe_value)
    n = fr.fringe_order
    d = 2 * R
    # the horizontal diameter (row through y = 0): Frocht's sigma_x - sigma_y there, written out independently
    row = int(round(view.place.to_px([[0.0, 0.0]])[0, 1]))
    xy = view.place.to_m(np.column_stack([np.arange(view.cols), np.full(view.cols, row)]))
    x = xy[:, 0]
    q = d ** 2 + 4 * x ** 2
    diff = 2 * p / (np.pi * H_T * d) * (((d ** 2 - 4 * x ** 2) / q) ** 2 + 4 * d ** 4 / q ** 2 - 1)
    expect = diff * H_T / H.fringe_value
    on = np.isfinite(n[row])
    assert on.sum() > 100
    assert np.allclose(n[row, on], np.abs(expect[on]), rtol=1e-9, atol=1e-9)
    # the centre: N = 8 P / (pi D f_sigma)
    centre = view.place.to_px([[0.0, 0.0]])[0]
    assert abs(n[int(round(centre[1])), int(round(centre[0]))] / (8 * p / (np.pi * d * H.fringe_value)) - 1) < 0.01
    assert np.isnan(n[0, 0])                               # outside the disk


def test_point_force_field_draws_what_the_camera_draws():
    a = asm.lattices.chain(2)
    ppm = 25 / R
    view = render.View.around(a, ppm)
    # disk 0: the charge on top and its neighbour below, unbalanced (it accelerates); disk 1 loaded from above
    pos0, f0 = pdisk.forces_at_angles(R, [np.pi / 2, -np.pi / 2], [900.0, 400.0], None, a.positions[0])
    pos1, f1 = pdisk.forces_at_angles(R, [np.pi / 2], [400.0], None, a.positions[1])
    stress = render.point_force_stress(a.positions, a.radii, H_T, {0: (pos0, f0), 1: (pos1, f1)}, H.youngs_modulus,
                                       H.poisson_ratio)
    mine = render.stress_frame(view, stress, a.positions, a.radii, H_T, H.fringe_value).fringe_order
    from granwave.photoelastic import kernels
    ptr = np.array([0, 2, 3])
    fpos, fvec = np.vstack([pos0, pos1]), np.vstack([f0, f1])
    owner = np.repeat([0, 1], np.diff(ptr))
    breg = pdisk.hertz_widths(fvec, fpos, a.positions[owner], a.radii[owner], H_T, H.youngs_modulus,
                              H.poisson_ratio)
    cam = np.full((view.rows, view.cols), np.nan)
    kernels.fringe_field(cam, view.place.x0, view.place.y0, ppm, a.positions, a.radii, H_T, H.fringe_value, ptr, fpos,
                         fvec, breg)
    both = np.isfinite(mine) & np.isfinite(cam)
    assert both.sum() > 0.9 * np.isfinite(cam).sum()
    assert np.allclose(mine[both], cam[both], rtol=1e-9, atol=1e-9)


def test_the_report_frames_set_fires_the_camera_at_its_printed_times():
    from granwave.report import frames as report_frames
    from granwave.report.photoelastic import PRINTED_FRAMES
    t = report_frames.camera_times()
    assert t.size == 20 and np.all(np.diff(t) > 0)
    for frame, printed in PRINTED_FRAMES[report_frames.CAMERA]:
        # the printed times scatter about the camera's line by less than half a frame (a spark-gap camera's gaps
        # are not even); a frame number off by one would be a whole interval away
        assert abs(t[frame - 1] - printed) < 0.5 * np.mean(np.diff(t))

"""The fringe image, drawn a row at a time, against the stress evaluated pixel by pixel (``disk_stress``)."""

import numpy as np

from granwave.photoelastic import kernels


def test_each_pixel_of_the_image_is_the_stress_optic_law_of_the_point_stress_and_only_inside_the_disks():
    rng = np.random.default_rng(3)
    h, fv, ppm = 6.35e-3, 7000.0, 3000.0
    centres = np.array([[0.0, 0.0], [0.0254, 0.003]])
    radii = np.array([0.0127, 0.0121])
    # unbalanced forces on the rims (the disks accelerate), a Hertz width each
    ptr = np.array([0, 3, 7])
    owner = np.repeat([0, 1], np.diff(ptr))
    ang = rng.uniform(0, 2 * np.pi, ptr[-1])
    fpos = centres[owner] + radii[owner, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    fvec = -rng.uniform(50, 500, (ptr[-1], 1)) * np.stack([np.cos(ang + 0.2), np.sin(ang + 0.2)], axis=1)
    breg = rng.uniform(1e-4, 5e-4, ptr[-1])
    x0, y1 = -0.015, 0.018
    img = np.full((int(0.036 * ppm), int(0.056 * ppm)), np.nan)
    kernels.fringe_field(img, x0, y1, ppm, centres, radii, h, fv, ptr, fpos, fvec, breg)

    rows, cols = img.shape
    px, py = np.meshgrid(x0 + (np.arange(cols) + 0.5) / ppm, y1 - (np.arange(rows) + 0.5) / ppm)
    want = np.full(img.shape, np.nan)
    for d in range(2):
        inner = radii[d] - 0.5 / ppm
        inside = (px - centres[d, 0]) ** 2 + (py - centres[d, 1]) ** 2 < inner * inner
        k = slice(ptr[d], ptr[d + 1])
        s = kernels.disk_stress(np.stack([px[inside], py[inside]], axis=1), centres[d, 0], centres[d, 1], radii[d],
                                h, fpos[k], fvec[k], breg[k])
        sxx, syy, sxy = s.T
        want[inside] = np.sqrt((sxx - syy) * (sxx - syy) + 4.0 * sxy * sxy) * h / fv
    assert np.isfinite(img).sum() > 0.5 * np.pi * (radii ** 2).sum() * ppm ** 2
    np.testing.assert_array_equal(np.isnan(img), np.isnan(want))
    np.testing.assert_array_equal(img, want)          # the same operations in the same order

"""A disk's light and background: the least-squares line of its pixels on the model's shade, within bounds."""

import numpy as np
import pytest

from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import inversion


@pytest.fixture(scope="module")
def model():
    rng = np.random.default_rng(5)
    d = inversion.DiskImage(rng.uniform(0, 1, (41, 41)), (20.0, 20.0), 20.0, np.array([0.5 * np.pi, -0.5 * np.pi]))
    return inversion.disk_model(d, 20.0 / 0.0127, 6.35e-3, H.fringe_value, H.youngs_modulus, H.poisson_ratio)


@pytest.mark.parametrize("scale", [0.3, 1.0, 3.0])
def test_light_and_background_are_the_least_squares_line_within_their_bounds(model, scale):
    """A shade that explains the pixels with light 1.3 / scale (clipped at 2 for the smallest scale)."""
    rng = np.random.default_rng(int(10 * scale))
    shade = (model.data - 0.05) / 1.3 + rng.normal(0, 0.02, model.data.size)
    light, bg = model.photometry(scale * shade, least=0.1)
    a = np.column_stack([scale * shade, np.ones_like(shade)])
    want = np.linalg.lstsq(a, model.data, rcond=None)[0][0]
    want = np.clip(want, 0.1, inversion.LIGHT_BOUNDS[1])
    assert light == pytest.approx(want, rel=1e-10) and light == pytest.approx(min(1.3 / scale, 2.0), rel=0.05)
    assert bg == pytest.approx(np.clip(np.mean(model.data - light * scale * shade), *inversion.BACKGROUND_BOUNDS),
                               rel=1e-10)


def test_a_flat_shade_gives_the_minimum_norm_light(model):
    shade = np.full(model.data.size, 0.7)
    light, _ = model.photometry(shade, least=0.0)
    want = np.linalg.lstsq(np.column_stack([shade, np.ones_like(shade)]), model.data, rcond=None)[0][0]
    assert light == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("field", ["dark", "light"])
def test_the_blurred_shade_is_scipys_gaussian_blur_of_the_disks_own_light(field):
    """The lens blur, two correlations with taps taken once, is scipy's gaussian_filter of the disk's light (dark
    outside it), over the blur of the disk's extent, bit for bit."""
    from scipy import ndimage

    rng = np.random.default_rng(2)
    d = inversion.DiskImage(rng.uniform(0, 1, (45, 47)), (23.0, 22.0), 20.0, np.array([0.5 * np.pi, -0.5 * np.pi]))
    m = inversion.disk_model(d, 20.0 / 0.0127, 6.35e-3, H.fringe_value, H.youngs_modulus, H.poisson_ratio,
                             field=field, blur_px=1.3)
    fn, ft = np.array([300.0, 300.0]), np.zeros(2)
    got = m.shade(fn, ft)
    n = m.buf                                       # the fringe orders the shade was drawn from
    lit = np.sin(np.pi * n) ** 2
    lit = lit if field == "dark" else 1.0 - lit
    want = ndimage.gaussian_filter(np.where(m.inside, lit, 0.0), 1.3)[m.mask]
    want /= ndimage.gaussian_filter(m.inside.astype(float), 1.3)[m.mask]
    assert np.isfinite(got).all() and got.std() > 0.05
    np.testing.assert_array_equal(got, want)

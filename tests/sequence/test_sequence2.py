"""Sequence 2: frames a DEM with Hertz contacts drew, fitted with the linear law and with Hertz's.

The linear law must fail the residual test (chi^2 of the frames' contact forces above its 99th percentile)
that the Hertz law passes; and the Hertz fit must find the modulus and the pulse that drew the frames."""

import numpy as np

from granwave.sequence import calibrate, forcefit, model
from seqdata import hertz_chain


def test_the_linear_law_fails_the_residual_test_that_hertz_passes():
    d = hertz_chain()
    lin = forcefit.fit(model.Model(d.assembly, model.Spec("linear", ("kn", "cn", "peak"),
                                                          {"kn": 6.4e6, "cn": 10.0, "peak": 800.0}, load_on=(0,)),
                                   d.seq.times), d.samples)
    hz = forcefit.fit(model.Model(d.assembly, model.Spec("hertz", ("modulus", "cn", "peak"),
                                                         {"modulus": 3e9, "cn": 5.0, "peak": 800.0}, load_on=(0,)),
                                  d.seq.times), d.samples)
    assert lin.converged and hz.converged
    assert not lin.passes and lin.p_value < forcefit.SIGNIFICANCE
    assert hz.passes
    assert abs(hz.values["modulus"] / 4.8e9 - 1) < 0.05
    assert abs(hz.values["peak"] / 1000.0 - 1) < 0.05


def test_calibration_reports_both_fits_and_which_the_data_support():
    d = hertz_chain()
    spec = model.Spec("hertz", ("modulus", "peak"), {"modulus": 3e9, "cn": 0.0, "peak": 800.0}, load_on=(0,))
    cal = calibrate.calibrate(d.seq, d.assembly, d.view, spec, d.optics, samples=d.samples, n_boot=3, folds=3)
    assert cal.converged
    for fit in (cal.force, cal.image):
        assert abs(fit.values["modulus"] / 4.8e9 - 1) < 0.05
        assert abs(fit.values["peak"] / 1000.0 - 1) < 0.05
    # the image fit draws the frames at least as close as the force fit's parameters do
    assert np.mean(np.square(cal.frame_rms["image_fit_pixels"])) <= np.mean(np.square(cal.frame_rms["force_fit_pixels"]))
    assert cal.support["fit"] in ("images", "contact forces") and cal.support["why"]
    lo = cal.stats["leave_out"]
    assert lo["folds"] == 3 and lo["relative_rms"] < 0.05      # frames left out predicted within 5 % of the peak


def test_the_multiscale_image_distance_is_not_trapped_where_fringes_alias():
    """From 2.5 times the pulse and a third of the modulus the frames' fringes are aliased against the model's:
    the image fit on the pixels alone is trapped; the multi-scale one, coarse first, reaches the drawing run."""
    from granwave.sequence import imagefit
    d = hertz_chain()
    seq = d.seq.subset(np.arange(1, 7))           # six frames that see the pulse keep it quick
    spec = model.Spec("hertz", ("modulus", "peak"), {"modulus": 3e9, "cn": 0.0, "peak": 800.0}, load_on=(0,))
    im = imagefit.ImageModel(model.Model(d.assembly, spec, seq.times), seq, d.view, d.optics)
    far = {"modulus": 1.5e9, "peak": 2500.0}
    multi = imagefit.fit(im, far)
    assert abs(multi.values["peak"] / 1000.0 - 1) < 0.03 and abs(multi.values["modulus"] / 4.8e9 - 1) < 0.03
    single = imagefit.fit(im, far, levels=(0.0,))
    assert abs(single.values["peak"] / 1000.0 - 1) > 0.5          # the control: one scale is trapped
    assert multi.chi2 < single.chi2

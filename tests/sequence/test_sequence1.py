"""Sequence 1: frames no DEM drew -- issue 25's finite element chain of elastic Homalite disks under the report's
60 us pulse, drawn from its own stress field and degraded like a photograph.  From the frames alone the fit must
recover the pulse's peak within 10 % and every contact's peak force within 10 % of the finite element ones, and
give K_n beside the continuum-calibrated value (issue 25's fit of F = K delta + C delta' to each contact)."""

import numpy as np

from granwave.elastodynamics.chain import approach, fit_linear
from granwave.sequence import forcefit, model
from seqdata import fe_chain


def fe_peaks(d) -> np.ndarray:
    return np.array([d.run.contact[f"disk{c.i}/disk{c.i + 1}"]["normal"].max() for c in d.contacts if c.kind == "disk"])


def fitted_peaks(m, values, d) -> np.ndarray:
    f = m.forces(values, d.run.time)
    return f[:, [k for k, c in enumerate(m.contacts) if c.kind == "disk"]].max(axis=0)


def fit(d, law, free, start):
    m = model.Model(d.assembly, model.Spec(law, free, start, load_on=(0,)), d.seq.times)
    return m, forcefit.fit(m, d.samples)


def test_the_frames_give_the_pulse_peak_and_the_contact_peaks_of_the_finite_elements():
    d = fe_chain()
    m, f = fit(d, "hertz", ("modulus", "cn", "peak"), {"modulus": 3e9, "cn": 5.0, "peak": 600.0})
    assert f.converged
    assert abs(f.values["peak"] / 1000.0 - 1) < 0.10
    assert np.all(np.abs(fitted_peaks(m, f.values, d) / fe_peaks(d) - 1) < 0.10)


def test_the_linear_law_gives_the_continuum_stiffness_and_explains_the_frames_less_well():
    d = fe_chain()
    m, lin = fit(d, "linear", ("kn", "cn", "peak"), {"kn": 3e6, "cn": 10.0, "peak": 600.0})
    _, hz = fit(d, "hertz", ("modulus", "cn", "peak"), {"modulus": 3e9, "cn": 5.0, "peak": 600.0})
    continuum = np.mean([fit_linear(d.run.time, d.run.contact[k]["normal"],
                                    approach(d.run, *k.split("/"))).stiffness for k in d.run.contact])
    assert abs(lin.values["kn"] / continuum - 1) < 0.15
    # the linear law's contact peaks fall short of the finite element ones; its chi^2 is above Hertz's
    assert np.all(fitted_peaks(m, lin.values, d) < 0.9 * fe_peaks(d))
    assert lin.chi2 > hz.chi2

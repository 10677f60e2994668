"""Identifiability: frames taken only after the pulse has passed the first two disks cannot pin its shape, and the
output must say so rather than return a confident number; frames that see the pulse pin it."""

import numpy as np
import pytest

from granwave.sequence import calibrate, forcefit, model
from seqdata import hertz_chain


def late_frames(d) -> np.ndarray:
    """Frames after the pulse has passed the first two disks: the charge, contact 0-1 and contact 1-2 all past
    their peaks and below 1 % of the pulse's."""
    kinds = [c.kind for c in d.model.contacts]
    first = [kinds.index("load"), 0, 1]
    f = d.forces[:, first]
    past = np.arange(f.shape[0])[:, None] > np.argmax(f, axis=0)[None, :]
    return np.flatnonzero(np.all(past & (f < 0.01 * d.truth.values["peak"]), axis=1))


def run(d, frames, free, shapes=model.FAMILIES):
    sub = d.seq.subset(frames)
    samples = forcefit.Samples(d.samples.force[frames], d.samples.sigma[frames], d.samples.rms[frames])
    spec = model.Spec("hertz", free, {"modulus": 3e9, "cn": 0.0, "peak": 800.0, "duration": 50e-6}, load_on=(0,))
    return calibrate.calibrate(sub, d.assembly, d.view, spec, d.optics, shapes=shapes, image=False,
                               n_boot=2, folds=0, samples=samples)


# both families fitted: the family is not told apart; one family with its rise free: the rise and duration are
# not pinned (the Jacobian's and the bootstrap's spread)
@pytest.mark.parametrize("free, shapes", [(("modulus", "peak", "duration"), model.FAMILIES),
                                          (("modulus", "peak", "rise", "duration"), ("triangular",))])
def test_late_frames_say_the_pulse_shape_is_not_identified(free, shapes):
    d = hertz_chain()
    late = late_frames(d)
    assert late.size >= len(free) and late[0] > 0
    cal = run(d, late, free, shapes)
    assert cal.shape["identified"] is False
    assert "not" not in cal.shape["why"] and cal.shape["why"]         # a reason, not a verdict word
    if "rise" in cal.stats["parameters"]:          # the triangular family won: its rise is not pinned either
        assert not cal.stats["parameters"]["rise"]["identified"]


def test_frames_that_see_the_pulse_pin_its_shape():
    d = hertz_chain()
    cal = run(d, np.arange(d.seq.n), ("modulus", "peak", "rise", "duration"))
    assert cal.shape["identified"] is True, cal.shape["why"]
    assert cal.shape["family"] == "triangular"
    p = cal.stats["parameters"]
    assert abs(p["duration"]["value"] / 60e-6 - 1) < 0.1
    assert abs(p["rise"]["value"] - 0.5) < 0.1

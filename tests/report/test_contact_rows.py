"""Paper H's simulated rows (report.contact) against theory and conservation, on reproduce's own runs."""

import numpy as np
import pytest

from granwave.elastodynamics import fronts
from granwave.report import contact as C


def test_the_s_front_at_113_us_is_where_the_s_wave_the_p_pulse_sent_off_the_contact_has_run():
    run, _ = C.simulate(1)
    f = C.s2s1(run)
    # theory: c_s (t - t_P), t_P the P front's arrival from the borehole wall
    assert f["depth"] == pytest.approx(f["S2P1 theory"], rel=0.03)
    assert np.ptp(f["per ray"]) < 0.03 * f["depth"]          # a circle: the rays agree


def test_the_impulse_through_the_contact_is_the_momentum_the_disc_loses():
    run, amp = C.simulate(4)
    t = run.time
    disc = run.model.nodes_of("disc")
    mass = 2 * run.model.mass[2 * disc + 1].sum()            # the whole disc (a mirror half model)
    vy = np.gradient(run.body_motion["disc"][:, 1], t)
    charge = 1e3 * amp * 2 * (C.H_PULSE / C.H_C1) / np.pi     # the half-sine's impulse, downward
    force = 2 * run.contact["disc/base"]["normal"]
    k = np.argmin(np.abs(t - 230e-6))
    # the disc has no support or dashpot: its momentum is the charge's impulse less the contact's
    assert mass * vy[k] == pytest.approx(fronts.impulse_windows(t, force, [0, t[k]])[0] - charge, rel=0.01)
    split = C.transfer_split(run, 4)
    assert list(split) == ["P", "S", "R"]
    assert sum(split.values()) == pytest.approx(fronts.impulse_windows(t, force, [C.arrivals(4)["P"], t[-1]])[0],
                                                rel=1e-9)

"""The report's conflicts with itself, each from a closed form of the report's own numbers, and the verdicts
they decide."""

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid

from granwave.report import consistency as C
from granwave.report import reproduce as rp


def test_chain_coefficient_and_drop_agree_as_paper_d_says():
    """0.97 per disc against 20 % over 5 D: contact k errs (0.97 / 0.8^(1/5))^k - 1; mean over six, ~ 5 %."""
    e = C.chain_hybrid_errors()
    assert e[0] == pytest.approx(0.97 / 0.8 ** 0.2 - 1, rel=1e-12)
    assert e[4] == pytest.approx(0.97 ** 5 / 0.8 - 1, rel=1e-12)          # five contacts: the 5 D itself
    assert (round(e[0], 3), round(e[-1], 3)) == (0.014, 0.089)
    assert e.mean() == pytest.approx(0.05, abs=0.002)                      # Paper D's "5%" (line ~816)
    assert C.chain_hybrid_errors(0.8 ** 0.2, 0.2).max() < 1e-12           # a hybrid at the chain's own ratio


def test_sideways_drift_is_the_double_integral_of_a_triangular_force():
    t = np.linspace(0, C.PULSE_AT_CONTACT, 20001)
    f = 100.0 * (1 - np.abs(2 * t / t[-1] - 1))
    v = cumulative_trapezoid(f / C.DISK_MASS, t, initial=0)
    x = cumulative_trapezoid(v, t, initial=0)
    assert C.sideways_drift(100.0) == pytest.approx(x[-1], rel=1e-6)


def test_junction_balance_needs_a_side_force_only_off_axis():
    assert C.junction_balance(1.0, 0.0)["side force / P1"] == pytest.approx(0.0, abs=1e-15)
    j = C.junction_balance(1.0, 30.0)
    assert j["side force / P1"] == pytest.approx(0.5)
    assert j["drift / stem compression"] == pytest.approx(0.5 * C.PULSE_AT_CONTACT ** 2 * C.KN / (4 * C.DISK_MASS))


def test_geometry_1b_side_disk_needs_about_640_n_from_the_frame():
    """Branch vectors at 30 degrees from the vertical: outward force (P2 + P4) sin 30, P2 = 0.6 x 1300 N, P4 =
    0.65 P2."""
    g = C.geometry_1b_frame()
    assert g["outward force on a side disk, N"] == pytest.approx(0.5 * (780 + 0.65 * 780), rel=1e-9)
    assert 600 < g["outward force on a side disk, N"] < 680


def test_no_sign_of_the_printed_alpha_e_meets_both_eq_13_and_fig_7():
    printed = {r["alpha_e, lb"]: r for r in C.alpha_e_readings(exponents=(6,))}
    assert set(printed) == {7.3e6, -7.3e6}
    assert printed[7.3e6]["eq. 13 holds"] and not printed[7.3e6]["porous slower"]
    assert not printed[-7.3e6]["eq. 13 holds"]


def test_paper_h_contact_lengths_against_its_bound():
    lengths = C.contact_lengths()
    half_plane = lengths["disc-half plane, 56 us (line ~1743)"]
    assert half_plane["a/R (a the half-length)"] == pytest.approx(7.5 / 76.2, rel=1e-12)
    assert all(v["times the bound"] > 1 for v in lengths.values())


def test_every_finding_names_rows_that_exist_and_its_place():
    ids = {v["id"] for v in rp.reference_values()}
    for f in C.data_check():
        assert set(f["ids"]) <= ids and "line ~" in f["where"] and f["what"]


def test_verdicts_carry_their_class_and_evidence():
    rows = {r.id: r for r in rp.run(["contact.", "rock.brazilian_average_marble_C", "dbt.periodic.speed_settles"]).rows}
    for key in ("contact.disc_halfplane_a_over_R", "contact.disc_disc_a_over_R"):
        r = rows[key]
        assert r.agrees is False and r.verdict == "disagrees: report inconsistent"
        assert r.evidence["ids"] and "times the bound" in str(r.evidence["numbers"]) and r.cause
    assert rows["contact.contact_time"].verdict == "holds by construction"
    assert rows["dbt.periodic.speed_settles"].verdict == "holds by construction"
    assert rows["rock.brazilian_average_marble_C"].verdict == "arithmetic"
    counts = rp.verdict_counts(list(rows.values()))
    assert sum(counts.values()) == len(rows) and set(counts) == set(rp.VERDICTS)


@pytest.mark.parametrize("status, agrees, kind, cls, expect", [
    ("calibration_target", True, None, None, "calibration target: met"),
    ("calibration_target", False, None, None, "calibration target: missed"),
    ("computed", False, None, "set-up", "disagrees: set-up"),
    ("computed", False, None, None, "disagrees: unexplained"),
    ("computed", True, "arithmetic", None, "arithmetic"),
    ("input", None, None, None, "input")])
def test_verdict_names(status, agrees, kind, cls, expect):
    assert rp.verdict(status, agrees, kind, cls) == expect and expect in rp.VERDICTS

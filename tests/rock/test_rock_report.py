"""The `rock.` rows and Paper H's eq. 1-2 `contact.` rows of `granwave reproduce` that run fast (the marble chains are in test_rock_marble)."""

import numpy as np
import pytest

from granwave.report import contact, rock
from granwave.report.reproduce import measured_values


def test_contact_rows():
    out = {}
    contact._bounds(out)
    m = measured_values()
    hp, dd = out["contact.disc_halfplane_a_over_R"], out["contact.disc_disc_a_over_R"]
    assert dd["computed"] / hp["computed"] == pytest.approx(1 / np.sqrt(2), rel=0.01)
    assert hp["measure_value"]["printed ratio"] == pytest.approx(m["contact.disc_disc_a_over_R"]
                                                                 / m["contact.disc_halfplane_a_over_R"])
    assert out["contact.contact_time"]["computed"] == pytest.approx(m["contact.contact_time"], rel=0.05)
    assert 1050 < hp["measure_value"]["Rayleigh speed"]["c_R from E, nu, rho of Homalite 100 (plate), m/s"] < 1150
    for row in out.values():
        assert row["measure"] and row["reason"]


def test_brazil_and_averaging_rows():
    out, figs = {}, {}
    rock._brazil(out, figs)
    rock._averaging(out, figs)
    m = measured_values()
    assert out["rock.brazilian_average_marble_C"]["computed"] == pytest.approx(m["rock.brazilian_average_marble_C"],
                                                                             abs=0.5)
    assert "1114" in out["rock.brazilian_average_marble_C"]["reason"]
    g = out["rock.gauge_averaging_error"]
    assert g["status"] == "calibration_target"
    assert g["computed"] == pytest.approx(m["rock.gauge_averaging_error"], rel=1e-6)
    assert 2.5e-3 < g["measure_value"]["implied gauge length L, m"] < 3.3e-3


def test_figures_without_data_draw_nothing(tmp_path):
    assert rock.figures({}, tmp_path) == []

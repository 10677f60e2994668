"""Brazilian tests (Paper I eq. 5) and the data checks on Tables A-C."""

import numpy as np
import pytest

from granwave.photoelastic import disk
from granwave.rock import brazil


def test_formula_is_the_centre_stress_of_the_brazil_disk():
    p, d, t = 4000.0, 31.75e-3, 12.7e-3
    assert brazil.tensile_strength(p, d, t) == pytest.approx(2 * p / (np.pi * d * t))
    sxx, _, _ = disk.brazil(0.0, 0.0, p, d / 2, t)        # Frocht's closed form: tension across the loaded diameter
    assert brazil.tensile_strength(p, d, t) == pytest.approx(float(sxx), rel=1e-12)
    assert brazil.failure_load(brazil.tensile_strength(p, d, t), d, t) == pytest.approx(p)


def test_table_a_averages_and_scatter():
    av = brazil.averages(brazil.table_a())
    assert av["A"]["mean"] == pytest.approx(1132.5)
    assert av["B"]["mean"] == pytest.approx(1135.0)
    assert av["C"]["mean"] == pytest.approx(1441.25)
    assert av["D"]["std"] == pytest.approx(np.std([800, 1140, 1120, 670], ddof=1))


def test_data_checks_say_what_does_not_add_up():
    notes = " | ".join(brazil.data_checks())
    assert "marble A (line 2014): the printed average 1114 is not the mean of its four entries, 1132.5" in notes
    assert "marble B (line 2015): the printed average 1125 is not the mean of its four entries, 1135" in notes
    assert "marble C" not in notes.split("units")[0] and "marble D" not in notes.split("units")[0]
    assert "1145" in notes                                  # the text's own value for A
    assert "own weight" in notes                            # N/m^2 is implausible
    assert "958 to 1525" in notes                           # the text's percentages disagree with each other


def test_units_check_compares_with_the_disk_weight():
    note = brazil.units_note(brazil.table_a())
    load = brazil.failure_load(np.mean([1132.5, 1135.0, 1441.25, 932.5]))
    assert f"P_max = {load:.2f} N" in note


def test_tables_b_and_c_series():
    s = brazil.residual_series()
    loadings, strength = s["loadings"]["disk 1"]
    assert loadings == [1, 2, 3, 4, 5] and np.isnan(strength[3])
    assert s["charge"]["disk 2"][1] == [1160, 1070, 780, 653]


@pytest.mark.parametrize("text, words", [
    ("grade,test_1\nA,12x\n", ["line 2", "'test_1'", "'12x'"]),
    ("grade,test_1,test_2\nA,1\n", ["line 2", "2 values for 3 columns"]),
    ("grade,test_1\nA,-5\n", ["line 2", "'test_1'", ">= 0"]),
])
def test_bad_table_names_row_and_column(tmp_path, text, words):
    p = tmp_path / "t.csv"
    p.write_text(text)
    with pytest.raises(brazil.TableError) as e:
        brazil.read_table(p)
    for w in words:
        assert w in str(e.value)


def test_bad_formula_input():
    with pytest.raises(ValueError, match="diameter"):
        brazil.tensile_strength(100.0, 0.0, 0.01)
    with pytest.raises(ValueError, match="P_max"):
        brazil.tensile_strength(-1.0)

"""Paper D's transfer coefficients: contact numbering, Fig. 3 models, tables, symmetry, interpolation, CSV."""

import subprocess
import sys
from decimal import ROUND_HALF_UP, Decimal

import numpy as np
import pytest

from granwave import assembly as asm
from granwave import transfer as T
from granwave.transfer import tables

D = asm.lattices.DIAMETER


def _angles(a, disk, entry):
    return T.model_angles(T.numbering(T.output_contacts(a, disk, entry)))


# --- numbering on the report's packings -------------------------------------------------------------

def test_chain_has_one_output_numbered_2_straight_on():
    c = asm.chain(5)
    numbered = T.numbering(T.output_contacts(c, 2, 1))
    assert list(numbered) == [2] and numbered[2].neighbour == 3
    assert _angles(c, 2, 1) == pytest.approx((90, 0, 90))


def test_hcp_has_three_outputs_60_0_60_numbered_anticlockwise_to_clockwise():
    h = asm.hcp(5, 7)
    disk, entry = 10, 3  # row 1, input from the row above, down and to the right
    contacts = T.output_contacts(h, disk, entry)
    assert len(contacts) == 5 and len(T.transmitting(contacts)) == 3
    numbered = T.numbering(contacts)
    assert _angles(h, disk, entry) == pytest.approx((60, 0, 60))
    assert [numbered[n].phi_deg for n in (1, 2, 3)] == pytest.approx([-60, 0, 60])
    # phi > 0 is clockwise, the traveller's right: seen from T along the input direction
    u = h.positions[disk] - h.positions[entry]
    for n, sign in ((1, 1), (3, -1)):
        w = h.positions[h.index_of([numbered[n].neighbour])[0]] - h.positions[disk]
        assert np.sign(u[0] * w[1] - u[1] * w[0]) == sign  # 1 anticlockwise of straight on, 3 clockwise


def test_square_side_contacts_at_90_do_not_transmit():
    s = asm.square(3, 3)
    contacts = T.output_contacts(s, 4, 1)
    assert sorted(c.theta_deg for c in contacts) == pytest.approx([0, 90, 90])
    assert list(T.numbering(contacts)) == [2]


def test_branch_chain_outputs_are_1_and_2_by_phi():
    b = asm.branch_chain(30, 45)
    j = b.tags["junction"][0]
    numbered = T.numbering(T.output_contacts(b, j, j - 1))
    # branch 1 is on the page's left, clockwise of the downward stem (phi = +30), so it is contact 2
    assert numbered[1].neighbour == b.tags["branch2"][1] and numbered[1].phi_deg == pytest.approx(-45)
    assert numbered[2].neighbour == b.tags["branch1"][1] and numbered[2].phi_deg == pytest.approx(30)
    assert T.model_angles(numbered) == pytest.approx((45, 30, 90))


def test_two_outputs_are_1_2_even_when_2_is_further_from_straight_on():
    # Fig. 4: C2 of the three-contact model at theta1 = 30 runs over theta2 up to 90
    m = T.three_contact_model(30, 75)
    assert _angles(m, m.tags["test"][0], m.tags["input"][0]) == pytest.approx((30, 75, 90))


def test_output_contacts_needs_a_touching_input():
    with pytest.raises(ValueError, match="does not touch"):
        T.output_contacts(asm.chain(5), 2, 0)


# --- Fig. 3 model builders ----------------------------------------------------------------------------

@pytest.mark.parametrize("build, angles", [
    (lambda: T.two_contact_model(35), (90, 35, 90)),
    (lambda: T.two_contact_model(0, n_in=2, n_out=1), (90, 0, 90)),
    (lambda: T.three_contact_model(45, 20), (45, 20, 90)),
    (lambda: T.three_contact_model(75, 10, side2=-1), (75, 10, 90)),
    (lambda: T.four_contact_model(60, 0, 65), (60, 0, 65)),
    (lambda: T.four_contact_model(80, 10, 50, side2=-1), (80, 10, 50)),
])
def test_model_angles_round_trip(build, angles):
    m = build()
    t, entry = m.tags["test"][0], m.tags["input"][0]
    assert m.tags["input"] == [m.tags["input_disks"][-2], t] and m.tags["charge"] == [0]
    numbered = T.numbering(T.output_contacts(m, t, entry))
    assert T.model_angles(numbered) == pytest.approx(angles)
    for n, c in numbered.items():
        assert m.tags[f"output{n}"] == [t, c.neighbour] and m.tags[f"output{n}_disks"][:2] == [t, c.neighbour]
    # disks touch along each chain and never overlap
    d = np.hypot(*(m.positions[:, None] - m.positions[None]).transpose(2, 0, 1))
    assert d[np.triu_indices(m.n, 1)].min() >= D * (1 - 1e-9)
    assert m.positions[0, 1] == 0 and m.radii[0] == pytest.approx(D / 2)


@pytest.mark.parametrize("build, words", [
    (lambda: T.three_contact_model(20, 30), ["theta1 = 20", "theta2 = 30", "50 degrees apart", "60"]),
    (lambda: T.four_contact_model(60, 10, 60), ["theta2 = 10", "output 2 and output 3", "50 degrees"]),
    (lambda: T.four_contact_model(60, 10, 80, side2=-1), ["output 1 and output 2", "50 degrees"]),
    (lambda: T.four_contact_model(70, 10, 45, side2=-1), ["output 2 and output 3", "55 degrees"]),
    (lambda: T.four_contact_model(10, 80, 50, side2=-1), ["order [2, 1, 3]"]),
    (lambda: T.two_contact_model(95), ["theta2 = 95"]),
])
def test_overlapping_models_are_refused_naming_the_angles(build, words):
    with pytest.raises(ValueError) as err:
        build()
    for w in words:
        assert w in str(err.value)


# --- tables: symmetry, interpolation, zeros -----------------------------------------------------------

def test_lagrange_reproduces_the_worked_example():
    # Paper D: C1(60,0,60) = 0.28, C1(70,0,60) = 0.294, C1(80,0,60) = 0.32 give C1(65,0,60) = 0.286
    v = T.lagrange(65, [60, 70, 80], [0.28, 0.294, 0.32])
    assert v == pytest.approx(0.2855, abs=1e-12)  # the quadratic's exact value; a straight line gives 0.287
    assert Decimal(f"{v:.9f}").quantize(Decimal("0.001"), ROUND_HALF_UP) == Decimal("0.286")
    t = T.stated_table()
    assert t.coefficient(1, 65, 0, 60) == pytest.approx(v, abs=1e-12)
    assert t.coefficient(3, 60, 0, 65) == pytest.approx(v, abs=1e-12)  # C1(t1, 0, t3) = C3(t3, 0, t1)
    with pytest.raises(ValueError, match="distinct"):
        T.lagrange(1, [60, 60], [0.1, 0.2])


def test_symmetry_1_2_fills_C1_from_C2():
    ts = [0.0, 30.0, 60.0, 80.0]
    f = [0.9, 0.7, 0.4, 0.1]
    t = T.CoefficientTable([(2, 45.0, x, 90.0, y) for x, y in zip(ts, f)])
    for x, y in zip(ts, f):
        assert t.coefficient(1, x, 45, 90) == pytest.approx(y)  # C1(t1, t2, 90) = C2(t2, t1, 90)
    assert t.coefficient(1, 35, 45, 90) == pytest.approx(t.coefficient(2, 45, 35, 90))
    assert t.coefficient(1, 35, 45, 90) == pytest.approx(T.lagrange(35, [30, 60, 0], [0.7, 0.4, 0.9]))
    with pytest.raises(ValueError):
        t.coefficient(2, 35, 45, 90)  # no rule maps C2(t1, t2, 90) onto the C2 curve with t1, t2 swapped


def test_symmetry_1_3_fills_C1_from_C3():
    t = T.CoefficientTable([(3, 50.0, 0.0, 60.0, 0.31), (3, 70.0, 0.0, 60.0, 0.27)])
    assert t.coefficient(1, 60, 0, 50) == pytest.approx(0.31)
    assert t.coefficient(1, 60, 0, 70) == pytest.approx(0.27)
    assert t.coefficient(1, 60, 0, 60) == pytest.approx(0.29)  # straight line through the 2 nodes


def test_tensor_product_interpolation_is_exact_for_biquadratics():
    def f(t1, t3):
        return 0.5 + 1e-3 * t1 - 3e-5 * t1 * t3 + 2e-6 * t3 ** 2 - 1e-6 * t1 ** 2 * t3 / 90
    grid = [30.0, 45.0, 60.0, 75.0]
    t = T.CoefficientTable([(2, a, 0.0, b, f(a, b)) for a in grid for b in grid])
    assert t.coefficient(2, 50, 0, 55) == pytest.approx(f(50, 55), abs=1e-12)
    assert t.coefficient(2, [50, 70], 0, [[55], [35]]) == pytest.approx(
        np.array([[f(50, 55), f(70, 55)], [f(50, 35), f(70, 35)]]), abs=1e-12)


def test_zero_at_90_and_absent_contacts():
    t = T.stated_table()
    assert t.coefficient(2, 90, 0, 90) == pytest.approx(0.97)
    assert t.coefficient(2, 120, 0, 100) == pytest.approx(0.97)  # >= 90 is an absent contact
    assert t.coefficient(1, 90, 0, 90) == 0.0 and t.coefficient(3, 60, 0, 90) == 0.0
    assert t.coefficient(2, 60, 90, 90) == 0.0
    assert isinstance(t.coefficient(2, 60, 0, 60), float)
    with pytest.raises(ValueError, match="theta2"):
        t.coefficient(2, 60, -5, 60)


def test_no_extrapolation_names_the_angle():
    with pytest.raises(ValueError) as err:
        T.stated_table().coefficient(1, 50, 0, 60)
    msg = str(err.value)
    assert "C1(50, 0, 60)" in msg and "along theta1 (at theta2 = 0, theta3 = 60) the table holds 60..80" in msg


def test_stated_coefficients_and_their_sources():
    t = T.stated_table()
    for s in T.STATED:
        assert s.source.startswith("Paper D line")
        assert t.coefficient(s.j, s.theta1, s.theta2, s.theta3) == s.value
    assert len(t.points) == len(T.STATED) - 1  # C1(60, 0, 60) = 0.28 is stated twice
    assert t.coefficient(2, 60, 0, 65) == 0.775 and t.coefficient(1, 60, 0, 65) == 0.273


# --- consistency checks ------------------------------------------------------------------------------

def test_consistency_check_flags_0273_against_0286():
    notes = T.consistency_check(T.stated_table())
    assert len(notes) == 1
    assert "C1(60, 0, 65) = 0.273" in notes[0] and "C1(65, 0, 60) = 0.2855" in notes[0]
    assert "+0.0125" in notes[0] and "C3(60, 0, 65)" in notes[0]


def test_consistency_check_flags_symmetric_partners_and_nonzero_at_90():
    t = T.CoefficientTable([(1, 60.0, 0.0, 65.0, 0.273), (3, 65.0, 0.0, 60.0, 0.30), (3, 60.0, 0.0, 90.0, 0.1)])
    assert t.coefficient(1, 60, 0, 65) == 0.273 and t.coefficient(3, 65, 0, 60) == 0.30  # tabulated beats image
    notes = T.consistency_check(t)
    assert any("C1(60, 0, 65) = 0.273" in n and "C3(65, 0, 60) = 0.3" in n for n in notes)
    assert any("C3(60, 0, 90) = 0.1" in n and "identically zero" in n for n in notes)
    assert T.consistency_check(T.CoefficientTable([(1, 60.0, 0.0, 60.0, 0.28), (3, 60.0, 0.0, 60.0, 0.28)])) == []


# --- CSV ----------------------------------------------------------------------------------------------

def test_csv_round_trip(tmp_path):
    t = T.stated_table()
    t2 = T.CoefficientTable(t.points + [(2, 1 / 3, 0.0, 90.0, 2 / 3)], source="x: with a colon",
                            parameters={"fig": "4"})
    for table in (t, t2):
        path = tmp_path / "c.csv"
        T.write_csv(table, path)
        back = T.read_csv(path)
        assert back == table and back.source == table.source and back.parameters == table.parameters
    assert path.read_text().startswith("# source: x: with a colon\n# fig: 4\nj,theta1_deg")


HEADER = "# source: test\nj,theta1_deg,theta2_deg,theta3_deg,C\n"


@pytest.mark.parametrize("body, line, column, hint", [
    ("j,theta1_deg,theta3_deg,C\n2,90,90,0.97\n", 1, "theta2_deg", "header must hold"),
    (HEADER + "2,90,0,90,0.97\n1,abc,0,60,0.28\n", 4, "theta1_deg", "not a finite number"),
    (HEADER + "4,60,0,60,0.28\n", 3, "j", "1, 2 or 3"),
    (HEADER + "1.5,60,0,60,0.28\n", 3, "j", "1, 2 or 3"),
    (HEADER + "1,60,0,95,0.28\n", 3, "theta3_deg", "outside [0, 90]"),
    (HEADER + "1,60,-1,60,0.28\n", 3, "theta2_deg", "outside [0, 90]"),
    (HEADER + "\n1,60,0,60,-0.1\n", 4, "C", "negative"),
    (HEADER + "1,60,0,60,nan\n", 3, "C", "not a finite number"),
    (HEADER + "1,60,0,60,inf\n", 3, "C", "not a finite number"),
    (HEADER + "1,60,0,60\n", 3, "C", "4 values for the 5 columns"),
    (HEADER + "1,60,0,60,\n", 3, "C", "not a finite number"),
])
def test_malformed_csv_names_file_row_and_column(tmp_path, body, line, column, hint):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(ValueError) as err:
        T.read_csv(path)
    msg = str(err.value)
    assert "bad.csv" in msg and f"line {line}" in msg and f"column {column!r}" in msg and hint in msg


@pytest.mark.parametrize("body, words", [
    (HEADER + "1,60,0,60,0.28\n1,60,0,60.0,0.29\n", ["line 4", "repeats line 3"]),
    (HEADER.replace(",C", ",C,extra") + "1,60,0,60,0.28,1\n", ["line 2", "'extra'"]),
    (HEADER, ["no data rows"]),
    ("# only metadata\n", ["no header"]),
])
def test_malformed_csv_other_cases(tmp_path, body, words):
    path = tmp_path / "bad.csv"
    path.write_text(body)
    with pytest.raises(ValueError) as err:
        T.read_csv(path)
    assert "bad.csv" in str(err.value) and all(w in str(err.value) for w in words)
    with pytest.raises(ValueError, match="cannot be read"):
        T.read_csv(tmp_path / "missing.csv")


def test_transfer_imports_neither_engine_nor_report():
    code = ("import sys, granwave.transfer; "
            "bad = [m for m in sys.modules if m.startswith(('granwave.dem', 'granwave.report'))]; "
            "assert not bad, bad")
    subprocess.run([sys.executable, "-c", code], check=True)
    assert tables.COLUMNS == ("j", "theta1_deg", "theta2_deg", "theta3_deg", "C")

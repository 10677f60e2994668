"""The test photographs in tests/data/photographs: their ground truth is a dry packing in equilibrium, and the
finite-element stresses they are drawn from match the closed-form Brazil disk.

The data come from ``tests/data/photographs/make_photographs.py``, a forward model granwave does not use
(plane-stress finite elements with Hertz contacts, not point loads); these tests check the data, not granwave.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).parents[1] / "data" / "photographs"
FAMILIES = ("family_a", "family_b")


def _generator():
    spec = importlib.util.spec_from_file_location("make_photographs", DATA / "make_photographs.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module           # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module", params=FAMILIES)
def truth(request):
    return json.loads((DATA / request.param / "truth.json").read_text())


def _world(truth, px):
    """Image (col, row) px to metres, x right, y up."""
    return np.array([px[0], -px[1]]) * truth["pixel_size_m"]


def _scale(truth):
    return max(c["normal_N"] for c in truth["contacts"])


def test_every_disk_balances(truth):
    """Force and moment balance of each disk from its contacts' points and force vectors and its weight."""
    n = len(truth["disks"])
    force = np.zeros((n, 2))
    moment = np.zeros(n)
    force[:, 1] = -np.array([d["weight_N"] for d in truth["disks"]])
    centres = [_world(truth, d["centre_px"]) for d in truth["disks"]]
    for c in truth["contacts"]:
        f = np.array(c["force_on_a_N"])
        point = _world(truth, c["point_px"])
        for disk, sign in ((c["a"], 1.0), (c["b"], -1.0)):
            if isinstance(disk, str):
                continue
            arm = point - centres[disk]
            force[disk] += sign * f
            moment[disk] += sign * (arm[0] * f[1] - arm[1] * f[0])
    radius = truth["radius_range_px"][1] * truth["pixel_size_m"]
    assert np.abs(force).max() < 1e-6 * _scale(truth)
    assert np.abs(moment).max() < 1e-6 * _scale(truth) * radius


def test_force_vectors_follow_the_stated_convention(truth):
    """force_on_a = -F_n u + F_t t, u from a's centre to the contact point, t = u turned +90 degrees."""
    for c in truth["contacts"]:
        u = _world(truth, c["point_px"]) - _world(truth, truth["disks"][c["a"]]["centre_px"])
        u /= np.hypot(*u)
        expected = -c["normal_N"] * u + c["tangential_N"] * np.array([-u[1], u[0]])
        assert np.allclose(c["force_on_a_N"], expected, atol=1e-9 * _scale(truth))
        assert np.isclose(np.arctan2(u[1], u[0]), c["angle_rad"], atol=1e-6)


def test_dry_friction(truth):
    """No tension, Coulomb's |F_t| <= mu F_n at every contact, and some friction in use."""
    fn = np.array([c["normal_N"] for c in truth["contacts"]])
    ft = np.array([c["tangential_N"] for c in truth["contacts"]])
    assert fn.min() >= 0
    assert np.all(np.abs(ft) <= truth["mu"] * fn * (1 + 1e-9) + 1e-12)
    assert np.mean(np.abs(ft) > 0.1 * fn) > 0.2


def test_contacts_touch_and_disks_do_not_overlap(truth):
    """Contact points lie on both rims (or on the wall face), and no other pair overlaps."""
    disks = truth["disks"]
    centres = np.array([d["centre_px"] for d in disks])
    radii = np.array([d["radius_px"] for d in disks])
    walls = {w["name"]: w for w in truth["walls"]}
    pairs = set()
    for c in truth["contacts"]:
        a, b, point = c["a"], c["b"], np.array(c["point_px"])
        assert abs(np.hypot(*(point - centres[a])) - radii[a]) < 1e-6
        if isinstance(b, str):
            axis = 0 if walls[b]["face_axis"] == "col" else 1
            assert abs(point[axis] - walls[b]["face_px"]) < 0.3
        else:
            assert abs(np.hypot(*(centres[b] - centres[a])) - radii[a] - radii[b]) < 0.3
            pairs.add((a, b))
    gap = np.hypot(*(centres[:, None] - centres[None]).transpose(2, 0, 1)) - radii[:, None] - radii[None]
    for a, b in zip(*np.nonzero(np.triu(gap < -0.3, 1))):
        assert (a, b) in pairs
    assert len(pairs) >= len(disks)


def _cut_load(truth, row):
    """Vertical load (N) that disk-disk contacts carry across a horizontal line at ``row`` (disks by centre)."""
    above = np.array([d["centre_px"][1] < row for d in truth["disks"]])
    load = 0.0
    for c in truth["contacts"]:
        if isinstance(c["b"], str) or above[c["a"]] == above[c["b"]]:
            continue
        fy = c["force_on_a_N"][1]
        load += fy if above[c["a"]] else -fy
    return load, above


def test_load_across_horizontal_cuts(truth):
    """Uniaxial compression: the same load crosses every height, up to the weight and the side walls' friction,
    and what crosses is exactly the platen load plus the weight above less that friction."""
    walls = {w["name"]: w for w in truth["walls"]}
    platen = -walls["platen"]["force_on_disks_N"][1]
    top, floor = walls["platen"]["face_px"], walls["floor"]["face_px"]
    loads = []
    reach = truth["radius_range_px"][1] + 1.0    # cuts below the centres of the platen's disks, above the floor's
    for row in np.linspace(top + reach, floor - reach, 10):
        load, above = _cut_load(truth, row)
        weight = sum(d["weight_N"] for d, up in zip(truth["disks"], above) if up)
        friction = sum(c["force_on_a_N"][1] for c in truth["contacts"] if c["b"] in ("left", "right") and above[c["a"]])
        assert load == pytest.approx(platen + weight - friction, abs=1e-6 * platen)
        loads.append(load)
    assert max(loads) - min(loads) < 0.1 * platen
    for cut in truth["horizontal_cuts"]:
        assert _cut_load(truth, cut["row_px"])[0] == pytest.approx(cut["disk_load_N"], abs=1e-9 * platen)


def test_walls_carry_the_load(truth):
    """Wall totals are the sums of their contacts; platen = floor + weight - side walls' friction, and the side
    walls push the packing inwards (they carry load)."""
    walls = {w["name"]: np.array(w["force_on_disks_N"]) for w in truth["walls"]}
    for name, total in walls.items():
        contacts = [np.array(c["force_on_a_N"]) for c in truth["contacts"] if c["b"] == name]
        assert np.allclose(total, np.sum(contacts, axis=0), atol=1e-9 * _scale(truth))
    weight = sum(d["weight_N"] for d in truth["disks"])
    vertical = walls["floor"][1] + walls["platen"][1] + walls["left"][1] + walls["right"][1]
    assert vertical == pytest.approx(weight, abs=1e-6 * _scale(truth))
    assert walls["left"][0] > 0.05 * walls["floor"][1] and walls["right"][0] < -0.05 * walls["floor"][1]
    assert truth["platen_load_N"] == pytest.approx(-walls["platen"][1])


def test_families_span_the_fringe_orders_and_cut_disks():
    """Across the families: fringe orders at loaded contacts from below 0.3 to about 5; disks cut by the frame or the
    image edge; bidisperse radii of 40-80 px; every wall contact in the packing."""
    orders, cut = [], 0
    for family in FAMILIES:
        t = json.loads((DATA / family / "truth.json").read_text())
        orders += [c["peak_fringe_order"] for c in t["contacts"] if c["normal_N"] > 0]
        cut += sum(d["cut"] and d["in_image"] for d in t["disks"])
        radii = {d["radius_px"] for d in t["disks"]}
        assert len(radii) == 2 and 40 <= min(radii) and max(radii) <= 80
        assert {w["name"] for w in t["walls"] if w["contacts"]} == {"left", "right", "floor", "platen"}
    assert min(orders) < 0.3 and 4.5 < max(orders) < 6
    assert cut >= 3


def test_photographs_are_what_truth_describes():
    """Image size, the 8-bit RGB format, and a background that is not black (dark field) or not white (light)."""
    from PIL import Image

    for family in FAMILIES:
        t = json.loads((DATA / family / "truth.json").read_text())
        img = np.asarray(Image.open(DATA / family / t["image"]))
        assert img.dtype == np.uint8 and img.shape == (t["size_px"][1], t["size_px"][0], 3)
        assert 5 < np.median(img[..., 1]) < 250
        assert (DATA / family / t["image"]).stat().st_size < 1_500_000


@pytest.fixture(scope="module")
def generator():
    return _generator()


def _brazil_difference(x, y, load, radius, thickness):
    """s1 - s2 of a disk under diametral point loads (Frocht): two Flamant fields and a uniform tension."""
    s = np.zeros((3,) + np.shape(x))
    for ay, dy in ((radius, -1.0), (-radius, 1.0)):
        rx, ry = x, y - ay
        k = -2 * load / (np.pi * thickness) * (ry * dy) / (rx ** 2 + ry ** 2) ** 2
        s += k * np.array([rx * rx, ry * ry, rx * ry])
    s[:2] += load / (np.pi * radius * thickness)
    return np.sqrt((s[0] - s[1]) ** 2 + 4 * s[2] ** 2)


def test_finite_elements_match_the_brazil_disk(generator):
    """The FE disk under two Hertz contacts: centre s1 - s2 = 8P/(pi D h) within 1 %, the field within 0.7 R
    within 3 % of the point-load closed form, and the peak near the contact 2 tau_max = 0.60 p0 within 8 %."""
    g = generator
    radius, load = 7e-3, 20.0
    width = g.hertz_half_width(load, radius, radius)
    st = g.solve_disk(radius, [np.pi / 2, -np.pi / 2], [load, load], [0.0, 0.0], [width, width])
    centre = st.difference(np.zeros(1), np.zeros(1))[0]
    assert centre == pytest.approx(8 * load / (np.pi * 2 * radius * g.THICKNESS), rel=0.01)
    rng = np.random.default_rng(3)
    r, phi = 0.7 * radius * np.sqrt(rng.uniform(size=400)), rng.uniform(0, 2 * np.pi, 400)
    x, y = r * np.cos(phi), r * np.sin(phi)
    closed = _brazil_difference(x, y, load, radius, g.THICKNESS)
    assert np.max(np.abs(st.difference(x, y) / closed - 1)) < 0.03
    p0 = 2 * load / (np.pi * width * g.THICKNESS)
    assert st.nodal_difference.max() == pytest.approx(0.60 * p0, rel=0.08)   # half-space value; the disk adds a little


def test_finite_elements_carry_a_tangential_load(generator):
    """Two forces along a chord (40 degrees off a diameter, so each has a counter-clockwise tangential part of
    tan 20 deg of its normal one): the stresses across the horizontal diameter add up to the force on the upper
    half, in both components."""
    g = generator
    radius, force = 7e-3, 15.0
    angles = np.array([np.pi / 2, -np.pi / 2 + np.radians(40)])
    points = radius * np.stack([np.cos(angles), np.sin(angles)], 1)
    chord = (points[1] - points[0]) / np.hypot(*(points[1] - points[0]))
    vectors = force * np.array([chord, -chord])
    u = points / radius
    t = np.stack([-u[:, 1], u[:, 0]], 1)
    fn, ft = -(vectors * u).sum(1), (vectors * t).sum(1)
    assert np.all(fn > 0) and np.all(np.abs(ft) > 0.3 * fn)
    widths = [g.hertz_half_width(f, radius, radius) for f in fn]
    st = g.solve_disk(radius, angles, fn, ft, widths)
    from matplotlib.tri import LinearTriInterpolator, Triangulation

    tri = Triangulation(st.points[0], st.points[1], st.triangles.T)
    x = np.linspace(-0.999, 0.999, 4001) * radius
    sxy, syy = (np.ma.filled(LinearTriInterpolator(tri, s)(x, 0 * x), np.nan) for s in (st.sxy, st.syy))
    carried = g.THICKNESS * np.array([np.trapezoid(sxy, x), np.trapezoid(syy, x)])
    assert np.allclose(carried, vectors[0], atol=0.01 * force)


def test_polariscope_and_render_of_one_disk(generator):
    """A single Brazil disk drawn without the instrument's faults: the green channel is I0 sin^2(pi N) of the closed
    form away from the contacts."""
    g = generator
    fam = g.Family("check", 1, (60.0, 60.0), (1, 0), 160.0, 0.1e-3, "dark", 1.0, margin_px=(20, 20, 20, 20),
                   leak=0.0, cross_talk=(0.0, 0.0), vignetting=0.0, gradient=0.0, blur=("gauss", 0.0), dust=0,
                   scratches=0, shot=0.0, read=0.0)
    radius_px, load = 60.0, 150.0
    pk = g.Packing(np.array([[80.0, 60.0]]), np.array([radius_px]), 160.0, 120.0)
    radius = radius_px * fam.pixel_size
    width = g.hertz_half_width(load, radius, None)
    st = g.solve_disk(radius, [np.pi / 2, -np.pi / 2], [load, load], [0.0, 0.0], [width, width])
    img, visible, _, _ = g.render(fam, pk, [st], np.random.default_rng(0))
    cols, rows, ox, oy = g._frame_geometry(fam, pk)
    yy, xx = np.mgrid[0:rows, 0:cols]
    x, y = (xx - ox - 80.0), (oy - yy - 60.0)
    inner = np.hypot(x, y) < 0.6 * radius_px
    order = _brazil_difference(x[inner] * fam.pixel_size, y[inner] * fam.pixel_size, load, radius,
                               g.THICKNESS) * g.THICKNESS / g.FRINGE_VALUE
    assert order.max() > 1.5                       # several fringes: the test sees their positions
    green = img[..., 1][inner] / 255.0
    i0 = np.percentile(green, 99.5)
    assert np.median(np.abs(green - i0 * np.sin(np.pi * order) ** 2)) < 0.03
    assert visible[0] == pytest.approx(1.0, abs=0.01)


def test_static_solve_of_a_small_packing(generator):
    """The generator's own force solve on a small stack built by hand (three disks on the floor between the walls,
    two in their pockets, touching, under the platen): balanced disks, no tension, Coulomb, the platen load as
    asked, and friction in use."""
    g = generator
    rng = np.random.default_rng(5)
    r = 40.0
    centres = np.array([[r, r], [3 * r, r], [5 * r, r], [2 * r, r + np.sqrt(3) * r], [4 * r, r + np.sqrt(3) * r]])
    radii = np.full(5, r)
    pk = g.Packing(centres, radii, 6 * r, 2 * r + np.sqrt(3) * r)
    contacts = g.find_contacts(pk)
    assert len(contacts) == 14
    px = 1e-4
    fn, ft, weight = g.static_forces(pk, contacts, 10.0, px, rng)
    assert fn.min() >= 0 and np.all(np.abs(ft) <= g.MU * fn * (1 + 1e-9) + 1e-12)
    assert np.mean(np.abs(ft) > 0.1 * fn) > 0.2
    force = np.zeros((radii.size, 2))
    force[:, 1] = -weight
    moment = np.zeros(radii.size)
    platen = 0.0
    for (i, j, u, _), n, t in zip(contacts, fn, ft):
        f = g.force_on_a(u, n, t)
        point = pk.centres[i] + pk.radii[i] * u
        for disk, sign in ((i, 1.0), (j, -1.0)):
            if isinstance(disk, str):
                continue
            arm = (point - pk.centres[disk]) * px
            force[disk] += sign * f
            moment[disk] += sign * (arm[0] * f[1] - arm[1] * f[0])
        platen += -f[1] if j == "platen" else 0.0
    assert np.abs(force).max() < 1e-7 * fn.max()
    assert np.abs(moment).max() < 1e-7 * fn.max() * radii.max() * px
    assert platen == pytest.approx(10.0, rel=1e-9)

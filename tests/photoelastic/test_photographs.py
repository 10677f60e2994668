"""solve-image on photographs granwave did not draw (tests/data/photographs: finite-element disks with Hertz
contacts, an independent static solve, a polariscope drawn at 3x, lens blur, cross-talk, vignetting, dust,
scratches, noise), and the limits a dry packing puts on every fit.

Each photograph is solved as a user would, from the pixel size, the optics and a radius range wider than the
disks (tests/data/photographs/README.md), and compared with its truth.json.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import detect, disk, inversion, network

DATA = Path(__file__).parents[1] / "data" / "photographs"
R, T = 0.0127, 6.35e-3
KW = dict(px_per_m=60 / R, thickness=T, fringe_value=H.fringe_value, youngs=H.youngs_modulus,
          poisson=H.poisson_ratio)
SEEN = 0.25            # disks of which at least this share is in the picture must be found


def _solve(family: str, radius, blur_px: float):
    truth = json.loads((DATA / family / "truth.json").read_text())
    img = detect.read_image(DATA / family / "photo.png", "raw")
    particles, fringe = detect.channel(img, truth["particle_channel"]), detect.channel(img, truth["fringe_channel"])
    optics = network.Optics(1 / truth["pixel_size_m"], truth["thickness_m"], truth["fringe_value_N_per_m"],
                            truth["youngs_Pa"], truth["poisson"], truth["density_kg_per_m3"], truth["field"], blur_px)
    return truth, network.solve_photograph(particles, fringe, radius, optics)


def _match(truth, net):
    """Detected disk -> truth disk (-1 where none within 2 px), and each solved contact's truth contact."""
    centres = np.array([d["centre_px"] for d in truth["disks"]])
    dist = np.hypot(*(net.disks.centres[:, None, :] - centres[None]).transpose(2, 0, 1))
    ids = np.where(dist.min(axis=1) < 2.0, dist.argmin(axis=1), -1)
    pairs = {frozenset((c["a"], c["b"])): c for c in truth["contacts"]}
    c = net.contacts
    out = {}
    for k in range(c.n):
        other = int(ids[c.b[k]]) if c.b[k] >= 0 else c.walls[-1 - c.b[k]]["kind"]
        t = pairs.get(frozenset((int(ids[c.a[k]]), other)))
        if t is not None and np.isfinite(net.normal[k]):
            out[k] = t
    return ids, out


@pytest.fixture(scope="module")
def family_a():
    """Dark field, 30 bidisperse disks of 44 and 66 px in a frame whose lip hides the rims of the disks against
    it, fringe orders up to 5."""
    return _solve("family_a", (40, 70), 0.9)


def test_every_disk_is_found_and_every_wall(family_a):
    truth, net = family_a
    ids, _ = _match(truth, net)
    seen = [i for i, d in enumerate(truth["disks"]) if d["visible_fraction"] >= SEEN]
    assert set(seen) <= set(ids) and (ids >= 0).all()                # every disk, none spurious
    assert {w["kind"] for w in net.contacts.walls} == {"left", "right", "floor", "platen"}
    assert net.missed == []


def test_forces_obey_a_dry_packing_and_match_the_truth(family_a):
    """No tension, Coulomb at every contact, median normal-force error < 10 % above a tenth of the largest."""
    truth, net = family_a
    solved = np.isfinite(net.normal)
    assert net.normal[solved].min() >= 0.0
    assert np.all(np.abs(net.tangential[solved]) <= net.limits.mu * net.normal[solved] * (1 + 1e-9) + 1e-12)
    _, pairs = _match(truth, net)
    top = max(c["normal_N"] for c in truth["contacts"])
    err = [abs(net.normal[k] - t["normal_N"]) / t["normal_N"] for k, t in pairs.items() if t["normal_N"] > 0.1 * top]
    assert len(err) >= 0.8 * sum(c["normal_N"] > 0.1 * top for c in truth["contacts"])
    assert np.median(err) < 0.10
    # where granwave is sure, it is right: a contact marked ok errs by less than 4 of its own sigmas or 15 %
    status = net.status()
    for k, t in pairs.items():
        if status[k] == "ok" and t["normal_N"] > 0.1 * top:
            assert abs(net.normal[k] - t["normal_N"]) < max(4 * net.sigma_normal[k], 0.15 * t["normal_N"])


def test_load_across_cuts_and_on_the_walls(family_a, tmp_path):
    """The vertical load across horizontal cuts is the same at every height (statics, light disks, little side
    friction: the truth's varies by 2.5 %) and the truth's; the platen and floor carry it; network.json says so."""
    truth, net = family_a
    cuts = net.cut_loads()["horizontal"]
    loads = np.array([r["load_N"] for r in cuts["cuts"]])
    want = np.mean([c["disk_load_N"] for c in truth["horizontal_cuts"]])
    assert len(loads) >= 5 and np.ptp(loads) < 0.10 * loads.mean()
    assert loads.mean() == pytest.approx(want, rel=0.10)
    walls = {w["kind"]: w for w in net.wall_totals()}
    true_walls = {w["name"]: w for w in truth["walls"]}
    for kind, axis in (("floor", 1), ("platen", 1), ("right", 0)):
        assert walls[kind]["load_N"] == pytest.approx(abs(true_walls[kind]["force_on_disks_N"][axis]), rel=0.10)
    # the left bar's lip hides its contacts: each is said to be hidden, and their total is still near
    status = net.status()
    left = [k for k in range(net.contacts.n) if net.contacts.b[k] < 0
            and net.contacts.walls[-1 - net.contacts.b[k]]["kind"] == "left"]
    assert left and all(status[k] == "hidden" for k in left)
    assert walls["left"]["load_N"] == pytest.approx(abs(true_walls["left"]["force_on_disks_N"][0]), rel=0.15)
    checks = json.loads(net.write(tmp_path)["json"].read_text())["checks"]
    assert checks["at_bound"]["share"] < 0.5 and not checks["warnings"]
    assert checks["uniaxial"]["weight_N"] == pytest.approx(sum(d["weight_N"] for d in truth["disks"]), rel=0.05)
    assert checks["third_law"]["mismatch_after_max_N"] == 0.0 and checks["third_law"]["mismatch_before_max_N"] > 0
    assert set(network.figures(net, net.fitted_image, net.fitted_image)) >= {"detection", "cuts"}


def test_a_light_field_photograph_cut_by_the_image_edge():
    truth, net = _solve("family_b", (38, 64), 0.8)
    ids, pairs = _match(truth, net)
    seen = [i for i, d in enumerate(truth["disks"]) if d["visible_fraction"] >= SEEN]
    assert set(seen) <= set(ids)
    solved = np.isfinite(net.normal)
    assert net.normal[solved].min() >= 0.0
    assert np.all(np.abs(net.tangential[solved]) <= net.limits.mu * net.normal[solved] * (1 + 1e-9) + 1e-12)
    top = max(c["normal_N"] for c in truth["contacts"])
    err = [abs(net.normal[k] - t["normal_N"]) / t["normal_N"] for k, t in pairs.items() if t["normal_N"] > 0.1 * top]
    assert np.median(err) < 0.10


def _three_contacts(angles_deg, fn, ft):
    ang = np.radians(angles_deg)
    return (ang,) + disk.balanced(ang, fn, ft)


def test_friction_beyond_coulomb_is_held_to_the_bound_and_flagged():
    """A disk drawn with |F_t| = 0.8 F_n at a contact: fitted with mu = 0.5 every contact keeps Coulomb and that
    one is flagged sliding; with mu = 1 the same image gives back the drawn forces, unflagged."""
    ang, fn, ft = _three_contacts([90.0, -40.0, -170.0], [60.0, 50.0, 0.0], [48.0, 0.0, 0.0])
    assert ft[0] / fn[0] == pytest.approx(0.8) and np.all(np.abs(ft[1:]) < 0.45 * fn[1:])
    d = inversion.synthetic_image(60, ang, fn, ft, noise=0.02, seed=1, **KW)
    held = inversion.fit_disk(d, limits=inversion.Limits(mu=0.5), **KW)
    assert np.all(np.abs(held.tangential) <= 0.5 * held.normal + 1e-9) and held.bound[0] == "coulomb"
    free = inversion.fit_disk(d, limits=inversion.Limits(mu=1.0), **KW)
    assert np.abs(free.normal - fn).max() < 0.02 * fn.max() and np.abs(free.tangential - ft).max() < 0.02 * fn.max()
    assert free.bound == ["", "", ""]


def test_tension_only_with_cohesion():
    """A glued disk drawn with one contact pulling: a dry fit returns no tension (that contact at its bound);
    with cohesion the fit gives the pull back."""
    ang, fn, ft = _three_contacts([90.0, -90.0, 45.0], [300.0, 250.0, 0.0], [0.0, 0.0, 0.0])
    assert fn[2] == pytest.approx(-50.0)                   # balance needs the third contact to pull
    d = inversion.synthetic_image(60, ang, fn, ft, noise=0.02, seed=2, **KW)
    dry = inversion.fit_disk(d, **KW)
    assert dry.normal.min() >= 0.0 and "normal" in dry.bound
    glued = inversion.fit_disk(d, limits=inversion.Limits(cohesion=100.0), **KW)
    assert np.abs(glued.normal - fn).max() < 0.03 * fn.max()
    with pytest.raises(ValueError, match="mu"):
        inversion.Limits(mu=-0.1)
    with pytest.raises(ValueError, match="cohesion"):
        inversion.Limits(cohesion=-1.0)


def test_a_fit_on_its_bounds_at_most_contacts_warns_with_the_likely_cause(family_a):
    truth, net = family_a
    import dataclasses
    stuck = dataclasses.replace(net, bound=["normal"] * net.contacts.n)
    (text,) = [w for w in stuck.warnings() if "bound" in w]
    assert "fringe value" in text and "thickness" in text and "field" in text
    assert not [w for w in net.warnings() if "bound" in w]


def test_bad_input_gets_one_line_naming_the_option(tmp_path):
    """A grey photograph when a colour channel is asked for, a mask of the wrong size, no disk in the radius
    range: exit 2 and one line that names the option, no traceback."""
    import typer
    from PIL import Image
    from typer.testing import CliRunner

    from granwave.cli.image import solve_image
    app = typer.Typer()
    app.command()(solve_image)
    rows, cols = np.mgrid[0:120, 0:120]
    disk_px = (np.hypot(cols - 60, rows - 60) < 15).astype(np.uint8) * 200
    Image.fromarray(disk_px).save(tmp_path / "grey.png")
    Image.fromarray(np.dstack([disk_px, disk_px // 2, 0 * disk_px])).save(tmp_path / "colour.png")
    Image.fromarray(np.zeros((50, 50), np.uint8)).save(tmp_path / "mask.png")
    base = ["--out", str(tmp_path / "out"), "--pixel-size", "0.5 mm", "--radius", "12,18"]
    for photo, extra, said in [("grey.png", [], "--particle-channel red: the image is grey"),
                               ("colour.png", ["--mask", str(tmp_path / "mask.png")], "--mask: the mask is 50 x 50"),
                               ("colour.png", ["--radius", "40,45"], "--radius 40,45: no disks found"),
                               ("colour.png", ["--mu", "-1"], "--mu = -1"),
                               ("colour.png", ["--cohesion", "-2 N"], "--cohesion = -2")]:
        run = CliRunner().invoke(app, [str(tmp_path / photo)] + base + extra)
        assert run.exit_code == 2 and said in run.output and "Traceback" not in run.output, run.output
        assert len([line for line in run.output.splitlines() if line.startswith("error:")]) == 1

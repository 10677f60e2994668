"""From a photograph to the contact-force network: detection, contacts, per-disk and joint solves, round trips."""

import json

import numpy as np
import pytest

from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import camera, detect, disk, inversion, network

PPM = 2000.0          # px per m: the disks are 20 to 30 px in radius


@pytest.fixture(scope="module")
def frame():
    """A polydisperse packing mid-wave (the pulse has left the charge disk): DEM forces and the camera's frame."""
    from granwave.dem import ContactLaw, Loading, Pulse, Simulation
    from granwave.dem.deposition import random_packing
    a = random_packing(20, width=5 * 0.0254, polydispersity=0.4, seed=2)
    sim = Simulation(a, ContactLaw(normal_damping=32.0), Loading(pulses=[Pulse(list(a.tags["charge"]), 1000.0)]),
                     dt=2e-6)
    sim.record_contacts()
    sim.run(duration=110e-6)
    res = sim.result()
    t = 100e-6
    centres, ptr, fpos, fvec = camera.disk_forces_at(res, t)
    fr = camera.render_forces(centres, a.radii, ptr, fpos, fvec, float(a.thickness[0]), H.fringe_value,
                              H.youngs_modulus, H.poisson_ratio, PPM, margin=0.004)
    x0, _, _, y1 = fr.extent
    true_px = np.stack([(centres[:, 0] - x0) * PPM - 0.5, (y1 - centres[:, 1]) * PPM - 0.5], 1)
    k = int(np.argmin(np.abs(res.contact_time - t)))
    forces = {frozenset((int(p), int(q))): float(res.contact_normal[k, c]) for c, (p, q) in
              enumerate(res.contact_pairs)}
    return a, fr, true_px, forces


def optics(a):
    return network.Optics(PPM, float(a.thickness[0]), H.fringe_value, H.youngs_modulus, H.poisson_ratio, H.density)


def matched(disks, true_px):
    d = np.hypot(*(disks.centres[:, None, :] - true_px[None]).transpose(2, 0, 1))
    return d.argmin(axis=1), d.min(axis=1)


def test_photograph_round_trip_recovers_the_dems_contact_forces(frame, tmp_path):
    """Render a DEM frame as a colour JPEG with blur, noise and uneven light; the pipeline finds every disk to
    a pixel and every loaded contact, and the dynamic joint solve gives the DEM's forces."""
    a, fr, true_px, forces = frame
    photo = camera.photograph(fr, noise=0.02, blur_px=0.7, illumination=0.2, jpeg_quality=92, seed=1)
    particles, fringe = detect.channel(photo, "red"), detect.channel(photo, "green")
    r = a.radii * PPM
    net = network.solve_photograph(particles, fringe, (0.85 * r.min(), 1.15 * r.max()), optics(a), dynamic=True)
    match, miss = matched(net.disks, true_px)
    assert net.disks.n == a.n and len(set(match)) == a.n and miss.max() < 1.0
    assert np.abs(net.disks.radii - r[match]).max() < 1.5
    c = net.contacts
    ids = a.ids[match]
    got = {frozenset((int(ids[c.a[k]]), int(ids[c.b[k]]))): net.normal[k] for k in range(c.n) if c.b[k] >= 0}
    top = max(forces.values())
    loaded = {p: f for p, f in forces.items() if f > 0.1 * top}
    # the deposit is chaotic: a fresh numba cache can settle it differently, so count only a few loaded contacts
    assert len(loaded) >= 3 and set(loaded) <= set(got)                   # every loaded contact found
    err = [abs(got[p] - f) / f for p, f in loaded.items()]
    assert np.median(err) < 0.08
    # a contact granwave is sure of is within 25 %; one it misses by more is said to be uncertain
    status = dict(zip((frozenset((int(ids[c.a[k]]), int(ids[c.b[k]]))) for k in range(c.n) if c.b[k] >= 0),
                      (s for k, s in enumerate(net.status()) if c.b[k] >= 0)))
    assert all(e < 0.25 or status[p] in ("uncertain", "misfit") for p, e in zip(loaded, err))
    assert sum(e < 0.25 for e in err) >= 0.8 * len(err)
    assert all(abs(got[p]) < 0.05 * top for p in got if forces.get(p, 0.0) == 0.0)   # open contacts carry ~0
    # Newton's third law: the joint solve brings the two sides of every contact together
    both = np.isfinite(net.mismatch_before)
    assert np.median(net.mismatch_after[both]) < 0.1 * np.median(net.mismatch_before[both])
    paths = net.write(tmp_path)
    figs = network.figures(net, photo, fringe)
    rows = (tmp_path / "network.csv").read_text().splitlines()
    assert len(rows) == 1 + c.n and "normal_N" in rows[0] and set(figs) >= {"detection", "network", "fringes", "cuts"}
    assert paths["json"].is_file()


def test_static_mode_cannot_match_an_accelerating_frame(frame):
    """Mid-pulse the disks accelerate: the balanced fit leaves a larger residual than the dynamic one."""
    a, fr, true_px, _ = frame
    photo = camera.photograph(fr)
    particles, fringe = detect.channel(photo, "red"), detect.channel(photo, "green")
    r = a.radii * PPM
    disks = detect.detect_disks(particles, (0.85 * r.min(), 1.15 * r.max()))
    contacts = network.find_contacts(disks, fringe)
    dyn = network.solve(fringe, disks, contacts, optics(a), dynamic=True, joint=False)
    sta = network.solve(fringe, disks, contacts, optics(a), joint=False)
    both = dyn.fitted & sta.fitted
    assert np.nanmedian(sta.rms[both]) > 1.5 * np.nanmedian(dyn.rms[both])


def test_a_disk_between_two_walls_calibrates_the_fringe_value():
    """A Brazil disk pressed by two platens (wall masks): the wall contacts are found, the static solve gives
    equal and opposite loads, and a known load gives back the fringe value."""
    rad, load = 40.0, 300.0
    d = inversion.synthetic_image(rad, [np.pi / 2, -np.pi / 2], load, 0.0, PPM, 6.35e-3, H.fringe_value,
                                  H.youngs_modulus, H.poisson_ratio)
    fringe = np.pad(d.image, 6)
    walls = np.zeros(fringe.shape, bool)
    cc, rr = d.centre_px[0] + 6, d.centre_px[1] + 6
    walls[:int(rr - rad) + 1, :] = True
    walls[int(rr + rad) + 1:, :] = True
    disks = detect.Disks(np.array([[cc, rr]]), np.array([rad]), np.ones(1))
    wrong = network.Optics(PPM, 6.35e-3, 2 * H.fringe_value, H.youngs_modulus, H.poisson_ratio)
    contacts = network.find_contacts(disks, fringe, walls=walls)
    assert contacts.n == 2 and set(contacts.b) == {-1, -2}
    net = network.solve(fringe, disks, contacts, wrong)
    assert net.normal == pytest.approx([2 * load, 2 * load], rel=0.03)        # twice the fringe value, twice F
    f = network.fringe_value_from_load(net, [0, 1], 2 * load)
    assert f == pytest.approx(H.fringe_value, rel=0.03)
    with pytest.raises(ValueError, match="known load"):
        network.fringe_value_from_load(net, [0], -1.0)


def test_an_unloaded_neighbour_is_rejected_by_its_fringe_signal():
    """Two disks side by side: touching and loaded, the contact is kept; touching but unloaded, it is not."""
    rad = 30.0
    img = np.zeros((80, 150))
    disks = detect.Disks(np.array([[40.0, 40.0], [100.5, 40.0]]), np.array([rad, rad]), np.ones(2))
    c = network.find_contacts(disks, img + np.random.default_rng(0).normal(0, 0.01, img.shape))
    assert c.n == 0 and len(c.rejected) == 1
    pos, f = disk.forces_at_angles(rad / PPM, [0.0, np.pi], 200.0)
    one = inversion.synthetic_image(rad, [0.0, np.pi], 200.0, 0.0, PPM, 6.35e-3, H.fringe_value, H.youngs_modulus,
                                    H.poisson_ratio).image
    loaded = img.copy()
    h, w = one.shape
    loaded[40 - h // 2:40 - h // 2 + h, 40 - w // 2:40 - w // 2 + w] = one
    loaded[40 - h // 2:40 - h // 2 + h, 100 - w // 2:100 - w // 2 + w] = one
    c = network.find_contacts(disks, loaded + np.random.default_rng(0).normal(0, 0.01, img.shape))
    assert c.n == 1 and len(c.rejected) == 0


@pytest.mark.parametrize("image, radii, said", [
    (np.zeros((100, 100)), (10, 20), "uniform"),
    (np.full((100, 100), 0.7), (10, 20), "uniform"),
    (None, (45, 49), "no disks found"),
    (None, (1, 5), "2 <= min"),
    (None, (10, 80), "does not fit"),
])
def test_detection_failures_say_what_to_change(image, radii, said):
    if image is None:                       # one disk of 15 px
        rows, cols = np.mgrid[0:100, 0:100]
        image = (np.hypot(cols - 50, rows - 50) < 15).astype(float)
    with pytest.raises(ValueError, match=said):
        detect.detect_disks(image, radii)


def test_disk_file_errors_name_the_line_and_column(tmp_path):
    p = tmp_path / "disks.csv"
    p.write_text("x_px,y_px,r_px\n10,20,5\n10,abc,5\n")
    with pytest.raises(ValueError, match=r"line 3, column y_px"):
        detect.read_disks_csv(p)
    p.write_text("x,y,r\n1,2,3\n")
    with pytest.raises(ValueError, match="line 1"):
        detect.read_disks_csv(p)
    p.write_text("x_px,y_px,r_px\n10,20,5\n30,20,6\n")
    got = detect.read_disks_csv(p)
    assert got.n == 2 and got.radii.tolist() == [5.0, 6.0]


def test_solve_image_command_on_a_jpeg(frame, tmp_path):
    from PIL import Image
    from typer.testing import CliRunner

    from granwave.cli.image import solve_image
    import typer
    app = typer.Typer()
    app.command()(solve_image)
    a, fr, _, forces = frame
    Image.fromarray(camera.photograph(fr, noise=0.01)).save(tmp_path / "photo.jpg", quality=95)
    r = a.radii * PPM
    run = CliRunner().invoke(app, [str(tmp_path / "photo.jpg"), "--out", str(tmp_path / "out"), "--radius",
                                   f"{0.85 * r.min():.1f},{1.15 * r.max():.1f}", "--pixel-size", f"{1e3 / PPM} mm",
                                   "--dynamic", "--youngs", f"{H.youngs_modulus} Pa", "--poisson",
                                   str(H.poisson_ratio), "--fringe-value", f"{H.fringe_value} N/m"])
    assert run.exit_code == 0, run.output
    rows = (tmp_path / "out" / "network.csv").read_text().splitlines()
    head = rows[0].split(",")
    got = sorted(float(x.split(",")[head.index("normal_N")]) for x in rows[1:])
    status = [x.split(",")[head.index("status")] for x in rows[1:]]
    # the DEM's largest force (303 N, beside the charge) comes out far too small and is marked uncertain
    # (test_photograph_round_trip...): the largest force found is one of the DEM's three largest
    assert any(got[-1] == pytest.approx(f, rel=0.1) for f in sorted(forces.values())[-3:])
    assert "uncertain" in status and (tmp_path / "out" / "cuts.png").is_file()
    for args, said in [(["--radius", "5"], "MIN,MAX"), (["--pixel-size", "3 kg", "--radius", "10,20"], "units"),
                       (["--radius", "200,210"], "does not fit")]:
        base = [str(tmp_path / "photo.jpg"), "--out", str(tmp_path / "o2"), "--pixel-size", "0.5 mm"]
        if "--pixel-size" in args:
            base = base[:-2]
        bad = CliRunner().invoke(app, base + args)
        assert bad.exit_code == 2 and said in bad.output and "Traceback" not in bad.output, bad.output
    black = tmp_path / "black.png"
    Image.fromarray(np.zeros((100, 100, 3), np.uint8)).save(black)
    bad = CliRunner().invoke(app, [str(black), "--out", str(tmp_path / "o3"), "--radius", "10,20",
                                   "--pixel-size", "0.5 mm"])
    assert bad.exit_code == 2 and "uniform" in bad.output


@pytest.fixture(scope="module")
def failing_row():
    """Four disks of 30 px between a top and a bottom wall (masks): 0 and 1 squeezed between them; 2 squeezed
    and also loaded from the sides, by contacts no neighbour shows (the model, knowing two, cannot draw it); 3
    smaller, pressed from the top only, so that just one contact is found (a static disk needs two)."""
    rad, pad = 30.5, 6               # odd windows: centres on pixels, so the walls lie straight above and below
    kw = dict(px_per_m=PPM, thickness=6.35e-3, fringe_value=H.fringe_value, youngs=H.youngs_modulus,
              poisson=H.poisson_ratio, noise=0.01)
    up_down = [np.pi / 2, -np.pi / 2]
    drawn = [inversion.synthetic_image(rad, up_down, 60.0, 0.0, seed=1, **kw),
             inversion.synthetic_image(rad, up_down, 50.0, 0.0, seed=2, **kw),
             inversion.synthetic_image(rad, up_down + [0.0, np.pi], [60.0, 60.0, 40.0, 40.0], 0.0, seed=3, **kw),
             inversion.synthetic_image(24.5, [np.pi / 2], 40.0, 0.0, seed=4, accelerating=True, **kw)]
    size = drawn[0].image.shape[0]
    fringe = np.zeros((size + 2 * pad, 4 * (size + 8)))
    centres, radii = [], []
    for i, d in enumerate(drawn):
        c0, r0 = i * (size + 8) + 4, pad + int(round(d.centre_px[1] - d.radius_px - (drawn[0].centre_px[1] - rad)))
        h, w = d.image.shape
        fringe[r0:r0 + h, c0:c0 + w] = d.image
        centres.append((c0 + d.centre_px[0], r0 + d.centre_px[1]))
        radii.append(d.radius_px)
    rr = drawn[0].centre_px[1] + pad
    walls = np.zeros(fringe.shape, bool)
    walls[:int(rr - rad) + 1, :] = True
    walls[int(rr + rad) + 1:, :] = True
    disks = detect.Disks(np.array(centres), np.array(radii), np.ones(4))
    contacts = network.find_contacts(disks, fringe, walls=walls)
    a = type("A", (), {"thickness": [6.35e-3]})
    return network.solve(fringe, disks, contacts, optics(a)), fringe


def test_solve_image_says_which_disks_and_contacts_failed(failing_row, tmp_path):
    """Issue 26: a disk whose rms is far above the median and a disk not solved are flagged per disk, on their
    contacts, in network.json/.csv, in the terminal's lines and in network.png; a success is not claimed."""
    net, fringe = failing_row
    assert net.disk_flags() == ["", "", "misfit", "not solved"]
    assert net.rms[2] > network.MISFIT * np.median(net.rms[:2])
    status = net.status()
    for k in range(net.contacts.n):
        want = {0: "ok", 1: "ok", 2: "misfit", 3: "unsolved"}[int(net.contacts.a[k])]
        assert status[k] == want, (k, status)
    lines = net.failures()
    assert any("disk 2 rms" in t and "misfit" in t for t in lines) and any("not solved" in t and "3" in t
                                                                            for t in lines)
    doc = json.loads(net.write(tmp_path)["json"].read_text())
    assert [d["flag"] for d in doc["disks"]] == ["", "", "misfit", "not solved"]
    assert doc["checks"]["disks"]["misfit"] == [2] and doc["checks"]["disks"]["not solved"] == [3]
    assert doc["checks"]["status"]["misfit"] == 2 and [w for w in doc["checks"]["warnings"] if "disk 2" in w]
    assert (tmp_path / "network.csv").read_text().count(",misfit") == 2
    ax = network.figures(net, fringe, fringe)["network"].axes[0]
    assert {p.get_gid() for p in ax.patches} == {"misfit 2", "not solved 3"}


def test_network_png_draws_no_chain_for_noise_and_marks_bounds(failing_row):
    """Issue 26: a contact of 1 % of the largest force, or one below its own uncertainty, is not drawn as a chain;
    a contact on a bound is marked where it sits."""
    import dataclasses
    net, fringe = failing_row
    drawn = {ln.get_gid() for ln in network.figures(net, fringe, fringe)["network"].axes[0].lines}
    assert drawn == {f"contact {k}" for k in (0, 1, 2, 4, 5, 6)}         # 3: disk 3's, not solved
    normal, sigma, bound = net.normal.copy(), net.sigma_normal.copy(), list(net.bound)
    normal[0] = 0.01 * np.nanmax(normal)
    sigma[4] = 1.5 * normal[4]
    bound[5] = "coulomb"
    noisy = dataclasses.replace(net, normal=normal, sigma_normal=sigma, bound=bound)
    drawn = {ln.get_gid() for ln in network.figures(noisy, fringe, fringe)["network"].axes[0].lines}
    assert drawn == {"contact 1", "contact 2", "contact 5", "bound 5", "contact 6"}
    assert any("Coulomb" in t and "contacts 5" in t for t in noisy.failures())

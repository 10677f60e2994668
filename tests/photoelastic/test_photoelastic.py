"""Photoelasticity: the Hertz contact field, the fits, whole disks, the camera, image inversion."""

import numpy as np
import pytest

from granwave import materials as mat
from granwave.photoelastic import camera, contact, disk, fit, inversion, optics

H = mat.HOMALITE_100
R, T = 0.0127, 6.35e-3
DELTA = contact.delta(R, R, H.youngs_modulus, H.poisson_ratio, H.youngs_modulus, H.poisson_ratio)


@pytest.mark.parametrize("beta", [0.0, 0.25, -0.4])
def test_smith_liu_equals_flamant_integral_over_hertz_tractions(beta):
    b = 0.4e-3
    rng = np.random.default_rng(2)
    x = rng.uniform(-3 * b, 3 * b, 40)
    z = rng.uniform(0.2 * b, 3 * b, 40)
    ours = np.array(contact.stress(x, z, b, beta, DELTA))
    ref = np.array(contact.flamant_integral(x, z, b, beta, DELTA, n=20000))
    assert np.allclose(ours, ref, rtol=1e-5, atol=1e-6 * np.abs(ref).max())


def test_minus_sign_under_the_root_gives_the_hertz_surface_pressure():
    b = 0.4e-3
    x = np.linspace(-0.9 * b, 0.9 * b, 7)
    szz = contact.stress(x, np.full_like(x, 1e-7 * b), b, 0.0, DELTA)[1]
    assert np.allclose(szz, -b / DELTA * np.sqrt(1 - (x / b) ** 2), rtol=1e-5)
    # the printed plus sign would leave the surface unloaded
    m, n = np.sqrt((b + x) ** 2), np.sqrt((b - x) ** 2)
    plus = np.pi * (m + n) / (m * n * np.sqrt(2 * m * n + 2 * x ** 2 + 2 * b ** 2))
    assert np.allclose(1e-12 * b * plus, 0.0, atol=1e-6)


def test_loads_from_half_length_and_back():
    fn, ft = contact.loads(0.3e-3, 0.2, DELTA, T)
    assert contact.half_length(fn, DELTA, T) == pytest.approx(0.3e-3)
    assert ft == pytest.approx(0.2 * fn)
    # Hertz: b^2 = 4 P R* / (pi E*) for two equal disks, P per unit thickness
    estar = H.youngs_modulus / (2 * (1 - H.poisson_ratio ** 2))
    assert 0.3e-3 ** 2 == pytest.approx(4 * fn / T * (R / 2) / (np.pi * estar))


@pytest.mark.parametrize("beta, geometry", [(0.0, False), (0.15, False), (0.1, True)])
def test_overdetermined_fit_round_trip(beta, geometry):
    rng = np.random.default_rng(5)
    fn_true = 600.0
    b = contact.half_length(fn_true, DELTA, T)
    ang = rng.uniform(0.15, np.pi - 0.15, 60)
    rad = rng.uniform(2 * b, 6 * b, 60)
    x, z = rad * np.cos(ang), rad * np.sin(ang)
    n = fit.model(x, z, b, beta, DELTA, T, H.fringe_value)
    noisy = n + rng.normal(0, 0.05 * n.mean(), n.size)
    if geometry:
        noisy = fit.model(x, z, b, beta, DELTA, T, H.fringe_value, x0=0.05 * b, z0=-0.03 * b, angle=0.02)
        noisy = noisy + rng.normal(0, 0.05 * n.mean(), n.size)
    f = fit.fit_contact(x, z, noisy, DELTA, T, H.fringe_value, geometry=geometry)
    if geometry:
        # orientation and friction trade off in the far field: compare the contact force as a vector
        def vec(fn, ft, a):
            return fn * np.array([-np.sin(a), np.cos(a)]) + ft * np.array([np.cos(a), np.sin(a)])
        got = vec(f.normal_load, f.tangential_load, f.angle)
        want = vec(fn_true, beta * fn_true, 0.02)
        assert np.hypot(*(got - want)) < 0.05 * fn_true
        return
    assert f.normal_load == pytest.approx(fn_true, rel=0.05)
    assert abs(f.normal_load - fn_true) < 4 * f.normal_load_std + 1e-9
    assert f.tangential_load == pytest.approx(beta * fn_true, abs=0.03 * fn_true)


def test_fit_refuses_too_few_points():
    with pytest.raises(ValueError, match="too few"):
        fit.fit_contact([1e-4, 2e-4], [1e-4, 1e-4], [1.0, 0.5], DELTA, T, H.fringe_value)


def test_whole_disk_matches_brazil_closed_form():
    p = 500.0
    pos, f = disk.forces_at_angles(R, [np.pi / 2, -np.pi / 2], p)
    rng = np.random.default_rng(0)
    r = R * np.sqrt(rng.uniform(0, 0.9, 50))
    th = rng.uniform(0, 2 * np.pi, 50)
    pts = np.stack([r * np.cos(th), r * np.sin(th)], 1)
    ours = np.array(disk.stress(pts, (0, 0), R, T, pos, f))
    ref = np.array(disk.brazil(pts[:, 0], pts[:, 1], p, R, T))
    assert np.allclose(ours, ref, rtol=1e-9, atol=1e-6 * np.abs(ref).max())
    # centre: sigma_x = 2P/(pi D h), sigma_y = -6P/(pi D h)
    c = disk.brazil(0.0, 0.0, p, R, T)
    assert c[0] == pytest.approx(2 * p / (np.pi * 2 * R * T)) and c[1] == pytest.approx(-6 * p / (np.pi * 2 * R * T))


def balanced_four():
    ang = np.array([0.3, 2.0, 3.6, 5.0])
    fn, ft = disk.balanced(ang, [300.0, 250.0, 280.0, 0.0], [40.0, -30.0, 0.0, 0.0])
    pos, f = disk.forces_at_angles(R, ang, fn, ft)
    assert np.allclose(f.sum(axis=0), 0, atol=1e-9) and abs(ft.sum()) < 1e-9     # forces and moments balance
    return ang, fn, ft


def test_rim_is_traction_free_away_from_the_loads():
    ang, fn, ft = balanced_four()
    pos, f = disk.forces_at_angles(R, ang, fn, ft)
    th = np.linspace(0, 2 * np.pi, 1441)[:-1]
    away = np.min(np.abs(np.angle(np.exp(1j * (th[:, None] - ang[None, :])))), axis=1) > 0.15
    rim = R * np.stack([np.cos(th), np.sin(th)], 1)[away]
    sxx, syy, sxy = disk.stress(rim, (0, 0), R, T, pos, f)
    n = rim / R
    tr = np.hypot(sxx * n[:, 0] + sxy * n[:, 1], sxy * n[:, 0] + syy * n[:, 1])
    inside = np.array(disk.stress(0.5 * rim, (0, 0), R, T, pos, f))
    assert tr.max() < 1e-8 * np.abs(inside).max()


def test_unbalanced_forces_are_refused():
    pos, f = disk.forces_at_angles(R, [0.0, 1.0], 100.0)
    with pytest.raises(ValueError, match="equilibrium"):
        disk.stress([[0.0, 0.0]], (0, 0), R, T, pos, f)


def test_stress_optic_law_and_polariscope():
    assert optics.fringe_order(21.9e3 / T, H.fringe_value, T) == pytest.approx(1.0)
    assert optics.intensity(0.5, "dark") == pytest.approx(1.0) and optics.intensity(0.5, "light") == pytest.approx(0.0)
    assert np.allclose(optics.white_light(np.zeros((2, 2))), 0.0)


def test_image_inversion_round_trip_with_noise():
    ang, fn, ft = balanced_four()
    kw = dict(px_per_m=60 / R, thickness=T, fringe_value=H.fringe_value, youngs=H.youngs_modulus,
              poisson=H.poisson_ratio)
    d = inversion.synthetic_image(60, ang, fn, ft, noise=0.05, seed=3, **kw)
    f = inversion.fit_disk(d, **kw)
    err = max(np.abs(f.normal - fn).max(), np.abs(f.tangential - ft).max()) / fn.max()
    assert err < 0.01
    assert f.residual_rms == pytest.approx(0.05, rel=0.1)      # down to the noise
    # several disks on threads give the same answers
    many = inversion.fit_disks([d, d], threads=2, **kw)
    assert all(np.allclose(m.normal, f.normal) for m in many)


def test_dynamic_inversion_recovers_the_forces_of_an_accelerating_disk():
    """Three unbalanced loads (a disk mid-pulse): the static fit cannot match the image, the dynamic one recovers
    every force; given the acceleration it balances with m a and I alpha."""
    ang = np.array([np.pi / 2, -np.pi / 6, -5 * np.pi / 6])
    fn, ft = np.array([300.0, 120.0, 60.0]), np.array([10.0, -15.0, 5.0])
    kw = dict(px_per_m=60 / R, thickness=T, fringe_value=H.fringe_value, youngs=H.youngs_modulus,
              poisson=H.poisson_ratio)
    d = inversion.synthetic_image(60, ang, fn, ft, noise=0.03, seed=5, accelerating=True, **kw)
    with pytest.raises(ValueError, match="equilibrium"):
        inversion.synthetic_image(60, ang, fn, ft, **kw)
    free = inversion.fit_disk(d, dynamic=True, **kw)
    err = max(np.abs(free.normal - fn).max(), np.abs(free.tangential - ft).max()) / fn.max()
    assert err < 0.02 and free.residual_rms == pytest.approx(0.03, rel=0.15)
    static = inversion.fit_disk(d, **kw)
    assert static.residual_rms > 2 * free.residual_rms
    pos, f = disk.forces_at_angles(R, ang, fn, ft)
    mass = H.density * np.pi * R ** 2 * T
    net, moment = f.sum(axis=0), np.sum(pos[:, 0] * f[:, 1] - pos[:, 1] * f[:, 0])
    acc = (net[0] / mass, net[1] / mass, moment / (mass * R ** 2 / 2))
    known = inversion.fit_disk(d, dynamic=True, acceleration=acc, density=H.density, **kw)
    got_pos, got = disk.forces_at_angles(R, ang, known.normal, known.tangential)
    # balanced with the inertia (rows of the least squares weighted far above the pixels), and what is left of
    # that balance is what the fit reports
    assert np.allclose(got.sum(axis=0), net, rtol=1e-5)
    assert np.allclose(known.balance[:2], got.sum(axis=0) - net, atol=1e-9 * fn.max())
    assert np.abs(known.normal - fn).max() < 0.02 * fn.max()
    with pytest.raises(ValueError, match="density"):
        inversion.fit_disk(d, dynamic=True, acceleration=acc, **kw)


def test_contacts_off_the_rim_are_refused():
    with pytest.raises(ValueError, match="not on the rim"):
        inversion.contact_angles_from_points((50, 50), 40, [(90, 50), (50, 60)])


def dem_run(a, duration):
    from granwave.dem.contact import ContactLaw
    from granwave.dem.loads import Loading, Pulse
    from granwave.dem.simulation import Simulation
    sim = Simulation(a, ContactLaw(normal_damping=32.0), Loading(pulses=[Pulse(list(a.tags["charge"]), 1000.0)]),
                     dt=2e-6)
    sim.record_contacts()
    sim.run(duration=duration)
    return sim.result()


def test_camera_frames_of_a_dem_run(tmp_path):
    from granwave import assembly as asm
    a = asm.hcp(4, 5)
    res = dem_run(a, 150e-6)
    times = camera.cranz_schardin_times(res, 20)
    fr = camera.frames(res, times, px_per_m=2000)
    assert len(fr) == 20
    # the charge disk is loaded early and the bottom row later
    top = a.positions[a.tags["charge"][0]]
    rows, cols = fr[0].fringe_order.shape
    col = int((top[0] - fr[0].extent[0]) * 2000)
    row = int((fr[0].extent[3] - top[1]) * 2000)
    early = [np.nanmax(f.fringe_order[max(row - 20, 0):row + 20, col - 20:col + 20]) for f in fr[:8]]
    assert max(early) > 0.5
    paths = camera.save_sequence(fr[:3], tmp_path, white=True)
    assert paths[-1].name == "sequence.gif" and all(p.stat().st_size > 0 for p in paths)


def test_frames_are_upright_the_charge_lights_first_and_frames_say_their_time(tmp_path):
    """A vertical chain charged on top: the top rows of the image light before the bottom rows (a frame
    flipped upside down fails), each PNG is stamped with its time, and no frames is an error."""
    from granwave import assembly as asm
    from matplotlib import pyplot as plt
    a = asm.chain(8)
    res = dem_run(a, 250e-6)
    fr = camera.frames(res, camera.cranz_schardin_times(res, 12), px_per_m=1000)
    rows = fr[0].fringe_order.shape[0]

    def first_lit(band):
        return next(k for k, f in enumerate(fr) if np.nanmax(np.nan_to_num(f.fringe_order[band])) > 0.3)
    assert first_lit(slice(0, rows // 4)) < first_lit(slice(3 * rows // 4, rows))
    paths = camera.save_sequence(fr[:2], tmp_path)
    stamped, plain = plt.imread(paths[0])[:12, :], camera.to_rgb(fr[0])[:12, :]
    assert np.abs(stamped[..., :3] - plain).max() > 0.3          # the time is written on the frame
    with pytest.raises(ValueError, match="1 or more"):
        camera.cranz_schardin_times(res, 0)


# ---------------------------------------------------------------- the camera's accelerating disks

RHO = H.density


def accelerating_set():
    """Two unbalanced rim forces with normal and tangential parts: the disk translates and spins."""
    pos, f = disk.forces_at_angles(R, [1.2, 4.0], [300.0, 120.0], [80.0, -20.0])
    net = f.sum(axis=0)
    moment = np.sum(pos[:, 0] * f[:, 1] - pos[:, 1] * f[:, 0])
    assert np.hypot(*net) > 0.2 * np.abs(f).sum() and abs(moment) > 0.3
    return pos, f, net, moment


def dalembert(pts, net, moment):
    """Body force per unit volume -rho a - rho alpha e_z x r of a disk accelerating under net force and moment."""
    m = RHO * np.pi * R ** 2 * T
    acc, alpha = net / m, moment / (m * R ** 2 / 2)
    return -RHO * acc[None, :] - RHO * alpha * np.stack([-pts[:, 1], pts[:, 0]], axis=1)


def test_an_accelerating_disk_has_a_free_rim_and_obeys_equilibrium_with_its_body_force():
    # one rim force only: pure acceleration
    pos, f = disk.forces_at_angles(R, [np.pi / 2], 400.0, 90.0)
    th = np.linspace(0, 2 * np.pi, 1441)[:-1]
    away = np.abs(np.angle(np.exp(1j * (th - np.pi / 2)))) > 0.1
    rim = R * np.stack([np.cos(th), np.sin(th)], 1)[away]
    sxx, syy, sxy = disk.stress(rim, (0, 0), R, T, pos, f, accelerating=True)
    n = rim / R
    tr = np.hypot(sxx * n[:, 0] + sxy * n[:, 1], sxy * n[:, 0] + syy * n[:, 1])
    inside = np.abs(disk.stress(0.5 * rim, (0, 0), R, T, pos, f, accelerating=True)).max()
    assert tr.max() < 1e-10 * inside
    # div sigma + b = 0 inside, by central differences: that force, and two that translate and spin the disk
    rng = np.random.default_rng(1)
    r, a = R * np.sqrt(rng.uniform(0, 0.7, 30)), rng.uniform(0, 2 * np.pi, 30)
    pts = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    e = 1e-5 * R
    for pos, f, net, moment in [(pos, f, f[0], pos[0, 0] * f[0, 1] - pos[0, 1] * f[0, 0]), accelerating_set()]:
        def s(p):
            return np.array(disk.stress(p, (0, 0), R, T, pos, f, accelerating=True))
        dx = (s(pts + [e, 0]) - s(pts - [e, 0])) / (2 * e)
        dy = (s(pts + [0, e]) - s(pts - [0, e])) / (2 * e)
        b = dalembert(pts, net, moment)
        res = np.stack([dx[0] + dy[2] + b[:, 0], dx[2] + dy[1] + b[:, 1]], axis=1)
        assert np.abs(res).max() < 1e-4 * np.abs(b).max()


def test_balanced_forces_give_the_plain_flamant_field():
    ang, fn, ft = balanced_four()
    pos, f = disk.forces_at_angles(R, ang, fn, ft)
    rng = np.random.default_rng(4)
    r, a = R * np.sqrt(rng.uniform(0, 0.9, 40)), rng.uniform(0, 2 * np.pi, 40)
    pts = np.stack([r * np.cos(a), r * np.sin(a)], 1)
    ours = np.array(disk.stress(pts, (0, 0), R, T, pos, f, accelerating=True))
    rr = pts[:, None, :] - pos[None, :, :]
    c = -2 / (np.pi * T) * np.einsum("pkj,kj->pk", rr, f) / np.sum(rr ** 2, axis=2) ** 2
    iso = -np.sum(f * pos / R) / (2 * np.pi * R * T)
    ref = np.array([(c * rr[..., 0] ** 2).sum(1) + iso, (c * rr[..., 1] ** 2).sum(1) + iso,
                    (c * rr[..., 0] * rr[..., 1]).sum(1)])
    assert np.allclose(ours, ref, rtol=1e-9, atol=1e-9 * np.abs(ref).max())


def test_each_segment_of_an_accelerating_disk_moves_by_newtons_law():
    # the part of the disk below a chord y = y0 is pulled only by the chord's traction, so
    # h int (sxy, syy) dx = its mass x its acceleration; a flipped body force gets this wrong
    pos, f = disk.forces_at_angles(R, [np.pi / 2], 400.0, 150.0)
    net, moment = f.sum(axis=0), pos[0, 0] * f[0, 1] - pos[0, 1] * f[0, 0]
    m = RHO * np.pi * R ** 2 * T
    acc, alpha = net / m, moment / (m * R ** 2 / 2)
    u, w = np.polynomial.legendre.leggauss(200)
    for y0 in (-0.7 * R, -0.3 * R, 0.2 * R, 0.5 * R):
        half = np.sqrt(R ** 2 - y0 ** 2)
        pts = np.stack([half * u, np.full_like(u, y0)], 1)
        sxx, syy, sxy = disk.stress(pts, (0, 0), R, T, pos, f, accelerating=True)
        pull = T * half * np.array([w @ sxy, w @ syy])
        area = R ** 2 * np.arccos(-y0 / R) + y0 * half
        first_moment_y = -2 / 3 * half ** 3            # int y dA over the segment
        want = RHO * T * (acc * area + alpha * np.array([-first_moment_y, 0.0]))
        assert np.allclose(pull, want, rtol=1e-6, atol=1e-6 * np.abs(want).max())


def test_camera_draws_every_disk_of_a_dem_frame_with_a_free_rim():
    from granwave import assembly as asm
    from granwave.photoelastic import kernels
    a = asm.hcp(4, 5)
    res = dem_run(a, 80e-6)
    centres, ptr, fpos, fvec = camera.disk_forces_at(res, 40e-6)
    th = np.linspace(0, 2 * np.pi, 721)[:-1]
    unbalanced = 0
    for d in range(a.n):
        s = slice(ptr[d], ptr[d + 1])
        if ptr[d + 1] == ptr[d]:
            continue
        unbalanced += np.hypot(*fvec[s].sum(axis=0)) > 0.1 * np.abs(fvec[s]).sum()
        u = (fpos[s] - centres[d]) / a.radii[d]
        away = np.min(np.abs(np.angle(np.exp(1j * (th[:, None] - np.arctan2(u[:, 1], u[:, 0])[None, :])))),
                      axis=1) > 0.1
        n = np.stack([np.cos(th), np.sin(th)], 1)[away]
        st = kernels.disk_stress(centres[d] + a.radii[d] * n, *centres[d], a.radii[d], T, fpos[s], fvec[s],
                                 np.zeros(ptr[d + 1] - ptr[d]))
        tr = np.hypot(st[:, 0] * n[:, 0] + st[:, 2] * n[:, 1], st[:, 2] * n[:, 0] + st[:, 1] * n[:, 1])
        inside = np.abs(kernels.disk_stress(centres[d] + 0.5 * a.radii[d] * n, *centres[d], a.radii[d], T,
                                            fpos[s], fvec[s], np.zeros(ptr[d + 1] - ptr[d]))).max()
        assert tr.max() < 1e-9 * inside
    assert unbalanced >= 3            # the frame is mid-pulse: disks accelerate
    # the image is that field: one disk's pixels match disk.stress of its forces
    fr = camera.render_forces(centres, a.radii, ptr, fpos, fvec, T, H.fringe_value, H.youngs_modulus,
                              H.poisson_ratio, 2000.0)
    d = int(np.argmax(np.diff(ptr)))
    s = slice(ptr[d], ptr[d + 1])
    rows, cols = np.nonzero(np.isfinite(fr.fringe_order))
    x = fr.extent[0] + (cols + 0.5) / 2000.0
    y = fr.extent[3] - (rows + 0.5) / 2000.0
    mine = np.hypot(x - centres[d, 0], y - centres[d, 1]) < 0.8 * a.radii[d]
    pts = np.stack([x[mine], y[mine]], 1)
    sxx, syy, sxy = disk.stress(pts, centres[d], a.radii[d], T, fpos[s], fvec[s],
                                regularize=(H.youngs_modulus, H.poisson_ratio), accelerating=True)
    want = optics.fringe_order(np.sqrt((sxx - syy) ** 2 + 4 * sxy ** 2), H.fringe_value, T)
    assert np.allclose(fr.fringe_order[rows[mine], cols[mine]], want, rtol=1e-9)


def test_cli_render_fit_contact_and_fit_image(tmp_path):
    from matplotlib import pyplot as plt
    from typer.testing import CliRunner
    from granwave.cli.main import app
    runner = CliRunner()
    # a run, then its frames
    sc = tmp_path / "s.toml"
    sc.write_text('[assembly]\nkind = "hcp"\nrows = 3\ncols = 4\n[[load]]\npeak = "500 N"\n'
                  '[run]\nduration = "100 us"\ndt = "2 us"\n[record]\ndisk_stride = 5\n')
    assert runner.invoke(app, ["run", str(sc), "--out", str(tmp_path / "run")]).exit_code == 0
    r = runner.invoke(app, ["render", str(tmp_path / "run"), "--out", str(tmp_path / "frames"), "--frames", "4",
                            "--px-per-m", "1500"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "frames" / "frame_04.png").exists() and (tmp_path / "frames" / "sequence.gif").exists()
    # fringe data around a contact
    fn = 400.0
    b = contact.half_length(fn, DELTA, T)
    ang = np.linspace(0.2, np.pi - 0.2, 30)
    x, z = 3 * b * np.cos(ang), 3 * b * np.sin(ang)
    n = fit.model(x, z, b, 0.0, DELTA, T, H.fringe_value)
    csv = tmp_path / "fringes.csv"
    np.savetxt(csv, np.column_stack([x, z, n]), delimiter=",", header="x_m,z_m,N", comments="")
    r = runner.invoke(app, ["fit-contact", str(csv)])
    import re
    said = " ".join(r.output.split())
    got = re.search(r"normal load ([-+0-9.eE]+)", said)
    assert r.exit_code == 0 and got and float(got.group(1)) == pytest.approx(fn, rel=1e-3), r.output
    # an image of one disk
    ang4, fn4, ft4 = balanced_four()
    d = inversion.synthetic_image(50, ang4, fn4, ft4, px_per_m=50 / R, thickness=T, fringe_value=H.fringe_value,
                                  youngs=H.youngs_modulus, poisson=H.poisson_ratio)
    png = tmp_path / "disk.png"
    plt.imsave(png, d.image, cmap="gray", vmin=0, vmax=1)
    c = d.centre_px
    pts = ";".join(f"{c[0] + 50 * np.cos(a):.2f},{c[1] - 50 * np.sin(a):.2f}" for a in ang4)
    r = runner.invoke(app, ["fit-image", str(png), "--centre", f"{c[0]},{c[1]}", "--radius-px", "50",
                            "--contacts", pts])
    assert r.exit_code == 0, r.output
    rows = [[float(v) for v in line.strip("│┃ ").split("│")] for line in r.output.splitlines()
            if line.startswith("│") and line.strip("│ ").split("│")[0].strip().isdigit()]
    assert [row[0] for row in rows] == [1, 2, 3, 4]
    assert [row[2] for row in rows] == pytest.approx(fn4, rel=0.02, abs=0.02 * fn4.max())
    bad = runner.invoke(app, ["fit-image", str(tmp_path / "nothing.png"), "--centre", "1,1", "--radius-px", "5",
                              "--contacts", "1,6;1,-4"])
    assert bad.exit_code == 2 and "cannot read the image" in " ".join(bad.output.split())

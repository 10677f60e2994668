"""Disk-wall contacts: their recorded histories, results.nc, the camera's drawing of them, a photograph round trip."""

import sys
import types

import numpy as np
import pytest

from granwave.assembly.core import Assembly
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, Wall, set_threads
from granwave.io.results import load
from granwave.materials import HOMALITE_100 as H
from granwave.photoelastic import camera, detect, network
from granwave.photoelastic import disk as pdisk

R = 0.0127           # 1 inch disks
G = 9.81
KN = 6.4e6
WALL_FIELDS = ("wall_contact_pairs", "wall_contact_normal", "wall_contact_tangential", "wall_contact_direction")


@pytest.fixture(autouse=True)
def one_thread():
    """Serial kernels: these runs have one or two disks, and waking threads would cost more than the work."""
    import numba
    before = numba.get_num_threads()
    set_threads(1)
    yield
    set_threads(before)


def round_trip(res, path):
    res.dataset.to_netcdf(path, engine="h5netcdf")
    back = load(path)
    for name in WALL_FIELDS:
        assert np.array_equal(getattr(res, name), getattr(back, name), equal_nan=True), name
    return back


def engine_loads(sim):
    """Net force (gravity included) and torque on each disk (assembly order) as the engine integrates them next."""
    f = sim.force[:, :2] + sim.wall_force_disk + sim.fext
    tq = sim.force[:, 2] + sim.wall_torque_disk
    out_f, out_t = np.empty_like(f), np.empty_like(tq)
    out_f[sim.order], out_t[sim.order] = f, tq
    return out_f, out_t


def drawn_loads(centres, ptr, fpos, fvec):
    """Net force and moment about the centre of each disk's drawn forces: m and I times its d'Alembert
    acceleration in the camera's model."""
    n = ptr.size - 1
    f, mom = np.zeros((n, 2)), np.zeros(n)
    for d in range(n):
        s = slice(ptr[d], ptr[d + 1])
        r = fpos[s] - centres[d]
        f[d] = fvec[s].sum(axis=0)
        mom[d] = np.sum(r[:, 0] * fvec[s, 1] - r[:, 1] * fvec[s, 0])
    return f, mom


def test_disks_on_a_floor_record_their_weight_across_rebuilds_in_one_order_and_through_results_nc(tmp_path):
    """Disk 7 rests on a floor (wall 0) beside a side wall (wall 1) just clear of it; disk 3 slides along the
    floor, frictionless, so the neighbour list is rebuilt under it.  The floor carries m g under each at every
    sample; the unloaded side wall is not recorded; the histories come in disk id order and survive results.nc
    exactly; a file without them still loads, with no wall contacts."""
    a = Assembly.from_arrays([(-0.04 + R + 1e-6, R), (0.0, R)], R, ids=[7, 3])
    walls = [Wall((-0.04, 0.0), (0.2, 0.0)), Wall((-0.04, 0.0), (-0.04, 0.05))]
    sim = Simulation(a, ContactLaw(normal_stiffness=KN, normal_damping=10.0, friction=0.0),
                     Loading(walls=walls, gravity=(0.0, -G)), dt=2e-6)
    sim.settle(tolerance=1e-12)
    sim.set_velocity([3], (5.0, 0.0))
    rebuilds = []
    rebuild = sim._rebuild

    def counted():
        rebuilds.append(sim.time)
        rebuild()
    sim._rebuild = counted
    sim.record_contacts(stride=5)
    sim.run(steps=1000)
    res = sim.result()
    assert len(rebuilds) >= 3
    mg = a.masses()[0] * G
    assert sim.wall_state[0].size == 3                       # the side wall is in the list, unloaded
    assert res.wall_contact_pairs.tolist() == [[3, 0], [7, 0]]
    assert res.wall_contact_normal.shape == (res.contact_time.size, 2)
    assert np.allclose(res.wall_contact_normal, mg, rtol=1e-5)
    assert np.all(res.wall_contact_tangential == 0.0)
    assert np.allclose(res.wall_contact_direction, [0.0, -1.0], rtol=0, atol=1e-12)
    assert sim.pos[sim.rank[1], 0] > 3 * sim.skin                   # disk 3 slid well beyond the skin
    round_trip(res, tmp_path / "results.nc")
    old = tmp_path / "old.nc"
    res.dataset.drop_dims("recorded_wall_contact").to_netcdf(old, engine="h5netcdf")
    back = load(old)
    assert back.wall_contact_pairs.shape == (0, 2) and back.wall_contact_normal.shape == (res.contact_time.size, 0)
    t = res.contact_time[-1]
    assert camera.disk_forces_at(back, t)[1].tolist() == [0, 0, 0]           # drawn without walls
    assert camera.disk_forces_at(res, t)[1].tolist() == [0, 1, 2]            # one floor load each


def test_a_disk_bouncing_off_a_floor_records_its_half_sine_impact_and_resumes_from_a_checkpoint(tmp_path):
    """A disk hits a rigid floor at v: the wall force is v sqrt(K m) sin(w (t - t_touch)), w = sqrt(K / m),
    during the contact and zero, with a zero direction, outside it.  The contact enters the neighbour list during
    the run and has left it at the end.  A run resumed from a checkpoint taken mid-impact records the same
    histories."""
    gap, v = 5e-3, 2.0                        # more than the skin: the wall contact arrives mid-run
    a = Assembly.from_arrays([(0.0, R + gap)], R)

    def make():
        sim = Simulation(a, ContactLaw(normal_stiffness=KN, friction=None),
                         Loading(walls=[Wall((-2 * R, 0.0), (2 * R, 0.0))]), dt=1e-6)
        sim.set_velocity([0], (0.0, -v))
        sim.record_contacts(stride=1)
        return sim

    sim = make()
    kn = sim.pair_params[sim.material[0], sim.wall_mat[0], 0]
    m = sim.mass[0]
    w = np.sqrt(kn / m)
    t_touch = gap / v
    steps = int(round((t_touch + np.pi / w + 2.5 * sim.skin / v) / sim.dt))
    res = sim.run(steps=steps).result()
    assert sim.wall_state[0].size == 0                        # the contact has left the list
    assert res.wall_contact_pairs.tolist() == [[0, 0]]
    t = res.contact_time
    s = t - t_touch
    touching = (s > 0) & (s < np.pi / w)
    expect = np.where(touching, v * np.sqrt(kn * m) * np.sin(w * s), 0.0)
    fn = res.wall_contact_normal[:, 0]
    assert np.abs(fn - expect).max() < 2e-3 * v * np.sqrt(kn * m)
    assert np.isfinite(res.wall_contact_direction).all()          # (0, 0) while open: no NaN in results.nc
    closed = np.hypot(*res.wall_contact_direction[:, 0].T) > 0
    assert np.array_equal(closed, fn > 0) and closed[touching].all()
    assert np.allclose(res.wall_contact_direction[closed, 0], [0.0, -1.0], rtol=0, atol=1e-12)
    round_trip(res, tmp_path / "results.nc")

    part = make()
    part.run(steps=int((t_touch + 0.5 * np.pi / w) / part.dt))
    part.save_checkpoint(tmp_path / "c.npz")
    again = make()
    again.load_checkpoint(tmp_path / "c.npz")
    again.run(steps=steps - part.step_count)
    resumed = again.result()
    for name in WALL_FIELDS:
        assert np.array_equal(getattr(resumed, name), getattr(res, name), equal_nan=True), name


def test_a_disk_at_rest_on_a_floor_is_drawn_with_its_floor_load_balanced_by_gravity():
    """At rest on a floor, a disk is drawn with one load, m g up at its lowest point.  Its d'Alembert body force,
    -rho a with a the drawn net force over m, is then gravity's: the drawn field satisfies
    div sigma + rho g = 0 inside the disk, and it is not zero (without the wall force it would be)."""
    a = Assembly.from_arrays([(0.0, R)], R)
    sim = Simulation(a, ContactLaw(normal_stiffness=KN, normal_damping=10.0),
                     Loading(walls=[Wall((-2 * R, 0.0), (2 * R, 0.0))], gravity=(0.0, -G)), dt=2e-6)
    sim.settle(tolerance=1e-12)
    sim.record_contacts()
    sim.record_disks()
    sim.run(steps=20)
    res = sim.result()
    t = res.contact_time[-1]
    centres, ptr, fpos, fvec = camera.disk_forces_at(res, t)
    m = a.masses()[0]
    assert ptr.tolist() == [0, 1]
    assert np.allclose(fpos[0], centres[0] - (0.0, R), rtol=0, atol=1e-12)
    assert np.allclose(fvec[0], (0.0, m * G), rtol=1e-5, atol=1e-12 * m * G)
    # gravity is a body force, not drawn: the drawn disk accelerates at the engine's a (here 0) less g
    a_engine = engine_loads(sim)[0] / m
    a_drawn = drawn_loads(centres, ptr, fpos, fvec)[0] / m
    assert np.allclose(a_engine, 0.0, atol=1e-5 * G)
    assert np.allclose(a_drawn, a_engine - np.array([0.0, -G]), rtol=0, atol=1e-9 * G)
    # equilibrium of the drawn field with gravity's body force, away from the load point
    h = float(a.thickness[0])
    rho_g = np.array([0.0, -H.density * G])
    rng = np.random.default_rng(0)
    ang, rad = rng.uniform(0, 2 * np.pi, 12), R * np.sqrt(rng.uniform(0.0, 0.5, 12))
    pts = centres[0] + np.stack([rad * np.cos(ang), rad * np.sin(ang)], 1)
    step = 1e-5

    def sig(p):
        return np.stack(pdisk.stress(p, centres[0], R, h, fpos, fvec, accelerating=True), 1)
    ex, ey = np.array([step, 0.0]), np.array([0.0, step])
    dx = (sig(pts + ex) - sig(pts - ex)) / (2 * step)
    dy = (sig(pts + ey) - sig(pts - ey)) / (2 * step)
    div = np.stack([dx[:, 0] + dy[:, 2], dx[:, 2] + dy[:, 1]], 1)
    assert np.allclose(div + rho_g, 0.0, atol=1e-3 * H.density * G)
    fr = camera.frames(res, [t], px_per_m=2000.0)[0]
    n = np.nan_to_num(fr.fringe_order)
    row, col = np.unravel_index(np.argmax(n), n.shape)
    x0, _, _, y1 = fr.extent
    peak_at = np.array([x0 + (col + 0.5) / 2000.0, y1 - (row + 0.5) / 2000.0])
    assert n.max() > 0 and np.hypot(*(peak_at - fpos[0])) < 0.2 * R       # the fringes crowd at the floor


def test_the_drawn_forces_of_disks_against_walls_give_the_engines_acceleration_mid_pulse():
    """A two-disk column pressed obliquely by a pulse into a floor (wall 0) and a side wall (wall 1), mid-pulse:
    each disk's drawn forces -- contacts, walls, the pulse -- have the net force and moment the engine
    integrates, so the camera's d'Alembert acceleration is the engine's, linear and angular."""
    a = Assembly.from_arrays([(0.0, R), (0.0, 3 * R)], R, ids=[5, 2])
    walls = [Wall((-4 * R, 0.0), (4 * R, 0.0)), Wall((R, 0.0), (R, 4 * R))]
    load = Loading(pulses=[Pulse([2], 1000.0, 60e-6, direction=(0.3, -1.0))], walls=walls)
    sim = Simulation(a, ContactLaw(normal_stiffness=KN, normal_damping=32.0, friction=0.5), load, dt=1e-6)
    sim.record_contacts()
    sim.record_disks()
    sim.run(duration=40e-6)
    res = sim.result()
    assert res.wall_contact_pairs.tolist() == [[2, 1], [5, 0], [5, 1]]         # by disk id, then wall
    assert res.wall_contact_normal[-1].min() > 10.0 and np.abs(res.wall_contact_tangential[-1]).min() > 5.0
    centres, ptr, fpos, fvec = camera.disk_forces_at(res, res.contact_time[-1])
    f_engine, t_engine = engine_loads(sim)
    f_drawn, m_drawn = drawn_loads(centres, ptr, fpos, fvec)
    scale = 1000.0
    m, inertia = a.masses(), a.inertias()
    assert np.allclose(f_drawn / m[:, None], f_engine / m[:, None], rtol=0, atol=1e-9 * scale / m.min())
    assert np.allclose(m_drawn / inertia, t_engine / inertia, rtol=0, atol=1e-9 * scale * R / inertia.min())


def test_a_photograph_of_a_column_on_a_floor_gives_back_the_floor_load():
    """A two-disk column on a floor, squeezed by a slow pulse from a loader above: the camera's frame at the pulse's
    peak, photographed with noise and blur, with wall masks for the floor and the loader, gives back the floor
    force the engine recorded."""
    a = Assembly.from_arrays([(0.0, R), (0.0, 3 * R)], R, ids=[5, 2])
    load = Loading(pulses=[Pulse([2], 300.0, 4e-3, shape="half-sine")], walls=[Wall((-4 * R, 0.0), (4 * R, 0.0))])
    sim = Simulation(a, ContactLaw(normal_stiffness=KN, normal_damping=32.0), load, dt=2e-6)
    sim.record_contacts(stride=10)
    sim.record_disks(stride=10)
    sim.run(duration=2e-3)
    res = sim.result()
    floor_load = float(res.wall_contact_normal[-1, 0])
    assert res.wall_contact_pairs.tolist() == [[5, 0]] and floor_load == pytest.approx(300.0, rel=0.01)
    ppm = 3000.0                              # 38 px radius
    centres, ptr, fpos, fvec = camera.disk_forces_at(res, res.contact_time[-1])
    fr = camera.render_forces(centres, a.radii, ptr, fpos, fvec, float(a.thickness[0]), H.fringe_value,
                              H.youngs_modulus, H.poisson_ratio, ppm, margin=0.004)
    _, _, _, y1 = fr.extent
    y = y1 - (np.arange(fr.fringe_order.shape[0]) + 0.5) / ppm
    walls = np.zeros(fr.fringe_order.shape, bool)
    walls[y < 0.0] = True                                          # the floor
    walls[y > centres[a.index_of([2])[0], 1] + R] = True           # the loader on the top disk
    photo = camera.photograph(fr, noise=0.01, blur_px=0.5, seed=1)
    optics = network.Optics(ppm, float(a.thickness[0]), H.fringe_value, H.youngs_modulus, H.poisson_ratio,
                            H.density)
    net = network.solve_photograph(detect.channel(photo, "red"), detect.channel(photo, "green"),
                                   (0.85 * R * ppm, 1.15 * R * ppm), optics, walls=walls)
    c = net.contacts
    bottom = int(np.argmax(net.disks.centres[:, 1]))               # image rows grow downwards
    floor = [k for k in range(c.n) if c.a[k] == bottom and c.b[k] < 0]
    assert net.disks.n == 2 and len(floor) == 1 and c.n == 3
    assert np.degrees(c.angle_a[floor[0]]) == pytest.approx(-90.0, abs=2.0)
    assert net.normal[floor[0]] == pytest.approx(floor_load, rel=0.04)


def test_camera_raw_is_read_through_rawpy_or_refused_with_the_fix(tmp_path, monkeypatch):
    photo = tmp_path / "shot.NEF"
    photo.write_bytes(b"not really raw")
    monkeypatch.setitem(sys.modules, "rawpy", None)          # rawpy not installed
    with pytest.raises(ValueError, match=r"needs rawpy: pip install rawpy"):
        detect.read_image(photo)
    rgb = np.zeros((4, 6, 3), np.uint8)
    rgb[..., 1] = 255

    class Raw:
        def __init__(self, path):
            if "bad" in path:
                raise fake.LibRawError("unsupported file")

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def postprocess(self):
            return rgb
    fake = types.SimpleNamespace(imread=Raw, LibRawError=type("LibRawError", (Exception,), {}))
    monkeypatch.setitem(sys.modules, "rawpy", fake)
    assert np.array_equal(detect.read_image(photo, "green"), np.ones((4, 6)))
    bad = tmp_path / "bad.dng"
    bad.write_bytes(b"")
    with pytest.raises(ValueError, match="cannot be read as camera raw: unsupported file"):
        detect.read_image(bad)

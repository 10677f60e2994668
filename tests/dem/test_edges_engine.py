"""Engine features without a test of their own, each against a closed form or an independent count."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, Wall
from granwave.dem.contact import PairOverride, effective_modulus, effective_shear_modulus
from granwave.materials import HOMALITE_100, STEEL

R = 0.0127


def two(gap=0.0, materials=None, material=None):
    """Two equal disks along x, centres 2R - gap apart (gap > 0: overlapping)."""
    a = asm.Assembly.from_arrays(np.array([[0.0, 0.0], [2 * R - gap, 0.0]]), np.full(2, R),
                                 materials=materials or [HOMALITE_100])
    if material is not None:
        a.material[:] = material
    return a


def exact_omega_max(a, kn, kt):
    """Largest eigenfrequency of the linear contact network (x, y, rotation of every disk), from its matrices."""
    n, p, r = a.n, a.positions, a.radii
    k = np.zeros((3 * n, 3 * n))
    for i in range(n):
        for j in range(i + 1, n):
            d = p[j] - p[i]
            dist = np.hypot(*d)
            if dist > r[i] + r[j] + 1e-12:
                continue
            nv = d / dist
            t = np.array([nv[1], -nv[0]])
            bn, bt = np.zeros(3 * n), np.zeros(3 * n)
            bn[3 * i:3 * i + 2], bn[3 * j:3 * j + 2] = -nv, nv
            bt[3 * i:3 * i + 2], bt[3 * j:3 * j + 2] = t, -t
            bt[3 * i + 2], bt[3 * j + 2] = -r[i], -r[j]
            k += kn * np.outer(bn, bn) + kt * np.outer(bt, bt)
    m = np.repeat(a.masses(), 3)
    m[2::3] = a.inertias()
    return float(np.sqrt(np.linalg.eigvalsh(k / np.sqrt(np.outer(m, m))).max()))


@pytest.mark.parametrize("block", [asm.hcp(3, 3), asm.square(3, 3), asm.chain(5)])
@pytest.mark.parametrize("ratio", [0.0, 1.0])
def test_critical_step_against_the_eigenvalue_bound(block, ratio):
    """Stable (below 2/omega_max) and not needlessly small (Gershgorin is within 0.68 of it here)."""
    kn = 6.4e6
    sim = Simulation(block, ContactLaw(normal_stiffness=kn, tangential_stiffness_ratio=ratio, friction=None),
                     dt=1e-8)
    bound = 2.0 / exact_omega_max(block, kn, ratio * kn)
    assert 0.66 * bound <= sim.dt_critical <= bound * (1 + 1e-12)


def test_hertz_critical_step_and_mindlin_stiffness_in_closed_form():
    """K_n = 2 E* sqrt(R* d) at the overlap d the largest load makes; k_t = 8 G* sqrt(R* d) per step of slip."""
    a = two()
    f = 500.0
    sim = Simulation(a, ContactLaw(kind="hertz", tangential_stiffness_ratio=0.0, friction=None),
                     Loading(pulses=[Pulse([0], f, 60e-6)]), dt=1e-8)
    es, rs, m = effective_modulus(HOMALITE_100, HOMALITE_100), R / 2, a.masses()[0]
    d = (3 * f / (4 * es * np.sqrt(rs))) ** (2 / 3)
    kn = 2 * es * np.sqrt(rs * d)
    assert sim.dt_critical == pytest.approx(2 / np.sqrt(2 * kn / m), rel=1e-9)
    # Mindlin: a free disk slides past a held one at an overlap d; one step of slip loads k_t v dt
    d0, v, dt = 2e-6, 0.01, 1e-8
    sim = Simulation(two(gap=d0), ContactLaw(kind="hertz", friction=None), Loading(fixed=[0]), dt=dt)
    sim.set_velocity([1], [0.0, v])
    sim.run(steps=1)
    _, ft = sim.contact_forces()
    kt = 8 * effective_shear_modulus(HOMALITE_100, HOMALITE_100) * np.sqrt(rs * d0)
    assert abs(ft[0]) == pytest.approx(kt * v * dt, rel=2e-3)


def test_cohesion_raises_the_coulomb_limit_by_c():
    """A disk sliding over a held one at a fixed overlap: |F_t| = mu F_n + c while it slips."""
    got = {}
    for c in (0.0, 7.0):
        sim = Simulation(two(gap=2e-6), ContactLaw(normal_stiffness=6.4e6, friction=0.3, cohesion=c),
                         Loading(fixed=[0]), dt=1e-7)
        sim.set_velocity([1], [0.0, 2.0])
        sim.run(steps=20)
        fn, ft = sim.contact_forces()                 # the recorder's scalar law
        got[c] = (fn[0], abs(ft[0]))
        # and, independently, the stepping kernel's force on the sliding disk (normal x, tangent y)
        kernel = sim.force[1]
        assert abs(kernel[1]) == pytest.approx(0.3 * abs(kernel[0]) + c, rel=1e-3)
    for c, (fn, ft) in got.items():
        assert fn > 0 and ft == pytest.approx(0.3 * fn + c, rel=1e-9)


def test_global_damping_dissipates_the_kinetic_energy_and_limits_the_step():
    """A lone disk under global damping C_g: v = v0 exp(-C_g t / m); the loss is what the motion lost."""
    a = asm.Assembly.from_arrays(np.array([[0.0, 0.0]]), np.array([R]), materials=[HOMALITE_100])
    m = a.masses()[0]
    strong = m / 1e-6
    assert Simulation(a, ContactLaw(normal_stiffness=6.4e6, global_damping=strong)).dt_critical == \
        pytest.approx(m / strong, rel=1e-12)                          # the explicit limit C_g dt < m
    with pytest.raises(ValueError, match="unstable"):
        Simulation(a, ContactLaw(normal_stiffness=6.4e6, global_damping=strong), dt=1.01e-6)
    cg = m / 2e-4
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6, global_damping=cg), dt=1e-7)
    v0, spin0 = 1.5, 40.0
    sim.set_velocity([0], [v0, 0.0], spin=spin0)
    sim.record_energy(stride=50)
    sim.run(steps=2000)
    t = sim.time
    assert sim.vel[0, 0] == pytest.approx(v0 * np.exp(-cg * t / m), rel=2e-3)
    e = sim.result().energy
    e0 = 0.5 * m * v0 ** 2 + 0.5 * (0.5 * m * R ** 2) * spin0 ** 2
    assert e["kinetic"][-1] + e["global_damping"][-1] == pytest.approx(e0, rel=2e-3)
    assert e["global_damping"][-1] > 0.5 * e0


def test_tangential_damping_energy_closes_the_budget():
    """A glancing impact with a tangential dashpot and no friction limit: what it takes is booked as local damping."""
    law = ContactLaw(normal_stiffness=6.4e6, tangential_stiffness_ratio=0.0, friction=None, tangential_damping=3.0)
    sim = Simulation(two(gap=-1e-5), law, dt=5e-8)
    sim.set_velocity([0], [0.5, 0.3])
    sim.record_energy(stride=20)
    sim.run(steps=4000)
    e = sim.result().energy
    total = e["kinetic"] + e["elastic"] + e["local_damping"] + e["friction"]
    assert e["local_damping"][-1] > 0.01 * e["kinetic"][0]
    assert np.allclose(total, e["kinetic"][0], rtol=2e-3)
    # and nothing without the dashpot
    sim = Simulation(two(gap=-1e-5), ContactLaw(normal_stiffness=6.4e6, tangential_stiffness_ratio=0.0,
                                                friction=None), dt=5e-8)
    sim.set_velocity([0], [0.5, 0.3])
    sim.run(steps=4000)
    assert sim.dissipated["local_damping"] == 0.0


def test_pair_override_sets_one_material_pair():
    a = two(gap=1e-5, materials=[HOMALITE_100, STEEL])
    a.material[1] = 1
    law = ContactLaw(pairs={("steel", "homalite100"): PairOverride(normal_stiffness=1.5e7, friction=0.1)})
    sim = Simulation(a, law, dt=1e-8)
    h, s = [m.name for m in sim.materials].index("homalite100"), [m.name for m in sim.materials].index("steel")
    from granwave.dem import kernels as K
    assert sim.pair_params[h, s, K.P_KN] == sim.pair_params[s, h, K.P_KN] == 1.5e7
    assert sim.pair_params[h, s, K.P_MU] == 0.1 and sim.pair_params[h, h, K.P_MU] == 0.5
    assert sim.pair_params[h, h, K.P_KN] == pytest.approx(6.4636e6, rel=1e-4)       # eq. 2.10 elsewhere
    fn, _ = sim.contact_forces()
    assert fn[0] == pytest.approx(1.5e7 * 1e-5, rel=1e-9)


def test_triangular_rise_and_table_start():
    p = Pulse([0], 100.0, 60e-6, rise=15e-6, start=10e-6)
    t = np.array([5e-6, 10e-6, 17.5e-6, 25e-6, 47.5e-6, 70e-6, 75e-6])
    assert np.allclose([p.amplitude(x) for x in t], [0, 0, 50, 100, 50, 0, 0], atol=1e-9)
    tab = Pulse([0], 2.0, shape="table", start=20e-6, table=(np.array([0.0, 1e-5, 3e-5]), np.array([0.0, 40.0, 0.0])))
    assert tab.duration == pytest.approx(3e-5)
    got = [tab.amplitude(x) for x in (10e-6, 20e-6, 25e-6, 30e-6, 40e-6, 50e-6, 60e-6)]
    assert np.allclose(got, [0, 0, 40, 80, 40, 0, 0], atol=1e-9)
    # and the engine applies it at those times: a lone free disk gains the impulse of the table
    a = asm.Assembly.from_arrays(np.array([[0.0, 0.0]]), np.array([R]), materials=[HOMALITE_100])
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6), Loading(pulses=[tab]), dt=1e-7)
    sim.run(steps=600)
    impulse = 2.0 * 0.5 * 40.0 * 3e-5
    assert -sim.vel[0, 1] * a.masses()[0] == pytest.approx(impulse, rel=1e-3)


@pytest.mark.parametrize("where", ["inclined", "end"])
def test_wall_force_is_normal_to_an_inclined_wall_and_radial_at_its_end(where):
    kn, ov = 6.4e6, 1e-5
    ang = np.radians(30)
    u = np.array([np.cos(ang), np.sin(ang)])
    nrm = np.array([-u[1], u[0]])
    if where == "inclined":
        wall = Wall(tuple(-0.05 * u), tuple(0.05 * u))
        centre, direction = nrm * (R - ov), nrm
    else:
        end = 0.05 * u
        wall = Wall(tuple(-0.05 * u), tuple(end))
        direction = np.array([np.cos(np.radians(80)), np.sin(np.radians(80))])     # beyond the end
        assert (direction @ u) > 0 and direction @ nrm > 0
        centre = end + direction * (R - ov)
    a = asm.Assembly.from_arrays(centre[None, :], np.array([R]), materials=[HOMALITE_100])
    sim = Simulation(a, ContactLaw(normal_stiffness=kn, friction=None, tangential_stiffness_ratio=0.0),
                     Loading(walls=[wall]), dt=1e-8)
    f = sim.wall_force_disk[0]
    assert np.allclose(f, kn * ov * direction, rtol=1e-6, atol=1e-9 * kn * ov)


def test_a_pair_that_leaves_the_neighbour_list_keeps_its_peak():
    """Two disks collide and fly apart beyond the skin: the list is rebuilt without them, the peak stays."""
    sim = Simulation(two(gap=-1e-6), ContactLaw(normal_stiffness=6.4e6, friction=None), dt=1e-6)
    sim.set_velocity([0], [1.0, 0.0])
    sim.record_contacts(pairs=[(0, 1)])
    sim.run(steps=10000)
    assert sim.ci.size == 0                      # the pair left the list
    res = sim.result()
    m = res.assembly.masses()[0] / 2
    assert res.peak_pairs.tolist() == [[0, 1]]
    assert res.peak_normal[0] == pytest.approx(res.contact_normal[:, 0].max(), rel=1e-12)
    assert res.peak_normal[0] == pytest.approx(1.0 * np.sqrt(6.4e6 * m), rel=5e-3)     # v sqrt(k m*)


def test_results_nc_round_trip_of_every_recorder(tmp_path):
    from granwave.io.results import load, write_outputs

    a = asm.hcp(4, 5)
    floor = float((a.positions[:, 1] - a.radii).min())
    load_ = Loading(pulses=[Pulse(a.tags["charge"], 600.0, 40e-6, rise=10e-6)],
                    walls=[Wall((-0.2, floor), (0.2, floor))])
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6, normal_damping=10.0), load_, dt=2e-6)
    sim.record_contacts(stride=2)
    sim.record_disks(disks=[int(i) for i in a.ids[::3]], stride=5)
    sim.record_energy(stride=4)
    sim.run(steps=120)
    res = sim.result()
    names = ("contact_pairs", "contact_time", "contact_normal", "contact_tangential", "peak_pairs", "peak_normal",
             "peak_time", "wall_peak_pairs", "wall_peak_normal", "wall_peak_time", "disk_ids", "disk_time",
             "disk_position", "disk_velocity", "disk_omega", "disk_rotation", "energy_time")
    # read before its Dataset is built (a result builds it on first use), then written and read back
    unbuilt = {name: getattr(res, name) for name in names} | {"energy": res.energy, "parameters": res.parameters}
    write_outputs(res, tmp_path)
    back = load(tmp_path)
    for name in names:
        assert np.array_equal(unbuilt[name], getattr(back, name)), name
        assert np.array_equal(getattr(res, name), getattr(back, name)), name
    assert res.wall_peak_pairs.shape[0] > 0 and res.disk_ids.tolist() == sorted(res.disk_ids.tolist())
    assert unbuilt["energy"].keys() == back.energy.keys() == res.energy.keys()
    assert all(np.array_equal(unbuilt["energy"][k], back.energy[k]) for k in back.energy)
    assert back.parameters == unbuilt["parameters"] == res.parameters
    assert back.loading.pulses[0].rise == 10e-6


def test_critical_step_with_an_enormous_dashpot_is_tiny_not_inf():
    """2/w (sqrt(1+z^2) - z) overflowed to inf - inf for z ~ 1e300 (found by the fuzz run); = 1/(w z) there."""
    import numpy as np

    from granwave.assembly.core import Assembly
    from granwave.dem.contact import ContactLaw
    from granwave.dem.simulation import Simulation

    a = Assembly.from_arrays([[0.0, 0.0], [0.0254, 0.0]], 0.0127)
    crit = {}
    for cn in (30.0, 1e300):
        sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6, normal_damping=cn, tangential_stiffness_ratio=0.0),
                         dt=1e-309)
        crit[cn] = sim.critical_time_step()
    m = a.masses().min()
    omega = np.sqrt(2 * 6.4e6 / m)
    z = 30.0 * 2 / m / (2 * omega)
    assert crit[30.0] >= 2 / omega * (np.sqrt(1 + z * z) - z) * (1 - 1e-12)
    z = 1e300 * 2 / m / (2 * omega)
    assert np.isfinite(crit[1e300]) and crit[1e300] > 0
    assert crit[1e300] <= 1 / (omega * z) * (1 + 1e-9)


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(-2**62, 2**62), st.integers(0, 7)), max_size=60))
def test_wall_keys_are_aligned_as_numpys_unique_rows(rows):
    """The wall recorder's (disk id, wall) alignment is np.unique(axis=0, return_inverse=True), by lexsort."""
    from granwave.dem.recorders import _unique_rows

    keys = np.array(rows, np.int64).reshape(-1, 2)
    pairs, place = _unique_rows(keys)
    want, inverse = np.unique(keys, axis=0, return_inverse=True)
    assert np.array_equal(pairs, want.reshape(-1, 2)) and np.array_equal(place, inverse.reshape(-1))


def test_peak_times_are_each_contacts_parabola_through_its_recorded_maximum():
    """With every contact recorded at every step, a peak's time is the vertex of the parabola through the three
    samples around its recorded maximum (closed form on equal steps), where that maximum is the kept peak; a
    contact whose recorded maximum is not the kept peak keeps the kernel's time."""
    a = asm.hcp(5, 6)
    load_ = Loading(pulses=[Pulse(a.tags["charge"], 800.0, 40e-6)])
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6, normal_damping=10.0), load_, dt=1e-6)
    sim.record_contacts(stride=1)
    sim.run(steps=150)
    res = sim.result()
    col = {tuple(p): k for k, p in enumerate(res.contact_pairs.tolist())}
    raw = dict(zip(map(tuple, sim.peak_rec.pairs(sim)[0].tolist()), sim.peak_rec.pairs(sim)[1][:, 1]))
    t = res.contact_time
    refined = 0
    for p, f, when in zip(res.peak_pairs.tolist(), res.peak_normal, res.peak_time):
        h = res.contact_normal[:, col[tuple(p)]]
        j = int(np.argmax(h))
        if h[j] == f and 0 < j < t.size - 1 and h[j - 1] - 2 * h[j] + h[j + 1] < 0:
            vertex = t[j] + 0.5 * (t[j + 1] - t[j]) * (h[j - 1] - h[j + 1]) / (h[j - 1] - 2 * h[j] + h[j + 1])
            assert when == pytest.approx(vertex, rel=1e-12, abs=1e-18)
            assert abs(when - t[j]) <= 0.5 * (t[j + 1] - t[j]) * (1 + 1e-12)
            refined += when != raw[tuple(p)]
        elif h[j] != f:
            assert when == raw[tuple(p)]
    assert refined > 10

"""The engine against analytic solutions (Paper B eqs. 1-8; Johnson's Hertz impact; lattice dynamics)."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, StaticLoad, Wall, dynamic_stiffness, hertz_collision_time
from granwave.materials import HOMALITE_100, STEEL

K = 6.4e6
D = 25.4e-3


def two_disks(gap=1e-5, materials=None, material=(0, 0)):
    pos = [(0.0, 0.0), (D + gap, 0.0)]
    return asm.Assembly.from_arrays(pos, D / 2, materials=materials or [HOMALITE_100], material=list(material))


def collide(law, v=1.0, dt=1e-7, steps=3000, a=None):
    a = a or two_disks()
    sim = Simulation(a, law, dt=dt)
    sim.set_velocity([0, 1], [(v / 2, 0.0), (-v / 2, 0.0)])
    sim.record_contacts(stride=1)
    sim.record_disks(stride=1)
    sim.run(steps=steps)
    return sim, sim.result()


def contact_time(res):
    fn = res.contact_normal[:, 0]
    t = res.contact_time
    on = np.nonzero(fn > 0)[0]
    # closing/opening instants interpolated from the overlap (linear in time over one step)
    return t[on[-1]] - t[on[0]] + (t[1] - t[0])


def test_two_disk_contact_time_is_half_period_of_reduced_mass():
    law = ContactLaw(normal_stiffness=K, tangential_stiffness_ratio=0, friction=None)
    a = two_disks()
    sim, res = collide(law, a=a)
    mstar = a.masses()[0] / 2
    expect = np.pi * np.sqrt(mstar / K)
    assert contact_time(res) == pytest.approx(expect, rel=5e-3)
    # elastic: the disks leave with the speed they came in
    v = res.disk_velocity[-1]
    assert v[1, 0] - v[0, 0] == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("cn", [5.0, 32.0, 80.0])
def test_restitution_matches_spring_dashpot_without_tension(cn):
    a = two_disks()
    mstar = a.masses()[0] / 2
    law = ContactLaw(normal_stiffness=K, normal_damping=cn, tangential_stiffness_ratio=0, friction=None)
    _, res = collide(law, a=a, dt=5e-8, steps=6000)
    v = res.disk_velocity[-1]
    e_dem = (v[1, 0] - v[0, 0]) / 1.0

    # independent reference: m* x'' = -(K x + c x'), ends when the force K x + c x' reaches zero
    def rhs(t, y):
        return [y[1], -(K * y[0] + cn * y[1]) / mstar]

    def release(t, y):
        return K * y[0] + cn * y[1] if t > 1e-9 else 1.0
    release.terminal = True
    release.direction = -1
    sol = solve_ivp(rhs, (0, 1e-3), [0.0, 1.0], events=release, rtol=1e-11, atol=1e-14)
    e_ref = -sol.y_events[0][0][1]
    assert e_dem == pytest.approx(e_ref, rel=2e-3)
    assert e_dem < 1.0


def test_hertz_collision_time_matches_johnson():
    a = two_disks(gap=1e-6)
    law = ContactLaw(kind="hertz", tangential_stiffness_ratio=0, friction=None)
    v = 2.0
    sim, res = collide(law, v=v, dt=2e-8, steps=6000, a=a)
    m = a.masses()[0]
    from granwave.dem.contact import effective_modulus
    expect = hertz_collision_time(m, m, D / 2, D / 2, effective_modulus(HOMALITE_100, HOMALITE_100), v)
    assert contact_time(res) == pytest.approx(expect, rel=1e-2)


def test_stiffness_from_eq_2_10():
    h = 6.35e-3
    assert dynamic_stiffness(4.8e9, 4.8e9, h) == pytest.approx(6.4e6, rel=0.015)
    e1, e2 = HOMALITE_100.youngs_modulus, STEEL.youngs_modulus
    steel = dynamic_stiffness(e1, e2, h)
    assert steel == pytest.approx(0.27 * np.pi * h * e1 * e2 / (2 * (e1 + e2)))
    # the steel-Homalite contact gets its own stiffness in the simulation's table
    a = two_disks(materials=[HOMALITE_100, STEEL], material=(0, 1))
    sim = Simulation(a, ContactLaw())
    assert sim.pair_params[0, 1, 0] == pytest.approx(steel)
    assert sim.pair_params[0, 0, 0] == pytest.approx(dynamic_stiffness(e1, e1, h))
    assert steel > 1.9 * sim.pair_params[0, 0, 0]


def fixed_chain(n_free, preload=2e-5):
    """Free disks between two fixed end disks, all compressed by ``preload`` per contact."""
    pos = np.stack([np.arange(n_free + 2) * (D - preload), np.zeros(n_free + 2)], axis=1)
    return asm.Assembly.from_arrays(pos, D / 2)


@pytest.mark.parametrize("mode", [1, 4, 9])
def test_chain_dispersion_relation(mode):
    """Normal modes of a fixed-fixed chain: w_n = 2 sqrt(K/m) sin(n pi / (2 (N+1)))."""
    n = 12
    a = fixed_chain(n)
    m = a.masses()[0]
    law = ContactLaw(normal_stiffness=K, tangential_stiffness_ratio=0, friction=None)
    sim = Simulation(a, law, Loading(fixed=[0, n + 1]), dt=5e-8)
    amp = 2e-6
    i = np.arange(1, n + 1)
    shape = amp * np.sin(mode * np.pi * i / (n + 1))
    sim.pos[sim.rank[i], 0] += shape
    sim.set_velocity([0], (0.0, 0.0))       # refresh forces after the displacement
    probe = int(np.argmax(np.abs(shape))) + 1
    sim.record_disks([probe], stride=1)
    omega = 2 * np.sqrt(K / m) * np.sin(mode * np.pi / (2 * (n + 1)))
    sim.run(duration=6 * 2 * np.pi / omega)
    res = sim.result()
    x = res.disk_position[:, 0, 0] - res.disk_position[:, 0, 0].mean()
    t = res.disk_time
    s = np.sign(x)
    cross = np.nonzero(s[:-1] * s[1:] < 0)[0]
    tc = t[cross] - x[cross] * (t[cross + 1] - t[cross]) / (x[cross + 1] - x[cross])
    period = 2 * np.mean(np.diff(tc))
    assert 2 * np.pi / period == pytest.approx(omega, rel=2e-3)


def test_long_wave_speed_of_a_chain():
    """A long pulse down a pre-compressed chain (all contacts stay closed) travels at c = D sqrt(K/m)."""
    a = fixed_chain(200, preload=2e-5)
    m = a.masses()[0]
    law = ContactLaw(normal_stiffness=K, tangential_stiffness_ratio=0, friction=None)
    # the free end disk 0 is held by a static force equal to the preload; the far end is fixed.
    # 600 us: kD/2 < 0.1, where the group velocity c cos(kD/2) is within 0.5 % of c
    load = Loading(pulses=[Pulse([0], 20.0, 600e-6, direction=(1.0, 0.0), shape="half-sine")],
                   static=[StaticLoad([0], (K * 2e-5, 0.0))], fixed=[201])
    sim = Simulation(a, law, load, dt=1e-6)
    sim.record_contacts([(k, k + 1) for k in range(10, 91, 5)], stride=1)
    sim.run(duration=2.5e-3)
    res = sim.result()
    from granwave.analysis import waves
    dist, arr = [], []
    for k in range(10, 91, 5):
        dist.append(k * (D - 2e-5))
        # the half-peak point of the rising front (the flat top ripples)
        arr.append(waves.arrival_time(res.contact_time, res.history(k, k + 1) - K * 2e-5, fraction=0.5))
    assert waves.wave_speed(dist, arr).speed == pytest.approx((D - 2e-5) * np.sqrt(K / m), rel=0.01)


def hcp_impact(dt, friction=None, cn=0.0, steps_time=300e-6, kt=1.0):
    a = asm.hcp(5, 6)
    law = ContactLaw(normal_stiffness=K, tangential_stiffness_ratio=kt, friction=friction, normal_damping=cn)
    load = Loading(pulses=[Pulse(a.tags["charge"], 200.0, 60e-6, direction=(0.3, -1.0))],
                   walls=[Wall((-0.2, -0.12), (0.2, -0.12))])
    sim = Simulation(a, law, load, dt=dt)
    sim.record_energy(stride=1)
    sim.run(duration=steps_time)
    return sim.result()


def energy_residual(res):
    e = res.energy
    total = e["kinetic"] + e["elastic"] + e["local_damping"] + e["friction"] + e["global_damping"]
    return np.max(np.abs(total - e["work_of_loads"])) / e["work_of_loads"].max()


def test_energy_is_conserved_without_damping_and_converges_with_dt():
    r1 = energy_residual(hcp_impact(1e-6))
    r2 = energy_residual(hcp_impact(0.5e-6))
    assert r1 < 0.02
    assert r2 < 0.6 * r1


def test_energy_budget_closes_with_damping_and_friction():
    res = hcp_impact(0.5e-6, friction=0.2, cn=32.0)
    e = res.energy
    assert e["local_damping"][-1] > 0.05 * e["work_of_loads"][-1]
    assert energy_residual(res) < 0.02


def test_momentum_is_conserved_in_a_free_assembly():
    """Two rows of touching disks, radii alternating R and 0.6 R: a torque arm taken from the wrong disk of a
    pair breaks the angular momentum (with equal radii it would not show)."""
    rng = np.random.default_rng(3)
    r = np.tile([D / 2, 0.3 * D], 6)
    x = np.concatenate([[0.0], np.cumsum(r[:-1] + r[1:])])
    a = asm.Assembly.from_arrays(np.concatenate([np.stack([x, 0 * x], 1), np.stack([x + r[0], D + 0 * x], 1)]),
                                 np.concatenate([r, r[::-1]]))
    law = ContactLaw(normal_stiffness=K, friction=0.3, normal_damping=20.0, tangential_damping=5.0)
    sim = Simulation(a, law, dt=1e-6)
    v0 = rng.normal(0, 0.5, size=(a.n, 2))
    sim.set_velocity(a.ids, v0, spin=rng.normal(0, 20.0, size=a.n))
    sim.record_disks(stride=50)
    sim.run(steps=1000)
    res = sim.result()
    m = a.masses()[a.index_of(res.disk_ids)]
    p = (m[None, :, None] * res.disk_velocity).sum(axis=1)
    assert np.abs(p - p[0]).max() < 1e-10 * np.abs(m[:, None] * v0).sum()
    inertia = 0.5 * m * a.radii[a.index_of(res.disk_ids)] ** 2
    x, v = res.disk_position, res.disk_velocity
    L = (m * (x[..., 0] * v[..., 1] - x[..., 1] * v[..., 0])).sum(axis=1) + (inertia * res.disk_omega).sum(axis=1)
    assert np.abs(L - L[0]).max() < 1e-3 * np.abs(inertia * 20.0).sum()


def test_disk_sliding_at_the_coulomb_limit_then_rolling():
    """A disk launched along a floor: slides with deceleration mu g, then rolls at 2/3 of its speed."""
    mu, g, v0 = 0.3, 9.81, 1.0
    r = D / 2
    a = asm.Assembly.from_arrays([(0.0, r - 1e-9)], r)
    m = a.masses()[0]
    sink = m * g / K
    a.positions[0, 1] = r - sink
    law = ContactLaw(normal_stiffness=K, friction=mu, normal_damping=0.5 * 2 * np.sqrt(K * m))
    sim = Simulation(a, law, Loading(walls=[Wall((-1.0, 0.0), (1.0, 0.0))], gravity=(0.0, -g)), dt=2e-6)
    sim.set_velocity([0], (v0, 0.0))
    sim.record_disks(stride=10)
    t_roll = v0 / (3 * mu * g)
    sim.run(duration=1.5 * t_roll)
    res = sim.result()
    vx = res.disk_velocity[:, 0, 0]
    t = res.disk_time
    early = (t > 0.1 * t_roll) & (t < 0.8 * t_roll)
    decel = -np.polyfit(t[early], vx[early], 1)[0]
    assert decel == pytest.approx(mu * g, rel=0.02)
    assert vx[-1] == pytest.approx(2 * v0 / 3, rel=0.01)
    assert -res.disk_omega[-1, 0] * r == pytest.approx(vx[-1], rel=0.01)  # rolling without slip


def test_wall_impact_peak_load_is_v_sqrt_km_and_reaches_the_outputs(tmp_path):
    """A disk hitting a rigid floor at v: peak wall load v*sqrt(K m) a quarter period sqrt(m/K)*pi/2 after touch.

    The wall contact's peak is kept when it leaves the neighbour list and is written to results.nc
    and summary.json.
    """
    import json

    from granwave.dem import kernels as Kn
    from granwave.io.results import load, write_outputs

    gap, v = 1e-4, 0.5
    a = asm.Assembly.from_arrays([(0.0, D / 2 + gap)], D / 2, materials=[HOMALITE_100])
    floor = Wall((-D, 0.0), (D, 0.0), material="steel")
    sim = Simulation(a, ContactLaw(normal_stiffness=K, friction=None), Loading(walls=[floor]), dt=2e-7)
    sim.set_velocity([0], (0.0, -v))
    kw = sim.pair_params[sim.material[0], sim.wall_mat[0], Kn.P_KN]
    m = sim.mass[0]
    quarter = 0.5 * np.pi * np.sqrt(m / kw)
    sim.run(duration=gap / v + 4 * quarter + 3 * D / v)      # bounce well clear of the floor's skin
    assert sim.vel[0, 1] == pytest.approx(v, rel=1e-3)         # elastic rebound
    assert sim.wall_state[0].size == 0                         # the contact has left the list
    pairs, vals = sim.wall_peaks()
    assert pairs.tolist() == [[0, 0]]
    assert vals[0, 0] == pytest.approx(v * np.sqrt(kw * m), rel=2e-3)
    assert vals[0, 1] == pytest.approx(gap / v + quarter, rel=2e-3)
    write_outputs(sim.result(), tmp_path)
    back = load(tmp_path)
    assert back.wall_peak_pairs.tolist() == [[0, 0]] and back.wall_peak_normal[0] == vals[0, 0]
    walls = json.loads((tmp_path / "summary.json").read_text())["wall_contacts"]
    assert walls == [{"disk": 0, "wall": 0, "peak_normal_force_N": vals[0, 0], "time_of_peak_s": vals[0, 1]}]


def test_steady_sliding_dissipates_the_coulomb_force_times_the_slip():
    """A contact sliding at a steady rate (its spring already at the Coulomb limit) loses mu F_n |v_t| dt a
    step to friction, exactly: the spring keeps its energy and the force never left the limit."""
    from granwave.dem import kernels as K

    law = (K.NORMAL_HOOKE, K.DAMPING_VELOCITY, K.TANGENTIAL_LINEAR)
    kn, kt, mu, dt, ov = 6.4e6, 6.4e6, 0.5, 2e-6, 1e-5
    fn = kn * ov
    for vt in (0.3, -0.3, 2.0):
        f_old = np.sign(vt) * mu * fn
        out = K._contact(law, ov, 0.0, vt, 6e-3, 2e-3, kn, kt, 0.0, 0.0, mu, 0.0, 0.0, 0.0, dt, f_old)
        fn_got, ft, spring, _, dfric = out
        assert fn_got == pytest.approx(fn) and spring == pytest.approx(f_old) and ft == pytest.approx(f_old)
        assert dfric == pytest.approx(mu * fn * abs(vt) * dt, rel=1e-12)

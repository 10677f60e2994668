"""Engine behaviour: determinism, input checks, recorders, checkpoints."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, UnstableTimeStep, Wall, set_threads
from granwave.dem.threads import available
from granwave.materials import HOMALITE_100, STEEL

LAW = ContactLaw(normal_stiffness=6.4e6, normal_damping=32.0, friction=0.4)


def pulse_run(a, threads=1, steps=150):
    set_threads(threads)
    try:
        floor = float((a.positions[:, 1] - a.radii).min())        # touching the bottom row
        load = Loading(pulses=[Pulse(a.tags.get("charge", [0]), 800.0, 60e-6, direction=(0.2, -1.0))],
                       walls=[Wall((-0.3, floor), (0.3, floor))])
        sim = Simulation(a, LAW, load, dt=2e-6)
        sim.record_contacts(stride=5)
        sim.record_disks(stride=5)
        sim.run(steps=steps)
        return sim.result()
    finally:
        set_threads(1)


@pytest.mark.skipif(available() < 2, reason="one thread allowed (NUMBA_NUM_THREADS=1): nothing to compare")
def test_results_do_not_depend_on_threads():
    a = asm.hcp(12, 13)
    r1 = pulse_run(a, threads=1)
    r2 = pulse_run(a, threads=2)
    assert np.array_equal(r1.peak_pairs, r2.peak_pairs)
    assert np.array_equal(r1.peak_normal, r2.peak_normal)          # bit for bit
    assert np.array_equal(r1.disk_position, r2.disk_position)


def test_results_do_not_depend_on_disk_numbering():
    a = asm.hcp(8, 9)
    r1 = pulse_run(a)
    rng = np.random.default_rng(0)
    perm = rng.permutation(a.n)
    new_ids = rng.permutation(np.arange(1000, 1000 + a.n))
    b = asm.Assembly.from_arrays(a.positions[perm], a.radii[perm], ids=new_ids)
    charge = a.tags["charge"][0]
    b.tags["charge"] = [int(new_ids[np.nonzero(perm == charge)[0][0]])]
    r2 = pulse_run(b)
    # map b's ids back to a's
    back = {int(new_ids[k]): int(a.ids[perm[k]]) for k in range(a.n)}
    peaks2 = {tuple(sorted((back[int(x)], back[int(y)]))): f for (x, y), f in zip(r2.peak_pairs, r2.peak_normal)}
    peaks1 = {tuple(map(int, p)): f for p, f in zip(r1.peak_pairs, r1.peak_normal)}
    assert peaks1.keys() == peaks2.keys()
    assert max(abs(peaks1[k] - peaks2[k]) for k in peaks1) < 1e-9 * max(peaks1.values())


def test_unstable_time_step_is_refused_with_the_critical_value():
    a = asm.hcp(4, 5)
    sim = Simulation(a, LAW, dt=1e-7)
    crit = sim.dt_critical
    with pytest.raises(UnstableTimeStep, match=f"{crit:.4g}"):
        Simulation(a, LAW, dt=1.5 * crit)
    # and the estimate is a real bound: just under it, a dense packing stays bounded
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6), Loading(pulses=[Pulse([2], 50.0)]), dt=0.95 * crit)
    sim.record_energy(stride=10)
    sim.run(steps=400)
    e = sim.result().energy
    assert np.all(np.isfinite(e["kinetic"])) and e["kinetic"].max() < 10 * e["work_of_loads"].max()


def test_critical_step_limits_an_overlong_step_in_practice():
    """Past the critical step leapfrog blows up: the estimate must be below that point."""
    a = asm.chain(2)
    m = a.masses()[0]
    k = 6.4e6
    sim = Simulation(a, ContactLaw(normal_stiffness=k, tangential_stiffness_ratio=0, friction=None), dt=1e-7)
    omega = np.sqrt(2 * k / m)        # two free disks: the only mode
    assert sim.dt_critical <= 2 / omega * (1 + 1e-12)


def test_steel_inclusion_gets_heavier_disk_and_its_own_contact():
    a = asm.hcp(5, 5)
    a.materials.append(STEEL)
    a.material[7] = 1
    sim = Simulation(a, LAW)
    assert sim.mass[sim.rank[7]] == pytest.approx(a.masses()[0] * STEEL.density / HOMALITE_100.density)


def test_csv_assembly_keeps_ids(tmp_path):
    p = tmp_path / "disks.csv"
    p.write_text("id,x_m,y_m,radius_m,material\n17,0,0,0.0127,homalite100\n42,0.0254,0,0.0127,steel\n"
                 "5,0.0508,0,0.0127,homalite100\n")
    a = asm.Assembly.from_csv(p)
    assert list(a.ids) == [17, 42, 5]
    assert a.materials[a.material[1]].name == "steel"
    sim = Simulation(a, LAW, Loading(pulses=[Pulse([17], 100.0, direction=(1.0, 0.0))]), dt=2e-6)
    sim.run(steps=100)
    pairs = {tuple(p) for p in sim.result().peak_pairs}
    assert pairs == {(17, 42), (5, 42)}


@pytest.mark.parametrize("text, field", [
    ("id,x_m,y_m\n1,0,0\n", "radius_m"),
    ("id,x_m,y_m,radius_m\n1,0,zero,0.01\n", "line 2"),
    ("id,x_m,y_m,radius_m\n1,0,0,-0.01\n", "radius"),
    ("id,x_m,y_m,radius_m,material\n1,0,0,0.01,cheese\n", "cheese"),
])
def test_csv_errors_name_the_problem(tmp_path, text, field):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    with pytest.raises(ValueError, match=field):
        asm.Assembly.from_csv(p)


def test_unknown_disk_in_a_load_is_reported():
    a = asm.chain(3)
    with pytest.raises(ValueError, match="disk id 99"):
        Simulation(a, LAW, Loading(pulses=[Pulse([99], 10.0)]))


def test_checkpoint_resume_equals_uninterrupted_run(tmp_path):
    a = asm.hcp(6, 7)

    def make():
        load = Loading(pulses=[Pulse(a.tags["charge"], 500.0)], walls=[Wall((-0.2, -0.14), (0.2, -0.14))])
        sim = Simulation(a, LAW, load, dt=2e-6)
        sim.record_contacts(stride=3)
        sim.record_energy(stride=3)
        return sim

    full = make().run(steps=120).result()
    part = make().run(steps=60)
    part.save_checkpoint(tmp_path / "c.npz")
    again = make()
    again.load_checkpoint(tmp_path / "c.npz")
    again.run(steps=60)
    res = again.result()
    assert np.array_equal(res.contact_normal, full.contact_normal)
    assert np.array_equal(res.peak_normal, full.peak_normal)
    assert np.allclose(res.energy["local_damping"], full.energy["local_damping"], rtol=1e-12)


def test_settle_prestress_reaches_static_equilibrium():
    """A square block squeezed by 250 N on its top row settles so every column carries 250 N per disk."""
    a = asm.square(4, 3)
    top = [int(i) for i in a.ids[a.positions[:, 1] > -1e-9]]
    bottom = [int(i) for i in a.ids[a.positions[:, 1] < a.positions[:, 1].min() + 1e-9]]
    from granwave.dem import StaticLoad
    load = Loading(static=[StaticLoad(top, (0.0, -250.0))], fixed=bottom)
    sim = Simulation(a, ContactLaw(normal_stiffness=6.4e6, friction=0.5), load, dt=2e-6)
    sim.settle(tolerance=1e-10)
    fn, _ = sim.contact_forces()
    vertical = np.abs(sim.pos[sim.cj, 0] - sim.pos[sim.ci, 0]) < 1e-3
    assert np.allclose(fn[vertical], 250.0, rtol=1e-3)
    assert np.allclose(fn[~vertical], 0.0, atol=1e-3)


def test_hertz_run_refuses_to_go_unstable_as_contacts_stiffen():
    """A step fine for the light start becomes unstable under a huge load: stop with the new critical value."""
    a = asm.chain(6)
    law = ContactLaw(kind="hertz", tangential_stiffness_ratio=0, friction=None)
    light = Simulation(a, law, Loading(pulses=[Pulse([0], 1.0, 2e-3)]))
    hard = Simulation(a, law, Loading(pulses=[Pulse([0], 1.0, 2e-3)]), dt=0.9 * light.dt_critical)
    hard.loading.pulses[0].peak = 2e6          # the load rises far beyond what the start assumed
    with pytest.raises(UnstableTimeStep, match="stiffened"):
        hard.run(steps=3000)
    assert np.all(np.isfinite(hard.pos))


@pytest.mark.parametrize("kind", ["linear", "hertz"])
@pytest.mark.parametrize("mixed", [False, True, "second"])
def test_vector_kernel_sums_the_scalar_contact_law(kind, mixed):
    """Each disk's force from the vectorised kernel equals the sum of the scalar law over its pairs.

    A squeezed, shaken HCP block of slightly uneven disks inside a held ring, with low friction
    and tangential dashpots, so the list holds closed, open and slipping pairs; with steel
    inclusions the mixed-material kernel runs; "second": every disk steel, the second material of the
    list, so the one-material kernel must read that material's constants.  The scalar path is the
    contact recorder's.
    """
    a = asm.hcp(10, 11)
    rng = np.random.default_rng(3)
    radii = a.radii * rng.uniform(0.9985, 1.0005, a.n)
    a = asm.Assembly.from_arrays(a.positions * (1 - 5e-4), radii, materials=[HOMALITE_100])
    if mixed == "second":
        a = asm.Assembly.from_arrays(a.positions, a.radii, materials=[HOMALITE_100, STEEL], material=1)
    elif mixed:
        a = asm.with_inclusions(a, a.ids[::7], STEEL)
    lo, hi = a.positions.min(axis=0), a.positions.max(axis=0)
    ring = a.ids[np.any((a.positions < lo + 0.01) | (a.positions > hi - 0.01), axis=1)]
    law = ContactLaw(kind=kind, normal_stiffness=6.4e6 if kind == "linear" else None, normal_damping=5.0,
                     tangential_damping=2.0, friction=0.05)
    sim = Simulation(a, law, Loading(fixed=ring.tolist()))
    inner = np.setdiff1d(a.ids, ring)
    sim.set_velocity(inner, rng.uniform(-0.3, 0.3, (inner.size, 2)), spin=rng.uniform(-30, 30, inner.size))
    sim.run(steps=40)
    fn, ft = sim.contact_forces()
    closed = fn > 0
    slipping = np.isclose(np.abs(ft), 0.05 * fn, rtol=1e-9) & closed
    assert closed.sum() > 50 and (~closed).sum() > 10 and slipping.sum() > 10
    d = sim.pos[sim.cj] - sim.pos[sim.ci]
    n = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    on_j = fn[:, None] * n + ft[:, None] * np.stack([n[:, 1], -n[:, 0]], 1)
    expect = np.zeros((a.n, 3))
    for col in range(2):
        np.add.at(expect[:, col], sim.cj, on_j[:, col])
        np.add.at(expect[:, col], sim.ci, -on_j[:, col])
    np.add.at(expect[:, 2], sim.cj, ft * sim.radius[sim.cj])
    np.add.at(expect[:, 2], sim.ci, ft * sim.radius[sim.ci])
    scale = np.abs(expect[:, :2]).max()
    assert np.abs(sim.force[:, :2] - expect[:, :2]).max() < 1e-9 * scale
    assert np.abs(sim.force[:, 2] - expect[:, 2]).max() < 1e-9 * scale * sim.radius.max()

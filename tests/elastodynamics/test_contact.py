"""Unilateral contact: impenetrability, Coulomb's cone, energy, mirror symmetry, the DEM's duration at the fitted K."""

import numpy as np
import pytest

from granwave.elastodynamics import bodies, boundaries, chain, contact, integrate, loads, model
from granwave.materials import HOMALITE_100 as H

D, THICK = 25.4e-3, 6.35e-3


def two_disks(mirror=False, size=3e-3, fine=0.5e-3):
    r = D / 2
    bs = [bodies.disk(f"disk{i}", (0.0, -i * D), r, H, THICK, size, fine, contacts=(np.pi / 2, -np.pi / 2),
                      mirror=mirror) for i in (0, 1)]
    return model.assemble(bs)


@pytest.fixture(scope="module")
def pair_run():
    return chain.run_chain(n=2, t_end=120e-6, size=3e-3, fine=0.5e-3, every=2)


def test_frictionless_run_conserves_energy_and_books_it(pair_run):
    e = pair_run.energy
    # the books balance to round-off: E = W_loads + W_contact - D
    assert e["total"][-1] == pytest.approx(e["work"][-1] + e["contact_work"][-1], rel=1e-9)
    # and the contact neither makes nor loses more than 0.1 % of the work done on the bodies
    assert abs(e["contact_work"]).max() < 1e-3 * e["work"][-1]
    f = pair_run.contact["disk0/disk1"]
    assert f["normal"].max() > 500 and f["normal"].min() >= 0 and np.all(f["tangential"] == 0)


def _pressed_surface(mu):
    """Two disks and a predicted step that drives disk0 50 um into disk1 and 15 um sideways."""
    m = two_disks()
    s = contact.surface(m, contact.Pair("disk0", "disk1", friction=mu, reach=3e-3))
    rng = np.random.default_rng(1)
    du = np.zeros(s.dofs.size)
    upper = np.arange(s.n_slave)
    du[2 * upper + 1] = -50e-6 + 1e-7 * rng.standard_normal(upper.size)
    du[2 * upper] = 15e-6
    x = m.p[:, s.nodes] + du.reshape(-1, 2).T
    minv = 1.0 / m.mass[s.dofs]
    return s, x, du, minv


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_correction_closes_every_gap_and_keeps_coulombs_cone(mu):
    s, x, du, minv = _pressed_surface(mu)
    assert contact.gaps(s, x).gap.min() < -40e-6
    st, corr = contact.correct(s, x, du, minv, 1e-7)
    after = contact.gaps(s, x + corr.reshape(-1, 2).T).gap
    # closed at the slave nodes, to the change of geometry over this (very large) step: second order in it
    assert after.min() > -(0.01 if mu else 1e-4) * 50e-6
    assert np.all(st.normal >= 0) and st.active.size >= 3
    assert np.all(np.abs(st.tangential) <= mu * st.normal * (1 + 1e-9) + 1e-12)
    if mu:
        # the imposed sideways slip is far larger than any stick can hold: every node slides at the cone
        assert np.abs(st.tangential) == pytest.approx(mu * st.normal, rel=1e-6)


def test_mirror_half_model_gives_the_full_models_contact_force():
    out = []
    for mirror in (False, True):
        m = two_disks(mirror=mirror)
        mir = [("disk0", "mirror"), ("disk1", "mirror")] if mirror else []
        sup = boundaries.supports(m, mirror=mir)
        force = 1000.0 / (2 if mirror else 1)
        ld = loads.edge_patch(m, "disk0", (0, D / 2), 2e-3, force, loads.Pulse("triangular", 60e-6))
        run = integrate.march(m, sup, [ld], 80e-6, [contact.Pair("disk0", "disk1", reach=3e-3)], every=4)
        c = run.contact["disk0/disk1"]
        out.append((c["normal"] * (2 if mirror else 1), run))
    full = out[0][0]
    half = np.interp(out[0][1].time, out[1][1].time, out[1][0])      # the half model's critical step differs
    assert full.max() > 500
    assert np.max(np.abs(full - half)) < 0.05 * full.max()    # the two meshes differ: 3 % at 0.5 mm


def test_two_disk_contact_duration_matches_the_dem_at_the_fitted_stiffness(pair_run):
    from granwave import assembly as asm
    from granwave.dem import ContactLaw, Loading, Pulse, Simulation

    f = pair_run.contact["disk0/disk1"]["normal"]
    fit = chain.fit_linear(pair_run.time, f, chain.approach(pair_run, "disk0", "disk1"))
    law = ContactLaw(kind="linear", normal_stiffness=fit.stiffness, normal_damping=max(fit.damping, 0.0),
                     tangential_stiffness_ratio=0.0)
    sim = Simulation(asm.lattices.chain(2), law, Loading(pulses=[Pulse([0], 1000.0, 60e-6, direction=(0.0, -1.0))]),
                     dt=0.2e-6)
    sim.record_contacts(stride=1)
    sim.run(duration=120e-6)
    res = sim.result()
    dem = chain.contact_duration(res.contact_time, res.contact_normal[:, 0])
    fe = chain.contact_duration(pair_run.time, f)
    assert dem == pytest.approx(fe, rel=0.15)

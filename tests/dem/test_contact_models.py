"""The contact sub-models against their closed forms, and against LAMMPS through export-lammps, per contact."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import beta

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Simulation, StaticLoad, UnstableTimeStep, hertz_collision_time
from granwave.dem import contact_models as CM
from granwave.errors import GranwaveError
from granwave.materials import HOMALITE_100

D = 25.4e-3
R = D / 2
M = asm.Assembly.from_arrays([(0.0, 0.0)], R, materials=[HOMALITE_100]).masses()[0]
MSTAR = M / 2                                  # two equal free disks
ESTAR = CM.effective_modulus(HOMALITE_100, HOMALITE_100)
RSTAR = R / 2


def law(**kw):
    """Head-on, frictionless, no tangential spring: the normal and damping models alone."""
    return ContactLaw(tangential_stiffness_ratio=0.0, friction=None, **kw)


def restitution(contact, v, steps_per_contact=4000):
    """(e, contact duration) of two free Homalite disks meeting head-on at relative speed v."""
    a = asm.Assembly.from_arrays([(0.0, 0.0), (D, 0.0)], R, materials=[HOMALITE_100])
    estar = contact.normal_model.modulus(HOMALITE_100, HOMALITE_100)
    tc = hertz_collision_time(M, M, R, R, estar, v) if contact.normal_model.stiffens else np.pi * np.sqrt(
        MSTAR / contact.normal_stiffness)
    dt = tc / steps_per_contact
    sim = Simulation(a, contact, dt=dt)
    sim.set_velocity([0, 1], [(v / 2, 0.0), (-v / 2, 0.0)])
    sim.record_contacts(stride=1)
    sim.run(steps=int(1.6 * steps_per_contact))
    res = sim.result()
    fn = res.contact_normal[:, 0]
    on = np.nonzero(fn > 0)[0]
    assert on[-1] < fn.size - 10, "the disks are still in contact at the end of the run"
    vel, _ = sim.full_step_velocities()
    return (vel[1, 0] - vel[0, 0]) / v, (on[-1] - on[0] + 1) * dt


def tsuji_ode(e, v=1.0):
    """e of Tsuji's equation m x'' + sqrt(2) alpha(e) sqrt(m k) x^(1/4) x' + k x^(3/2) = 0 (Hertz, m = k = 1,
    no tension), solved by scipy: the closed form the kernel must give back."""
    c = np.sqrt(2.0) * CM.tsuji_alpha(e)

    def rhs(t, y):
        x, u = y
        return [u, -max(max(x, 0.0) ** 1.5 + c * max(x, 0.0) ** 0.25 * u, 0.0)]
    out = lambda t, y: y[0]
    out.terminal, out.direction = True, -1
    s = solve_ivp(rhs, [0, 50], [0.0, v], events=out, rtol=1e-11, atol=1e-13, max_step=0.005)
    return -s.y_events[0][0][1] / v


# ----------------------------------------------------------------- damping: e against impact speed
@pytest.mark.parametrize("e", [0.5, 0.8])
def test_tsuji_restitution_is_the_same_at_every_impact_speed_and_is_tsujis(e):
    speeds = [0.05, 0.5, 5.0]
    got = [restitution(law(kind="hertz", damping="tsuji", damping_coefficient=e), v)[0] for v in speeds]
    assert np.ptp(got) < 2e-3 * np.mean(got)              # constant over two decades of speed
    assert got == pytest.approx([tsuji_ode(e)] * 3, rel=2e-3)
    assert abs(np.mean(got) - e) < 0.06                      # Tsuji's e (no tension at the end raises it a little)


def test_tsuji_on_a_linear_spring_is_a_constant_dashpot_ratio():
    """hooke + tsuji: C = c sqrt(m* k), a linear oscillator with damping ratio c/2: e is the same at every speed
    and matches the spring-dashpot closed form (no tension)."""
    contact = law(normal_stiffness=6.4e6, damping="tsuji", damping_coefficient=0.7)
    got = [restitution(contact, v)[0] for v in (0.05, 5.0)]
    zeta = np.sqrt(2.0) * CM.tsuji_alpha(0.7) / 2
    w = np.sqrt(1 - zeta ** 2)
    # x'' + 2 zeta x' + x = 0 from x = 0, x' = 1: the force x + 2 zeta x' first reaches zero at t_end
    t_end = (np.pi - np.arctan2(2 * zeta * w, 1 - 2 * zeta ** 2)) / w
    x = np.exp(-zeta * t_end) * np.sin(w * t_end) / w
    u = np.exp(-zeta * t_end) * (np.cos(w * t_end) - zeta / w * np.sin(w * t_end))
    assert abs(x + 2 * zeta * u) < 1e-12
    assert got[0] == pytest.approx(got[1], rel=1e-3)
    assert got[0] == pytest.approx(-u, rel=2e-3)


def viscoelastic_first_order(c, v):
    """1 - e to first order in c for C = c m* sqrt(R* x) on Hertz: the energy c m* sqrt(R*) x^(1/2) x'^2
    integrated over the elastic collision, x_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)."""
    xmax = (15 * MSTAR * v ** 2 / (16 * ESTAR * np.sqrt(RSTAR))) ** 0.4
    return 2 * c * np.sqrt(RSTAR) * xmax ** 1.5 / v * 0.4 * beta(0.6, 1.5)


def mass_velocity_first_order(c, v):
    """1 - e to first order in c for C = c m* on Hertz."""
    xmax = (15 * MSTAR * v ** 2 / (16 * ESTAR * np.sqrt(RSTAR))) ** 0.4
    return 2 * c * xmax / v * 0.4 * beta(0.4, 1.5)


@pytest.mark.parametrize("damping, c, first_order, exponent", [
    ("viscoelastic", 3e4, viscoelastic_first_order, 0.2),      # Brilliantov et al.: 1 - e ~ v^(1/5)
    ("mass_velocity", 300.0, mass_velocity_first_order, -0.2)])  # a constant dashpot on Hertz: 1 - e ~ v^(-1/5)
def test_speed_dependence_of_restitution_on_hertz(damping, c, first_order, exponent):
    speeds = np.array([0.05, 5.0])
    loss = np.array([1 - restitution(law(kind="hertz", damping=damping, damping_coefficient=c), v)[0]
                     for v in speeds])
    assert loss == pytest.approx(first_order(c, speeds), rel=0.04)
    assert np.log(loss[1] / loss[0]) / np.log(100.0) == pytest.approx(exponent, abs=0.01)


def test_mass_velocity_on_a_linear_spring_does_not_depend_on_speed():
    contact = law(normal_stiffness=6.4e6, damping="mass_velocity", damping_coefficient=2000.0)
    got = [restitution(contact, v)[0] for v in (0.05, 5.0)]
    assert got[0] == pytest.approx(got[1], rel=1e-6)
    # the same dashpot as velocity damping with C = c m*
    same = restitution(law(normal_stiffness=6.4e6, normal_damping=2000.0 * MSTAR), 0.05)[0]
    assert got[0] == pytest.approx(same, rel=1e-9)


# ----------------------------------------------------------------- hertz/material
def test_hertz_material_collision_time_is_johnsons():
    """t = 2.868 (m*^2 / (R* E*^2 v))^(1/5) with E* = E / (2 (1 - nu^2)) of the law's E and nu, not Homalite's."""
    e_mod, nu = 1.2e9, 0.25
    contact = law(normal="hertz/material", youngs_modulus=e_mod, poisson_ratio=nu)
    estar = e_mod / (2 * (1 - nu ** 2))
    for v in (0.1, 3.0):
        e, t = restitution(contact, v)
        assert t == pytest.approx(hertz_collision_time(M, M, R, R, estar, v), rel=2e-3)
        assert e == pytest.approx(1.0, abs=1e-4)


def test_hertz_material_mindlin_uses_the_laws_shear_modulus():
    """k_t = 8 G* a with G* = E / (4 (2 - nu)(1 + nu)), LAMMPS's mix_stiffnessG of the law's E and nu."""
    e_mod, nu = 1.2e9, 0.25
    contact = ContactLaw(normal="hertz/material", youngs_modulus=e_mod, poisson_ratio=nu, friction=None)
    sim = Simulation(asm.Assembly.from_arrays([(0.0, 0.0), (D - 2e-6, 0.0)], R, materials=[HOMALITE_100]),
                     contact, Loading(fixed=[0]), dt=1e-8)
    sim.set_velocity([1], [0.0, 0.01])
    sim.run(steps=1)
    _, ft = sim.contact_forces()
    gstar = e_mod / (4 * (2 - nu) * (1 + nu))
    assert abs(ft[0]) == pytest.approx(8 * gstar * np.sqrt(RSTAR * 2e-6) * 0.01 * 1e-8, rel=2e-3)


# ----------------------------------------------------------------- energy and the critical step
@pytest.mark.parametrize("normal", ["hooke", "hertz", "hertz/material"])
def test_undamped_contacts_conserve_energy(normal):
    """A shaken, pushed hexagonal block without dashpots or tangential springs: kinetic + elastic - work of the
    load stays what it was, for every normal model (each computes its own energy)."""
    pos = [((c + 0.5 * (r % 2)) * D * (1 - 1e-4), r * D * (1 - 1e-4) * np.sqrt(3) / 2)
           for r in range(4) for c in range(4)]
    a = asm.Assembly.from_arrays(np.array(pos), R, materials=[HOMALITE_100])
    extra = {"youngs_modulus": 2e9, "poisson_ratio": 0.3} if normal == "hertz/material" else {}
    contact = law(normal=normal, normal_stiffness=6.4e6, **extra)
    sim = Simulation(a, contact, Loading(static=[StaticLoad([0], (1.0, 2.0))]), dt=None, safety=0.1)
    sim.set_velocity(a.ids, np.random.default_rng(3).uniform(-0.3, 0.3, (a.n, 2)))
    sim.record_energy(stride=10)
    sim.run(steps=3000)
    e = sim.result().energy
    total = e["kinetic"] + e["elastic"] - e["work_of_loads"]
    assert e["elastic"].max() > 0.05 * e["kinetic"][0]             # the contacts did work
    assert np.abs(total - total[0]).max() < 2e-3 * e["kinetic"][0]


PRESSED = 200.0      # N pressing two free disks together


def pressed_pair(contact, factor):
    """Two free disks pressed together by equal and opposite loads, shaken, run at ``factor`` times the
    engine's critical step; returns (dt_critical, largest speed at the end / at the start)."""
    a = asm.Assembly.from_arrays([(0.0, 0.0), (D, 0.0)], R, materials=[HOMALITE_100])
    load = Loading(static=[StaticLoad([0], (PRESSED, 0.0)), StaticLoad([1], (-PRESSED, 0.0))])
    sim = Simulation(a, contact, load, dt=1e-9)
    # start at the loaded overlap, so the contact's stiffness is the one the estimate takes
    ov = float(contact.normal_model.overlap_at(sim.pair_params, RSTAR, PRESSED)[0, 0])
    sim.pos[1, 0] = sim.pos[0, 0] + D - ov
    sim.set_velocity([0, 1], [(0.01, 0.0), (-0.01, 0.0)])
    crit = sim.critical_time_step()
    sim.dt = factor * crit           # past the refusals on purpose: what they guard against
    sim._check_running_dt = lambda: None
    sim._first = True
    v0 = np.abs(sim.vel).max()
    try:
        sim.run(steps=400)
        grew = np.abs(sim.vel).max() / v0
    except (ValueError, FloatingPointError):        # overflow or the running Hertz check: it blew up
        grew = np.inf
    return crit, grew


LAWS = {
    "hooke+velocity": dict(normal_stiffness=6.4e6, normal_damping=60.0),
    "hooke+mass_velocity": dict(normal_stiffness=6.4e6, damping="mass_velocity", damping_coefficient=1e4),
    "hooke+tsuji": dict(normal_stiffness=6.4e6, damping="tsuji", damping_coefficient=0.3),
    "hertz+viscoelastic": dict(kind="hertz", damping="viscoelastic", damping_coefficient=3e6),
    "hertz+tsuji": dict(kind="hertz", damping="tsuji", damping_coefficient=0.3),
    "hertz/material": dict(normal="hertz/material", youngs_modulus=2e9, poisson_ratio=0.3),
}


@pytest.mark.parametrize("name", list(LAWS))
def test_critical_step_bounds_stability(name):
    """Below the estimate the motion stays bounded; a little above it the engine refuses the step, and well
    above it the motion blows up (the estimate is not a mere safe guess)."""
    contact = law(**LAWS[name])
    crit, grew = pressed_pair(contact, 0.98)
    assert grew < 10.0          # near its limit the leapfrog's half-step speeds swing wider, but stay bounded
    a = asm.Assembly.from_arrays([(0.0, 0.0), (D, 0.0)], R, materials=[HOMALITE_100])
    load = Loading(static=[StaticLoad([0], (PRESSED, 0.0)), StaticLoad([1], (-PRESSED, 0.0))])
    with pytest.raises(UnstableTimeStep):
        Simulation(a, contact, load, dt=1.01 * Simulation(a, contact, load).dt_critical)
    assert pressed_pair(contact, 1.6)[1] > 1e3


# ----------------------------------------------------------------- the house
def test_a_law_is_frozen_and_refuses_what_its_models_do_not_take():
    c = ContactLaw()
    with pytest.raises(AttributeError):
        c.friction = 0.2
    assert ContactLaw(kind="hertz").law_code == (CM.Hertz.code, CM.Velocity.code, CM.Mindlin.code)
    assert ContactLaw(normal="hertz/material", youngs_modulus=1e9, poisson_ratio=0.3).name == \
        "hertz/material+velocity+mindlin"
    for kw, field in [(dict(damping="tsuji"), "contact.damping_coefficient"),
                      (dict(damping="tsuji", damping_coefficient=1.5), "contact.damping_coefficient"),
                      (dict(damping="tsuji", damping_coefficient=0.5, normal_damping=3.0), "contact.normal_damping"),
                      (dict(damping="velocity", damping_coefficient=0.5), "contact.damping_coefficient"),
                      (dict(damping="coulomb"), "contact.damping"),
                      (dict(normal="hertz/material"), "contact.youngs_modulus"),
                      (dict(normal="hertz/material", youngs_modulus=1e9, poisson_ratio=0.7), "contact.poisson_ratio"),
                      (dict(youngs_modulus=1e9), "contact.youngs_modulus"),
                      (dict(damping="viscoelastic", damping_coefficient=float("nan")), "contact.damping_coefficient")]:
        with pytest.raises(GranwaveError) as exc:
            ContactLaw(**kw)
        assert exc.value.field == field and "\n" not in str(exc.value) and field in str(exc.value)


# ----------------------------------------------------------------- against LAMMPS, per contact
@pytest.mark.parametrize("law_name, edit, dt", [
    ("hertz", 'damping = "tsuji"\ndamping_coefficient = 0.5', "0.5 us"),
    ("hertz", 'damping = "viscoelastic"\ndamping_coefficient = "1.5e7 1/(m*s)"', "0.25 us"),
    ("linear", 'damping = "mass_velocity"\ndamping_coefficient = "1.6e4 1/s"', "0.25 us"),
    ("linear", 'damping = "tsuji"\ndamping_coefficient = 0.6', "0.25 us"),
    ("hertz", 'normal = "hertz/material"\nyoungs_modulus = "2 GPa"\npoisson_ratio = 0.3\n'
              'normal_damping = "20 N*s/m"', "0.5 us")])
def test_each_new_law_matches_lammps_per_contact(tmp_path, law_name, edit, dt):
    """The block of test_lammps (frame walls: the disks' m* at walls too) through export-lammps, run by the
    PyPI lammps package, against granwave's own run: the motion, and every contact's peak force and time.

    LAMMPS's compute pair/local re-evaluates a dashpot with the full-step velocity, granwave reports the force
    the step applied (half-step velocity): peaks of strongly damped contacts differ by O(C dt / m*) while the
    motion agrees to rounding; the dashpots here are of the size test_lammps uses."""
    from test_lammps import _granwave, _lammps, _peak_differences, _run_deck, app, block
    from typer.testing import CliRunner

    from granwave.io.results import load as load_results
    _lammps()
    text = block(law_name, dt=dt).replace('normal_damping = "0 N*s/m"', edit)
    if "mass_velocity" in edit:       # held disks: LAMMPS's fix freeze gives m* = the free disk's mass, as granwave
        text = text.replace("[supports]\n", "[supports]\nfixed = [0, 4]\n")
    (tmp_path / "s.toml").write_text(text)
    r = CliRunner().invoke(app, ["export-lammps", str(tmp_path / "s.toml"), "--out", str(tmp_path / "deck")])
    assert r.exit_code == 0, r.output
    deck = (tmp_path / "deck" / "in.granwave").read_text()
    assert "pair_style granular" in deck
    _run_deck(tmp_path / "deck")
    r = CliRunner().invoke(app, ["import-lammps", str(tmp_path / "deck"), "--out", str(tmp_path / "lmp")])
    assert r.exit_code == 0, r.output
    theirs = load_results(tmp_path / "lmp")
    ours = _granwave(tmp_path / "s.toml")
    np.testing.assert_allclose(theirs.disk_position[-1], ours.disk_position[-1], rtol=0, atol=1e-15)
    d = _peak_differences(ours, theirs)
    assert len(d) >= 18
    assert np.abs(d[:, 0]).max() < 5e-3 and np.abs(d[:, 1]).max() < 1e-6

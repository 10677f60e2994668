"""`granwave bench`: the LAMMPS peer runs the same problem as granwave, for both contact laws."""

import importlib

import numpy as np
import pytest

from granwave.assembly.core import Assembly
from granwave.dem import benchmark as B
from granwave.dem.contact import ContactLaw
from granwave.dem.simulation import Simulation
from granwave.materials import HOMALITE_100


def _style_numbers(law):
    words = B.lammps_pair_style(law).split()
    return [float(w) for w in words[2:7]]


def _pair_forces(law, overlap, vn=0.0):
    """granwave's normal force on two bench disks at ``overlap``, closing at ``vn``."""
    r = B.DIAMETER / 2
    asm = Assembly.from_arrays([[0.0, 0.0], [2 * r - overlap, 0.0]], r, thickness=B.THICKNESS,
                               materials=[HOMALITE_100])
    contact = (ContactLaw(normal_stiffness=B.KN, friction=B.MU, normal_damping=B.CN) if law == "linear"
               else ContactLaw(kind="hertz", friction=B.MU))
    sim = Simulation(asm, contact, dt=1e-7)
    sim.set_velocity([asm.ids[0]], [[vn, 0.0]])
    return float(sim.contact_forces()[0][0])


def test_lammps_hertz_constants_give_granwaves_force():
    """gran/hertz/history: F = K_n d sqrt(R* d); the deck's K_n must reproduce granwave's Hertz force."""
    kn, kt, gn, gt, mu = _style_numbers("hertz")
    rstar = B.DIAMETER / 4
    for overlap in (1e-7, 1e-6, 1e-5):
        assert _pair_forces("hertz", overlap) == pytest.approx(kn * overlap * np.sqrt(rstar * overlap), rel=1e-6)
    # Mindlin: LAMMPS's tangential stiffness is K_t sqrt(R* d), granwave's 8 G* sqrt(R* d)
    g = HOMALITE_100.shear_modulus / (2 * (2 - HOMALITE_100.poisson_ratio))
    assert kt == pytest.approx(8 * g, rel=1e-12)
    assert (gn, gt, mu) == (0.0, 0.0, B.MU)


def test_lammps_hooke_damping_is_granwaves_dashpot():
    """gran/hooke/history damps with m_eff gamma_n; m_eff gamma_n must be granwave's C_n."""
    kn, kt, gn, gt, mu = _style_numbers("linear")
    m = HOMALITE_100.density * np.pi * (B.DIAMETER / 2) ** 2 * B.THICKNESS
    assert (kn, kt, mu) == (B.KN, B.KN, B.MU)
    assert m / 2 * gn == pytest.approx(B.CN, rel=1e-12)
    # the dashpot adds C_n v_n while closing (disk 0 moves towards disk 1 at v_n)
    assert _pair_forces("linear", 1e-6) == pytest.approx(kn * 1e-6, rel=1e-6)
    assert _pair_forces("linear", 1e-6, vn=0.01) - kn * 1e-6 == pytest.approx(B.CN * 0.01, rel=1e-6)
    assert "limit_damping" in B.lammps_pair_style("linear")   # no tension, as granwave's Paper B law


def test_unknown_law_is_refused():
    with pytest.raises(ValueError, match="law 'hooke'"):
        B.build(100, "hooke")


@pytest.mark.parametrize("law, tol", [("linear", 1e-3), ("hertz", 1e-2)])
def test_lammps_runs_the_same_problem(law, tol):
    """After 200 steps of the shaken block, LAMMPS and granwave hold the same kinetic energy.

    The linear laws are the same law; Hertz-Mindlin differs in the tangential history
    (LAMMPS rescales a stored total displacement, granwave adds increments of k_t v_t dt).
    """
    try:
        B._preload_mpi()
        importlib.import_module("lammps")
    except (ImportError, OSError) as exc:
        pytest.skip(f"the PyPI 'lammps' package is not importable ({exc}); pip install 'granwave[bench]'")
    ours = B.run_granwave(2000, 200, 1, law)
    peer = B.run_lammps(2000, 200, law)
    assert ours["translational_ke_J"] == pytest.approx(peer["translational_ke_J"], rel=tol)

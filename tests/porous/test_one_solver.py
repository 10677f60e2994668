"""The plates through granwave.elastodynamics give what an independent run gives: scikit-fem assembled here on the
solid and the water separately, the charge integrated on its facets by a FacetBasis, and a plain leapfrog."""

import numpy as np
import pytest
from skfem import Basis, BilinearForm, ElementTriP1, ElementVector, FacetBasis, LinearForm, MeshTri, asm
from skfem.helpers import dot
from skfem.models.elasticity import linear_elasticity

from granwave.porous import geometry as G
from granwave.porous import mesh as M
from granwave.porous import solver as S


@BilinearForm
def mass(u, v, w):
    return dot(u, v)


def independent(pm, plate, charge, dt, steps, frame_steps, nodes, watch, peak_every):
    """Frames' element stresses, probe u_y every step and the watched elements' running peak fringe order."""
    mesh = MeshTri(pm.p, pm.t)
    e = ElementVector(ElementTriP1())
    E, nu = plate.material.youngs_modulus, plate.material.poisson_ratio
    mu = E / (2 * (1 + nu))
    lam = E * nu / (1 - nu ** 2)                            # plane stress
    K, Mm = 0, 0
    for on, la, m, rho in ((~pm.fluid, lam, mu, plate.material.density),
                           (pm.fluid, G.WATER_BULK_MODULUS, 0.0, G.WATER_DENSITY)):
        if on.any():
            b = Basis(mesh, e, elements=np.flatnonzero(on))
            K = K + asm(linear_elasticity(la, m), b)
            Mm = Mm + rho * asm(mass, b)
    basis = Basis(mesh, e)
    mass_d = np.asarray(Mm.sum(axis=1)).ravel()
    xd, yd = basis.nodal_dofs
    free = np.ones(basis.N, bool)
    free[xd[np.abs(mesh.p[0]) < 1e-9]] = False               # the mirror
    mid = mesh.p[:, mesh.facets].mean(axis=1)
    top = np.intersect1d(np.flatnonzero((np.abs(mid[1]) < 1e-9) & (np.abs(mid[0]) < charge.width / 2)),
                         mesh.boundary_facets())
    traction = charge.peak_force / (charge.width * plate.thickness)
    f0 = asm(LinearForm(lambda v, w: -traction * v[1]), FacetBasis(mesh, e, facets=top))
    lam_el = np.where(pm.fluid, G.WATER_BULK_MODULUS, lam)
    mu_el = np.where(pm.fluid, 0.0, mu)
    grads = Basis(mesh, ElementTriP1(), intorder=1)

    def stress(u):
        ux, uy = u[xd], u[yd]
        g = [sum(grads.basis[j][0].grad[:, :, 0] * f[mesh.t[j]] for j in range(3)) for f in (ux, uy)]
        exx, eyy, gxy = g[0][0], g[1][1], g[0][1] + g[1][0]
        return (lam_el * (exx + eyy) + 2 * mu_el * exx, lam_el * (exx + eyy) + 2 * mu_el * eyy, mu_el * gxy)

    u, v = np.zeros(basis.N), np.zeros(basis.N)
    minv = np.where(free, 1 / mass_d, 0.0)
    frames, probe, peak = [], np.zeros((steps + 1, len(nodes))), np.zeros(mesh.t.shape[1])
    for k in range(steps + 1):
        if k in frame_steps:
            frames.append(np.stack(stress(u)))
        if k % peak_every == 0:
            sx, sy, sxy = stress(u)
            n = plate.thickness * np.hypot(sx - sy, 2 * sxy) / plate.material.fringe_value
            peak[watch] = np.maximum(peak[watch], n[watch])
        probe[k] = u[yd[nodes]]
        t = k * dt
        amp = np.sin(np.pi * t / charge.duration) ** 2 if 0 < t < charge.duration else 0.0
        v += dt * minv * (amp * f0 - K @ u)
        u += dt * v
    return np.array(frames), probe, peak


@pytest.mark.parametrize("saturated", [False, True])
def test_plate_run_is_the_independent_run_to_round_off(saturated):
    plate = G.Plate(width=60e-3, height=60e-3, zone_top=8e-3, zone_width=40e-3, zone_depth=30e-3,
                    holes=G.HoleArray("A", 12.7e-3, 9.5e-3), saturated=saturated)
    pm = M.build(plate, 3e-3, rim_size=1.2e-3)             # finer on the column's rims than at the other holes
    model = S.assemble(pm, plate)
    charge = S.Charge()
    times = np.array([6e-6, 12e-6, 18e-6])
    nodes = [int(np.argmin(pm.p[0] ** 2 + (pm.p[1] + d) ** 2)) for d in (4e-3, 20e-3, 50e-3)]
    col = np.abs(pm.holes[:, 0]) < 1e-9
    near = np.min(np.hypot(*(pm.p[:, pm.t].mean(axis=1)[:, None, :] - pm.holes[col][:, :, None])), axis=0)
    watch = np.flatnonzero(near < 1.5 * pm.radius)                # elements round the column's holes
    r = S.run(model, charge, 20e-6, frame_times=times, probes=pm.p[:, nodes].T, watch=watch)
    steps = r.probe_time.size - 1
    frames, probe, peak = independent(pm, plate, charge, r.dt, steps, set(np.rint(times / r.dt).astype(int)),
                                      nodes, watch, max(1, int(0.5e-6 / r.dt)))
    assert steps > 50 and peak.max() > 1.0 and np.abs(probe).max() > 0
    for mine, theirs in ((np.stack(r.frame_stress), frames), (r.probe_u[:, :, 1], probe), (r.peak_order, peak)):
        assert np.abs(mine - theirs).max() < 1e-11 * np.abs(theirs).max()

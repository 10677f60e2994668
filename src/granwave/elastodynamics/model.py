"""Plane-stress assembly of several bodies: stiffness, lumped mass, strain operators, the critical step.

K and M are assembled by scikit-fem on each body's linear triangles (plane
stress: lambda* = 2 lambda mu / (lambda + 2 mu)), times the body's thickness,
so forces are in N and energies in J; M is lumped (row sums).  Elements of a
body may be filled with an acoustic ``Fluid`` instead (water in a plate's
holes): an elastic medium with bulk modulus K and no shear modulus in the
displacement formulation, sharing nodes with the solid round it, so the solid
feels the fluid's pressure and no shear.  The bodies'
nodes are stacked, body after body: node i of the model has dofs 2i (x) and
2i + 1 (y).  The central-difference step is stable for dt < 2 / omega_max,
omega_max^2 the largest eigenvalue of M^-1 K (contact constraints imposed by
Lagrange multipliers do not raise it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import eigsh
from skfem import Basis, BilinearForm, ElementTriP1, ElementVector, MeshTri, asm
from skfem.helpers import dot
from skfem.models.elasticity import lame_parameters, linear_elasticity

from granwave.elastodynamics.bodies import Body

SAFETY = 0.9        # dt = 0.9 dt_crit by default


@BilinearForm
def vector_mass(u, v, w):
    return dot(u, v)


def plane_stress_lame(youngs: float, poisson: float) -> tuple[float, float]:
    """(lambda*, mu) of plane stress: the 3D Lame pair with lambda* = 2 lambda mu / (lambda + 2 mu)."""
    lam, mu = lame_parameters(youngs, poisson)
    return 2 * lam * mu / (lam + 2 * mu), mu


def strain_operators(mesh: MeshTri) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(Dx, Dy): element x- and y-derivatives of a nodal field on linear triangles (constant per element)."""
    scalar = Basis(mesh, ElementTriP1(), intorder=1)
    nel, nn = mesh.t.shape[1], mesh.p.shape[1]
    rows = np.repeat(np.arange(nel), 3)
    grad = np.stack([scalar.basis[j][0].grad[:, :, 0] for j in range(3)], axis=2)   # (2, nel, 3)
    return tuple(sp.csr_matrix((grad[i].ravel(), (rows, mesh.t.T.ravel())), shape=(nel, nn)) for i in (0, 1))


def max_frequency(K: sp.spmatrix, mass: np.ndarray, free: np.ndarray) -> float:
    """omega_max: the largest eigenvalue of M^-1/2 K M^-1/2 on the free dofs (Lanczos, scipy eigsh), + 1 %."""
    f = np.flatnonzero(free)
    s = sp.diags(1.0 / np.sqrt(mass[f]))
    a = s @ K.tocsr()[f][:, f] @ s
    # a seeded start: ARPACK's own random start advances per call, so the step would depend on the call's history
    v0 = np.random.default_rng(0).standard_normal(a.shape[0])
    lam = eigsh(a, k=1, which="LA", tol=1e-4, v0=v0, return_eigenvectors=False, maxiter=5000)[0]
    return float(1.01 * np.sqrt(lam))


@dataclass(frozen=True)
class Fluid:
    """An inviscid acoustic fluid: bulk modulus (Pa), density (kg/m^3); its sound speed is sqrt(K / rho)."""

    name: str
    bulk_modulus: float
    density: float

    def __post_init__(self):
        for n in ("bulk_modulus", "density"):
            v = getattr(self, n)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"fluid {self.name!r}: {n} = {v!r}; give a positive value in SI")


@dataclass
class Model:
    """Assembled bodies.  ``first_node[b]``: the model's number of body b's node 0 (len(bodies) + 1 entries)."""

    bodies: list[Body]
    p: np.ndarray               # (2, n) reference positions
    t: np.ndarray               # (3, nel) model node numbers
    first_node: np.ndarray
    first_element: np.ndarray
    K: sp.csr_matrix
    mass: np.ndarray            # lumped mass per dof (kg)
    Dx: sp.csr_matrix
    Dy: sp.csr_matrix
    lam: np.ndarray             # per element
    mu: np.ndarray
    thickness: np.ndarray       # per element
    area: np.ndarray            # per element
    _steps: dict = field(default_factory=dict, repr=False)   # critical steps already found, by the free dofs

    @property
    def n_dofs(self) -> int:
        return self.K.shape[0]

    def body_index(self, name: str) -> int:
        names = [b.name for b in self.bodies]
        if name not in names:
            raise ValueError(f"body {name!r} is not in the model; bodies: {', '.join(names)}")
        return names.index(name)

    def nodes_of(self, name: str) -> np.ndarray:
        b = self.body_index(name)
        return np.arange(self.first_node[b], self.first_node[b + 1])

    def edge(self, name: str, edge: str) -> np.ndarray:
        """(2, nf) model node pairs of a body's named boundary edge (body on the left of each pair)."""
        b = self.bodies[self.body_index(name)]
        if edge not in b.edges:
            raise ValueError(f"edge {edge!r} of body {name!r}: use one of {', '.join(b.edges)}")
        return b.edges[edge] + self.first_node[self.body_index(name)]

    def stress(self, u: np.ndarray) -> np.ndarray:
        """Element stresses (3, nel): sxx, syy, sxy in Pa, constant on each linear triangle."""
        ux, uy = u[0::2], u[1::2]
        exx, eyy = self.Dx @ ux, self.Dy @ uy
        gxy = self.Dy @ ux + self.Dx @ uy
        tr = self.lam * (exx + eyy)
        return np.stack([tr + 2 * self.mu * exx, tr + 2 * self.mu * eyy, self.mu * gxy])

    def energy(self, u: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """(kinetic, strain) energy in J."""
        return float(0.5 * v @ (self.mass * v)), float(0.5 * u @ (self.K @ u))

    def critical_step(self, free: np.ndarray | None = None) -> float:
        """2 / omega_max on the ``free`` dofs (default: all); found once per set of free dofs (eigsh is the costly
        part of a short run)."""
        free = np.ones(self.n_dofs, bool) if free is None else np.asarray(free, bool)
        key = np.packbits(free).tobytes()
        if key not in self._steps:
            self._steps[key] = 2.0 / max_frequency(self.K, self.mass, free)
        return self._steps[key]


def assemble(bodies: list[Body], fluids: dict | None = None) -> Model:
    """Stack the bodies and assemble plane-stress K, lumped M (both times each body's thickness) and Dx, Dy.

    ``fluids``: body name -> (Fluid, that body's element ids or bool mask filled with it)."""
    if not bodies:
        raise ValueError("bodies: give at least one body")
    names = [b.name for b in bodies]
    if len(set(names)) != len(names):
        raise ValueError(f"bodies: the names {names} repeat; give each body its own name")
    Ks, Ms, Dxs, Dys, lam, mu, th, area = [], [], [], [], [], [], [], []
    fluids = dict(fluids or {})
    unknown = set(fluids) - set(names)
    if unknown:
        raise ValueError(f"fluids: {sorted(unknown)} name no body; bodies: {', '.join(names)}")
    e = ElementVector(ElementTriP1())
    for b in bodies:
        mesh = MeshTri(b.p, b.t)
        nel = b.t.shape[1]
        ls, ms = plane_stress_lame(b.material.youngs_modulus, b.material.poisson_ratio)
        parts = [(ls, ms, b.material.density, np.ones(nel, bool))]
        if b.name in fluids:
            fl, where = fluids[b.name]
            wet = np.zeros(nel, bool)
            wet[np.asarray(where)] = True
            parts = [(ls, ms, b.material.density, ~wet), (fl.bulk_modulus, 0.0, fl.density, wet)]
        lam_b, mu_b = np.empty(nel), np.empty(nel)
        K, M = [], []
        for la, m_, rho, on in parts:
            if on.any():
                basis = Basis(mesh, e, elements=np.flatnonzero(on))
                K.append(asm(linear_elasticity(la, m_), basis))
                M.append(rho * np.asarray(asm(vector_mass, basis).sum(axis=1)).ravel())
                lam_b[on], mu_b[on] = la, m_
        Ks.append(b.thickness * sum(K[1:], K[0]))
        Ms.append(b.thickness * sum(M[1:], M[0]))
        dx, dy = strain_operators(mesh)
        Dxs.append(dx)
        Dys.append(dy)
        lam.append(lam_b)
        mu.append(mu_b)
        th.append(np.full(nel, b.thickness))
        a = b.p[:, b.t]
        area.append(0.5 * ((a[0, 1] - a[0, 0]) * (a[1, 2] - a[1, 0]) - (a[0, 2] - a[0, 0]) * (a[1, 1] - a[1, 0])))
    first_node = np.concatenate([[0], np.cumsum([b.p.shape[1] for b in bodies])])
    first_el = np.concatenate([[0], np.cumsum([b.t.shape[1] for b in bodies])])
    t = np.concatenate([b.t + first_node[i] for i, b in enumerate(bodies)], axis=1)
    return Model(list(bodies), np.concatenate([b.p for b in bodies], axis=1), t, first_node, first_el,
                 sp.block_diag(Ks, format="csr"), np.concatenate(Ms), sp.block_diag(Dxs, format="csr"),
                 sp.block_diag(Dys, format="csr"), np.concatenate(lam), np.concatenate(mu), np.concatenate(th),
                 np.concatenate(area))

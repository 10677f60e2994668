"""Explicit 2D elastodynamics of a plate in plane stress: linear triangles, lumped mass, central differences.

M u'' + K u = f(t), with K and M assembled by scikit-fem on linear
triangles (plane stress: lambda* = 2 lambda mu / (lambda + 2 mu)), M lumped
(row sums: a third of each triangle's mass on each node), and the central
difference (leapfrog) step

    v_{n+1/2} = v_{n-1/2} + dt M^-1 (f_n - K u_n),   u_{n+1} = u_n + dt v_{n+1/2}

which is stable for dt < 2 / omega_max (omega_max^2 the largest eigenvalue of
M^-1 K), second-order accurate, and conserves energy without damping.  Why
this scheme: docs/porous.md.

Water in the holes (the saturated plates of Paper G) is an acoustic fluid in
the displacement formulation: an elastic medium with bulk modulus K_w and no
shear modulus, sharing nodes with the solid on the hole boundary, so the solid
feels only the water's pressure (no shear can be carried across the circle).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree
from skfem import Basis, ElementTriP1, ElementVector, FacetBasis, LinearForm, asm
from skfem.models.elasticity import linear_elasticity

from granwave.elastodynamics.model import vector_mass, max_frequency, plane_stress_lame, strain_operators
from granwave.errors import GranwaveError
from granwave.photoelastic import optics
from granwave.porous.geometry import WATER_BULK_MODULUS, WATER_DENSITY, Plate
from granwave.porous.mesh import PlateMesh

SAFETY = 0.9        # dt = 0.9 dt_crit by default


@dataclass
class Model:
    """Assembled plate: stiffness, lumped mass, strain operators and the critical time step."""

    pm: PlateMesh
    plate: Plate
    K: sp.csr_matrix
    mass: np.ndarray            # lumped mass per dof (per unit thickness)
    free: np.ndarray            # bool per dof: not held by a boundary condition
    xdofs: np.ndarray
    ydofs: np.ndarray
    Dx: sp.csr_matrix           # element x-derivative of a nodal field
    Dy: sp.csr_matrix
    lam: np.ndarray             # per element
    mu: np.ndarray
    basis: Basis
    omega_max: float = 0.0

    @property
    def dt_critical(self) -> float:
        """2 / omega_max: the central-difference stability limit."""
        return float(2.0 / self.omega_max)

    def stress(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Element stresses (sxx, syy, sxy) of a displacement vector (constant on each linear triangle)."""
        ux, uy = u[self.xdofs], u[self.ydofs]
        exx, eyy = self.Dx @ ux, self.Dy @ uy
        gxy = self.Dy @ ux + self.Dx @ uy
        tr = self.lam * (exx + eyy)
        return tr + 2 * self.mu * exx, tr + 2 * self.mu * eyy, self.mu * gxy

    def fringe_order(self, stress) -> np.ndarray:
        """Isochromatic fringe order of element stresses (Paper B eq. 9); the water is not birefringent (0)."""
        n = optics.fringe_order(optics.principal_difference(*stress), self.plate.material.fringe_value,
                                self.plate.thickness)
        return np.where(self.mu > 0, n, 0.0)          # the water has mu = 0

    def energy(self, u: np.ndarray, v: np.ndarray) -> float:
        """Kinetic + strain energy per unit thickness (J/m); times the thickness for the plate's."""
        return float(0.5 * v @ (self.mass * v) + 0.5 * u @ (self.K @ u))


def assemble(pm: PlateMesh, plate: Plate, fixed: np.ndarray | None = None, symmetric: bool = True) -> Model:
    """Stiffness, lumped mass and critical time step of a meshed plate.

    ``symmetric``: the mesh is the half plate x >= 0 and u_x = 0 on x = 0 (the
    mirror condition of a load and holes symmetric about theta = 0).
    ``fixed``: further dofs held at zero.  No material damping: see docs/porous.md.
    """
    m = pm.mesh
    e = ElementVector(ElementTriP1())
    basis = Basis(m, e)
    lam_s, mu_s = plane_stress_lame(plate.material.youngs_modulus, plate.material.poisson_ratio)
    solid = np.flatnonzero(~pm.fluid)
    K = asm(linear_elasticity(lam_s, mu_s), Basis(m, e, elements=solid))
    M = plate.material.density * asm(vector_mass, Basis(m, e, elements=solid))
    lam = np.full(m.t.shape[1], lam_s)
    mu = np.full(m.t.shape[1], mu_s)
    if pm.fluid.any():
        water = np.flatnonzero(pm.fluid)
        K = K + asm(linear_elasticity(WATER_BULK_MODULUS, 0.0), Basis(m, e, elements=water))
        M = M + WATER_DENSITY * asm(vector_mass, Basis(m, e, elements=water))
        lam[water], mu[water] = WATER_BULK_MODULUS, 0.0
    mass = np.asarray(M.sum(axis=1)).ravel()
    xdofs, ydofs = basis.nodal_dofs
    free = np.ones(basis.N, bool)
    if symmetric:
        free[xdofs[np.abs(m.p[0]) < 1e-9]] = False
    if fixed is not None:
        free[np.asarray(fixed, int)] = False
    Dx, Dy = strain_operators(m)
    model = Model(pm, plate, K.tocsr(), mass, free, xdofs, ydofs, Dx, Dy, lam, mu, basis)
    model.omega_max = max_frequency(model.K, model.mass, model.free)
    return model


def _diverged(charge, t: float, dt: float, crit: float) -> GranwaveError:
    return GranwaveError(f"the plate's motion left double precision by t = {t * 1e6:.4g} us under "
                         f"charge.peak_force = {charge.peak_force:.4g} N, charge.width = {charge.width:.4g} m, "
                         f"charge.duration = {charge.duration:.4g} s, with dt = {dt:.4g} s (critical "
                         f"{crit:.4g} s): give a smaller charge.peak_force", "charge.peak_force")


@dataclass(frozen=True)
class Charge:
    """The explosive on the top edge (Paper G: "80mg of lead azide directly on top of the model").

    A pressure on a patch of ``width`` centred on x = 0, sin^2(pi t / duration)
    in time for 0 < t < duration (smooth: a finite-element front is then not
    fouled by the mesh's shortest waves).  The text gives neither the charge
    holder's footprint nor the pulse; the defaults (6.4 mm, the plate's
    thickness; 10 us, of the order of Paper H's 12.5 mm half-sine pulse at
    2120 m/s, ~6 us) and the peak force are granwave's choice: a 20 kN peak
    gives fringe orders of ~20 in the plate 28 mm below the charge (~70 on the
    first hole's rim), of the order of Paper H's N_max = 30 near its charges.
    The half-order front's speed depends on it (docs/porous.md).
    ``direction`` "normal" pushes into the plate; "tangential" shears the
    edge along +x (the S-wave test; it is antisymmetric, so not for half plates).
    """

    peak_force: float = 20e3
    duration: float = 10e-6
    width: float = 6.4e-3
    direction: str = "normal"

    def __post_init__(self):
        for name in ("peak_force", "duration", "width"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"charge.{name} = {v!r}: give a positive value (N, s, m)")
        if self.direction not in ("normal", "tangential"):
            raise ValueError(f"charge.direction = {self.direction!r}: use 'normal' or 'tangential'")

    def amplitude(self, t: float) -> float:
        return float(np.sin(np.pi * t / self.duration) ** 2) if 0.0 < t < self.duration else 0.0

    def vector(self, model: Model) -> np.ndarray:
        """Nodal forces per unit thickness at unit amplitude (traction F / (width h) on the patch)."""
        m = model.pm.mesh
        mid = m.p[:, m.facets].mean(axis=1)
        on = (np.abs(mid[1]) < 1e-9) & (np.abs(mid[0]) < self.width / 2)
        facets = np.intersect1d(np.flatnonzero(on), m.boundary_facets())
        if facets.size == 0:
            raise ValueError(f"charge.width = {self.width!r} m is narrower than the elements on the top edge; "
                             "widen the charge or refine the mesh")
        traction = self.peak_force / (self.width * model.plate.thickness)
        comp = 1 if self.direction == "normal" else 0
        sign = -1.0 if self.direction == "normal" else 1.0
        fb = FacetBasis(m, model.basis.elem, facets=facets)
        return asm(LinearForm(lambda v, w: sign * traction * v[comp]), fb)


@dataclass
class Result:
    """A run: stresses at the frame times, probe histories, and the running peak fringe order of each element."""

    model: Model
    charge: Charge
    dt: float
    frame_times: np.ndarray                 # the step times nearest the asked frame times
    frame_stress: list                      # (sxx, syy, sxy) per frame, per element
    probe_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    probe_u: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))   # (steps, probes) displacements
    peak_order: np.ndarray = field(default_factory=lambda: np.zeros(0))     # running max fringe order per element
    energy_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    energy: np.ndarray = field(default_factory=lambda: np.zeros(0))         # J/m
    work: np.ndarray = field(default_factory=lambda: np.zeros(0))           # J/m done by the charge


def rim_elements(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """Solid elements with a node on each hole's circle: (element ids sorted by hole, start of each hole's run)."""
    pm = model.pm
    if pm.holes.shape[0] == 0:
        return np.zeros(0, int), np.zeros(0, int)
    dist, which = cKDTree(pm.holes).query(pm.mesh.p.T)
    on_rim = np.abs(dist - pm.radius) < 1e-3 * pm.radius
    hole_of_node = np.where(on_rim, which, -1)
    h = hole_of_node[pm.mesh.t].max(axis=0)     # a triangle across a thin ligament counts for one of its holes
    h[pm.fluid] = -1
    el = np.flatnonzero(h >= 0)
    el = el[np.argsort(h[el], kind="stable")]
    starts = np.searchsorted(h[el], np.arange(pm.holes.shape[0]))
    return el, starts


def default_watch(model: Model) -> np.ndarray:
    """The elements Paper G reads peak fringe orders on: the hole rims, and the theta = 0 line (x < one element)."""
    rim, _ = rim_elements(model)
    centroid_x = model.pm.mesh.p[0, model.pm.mesh.t].mean(axis=0)
    return np.union1d(rim, np.flatnonzero(centroid_x < model.pm.size))


def run(model: Model, charge: Charge, t_end: float, dt: float | None = None, frame_times=(),
        probes: np.ndarray | None = None, watch: np.ndarray | None = None, peak_interval: float = 0.5e-6,
        energy_every: int = 0, progress=None) -> Result:
    """March the plate from rest under the charge to ``t_end``.

    ``dt`` None: 0.9 of the critical step; a ``dt`` above the critical step is
    refused.  ``probes``: dofs whose displacement is kept every step.
    ``watch``: elements whose running peak fringe order is kept (default
    :func:`default_watch`; whence Paper G's "maximum fringe order around the
    hole"), sampled every
    ``peak_interval`` (0.5 us: within 1 % of the peak of the 10 us pulse).  ``energy_every``: steps
    between energy samples (0: none).  ``progress(done, total)`` is called now and then.
    """
    crit = model.dt_critical
    if dt is None:
        dt = SAFETY * crit
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r}: give a positive time step in s, or None for {SAFETY} x the critical step")
    if dt > crit:
        raise ValueError(f"dt = {dt:.4g} s exceeds the critical time step {crit:.4g} s of this mesh "
                         f"(2 / omega_max, omega_max = {model.omega_max:.4g} rad/s): use dt <= {crit:.4g} s")
    if not (np.isfinite(t_end) and t_end > 0):
        raise ValueError(f"t_end = {t_end!r}: give a positive duration in s")
    steps = int(np.ceil(t_end / dt))
    frame_times = np.asarray(frame_times, float)
    frame_steps = np.clip(np.rint(frame_times / dt).astype(int), 0, steps)
    n = model.K.shape[0]
    u = np.zeros(n)
    v = np.zeros(n)                           # v_{n-1/2}
    dt_minv = dt * np.where(model.free, 1.0 / model.mass, 0.0)
    f0 = charge.vector(model)
    load = np.flatnonzero(f0)                 # the charge's few dofs: the load is added there only
    f_load = f0[load]
    K = model.K
    probes = np.zeros(0, int) if probes is None else np.asarray(probes, int)
    probe_u = np.zeros((steps + 1, probes.size))
    peak = np.zeros(model.pm.mesh.t.shape[1])
    watch = default_watch(model) if watch is None else np.asarray(watch, int)
    # the watched elements' strain operators, sliced once rather than every sample
    watched = replace(model, Dx=model.Dx[watch], Dy=model.Dy[watch], lam=model.lam[watch], mu=model.mu[watch])
    peak_every = max(1, int(peak_interval / dt))
    frames: list = [None] * frame_times.size
    e_t, e_v, e_w = [], [], []
    work = 0.0
    with np.errstate(over="ignore", invalid="ignore"):      # an overflow is caught below, in one line
        for k in range(steps + 1):
            t = k * dt
            for j in np.flatnonzero(frame_steps == k):
                frames[j] = model.stress(u)
            if k % peak_every == 0:
                peak[watch] = np.maximum(peak[watch], watched.fringe_order(watched.stress(u)))
            probe_u[k] = u[probes]
            if k == steps:
                break
            amp = charge.amplitude(t)
            dv = K @ u                            # in place from here: dv = -dt M^-1 (f - K u)
            dv[load] -= amp * f_load
            dv *= dt_minv
            if energy_every and k % energy_every == 0:
                vm = v - 0.5 * dv                 # v at the integer step
                e_t.append(t)
                e_v.append(0.5 * vm @ (model.mass * vm) + 0.5 * u @ (K @ u))
                e_w.append(work)
            work += amp * f_load @ (dt * (v[load] - 0.5 * dv[load]))
            v -= dv
            u += dt * v
            if k % 200 == 0:
                if not np.isfinite(u).all():
                    raise _diverged(charge, t, dt, crit)
                if progress:
                    progress(k, steps)
    if not np.all(np.isfinite(u)):
        raise _diverged(charge, t_end, dt, crit)
    if progress:
        progress(steps, steps)
    return Result(model, charge, dt, frame_steps * dt, frames, np.arange(steps + 1) * dt, probe_u, peak,
                  np.array(e_t), np.array(e_v), np.array(e_w))

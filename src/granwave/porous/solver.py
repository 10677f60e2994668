"""A Paper G plate on the elastodynamics package: the half plate, its water, its charge, and what Paper G reads.

The plate is one :class:`granwave.elastodynamics.bodies.Body` assembled by
:func:`granwave.elastodynamics.model.assemble` (plane stress, lumped mass,
times the thickness) with the mirror u_x = 0 on x = 0, and marched by
:func:`granwave.elastodynamics.integrate.march` (central differences; why this
scheme: docs/porous.md).  What is the plate's own:

* water in the holes (the saturated plates of Paper G) is an
  ``elastodynamics.model.Fluid`` (bulk modulus, no shear modulus) sharing nodes
  with the solid on the hole boundary, so the solid feels only its pressure;
* the charge, a sin^2 pressure on a patch of the top edge (``loads.edge_pressure``);
* the watched peak fringe orders: of the elements along theta = 0 (the unflawed
  plate's decay), and on the rims of the column of holes below the charge
  (Paper G's "maximum fringe order around the hole"), read at the rim itself.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from granwave.elastodynamics import boundaries, loads
from granwave.elastodynamics.integrate import Diverged, Run, march
from granwave.elastodynamics.model import SAFETY, Fluid, Model, assemble as assemble_bodies
from granwave.errors import GranwaveError
from granwave.photoelastic import optics
from granwave.porous.geometry import WATER_BULK_MODULUS, WATER_DENSITY, Plate
from granwave.porous.mesh import PlateMesh

WATER = Fluid("water", WATER_BULK_MODULUS, WATER_DENSITY)
SYMMETRIES = ("mirror", "antimirror")


@dataclass
class PlateModel:
    """An assembled half plate: the elastodynamics ``model``, its ``supports`` and the plate it came from."""

    pm: PlateMesh
    plate: Plate
    model: Model
    supports: boundaries.Supports

    @property
    def dt_critical(self) -> float:
        """2 / omega_max on the free dofs: the central-difference stability limit."""
        return self.model.critical_step(self.supports.free)

    def stress(self, u: np.ndarray) -> np.ndarray:
        """Element stresses (3, nel): sxx, syy, sxy in Pa."""
        return self.model.stress(u)

    def fringe_order(self, stress) -> np.ndarray:
        """Isochromatic fringe order of element stresses (Paper B eq. 9); the water, shear-free, shows none (0)."""
        return optics.fringe_order(optics.principal_difference(*stress), self.plate.material.fringe_value,
                                   self.plate.thickness)


def assemble(pm: PlateMesh, plate: Plate, symmetry: str = "mirror") -> PlateModel:
    """The meshed half plate assembled, held on x = 0 as the mirror image of a symmetric load (``"mirror"``:
    u_x = 0) or of an antisymmetric one (``"antimirror"``: u_y = 0).  No material damping: see docs/porous.md."""
    if symmetry not in SYMMETRIES:
        raise ValueError(f"symmetry = {symmetry!r}: use one of {', '.join(SYMMETRIES)}")
    fluids = {"plate": (WATER, pm.fluid)} if pm.fluid.any() else None
    model = assemble_bodies([pm.body], fluids)
    held = [("plate", "mirror")]
    sup = boundaries.supports(model, mirror=held) if symmetry == "mirror" else boundaries.supports(model,
                                                                                                 antimirror=held)
    return PlateModel(pm, plate, model, sup)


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
    edge along +x (the S-wave test; it is antisymmetric: run it with ``symmetry="antimirror"``).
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

    def load(self, pmodel: PlateModel) -> loads.Load:
        """The traction F / (width h) on the top edge's elements within width/2 of x = 0, sin^2 in time."""
        pressure = self.peak_force / (self.width * pmodel.plate.thickness)
        sign = 1.0 if self.direction == "normal" else -1.0       # the edge's counter-clockwise tangent is -x
        try:
            return loads.edge_pressure(pmodel.model, "plate", (0.0, 0.0), self.width, sign * pressure,
                                       loads.Pulse("sin2", self.duration), edge="top", direction=self.direction)
        except ValueError:
            raise ValueError(f"charge.width = {self.width!r} m is narrower than the elements on the top edge; "
                             "widen the charge or refine the mesh") from None


@dataclass
class Rim:
    """The rim chords of the column of holes below the charge: ``hole`` (index into ``pm.holes``) per chord, and
    ``op`` (chords x dofs): sigma_1 - sigma_2 in the solid at each chord, up to its sign."""

    hole: np.ndarray
    op: sp.csr_matrix
    starts: np.ndarray          # first chord of each hole in ``hole`` (sorted)


def rim(pmodel: PlateModel) -> Rim:
    """The stress on the column's rims read at the rim itself (Paper G reads fringe orders on the hole's edge).

    There the solid carries sigma_rr = -p (the water's pressure, 0 in a dry hole) and no shear, so sigma_1 -
    sigma_2 = |sigma_tt - sigma_rr| = |E eps_tt - (1 - nu) sigma_rr| (plane stress), eps_tt the strain along
    the rim chord, exact from its two nodes' displacements.  A constant-stress element's own value lags the
    rim's by its centroid's distance from it, ~0.8 h / a of the peak (a the hole radius)."""
    pm, model = pmodel.pm, pmodel.model
    p, t = pm.p, pm.t
    col = np.flatnonzero(np.abs(pm.holes[:, 0]) < 1e-9) if pm.holes.size else np.zeros(0, int)
    if col.size == 0:
        return Rim(np.zeros(0, int), sp.csr_matrix((0, model.n_dofs)), np.zeros(0, int))
    dist, which = cKDTree(pm.holes[col]).query(p.T)
    on = np.where(np.abs(dist - pm.radius) < 1e-3 * pm.radius, col[which], -1)
    edges = np.concatenate([t[[0, 1]], t[[1, 2]], t[[2, 0]]], axis=1)
    owner = np.tile(np.arange(t.shape[1]), 3)
    keep = (on[edges[0]] >= 0) & (on[edges[0]] == on[edges[1]])
    solid = keep & ~pm.fluid[owner]
    a, b, hole = edges[0, solid], edges[1, solid], on[edges[0, solid]]
    d = p[:, b] - p[:, a]
    w = d / (d * d).sum(axis=0)                 # eps_tt = (u_b - u_a) . d / |d|^2
    n = a.size
    rows = np.repeat(np.arange(n), 4)
    cols = np.stack([2 * b, 2 * b + 1, 2 * a, 2 * a + 1], axis=1).ravel()
    E, nu = pmodel.plate.material.youngs_modulus, pmodel.plate.material.poisson_ratio
    op = sp.csr_matrix((E * np.stack([w[0], w[1], -w[0], -w[1]], axis=1).ravel(), (rows, cols)),
                       shape=(n, model.n_dofs))
    if pm.fluid.any():
        # the water element across each chord: its pressure is the solid's -sigma_rr there
        wet = keep & pm.fluid[owner]
        key = {tuple(sorted(e)): el for e, el in zip(edges[:, wet].T.tolist(), owner[wet].tolist())}
        fe = np.array([key[tuple(sorted(e))] for e in zip(a.tolist(), b.tolist())], int)
        dx, dy = model.Dx[fe].tocoo(), model.Dy[fe].tocoo()          # tr eps of each water element, on the dofs
        div = sp.csr_matrix((np.concatenate([dx.data, dy.data]), (np.concatenate([dx.row, dy.row]),
                                                                  np.concatenate([2 * dx.col, 2 * dy.col + 1]))),
                            shape=(n, model.n_dofs))
        op = op - (1 - nu) * sp.diags(model.lam[fe]) @ div
    order = np.argsort(hole, kind="stable")
    hole = hole[order]
    return Rim(hole, op.tocsr()[order], np.searchsorted(hole, np.unique(hole)))


def default_watch(pmodel: PlateModel) -> np.ndarray:
    """The elements whose peak fringe order is kept: along theta = 0 (centroid x < one element), where the
    unflawed plate's decay is read."""
    centroid_x = pmodel.pm.p[0, pmodel.pm.t].mean(axis=0)
    return np.flatnonzero(centroid_x < pmodel.pm.size)


@dataclass
class Result:
    """A run: the elastodynamics ``run`` (frames, probe histories, energy books) and the peak fringe orders."""

    model: PlateModel
    charge: Charge
    run: Run
    peak_order: np.ndarray        # running max fringe order per element (0 where not watched)
    rim_order: np.ndarray         # running max fringe order at each chord of ``rim``
    rim: Rim

    @property
    def dt(self) -> float:
        return self.run.dt

    @property
    def frame_times(self) -> np.ndarray:
        return self.run.frame_times

    @property
    def frame_stress(self) -> list:
        """Element stresses (3, nel) per frame."""
        return [self.model.stress(u) for u in self.run.frame_u]

    @property
    def probe_time(self) -> np.ndarray:
        return self.run.time

    @property
    def probe_u(self) -> np.ndarray:
        """(time, probe, ux/uy) displacements at the probe points (m)."""
        return self.run.probe_displacement


def run(pmodel: PlateModel, charge: Charge, t_end: float, dt: float | None = None, frame_times=(),
        probes=None, watch: np.ndarray | None = None, peak_interval: float = 0.5e-6, every: int = 1,
        progress=None) -> Result:
    """March the plate from rest under the charge to ``t_end`` (``elastodynamics.integrate.march``).

    ``dt`` None: 0.9 of the critical step; a ``dt`` above it is refused.  ``probes``: points (n, 2) m whose
    displacement is kept every ``every`` steps (with the energy books).  ``watch``: elements whose running
    peak fringe order is kept (default :func:`default_watch`), with the column's rims (:func:`rim`), sampled
    every ``peak_interval`` (0.5 us: within 1 % of the peak of the 10 us pulse).  ``progress(done, total)``
    is called now and then."""
    model = pmodel.model
    step = SAFETY * pmodel.dt_critical if dt is None else dt
    if not (np.isfinite(step) and step > 0):
        raise ValueError(f"dt = {dt!r}: give a positive time step in s, or None for {SAFETY} x the critical step")
    watch = default_watch(pmodel) if watch is None else np.asarray(watch, int)
    rims = rim(pmodel)
    # the watched elements' strain operators, sliced once rather than every sample
    watched = replace(model, Dx=model.Dx[watch], Dy=model.Dy[watch], lam=model.lam[watch], mu=model.mu[watch])
    scale = pmodel.plate.thickness / pmodel.plate.material.fringe_value

    def orders(u):
        return np.concatenate([pmodel.fringe_order(watched.stress(u)), scale * np.abs(rims.op @ u)])

    try:
        r = march(model, pmodel.supports, [charge.load(pmodel)], t_end, dt=dt, frame_times=frame_times,
                  probe_points=probes, every=every, progress=progress, watch=orders,
                  watch_every=max(1, int(peak_interval / step)))
    except Diverged as exc:
        raise GranwaveError(
            f"the plate's motion left double precision by t = {exc.time * 1e6:.4g} us under charge.peak_force = "
            f"{charge.peak_force:.4g} N, charge.width = {charge.width:.4g} m, charge.duration = "
            f"{charge.duration:.4g} s, with dt = {step:.4g} s (critical {pmodel.dt_critical:.4g} s): give a smaller "
            "charge.peak_force", "charge.peak_force") from None
    if progress:
        progress(1, 1)
    peak = np.zeros(pmodel.pm.t.shape[1])
    peak[watch] = r.peak[:watch.size]
    return Result(pmodel, charge, r, peak, r.peak[watch.size:], rims)

"""Test photographs of loaded disk packings, drawn by a forward model that granwave does not use.

Run ``python tests/data/photographs/make_photographs.py`` (no arguments; seeded, so the output is
the same on every run) to rewrite ``family_a/`` and ``family_b/``, each holding ``photo.png`` and
``truth.json``.  It needs numpy, scipy, scikit-fem, gmsh, matplotlib and Pillow; it never imports
``granwave.photoelastic`` (the model under test), nor any other part of granwave.

How an image is made:

1. **Packing.**  Two disk sizes are dropped into a rectangular frame and relaxed to a frictionless
   minimum of a soft-overlap energy under gravity (floor and side walls fixed), then squeezed by
   a top platen.  The relaxation only gives the *geometry*: which disks touch.
2. **Forces.**  An independent static solve over the contact forces of that geometry: every
   disk's two force and one moment balance (with its real weight), a given platen load, and a
   dry frictional packing's bounds F_n >= 0, |F_t| <= mu F_n (mu = 0.5, walls included).  Of
   the many admissible force networks it takes one near the relaxation's frictionless forces
   (least absolute deviation, a linear programme), then walks, balanced, towards random
   tangential forces until bounds stop it, so it carries friction and a few contacts slide.
3. **Stress.**  Each disk is a plane-stress finite element solve (scikit-fem, quadratic
   triangles on a gmsh mesh graded down to the contact widths), loaded on its rim by a Hertz
   pressure over each contact's half-width and a Cattaneo-Mindlin shear (partial slip), and by
   its weight as a body force.  Not a superposition of point loads.
4. **Optics.**  Circular polariscope with fringe order N = h (s1 - s2) / f_sigma (Paper B eq. 9):
   dark field I = I0 sin^2(pi N), light field I = I0 cos^2(pi N), drawn at 3x the final
   resolution and averaged down.  Red: the disks under unpolarised light; green: the fringes.
5. **Instrument.**  Colour cross-talk between the channels, a leaky (never black) dark field,
   vignetting and a lighting gradient, lens blur (Gaussian or defocus disk), scratches on the
   polariscope sheet, dust, shot and read noise, 8-bit quantisation.

Conventions of truth.json (those of ``granwave solve-image``):

- pixel coordinates are (column, row) of the final image, rows growing downwards, a pixel's
  centre at integer coordinates; force vectors are (x, y) in newtons with x to the right and
  y **up**; contact angles are radians from +x, y up, seen from disk ``a``;
- ``normal_N`` > 0 presses into both bodies; ``tangential_N`` is counter-clockwise along disk
  ``a``'s rim and, for a disk-disk contact, the same number counter-clockwise along ``b``'s rim;
  the force on ``a`` is ``-normal u + tangential t`` with ``u`` the unit vector from ``a``'s
  centre to the contact and ``t`` = ``u`` turned 90 degrees counter-clockwise;
- a wall's ``force_on_disks_N`` is the sum of the forces it exerts on the disks; the platen's
  vertical part equals the floor's plus the disks' weight (``weight_N`` per disk).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import ndimage, optimize, sparse
from scipy.sparse.linalg import spsolve

HERE = Path(__file__).resolve().parent
THICKNESS = 6.35e-3            # m (the solver's default)
FRINGE_VALUE = 21.9e3          # N/m, Homalite 100 (the solver's default)
YOUNGS, POISSON = 4.8e9, 0.31  # Homalite 100
DENSITY = 1200.0               # kg/m^3
WALL_YOUNGS, WALL_POISSON = 70e9, 0.33   # aluminium frame
MU = 0.5
GRAVITY = 9.81
OVERSAMPLE = 3


# ---------------------------------------------------------------- packing geometry (pixels, y up)

@dataclass
class Packing:
    """Disks in a box: floor y = 0, side walls x = 0 and x = width, platen y = top (pixels, y up)."""

    centres: np.ndarray
    radii: np.ndarray
    width: float
    top: float


def _overlap_energy(z, radii, width, top, g):
    """Soft-overlap energy and gradient: 1/2 overlap^2 per pair and per wall, plus g r^2 y (gravity)."""
    n = radii.size
    p = z.reshape(n, 2)
    e = float(g * (radii ** 2 * p[:, 1]).sum())
    grad = np.zeros_like(p)
    grad[:, 1] += g * radii ** 2
    d = p[:, None, :] - p[None, :, :]
    dist = np.sqrt((d ** 2).sum(-1)) + np.eye(n)
    ov = np.triu(np.clip(radii[:, None] + radii[None, :] - dist, 0, None), 1)
    e += 0.5 * float((ov ** 2).sum())
    f = (ov / dist)[..., None] * d
    grad -= f.sum(1) - f.sum(0)
    for axis, limit, sign in ((0, 0.0, -1), (0, width, 1), (1, 0.0, -1), (1, top, 1)):
        o = np.clip(sign * (p[:, axis] - limit) + radii, 0, None)
        e += 0.5 * float((o ** 2).sum())
        grad[:, axis] += sign * o
    return e, grad.ravel()


def relax_packing(rng, radii, width, step_px=1.0, max_overlap_px=0.6):
    """A frictionless packing of ``radii`` settled in a box of ``width``, then squeezed by a platen lowered in steps
    of ``step_px`` until the packing jams (an overlap reaches ``max_overlap_px``), then trued up so that contacts
    just touch.  Returns the relaxed (soft) and the trued packing."""
    n = radii.size
    cols = max(1, int(width // (2.2 * radii.max())))
    start = np.zeros((n, 2))
    for k, i in enumerate(rng.permutation(n)):
        start[i] = ((k % cols + 0.5 + rng.uniform(-0.2, 0.2)) * width / cols, (k // cols + 0.5) * 2.3 * radii.max())
    opts = dict(maxiter=20000, ftol=1e-13, gtol=1e-9)
    z = start.ravel()
    for g in (1e-3, 1e-6):   # settle fast, then let the overlaps of the fast settling relax
        z = optimize.minimize(_overlap_energy, z, args=(radii, width, 1e9, g), jac=True, method="L-BFGS-B",
                              options=opts).x
    top = float((z.reshape(n, 2)[:, 1] + radii).max())
    while True:
        top -= step_px
        z = optimize.minimize(_overlap_energy, z, args=(radii, width, top, 1e-6), jac=True, method="L-BFGS-B",
                              options=opts).x
        pk = Packing(z.reshape(n, 2), radii, width, top)
        if max(s for *_, s in find_contacts(pk)) >= max_overlap_px:
            return pk, true_up(pk)


def true_up(pk: Packing, gap_px: float = 0.25):
    """Move the disks and the platen (least squares) so that every contact (rims within ``gap_px``) just touches."""
    contacts = find_contacts(pk, gap_px)
    n = pk.radii.size
    start = np.concatenate([pk.centres.ravel(), [pk.top]])

    def gaps(z):
        p = z[:-1].reshape(n, 2)
        return np.concatenate([[_gaps(p, pk.radii, pk.width, z[-1], i, j) for i, j, _, _ in contacts],
                               1e-6 * (z - start)])

    z = optimize.least_squares(gaps, start, xtol=1e-12, ftol=1e-12).x
    trued = Packing(z[:-1].reshape(n, 2), pk.radii, pk.width, float(z[-1]))
    return trued if len(find_contacts(trued, gap_px)) == len(contacts) else true_up(trued, gap_px)


WALLS = ("left", "right", "floor", "platen")


def _gaps(p, r, width, top, i, j):
    """Gap (px) between disk i and disk or wall j."""
    if isinstance(j, str):
        return {"left": p[i, 0] - r[i], "right": width - p[i, 0] - r[i], "floor": p[i, 1] - r[i],
                "platen": top - p[i, 1] - r[i]}[j]
    return np.hypot(*(p[j] - p[i])) - r[i] - r[j]


WALL_NORMALS = {"left": (-1.0, 0.0), "right": (1.0, 0.0), "floor": (0.0, -1.0), "platen": (0.0, 1.0)}


def find_contacts(pk: Packing, gap_px: float = 0.25, soft: Packing | None = None):
    """Touching pairs and disk-wall contacts (rims within ``gap_px``): list of (a, b, u, load) with ``b`` a disk
    index or a wall name, ``u`` the unit vector from ``a``'s centre to the contact and ``load`` the overlap
    (px) of the pair in the relaxed packing ``soft`` (default ``pk``), its frictionless force."""
    soft = pk if soft is None else soft
    p, r = pk.centres, pk.radii
    out = []
    for i in range(r.size):
        for j in [*range(i + 1, r.size), *WALLS]:
            if _gaps(p, r, pk.width, pk.top, i, j) < gap_px:
                u = np.array(WALL_NORMALS[j]) if isinstance(j, str) else (p[j] - p[i]) / np.hypot(*(p[j] - p[i]))
                out.append((i, j, u, max(-_gaps(soft.centres, r, soft.width, soft.top, i, j), 0.0)))
    return out


# ---------------------------------------------------------------- static forces

def static_forces(pk: Packing, contacts, platen_load, px_m, rng, mu=MU):
    """Contact forces (F_n, F_t) in N of a dry frictional packing in equilibrium under ``platen_load``.

    Unknowns F_n, F_t per contact; per disk sum F + W = 0 and sum R F_t = 0; the platen's
    normal forces add up to ``platen_load``; F_n >= 0, |F_t| <= mu F_n.  Start: the admissible forces nearest
    (least absolute deviation) the relaxation's frictionless ones; then friction is put on (see below).
    """
    n, c = pk.radii.size, len(contacts)
    weight = DENSITY * THICKNESS * np.pi * (pk.radii * px_m) ** 2 * GRAVITY
    a_eq = np.zeros((3 * n + 1, 2 * c))
    b_eq = np.zeros(3 * n + 1)
    b_eq[1:3 * n:3] = weight
    for k, (i, j, u, _) in enumerate(contacts):
        t = np.array([-u[1], u[0]])
        # the contact point is on a's rim; b's arm to it differs from b's radius by what is left of the gap
        arms = [pk.radii[i], 0.0 if isinstance(j, str) else np.hypot(*(pk.centres[j] - pk.centres[i])) - pk.radii[i]]
        for disk, sign in ((i, 1.0), (j, -1.0)):
            if isinstance(disk, str):
                continue
            a_eq[3 * disk:3 * disk + 2, k] = -sign * u          # force on the disk: sign (-F_n u + F_t t)
            a_eq[3 * disk:3 * disk + 2, c + k] = sign * t
            a_eq[3 * disk + 2, c + k] = arms[disk == j] * px_m   # the moment is +arm F_t on both disks
        if j == "platen":
            a_eq[3 * n, k] = 1.0
    b_eq[3 * n] = platen_load
    soft = np.array([s for *_, s in contacts])
    fn0 = soft * platen_load / max(soft[[j == "platen" for _, j, _, _ in contacts]].sum(), 1e-12)
    # least absolute deviation from a target, as a linear programme (HiGHS): variables z (forces), e >= |z - target|
    eye = np.eye(2 * c)
    coulomb = np.block([[-mu * np.eye(c), np.eye(c)], [-mu * np.eye(c), -np.eye(c)]])
    a_ub = np.block([[eye, -eye], [-eye, -eye], [coulomb, np.zeros((2 * c, 2 * c))]])

    def nearest(target):
        res = optimize.linprog(np.r_[np.zeros(2 * c), np.ones(2 * c)], A_ub=a_ub,
                               b_ub=np.concatenate([target, -target, np.zeros(2 * c)]),
                               A_eq=np.hstack([a_eq, np.zeros_like(a_eq)]), b_eq=b_eq / platen_load,
                               bounds=[(0, None)] * c + [(None, None)] * c + [(0, None)] * (2 * c), method="highs",
                               options=dict(primal_feasibility_tolerance=1e-10, dual_feasibility_tolerance=1e-10))
        if res.status != 0:
            raise RuntimeError(f"static solve failed: {res.message}")
        return res.x[:2 * c]

    # from the admissible forces nearest the frictionless ones, walk (staying balanced) towards the least-squares
    # balanced forces nearest them with random friction put on; a contact whose bound stops the walk is held there
    z = nearest(np.concatenate([fn0, np.zeros(c)]) / platen_load)
    target = np.concatenate([z[:c], mu * z[:c] * rng.uniform(-0.8, 0.8, c)])
    g = np.vstack([np.eye(c, 2 * c), -coulomb])        # g z >= 0: F_n >= 0 and Coulomb
    held = []
    for _ in range(2 * c):
        rows = np.vstack([a_eq] + [np.eye(1, 2 * c, k) for k in held] + [np.eye(1, 2 * c, c + k) for k in held])
        idx = np.array(held, int)
        rhs = np.concatenate([b_eq / platen_load, z[idx], z[idx + c]])
        d = target + np.linalg.lstsq(rows, rhs - rows @ target, rcond=None)[0] - z
        step, room = g @ d, np.maximum(g @ z, 0.0)
        blocking = step < -1e-13
        ratio = np.where(blocking, room / np.where(blocking, -step, 1.0), np.inf)
        lam = min(1.0, ratio.min())
        z = z + lam * d
        if lam == 1.0:
            break
        held.append(int(np.argmin(ratio)) % c)
    z = z * platen_load
    open_ = z[:c] < 1e-12 * platen_load    # rounding: no tension, no friction without load
    return np.where(open_, 0.0, z[:c]), np.where(open_, 0.0, z[c:]), weight


# ---------------------------------------------------------------- one disk: plane-stress finite elements

def hertz_half_width(force, radius, other_radius=None):
    """Hertz half-width (m) of a line contact of ``force`` (N) over the thickness: disk on disk, or on the frame."""
    if force <= 0:
        return 0.0
    if other_radius is None:
        r_eff = radius
        e_eff = 1.0 / ((1 - POISSON ** 2) / YOUNGS + (1 - WALL_POISSON ** 2) / WALL_YOUNGS)
    else:
        r_eff = radius * other_radius / (radius + other_radius)
        e_eff = YOUNGS / (2 * (1 - POISSON ** 2))
    return float(np.sqrt(4 * force * r_eff / (np.pi * THICKNESS * e_eff)))


def disk_mesh(radius, angles, widths):
    """gmsh triangles of a disk (m), graded from a quarter of each contact's half-width to R/14."""
    import gmsh

    from skfem import MeshTri

    fine = np.maximum(np.asarray(widths, float) / 4, radius / 1500)
    spots = radius * np.stack([np.cos(angles), np.sin(angles)], 1) if len(angles) else np.zeros((0, 2))
    coarse = radius / 14

    def size(dim, tag, x, y, z, lc):
        if not len(spots):
            return coarse
        d = np.hypot(spots[:, 0] - x, spots[:, 1] - y)
        return float(min(coarse, (fine + 0.25 * d).min()))

    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("disk")
        gmsh.model.occ.addDisk(0, 0, 0, radius, radius)
        gmsh.model.occ.synchronize()
        for opt in ("Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature"):
            gmsh.option.setNumber(opt, 0)
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.model.mesh.setSizeCallback(size)
        gmsh.model.mesh.generate(2)
        tags, xyz, _ = gmsh.model.mesh.getNodes()
        _, elems = gmsh.model.mesh.getElementsByType(2)
    finally:
        gmsh.finalize()
    index = np.full(int(tags.max()) + 1, -1)
    index[tags.astype(int)] = np.arange(tags.size)
    tri = index[elems.astype(int)].reshape(-1, 3)
    used = np.unique(tri)
    renum = np.full(tags.size, -1)
    renum[used] = np.arange(used.size)
    return MeshTri(xyz.reshape(-1, 3)[used, :2].T.copy(), renum[tri].T.copy())


@dataclass
class DiskStress:
    """Nodal in-plane stresses (Pa) of one disk on its mesh vertices (disk-centred coordinates, m, y up)."""

    points: np.ndarray
    triangles: np.ndarray
    sxx: np.ndarray
    syy: np.ndarray
    sxy: np.ndarray

    def difference(self, x, y):
        """s1 - s2 at points (m, disk-centred), linear between the mesh vertices; nan outside."""
        from matplotlib.tri import LinearTriInterpolator, Triangulation

        tri = Triangulation(self.points[0], self.points[1], self.triangles.T)
        vals = [np.ma.filled(LinearTriInterpolator(tri, s)(x, y), np.nan) for s in (self.sxx, self.syy, self.sxy)]
        return np.sqrt((vals[0] - vals[1]) ** 2 + 4 * vals[2] ** 2)

    @property
    def nodal_difference(self):
        return np.sqrt((self.sxx - self.syy) ** 2 + 4 * self.sxy ** 2)


def _contact_profiles(x, y, radius, angle, width, fn, ft):
    """Hertz pressure p and Cattaneo-Mindlin shear q (Pa, q counter-clockwise) of one contact at rim points (x, y)."""
    s = radius * np.angle(np.exp(1j * (np.arctan2(y, x) - angle)))
    p0 = 2 * fn / (np.pi * width * THICKNESS)
    p = p0 * np.sqrt(np.clip(1 - (s / width) ** 2, 0, None))
    stick = width * np.sqrt(max(1 - abs(ft) / (MU * fn), 0.0))   # stick zone half-width
    q = MU * p
    if stick > 0:
        q = q - MU * p0 * (stick / width) * np.sqrt(np.clip(1 - (s / stick) ** 2, 0, None))
    return p, np.sign(ft) * q


def solve_disk(radius, angles, normal, tangential, widths, body_force=(0.0, 0.0)):
    """Plane-stress FE stresses of a disk (radius m) under rim contacts and a uniform body force (N/m^3).

    Each contact: Hertz pressure over half-width ``widths[k]`` with resultant ``normal[k]`` (N,
    pressing in) and a Cattaneo-Mindlin shear with resultant ``tangential[k]`` (N, counter-
    clockwise).  The load vectors are scaled to their exact resultants, the small imbalance left
    by quadrature is projected out, and the rigid motions are removed by Lagrange multipliers.
    """
    from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector, FacetBasis, LinearForm, asm
    from skfem.helpers import dot
    from skfem.models.elasticity import linear_elasticity

    angles, normal, tangential, widths = (np.atleast_1d(np.asarray(v, float)) for v in
                                          (angles, normal, tangential, widths))
    loaded = normal > 0
    mesh = disk_mesh(radius, angles[loaded], widths[loaded])
    basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=4)
    shear = YOUNGS / (2 * (1 + POISSON))
    lam = YOUNGS * POISSON / (1 - POISSON ** 2)           # plane stress
    k = asm(linear_elasticity(lam, shear), basis)
    ix, iy = basis.split_indices()
    loc = basis.doflocs
    rigid = np.zeros((basis.N, 3))
    rigid[ix, 0], rigid[iy, 1] = 1.0, 1.0
    rigid[ix, 2], rigid[iy, 2] = -loc[1, ix], loc[0, iy]

    @LinearForm
    def body(v, w):
        return body_force[0] * v[0] + body_force[1] * v[1]

    f = asm(body, basis)
    mid = mesh.p[:, mesh.facets[:, mesh.boundary_facets()]].mean(axis=1)
    facet_angle = np.arctan2(mid[1], mid[0])
    for a, fn, ft, wd in zip(angles[loaded], normal[loaded], tangential[loaded], widths[loaded]):
        near = mesh.boundary_facets()[np.abs(np.angle(np.exp(1j * (facet_angle - a)))) * radius < wd + radius / 20]
        fb = FacetBasis(mesh, basis.elem, facets=near, intorder=8)
        u, t = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        for part, resultant in ((0, -fn * u), (1, ft * t)):
            if not resultant.any():
                continue

            @LinearForm
            def trac(v, w, part=part):
                phi = np.arctan2(w.x[1], w.x[0])
                prof = _contact_profiles(w.x[0], w.x[1], radius, a, wd, fn, ft)[part]
                vec = -np.stack([np.cos(phi), np.sin(phi)]) if part == 0 else np.stack([-np.sin(phi), np.cos(phi)])
                return dot(prof * vec, v)

            vec = asm(trac, fb)
            got = rigid[:, :2].T @ vec                       # its resultant per unit thickness
            f += vec * (resultant @ resultant / THICKNESS) / (got @ resultant)
    # remove what quadrature left unbalanced (a discrete load must be orthogonal to the rigid motions)
    mass = rigid.T @ rigid
    f -= rigid @ np.linalg.solve(mass, rigid.T @ f)
    big = sparse.bmat([[k, sparse.csr_matrix(rigid)], [sparse.csr_matrix(rigid.T), None]], format="csc")
    sol = spsolve(big, np.concatenate([f, np.zeros(3)]))[:basis.N]
    grad = basis.interpolate(sol).grad
    exx, eyy, exy = grad[0, 0], grad[1, 1], 0.5 * (grad[0, 1] + grad[1, 0])
    c = YOUNGS / (1 - POISSON ** 2)
    scalar = basis.with_element(ElementTriP1())
    sxx, syy, sxy = (scalar.project(v) for v in (c * (exx + POISSON * eyy), c * (eyy + POISSON * exx),
                                                  2 * shear * exy))
    return DiskStress(mesh.p, mesh.t, sxx, syy, sxy)


# ---------------------------------------------------------------- a family: scene, forces, stresses, image

@dataclass
class Family:
    """One family of photographs: the packing, the optics and the instrument's faults."""

    name: str
    seed: int
    radii_px: tuple           # (small, large)
    counts: tuple             # (small, large)
    width_px: float           # inside of the frame
    pixel_size: float         # m
    field: str                # dark or light
    peak_fringe_order: float  # at the most loaded contact (sets the platen load)
    bar_px: int = 40          # frame bars
    platen_px: int = 46
    margin_px: tuple = (60, 60, 60, 60)   # left, right, top, bottom; negative: the image edge cuts the frame off
    lip_px: float = 0.0       # the left bar's front lip hides this much of the disks against it
    albedo: float = 0.82      # disks in the particle channel
    leak: float = 0.05        # light through crossed (dark field) or lost by parallel (light field) polarisers
    cross_talk: tuple = (0.06, 0.08)   # fringe signal in red, particle signal in green
    vignetting: float = 0.25
    gradient: float = 0.15
    blur: tuple = ("gauss", 0.9)       # Gaussian sigma or defocus disk radius (px)
    dust: int = 10
    scratches: int = 3
    shot: float = 2e-4        # variance per unit intensity
    read: float = 0.004       # std


FAMILIES = (
    Family("family_a", 11, (44.0, 66.0), (14, 16), 600.0, 0.104e-3, "dark", 5.0, lip_px=6.0, leak=0.08),
    Family("family_b", 23, (42.0, 60.0), (14, 14), 700.0, 0.12e-3, "light", 3.0, bar_px=34, platen_px=40,
           margin_px=(50, -130, 50, 45), albedo=0.76, leak=0.08, cross_talk=(0.12, 0.15), vignetting=0.35,
           gradient=-0.2, blur=("defocus", 1.6), dust=14, scratches=4, shot=3e-4, read=0.006),
)


def _estimated_peak_order(fn, pk, contacts, px_m):
    """Hertz estimate of the largest fringe order, 2 tau_max = 0.6 p0 (used only to pick the platen load)."""
    best = 0.0
    for f, (i, j, _, _) in zip(fn, contacts):
        a = hertz_half_width(f, pk.radii[i] * px_m, None if isinstance(j, str) else pk.radii[j] * px_m)
        if a > 0:
            best = max(best, 0.6 * 2 * f / (np.pi * a * FRINGE_VALUE))
    return best


def build(fam: Family):
    """The packing, its contact forces and every disk's stresses for one family."""
    rng = np.random.default_rng(fam.seed)
    radii = rng.permutation(np.r_[np.full(fam.counts[0], fam.radii_px[0]), np.full(fam.counts[1], fam.radii_px[1])])
    soft, pk = relax_packing(rng, radii, fam.width_px)
    contacts = find_contacts(pk, soft=soft)
    state = rng.bit_generator.state
    fn, _, _ = static_forces(pk, contacts, 1.0, fam.pixel_size, rng)
    load = (fam.peak_fringe_order / _estimated_peak_order(fn, pk, contacts, fam.pixel_size)) ** 2
    rng.bit_generator.state = state     # the same tangential targets at the real load
    fn, ft, weight = static_forces(pk, contacts, load, fam.pixel_size, rng)
    stresses = []
    for d in range(radii.size):
        ang, nrm, tan, wid = [], [], [], []
        for k, (i, j, u, _) in enumerate(contacts):
            if d not in (i, j):
                continue
            v = u if d == i else -u
            other = j if d == i else i
            ang.append(np.arctan2(v[1], v[0]))
            nrm.append(fn[k])
            tan.append(ft[k])
            wid.append(hertz_half_width(fn[k], radii[d] * fam.pixel_size,
                                        None if isinstance(other, str) else radii[other] * fam.pixel_size))
        stresses.append(solve_disk(radii[d] * fam.pixel_size, ang, nrm, tan, wid,
                                   body_force=(0.0, -DENSITY * GRAVITY)))
    return pk, contacts, fn, ft, weight, stresses


def _frame_geometry(fam: Family, pk: Packing):
    """Image size and the world (px, y up, origin at the floor's left inner corner) to image offsets."""
    left, right, top, bottom = fam.margin_px
    ox = left + fam.bar_px
    oy = top + fam.platen_px + pk.top
    cols = int(round(ox + pk.width + fam.bar_px + right))
    rows = int(round(oy + fam.bar_px + bottom))
    return cols, rows, ox, oy


def _fine_grid(cols, rows, ox, oy):
    """World coordinates of the centres of the 3x-oversampled pixels."""
    c = (np.arange(cols * OVERSAMPLE) + 0.5) / OVERSAMPLE - 0.5
    r = (np.arange(rows * OVERSAMPLE) + 0.5) / OVERSAMPLE - 0.5
    return c - ox, oy - r


def polariscope(order, field, i0, leak):
    """Circular polariscope (Paper B eq. 9): dark field I0 sin^2(pi N), light field I0 cos^2(pi N), with ``leak``
    of the light getting through crossed polarisers (and lost through parallel ones)."""
    s2 = np.sin(np.pi * np.asarray(order)) ** 2
    return i0 * (leak + (1 - 2 * leak) * (s2 if field == "dark" else 1 - s2))


def render(fam: Family, pk: Packing, stresses, rng):
    """The photograph (uint8 RGB), and per disk its visible fraction, largest and centre fringe orders."""
    cols, rows, ox, oy = _frame_geometry(fam, pk)
    x, y = _fine_grid(cols, rows, ox, oy)
    part = np.full((y.size, x.size), 0.07, np.float32)
    light = 0.9
    fringe = np.full_like(part, polariscope(0.0, fam.field, light, fam.leak))
    owner = np.full(part.shape, -1, np.int16)
    max_order, centre_order = [], []
    for d, (centre, r) in enumerate(zip(pk.centres, pk.radii)):
        c0, c1 = np.searchsorted(x, [centre[0] - r - 1, centre[0] + r + 1])
        r0, r1 = np.searchsorted(-y, [-(centre[1] + r + 1), -(centre[1] - r - 1)])
        xx, yy = np.meshgrid(x[c0:c1] - centre[0], y[r0:r1] - centre[1])
        rho = np.hypot(xx, yy)
        inside = rho < r
        shrink = np.minimum(1.0, 0.997 * r / np.maximum(rho[inside], 1e-9))   # the mesh is a polygon in the circle
        diff = stresses[d].difference(xx[inside] * shrink * fam.pixel_size, yy[inside] * shrink * fam.pixel_size)
        order = np.nan_to_num(diff) * THICKNESS / FRINGE_VALUE
        max_order.append(float(stresses[d].nodal_difference.max() * THICKNESS / FRINGE_VALUE))
        centre_order.append(float(stresses[d].difference(np.zeros(1), np.zeros(1))[0] * THICKNESS / FRINGE_VALUE))
        optic = polariscope(order, fam.field, light * rng.uniform(0.93, 1.05), fam.leak)
        albedo = fam.albedo * rng.uniform(0.95, 1.05) * (1 - 0.35 * np.exp(-(r - rho[inside]) / 1.2))  # dark rim
        for img, val in ((part, albedo), (fringe, optic)):
            win = img[r0:r1, c0:c1]
            win[inside] = val
        owner[r0:r1, c0:c1][inside] = d
    # the frame (opaque aluminium, brushed): sides, floor, platen between the sides; the left lip over the disks
    yy, xx = np.meshgrid(y, x, indexing="ij")
    top_bar = pk.top + fam.platen_px
    frame = (((xx < fam.lip_px) & (xx > -fam.bar_px)) | ((xx > pk.width) & (xx < pk.width + fam.bar_px))) & \
        (yy > -fam.bar_px) & (yy < top_bar + 25)
    frame |= (yy < 0) & (yy > -fam.bar_px) & (xx > -fam.bar_px) & (xx < pk.width + fam.bar_px)
    frame |= (yy > pk.top) & (yy < top_bar) & (xx > 1) & (xx < pk.width - 1)
    brushed = 0.5 + 0.03 * np.sin(xx * 0.9 + 2 * np.sin(yy * 0.05))
    part[frame] = brushed[frame]
    fringe[frame] = 0.015
    owner[frame] = -2
    visible = np.array([(owner == d).sum() for d in range(pk.radii.size)], float)
    full = np.pi * (pk.radii * OVERSAMPLE) ** 2
    # down to the final resolution
    rgb = np.stack([part, fringe], -1).reshape(rows, OVERSAMPLE, cols, OVERSAMPLE, 2).mean((1, 3))
    return _instrument(fam, rgb, rng), np.minimum(visible / full, 1.0), np.array(max_order), np.array(centre_order)


def _instrument(fam: Family, img, rng):
    """Cross-talk, uneven light, scratches, lens blur, dust, noise and 8-bit quantisation of (particles, fringes)."""
    from skimage.draw import line_aa

    rows, cols = img.shape[:2]
    p, f = img[..., 0], img[..., 1]
    rgb = np.stack([p + fam.cross_talk[0] * f, f + fam.cross_talk[1] * p, 0.1 * p + 0.05 * f], -1)
    yy, xx = np.mgrid[0:rows, 0:cols]
    cx, cy = cols * rng.uniform(0.4, 0.6), rows * rng.uniform(0.4, 0.6)
    vign = 1 - fam.vignetting * ((xx - cx) ** 2 + (yy - cy) ** 2) / (0.25 * (rows ** 2 + cols ** 2))
    rgb *= (vign * (1 + fam.gradient * (xx / cols - 0.5)))[..., None]
    for _ in range(fam.scratches):      # on the polariscope's sheets: thin, faint, in focus before the lens
        r0, c0 = rng.integers(0, rows), rng.integers(0, cols)
        length, angle = rng.uniform(40, 160), rng.uniform(0, np.pi)
        rr, cc, val = line_aa(r0, c0, int(r0 + length * np.sin(angle)), int(c0 + length * np.cos(angle)))
        ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        rgb[rr[ok], cc[ok]] += (rng.choice([-1, 1]) * 0.12 * val[ok])[:, None]
    kind, size = fam.blur
    if kind == "gauss":
        rgb = ndimage.gaussian_filter(rgb, (size, size, 0))
    else:
        k = int(np.ceil(size))
        ky, kx = np.mgrid[-k:k + 1, -k:k + 1]
        psf = (np.hypot(kx, ky) <= size).astype(float)
        rgb = np.stack([ndimage.convolve(rgb[..., c], psf / psf.sum(), mode="nearest") for c in range(3)], -1)
    for _ in range(fam.dust):           # dust on the sensor's cover glass: soft dark blobs
        r0, c0, s = rng.uniform(0, rows), rng.uniform(0, cols), rng.uniform(1.5, 5.0)
        rgb *= (1 - rng.uniform(0.2, 0.6) * np.exp(-((yy - r0) ** 2 + (xx - c0) ** 2) / (2 * s ** 2)))[..., None]
    rgb = np.clip(rgb, 0, None)
    rgb = rgb + rng.normal(size=rgb.shape) * np.sqrt(fam.shot * rgb + fam.read ** 2)
    return np.round(np.clip(rgb, 0, 1) * 255).astype(np.uint8)


def force_on_a(u, fn, ft):
    """Force (N, x right, y up) of a contact on its disk ``a``: -F_n u + F_t t."""
    u = np.asarray(u, float)
    return -fn * u + ft * np.array([-u[1], u[0]])


def horizontal_cuts(pk: Packing, contacts, fn, ft, weight, heights):
    """Vertical load (N) carried across horizontal cuts by disk-disk contacts, and what statics says it must be.

    For the disks whose centres lie above a cut: disk load = platen load + their weight - the side walls'
    friction on them (y up).
    """
    out = []
    for h in heights:
        above = pk.centres[:, 1] > h
        load = friction = platen = 0.0
        for (i, j, u, _), n_, t_ in zip(contacts, fn, ft):
            fy = force_on_a(u, n_, t_)[1]
            if j in ("left", "right") and above[i]:
                friction += fy
            elif j == "platen":
                platen -= fy
            elif not isinstance(j, str) and above[i] != above[j]:
                load += fy if above[i] else -fy
        out.append(dict(height_px=float(h), disk_load_N=load, platen_N=platen,
                        weight_above_N=float(weight[above].sum()),
                        side_friction_above_N=friction))
    return out


def truth(fam: Family, pk, contacts, fn, ft, weight, visible, max_order, centre_order, stresses):
    """The ground truth of one photograph as a JSON-ready dict (conventions in this module's docstring)."""
    cols, rows, ox, oy = _frame_geometry(fam, pk)
    to_px = lambda p: [float(ox + p[0]), float(oy - p[1])]           # noqa: E731 (world px, y up -> col, row)

    def seen(p):
        c, r = to_px(p)
        inside = 0 <= c <= cols - 1 and 0 <= r <= rows - 1
        hidden = p[0] < fam.lip_px and p[1] < pk.top
        return bool(inside and not hidden)

    disks = [dict(id=d, centre_px=to_px(pk.centres[d]), radius_px=float(pk.radii[d]),
                  cut=bool(visible[d] < 0.999), visible_fraction=float(visible[d]), in_image=bool(visible[d] > 0),
                  weight_N=float(weight[d]),
                  max_fringe_order=float(max_order[d]), centre_fringe_order=float(centre_order[d]))
             for d in range(pk.radii.size)]
    cs = []
    for k, (i, j, u, _) in enumerate(contacts):
        point = pk.centres[i] + pk.radii[i] * u
        other = None if isinstance(j, str) else pk.radii[j] * fam.pixel_size
        half = hertz_half_width(fn[k], pk.radii[i] * fam.pixel_size, other)
        peak = 0.0
        for d, v in ((i, u), (j, -u)):
            if isinstance(d, str):
                continue
            st = stresses[d]
            near = np.hypot(*(st.points - (pk.radii[d] * fam.pixel_size * v)[:, None])) < 3 * max(half, 1e-5)
            peak = max(peak, float(st.nodal_difference[near].max() * THICKNESS / FRINGE_VALUE) if near.any() else 0.0)
        cs.append(dict(id=k, a=int(i), b=j if isinstance(j, str) else int(j), point_px=to_px(point),
                       angle_rad=float(np.arctan2(u[1], u[0])), normal_N=float(fn[k]), tangential_N=float(ft[k]),
                       force_on_a_N=force_on_a(u, fn[k], ft[k]).tolist(), half_width_px=half / fam.pixel_size,
                       at_coulomb_bound=bool(fn[k] > 0 and abs(ft[k]) >= 0.999 * MU * fn[k]),
                       peak_fringe_order=peak, visible=seen(point)))
    faces = {"left": ("col", ox, ox + fam.lip_px), "right": ("col", ox + pk.width, ox + pk.width),
             "floor": ("row", oy, oy), "platen": ("row", oy - pk.top, oy - pk.top)}
    walls = []
    for w in WALLS:
        total = sum((force_on_a(u, fn[k], ft[k]) for k, (i, j, u, _) in enumerate(contacts) if j == w), np.zeros(2))
        axis, face, edge = faces[w]
        walls.append(dict(name=w, force_on_disks_N=total.tolist(), contacts=sum(j == w for _, j, _, _ in contacts),
                          face_axis=axis, face_px=float(face), visible_edge_px=float(edge),
                          visible=bool(0 <= face <= (cols if axis == "col" else rows) - 1)))
    heights = np.linspace(0.15, 0.85, 8) * pk.top
    cuts = horizontal_cuts(pk, contacts, fn, ft, weight, heights)
    for c in cuts:
        c["row_px"] = float(oy - c.pop("height_px"))
    return dict(
        image="photo.png", generator="tests/data/photographs/make_photographs.py", seed=fam.seed,
        size_px=[cols, rows], pixel_size_m=fam.pixel_size, thickness_m=THICKNESS, fringe_value_N_per_m=FRINGE_VALUE,
        youngs_Pa=YOUNGS, poisson=POISSON, density_kg_per_m3=DENSITY, gravity_m_per_s2=GRAVITY, mu=MU,
        field=fam.field, particle_channel="red", fringe_channel="green",
        radius_range_px=[float(pk.radii.min()), float(pk.radii.max())],
        platen_load_N=float(-walls[3]["force_on_disks_N"][1]),
        conventions=("pixels (col, row), rows down, pixel centres at integers; forces (x right, y up) in N; "
                     "normal_N > 0 presses in; tangential_N counter-clockwise along the rim of a (and of b); "
                     "force on a = -normal u + tangential t, u from a's centre to the contact, t = u turned +90 deg; "
                     "angle_rad from +x, y up, seen from a; a wall's force_on_disks_N sums its contacts' forces"),
        optics=dict(leak=fam.leak, cross_talk_fringe_in_red=fam.cross_talk[0],
                    cross_talk_particles_in_green=fam.cross_talk[1], vignetting=fam.vignetting,
                    gradient=fam.gradient, blur=list(fam.blur), dust=fam.dust, scratches=fam.scratches,
                    shot_variance=fam.shot, read_std=fam.read, oversample=OVERSAMPLE, frame_lip_px=fam.lip_px),
        disks=disks, contacts=cs, walls=walls, horizontal_cuts=cuts)


def make(fam: Family, folder: Path = HERE):
    """Write ``photo.png`` and ``truth.json`` of one family under ``folder / fam.name``."""
    from PIL import Image

    pk, contacts, fn, ft, weight, stresses = build(fam)
    rng = np.random.default_rng(fam.seed + 1000)
    image, visible, max_order, centre_order = render(fam, pk, stresses, rng)
    out = folder / fam.name
    out.mkdir(parents=True, exist_ok=True)
    Image.fromarray(image).save(out / "photo.png", optimize=True)
    data = truth(fam, pk, contacts, fn, ft, weight, visible, max_order, centre_order, stresses)
    (out / "truth.json").write_text(json.dumps(data, indent=1) + "\n")
    return out


if __name__ == "__main__":
    for family in FAMILIES:
        print("wrote", make(family))

"""From a photograph of a packing to its contact-force network (what PeGS and pepe do, and the dynamic case).

The pipeline, each step usable alone:

1. ``detect.detect_disks`` on the particle image (or ``detect.read_disks_csv``);
2. :func:`find_contacts`: neighbours within a gap tolerance, kept where the
   fringe image shows a loaded contact (its G^2 above the noise's), plus
   contacts with the walls of a mask;
3. :func:`solve`: every disk fitted alone (``inversion.fit_disk``, in parallel,
   started from the G^2 at its contacts), then the network reconciled.  A contact
   seen from both its disks gets two estimates; Newton's third law says they are
   one force.  The joint solve is a global least squares over all disks' images,
   warm-started from the single fits, with each disk's balance kept exactly (or
   its acceleration free, ``dynamic``) and the two sides of every contact tied by
   a penalty of weight ``coupling``.  The mismatch of the two sides is reported per
   contact, before and after.

Sign conventions: a contact's normal force presses into both disks; its
tangential force is counter-clockwise along each disk's rim, the same number
seen from both sides (``disk.forces_at_angles``).  Pixel coordinates are
(column, row), rows growing downwards; angles are radians from +x with y up.
"""

from __future__ import annotations

import json
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import ndimage, sparse
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from granwave.photoelastic import detect, inversion
from granwave.photoelastic.detect import Disks
from granwave.files import atomic_write


@dataclass(frozen=True)
class Optics:
    """What turns fringes into newtons: the pixel scale, the disks' material and thickness."""

    px_per_m: float
    thickness: float
    fringe_value: float
    youngs: float
    poisson: float
    density: float = 1200.0
    field: str = "dark"

    def kwargs(self) -> dict:
        return dict(px_per_m=self.px_per_m, thickness=self.thickness, fringe_value=self.fringe_value,
                    youngs=self.youngs, poisson=self.poisson, field=self.field)


@dataclass
class Contacts:
    """Contacts of a packing: disk ``a[c]`` with disk ``b[c]``, or with wall ``-1 - b[c]`` where ``b[c] < 0``.

    ``angle_a`` / ``angle_b``: the contact's direction seen from each side (radians,
    y up; ``angle_b`` is nan for walls); ``signal``: its G^2; ``rejected``: the
    neighbour pairs whose fringe signal was below ``threshold``.
    """

    a: np.ndarray
    b: np.ndarray
    angle_a: np.ndarray
    angle_b: np.ndarray
    signal: np.ndarray
    threshold: float
    rejected: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int))

    @property
    def n(self) -> int:
        return int(self.a.size)

    def of_disk(self, d: int) -> list[tuple[int, float]]:
        """(contact, angle on disk d) of every contact of disk d."""
        out = [(c, float(self.angle_a[c])) for c in np.flatnonzero(self.a == d)]
        return out + [(c, float(self.angle_b[c])) for c in np.flatnonzero(self.b == d)]


def _direction(frm, to) -> float:
    return float(np.arctan2(-(to[1] - frm[1]), to[0] - frm[0]))        # image rows grow downwards


def noise_signal(fringe: np.ndarray) -> float:
    """G^2 of the image's own noise: sigma^2 for central differences of white noise of std sigma.

    sigma by Immerkaer's estimator (Comput. Vis. Image Underst. 64, 1996): the mean
    |Laplacian-difference| of the image, blind to its smooth content."""
    img = np.asarray(fringe, float)
    kernel = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]])
    lap = ndimage.convolve(img, kernel)[1:-1, 1:-1]
    sigma = np.sqrt(np.pi / 2) * np.abs(lap).mean() / 6.0
    return float(sigma) ** 2


def find_contacts(disks: Disks, fringe: np.ndarray, gap_px: float | None = None, walls: np.ndarray | None = None,
                  signal_factor: float = 4.0) -> Contacts:
    """Touching neighbours (rims within ``gap_px``) and disk-wall contacts, validated by the fringe signal.

    ``gap_px`` defaults to 0.15 of the median radius: generous, since detected
    radii err by a pixel or so and the fringe signal weeds out open gaps.

    A candidate is kept when the larger G^2 of its two sides
    (``inversion.contact_signal``) exceeds ``signal_factor`` times the noise's.
    ``walls`` is a boolean mask (True on walls and frames); each connected part is
    one wall, touching a disk whose rim comes within ``gap_px`` of it.
    """
    gap_px = 0.15 * float(np.median(disks.radii)) if gap_px is None else gap_px
    if not gap_px >= 0:
        raise ValueError(f"gap_px = {gap_px}: give a gap tolerance >= 0 pixels")
    c, r = disks.centres, disks.radii
    threshold = signal_factor * noise_signal(fringe)
    cand = []
    pairs = cKDTree(c).query_pairs(2 * r.max() + gap_px, output_type="ndarray") if disks.n > 1 else np.zeros((0, 2))
    for i, j in pairs:
        if np.hypot(*(c[j] - c[i])) - r[i] - r[j] <= gap_px:
            cand.append((int(i), int(j), _direction(c[i], c[j]), _direction(c[j], c[i])))
    if walls is not None:
        mask = np.asarray(walls, bool)
        if mask.shape != np.shape(fringe)[:2]:
            raise ValueError(f"wall mask {mask.shape} does not match the image {np.shape(fringe)[:2]}; give a mask "
                             "of the photograph's size")
        labels, n_walls = ndimage.label(mask)
        for w in range(1, n_walls + 1):
            dist, (iy, ix) = ndimage.distance_transform_edt(labels != w, return_indices=True)
            for i in range(disks.n):
                col, row = (int(np.clip(round(v), 0, s - 1)) for v, s in zip(c[i], mask.shape[::-1]))
                if dist[row, col] <= r[i] + gap_px:
                    cand.append((i, -w, _direction(c[i], (ix[row, col], iy[row, col])), np.nan))
    img = np.asarray(fringe, float)

    def signal(d, angle):             # on the disk's own window: the cost does not grow with the image
        win, centre, _ = _crop(img, c[d], r[d])
        return inversion.contact_signal(win, centre, r[d], [angle])[0]
    keep, rejected, sig = [], [], []
    for i, j, ai, aj in cand:
        s = signal(i, ai)
        if j >= 0:
            s = max(s, signal(j, aj))
        (keep if s > threshold else rejected).append((i, j, ai, aj))
        if s > threshold:
            sig.append(s)
    k = np.array(keep, float).reshape(-1, 4)
    return Contacts(k[:, 0].astype(int), k[:, 1].astype(int), k[:, 2], k[:, 3], np.array(sig), threshold,
                    np.array([(i, j) for i, j, _, _ in rejected], int).reshape(-1, 2))


@dataclass
class Network:
    """The force network: per contact its normal and tangential force (N) with their standard errors.

    ``mismatch_before`` / ``mismatch_after``: |difference| (N) of the force a
    contact carries as seen from its two disks, from the single-disk fits and
    after the joint solve (nan for wall contacts and unfitted disks).  Per disk:
    ``fitted`` (False where it has too few contacts to solve), ``rms`` the rms of
    its residual image, ``model`` its fitted fringe image.
    """

    disks: Disks
    contacts: Contacts
    optics: Optics
    normal: np.ndarray
    tangential: np.ndarray
    sigma_normal: np.ndarray
    sigma_tangential: np.ndarray
    mismatch_before: np.ndarray
    mismatch_after: np.ndarray
    fitted: np.ndarray
    rms: np.ndarray
    fitted_image: np.ndarray
    dynamic: bool

    def rows(self) -> list[dict]:
        out = []
        for k in range(self.contacts.n):
            a, b = int(self.contacts.a[k]), int(self.contacts.b[k])
            out.append({"contact": k, "disk_a": a, "disk_b": b if b >= 0 else None, "wall": -1 - b if b < 0 else None,
                        "angle_a_deg": float(np.degrees(self.contacts.angle_a[k])),
                        "normal_N": float(self.normal[k]), "sigma_normal_N": float(self.sigma_normal[k]),
                        "tangential_N": float(self.tangential[k]),
                        "sigma_tangential_N": float(self.sigma_tangential[k]),
                        "mismatch_before_N": float(self.mismatch_before[k]),
                        "mismatch_after_N": float(self.mismatch_after[k])})
        return out

    def write(self, folder: str | Path) -> dict[str, Path]:
        """network.csv (one row per contact), network.json (disks and contacts)."""
        import csv

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        rows = self.rows()
        keys = list(rows[0]) if rows else ["contact"]

        def write_csv(path):
            with path.open("w", newline="") as fh:
                w = csv.DictWriter(fh, keys)
                w.writeheader()
                w.writerows({k: ("" if v is None else v) for k, v in r.items()} for r in rows)
        atomic_write(folder / "network.csv", write_csv)
        ppm = self.optics.px_per_m
        disks = [{"disk": d, "x_px": float(self.disks.centres[d, 0]), "y_px": float(self.disks.centres[d, 1]),
                  "r_px": float(self.disks.radii[d]), "r_m": float(self.disks.radii[d] / ppm),
                  "fitted": bool(self.fitted[d]), "rms": float(self.rms[d])} for d in range(self.disks.n)]
        atomic_write(folder / "network.json", lambda p: p.write_text(json.dumps(
            {"optics": self.optics.__dict__, "dynamic": self.dynamic, "disks": disks, "contacts": rows},
            indent=1, default=lambda x: None if x != x else x)))
        return {"csv": folder / "network.csv", "json": folder / "network.json"}


def _crop(image, centre, radius, pad: int = 3):
    """The disk's window of the image, and its centre in the window's pixels."""
    c0 = max(0, int(np.floor(centre[0] - radius)) - pad)
    r0 = max(0, int(np.floor(centre[1] - radius)) - pad)
    c1 = min(image.shape[1], int(np.ceil(centre[0] + radius)) + pad + 1)
    r1 = min(image.shape[0], int(np.ceil(centre[1] + radius)) + pad + 1)
    return image[r0:r1, c0:c1], (centre[0] - c0, centre[1] - r0), (r0, c0)


class _Cached:
    """A disk model whose last two residuals are kept: a finite-difference step that does not move this disk's
    forces costs nothing."""

    def __init__(self, model):
        self.model = model
        self.memo: list[tuple[bytes, np.ndarray]] = []

    def residual(self, q):
        key = np.asarray(q, float).tobytes()
        for k, v in self.memo:
            if k == key:
                return v
        v = self.model.residual(q)
        self.memo = (self.memo + [(key, v)])[-2:]
        return v


def solve(fringe: np.ndarray, disks: Disks, contacts: Contacts, optics: Optics, dynamic: bool = False,
          tangential: bool = True, joint: bool = True, coupling: float = 10.0, threads: int = 2,
          max_force: float = 5000.0, progress=None) -> Network:
    """Every disk's contact forces from the fringe image, then the network reconciled (module docstring).

    ``dynamic``: disks may accelerate (a frame taken during a pulse); static
    disks need two contacts, dynamic ones one.  ``coupling`` weighs Newton's third
    law against the images in the joint solve.  ``progress(done, total)`` is called
    as disks are fitted.
    """
    img = np.asarray(fringe, float)
    need = 1 if dynamic else 2
    per_disk = [contacts.of_disk(d) for d in range(disks.n)]
    todo = [d for d in range(disks.n) if len(per_disk[d]) >= need]
    windows = {}
    for d in todo:
        win, centre, _ = _crop(img, disks.centres[d], disks.radii[d])
        windows[d] = inversion.DiskImage(win, centre, float(disks.radii[d]), np.array([a for _, a in per_disk[d]]))
    kw = optics.kwargs() | dict(tangential=tangential, dynamic=dynamic)
    built = {d: inversion.disk_model(windows[d], **kw) for d in todo}      # for the single fits and the joint solve
    done = [0]

    def fit(d):
        f = inversion.fit_model(windows[d], *built[d], dynamic, max_force=max_force)
        done[0] += 1
        if progress:
            progress(done[0], len(todo))
        return f

    pool = ThreadPoolExecutor(max_workers=threads)
    try:
        fits = dict(zip(todo, pool.map(fit, todo)))
        models = {d: _Cached(built[d][0]) for d in todo}
        return _solve(img, disks, contacts, optics, dynamic, joint, coupling, per_disk, todo, models, fits, pool)
    finally:
        pool.shutdown()


def _solve(img, disks, contacts, optics, dynamic, joint, coupling, per_disk, todo, models, fits, pool):
    """The joint solve and the network, from the single-disk fits and their cached models (see :func:`solve`)."""
    slot = {}                                 # (contact, disk) -> index of that contact among the disk's
    for d in todo:
        for k, (c, _) in enumerate(per_disk[d]):
            slot[(c, d)] = k
    cols, start = {}, 0
    for d in todo:
        n = models[d].model.basis.shape[1]
        cols[d] = np.arange(start, start + n)
        start += n
    z0 = np.concatenate([fits[d].coordinates for d in todo]) if todo else np.zeros(0)
    shared = [c for c in range(contacts.n) if contacts.b[c] >= 0 and contacts.a[c] in models
              and contacts.b[c] in models]

    def side(z, c, d):
        """(F_n, F_t) of contact c as disk d sees it, and its linear map from z."""
        m = models[d].model
        k, K = slot[(c, d)], m.angles.size
        rows = m.basis[[k, K + k]]
        return m.offset[[k, K + k]] + rows @ z[cols[d]], rows

    before = _mismatch(z0, shared, contacts, side)
    scale = max(np.median(np.abs(np.concatenate([fits[d].normal for d in todo]))) if todo else 1.0, 1.0)
    weight = coupling * np.sqrt(np.mean([models[d].model.mask.sum() for d in todo])) / scale if todo else 0.0

    def residual(z):
        parts = list(pool.map(lambda d: models[d].residual(z[cols[d]]), todo))
        for c in shared:
            pa, _ = side(z, c, int(contacts.a[c]))
            pb, _ = side(z, c, int(contacts.b[c]))
            parts.append(weight * (pa - pb))
        return np.concatenate(parts) if parts else np.zeros(0)

    z = z0
    jac = None
    if joint and shared:
        pattern = _sparsity(todo, models, cols, shared, contacts, start)
        sol = least_squares(residual, z0, jac_sparsity=pattern, x_scale=scale, diff_step=1e-4, method="trf",
                            tr_solver="lsmr")
        z, jac = sol.x, sol.jac
    res = residual(z)
    after = _mismatch(z, shared, contacts, side) if joint else before
    if jac is None and todo:
        jac = sparse.csr_matrix(_dense_jacobian(residual, z, scale))
    cov = _covariance(jac, res, z.size) if todo else np.zeros((0, 0))
    normal, tang, sn, st = (np.full(contacts.n, np.nan) for _ in range(4))
    for c in range(contacts.n):
        sides = [int(contacts.a[c])] + ([int(contacts.b[c])] if contacts.b[c] >= 0 else [])
        sides = [d for d in sides if d in models]
        if not sides:
            continue
        g = np.zeros((2, z.size))
        value = np.zeros(2)
        for d in sides:
            p, rows = side(z, c, d)
            value += p / len(sides)
            g[:, cols[d]] += rows / len(sides)
        normal[c], tang[c] = value
        var = np.einsum("ij,jk,ik->i", g, cov, g)
        sn[c], st[c] = np.sqrt(np.maximum(var, 0.0))
    rms = np.full(disks.n, np.nan)
    fitted_image = np.full(img.shape, np.nan)
    for d in todo:
        m = models[d].model
        r_d = m.residual(z[cols[d]])
        rms[d] = float(np.sqrt(np.mean(r_d ** 2)))
        _, _, (r0, c0) = _crop(img, disks.centres[d], disks.radii[d])
        rr, cc = np.nonzero(m.mask)
        fitted_image[r0 + rr, c0 + cc] = m.intensity(z[cols[d]])
    fitted = np.zeros(disks.n, bool)
    fitted[todo] = True
    return Network(disks, contacts, optics, normal, tang, sn, st, before, after, fitted, rms, fitted_image, dynamic)


def _mismatch(z, shared, contacts, side) -> np.ndarray:
    out = np.full(contacts.n, np.nan)
    for c in shared:
        pa, _ = side(z, c, int(contacts.a[c]))
        pb, _ = side(z, c, int(contacts.b[c]))
        out[c] = float(np.hypot(*(pa - pb)))
    return out


def _sparsity(todo, models, cols, shared, contacts, n_cols):
    """Which unknowns each residual depends on: a disk's pixels on its own forces, a tie on its two disks'."""
    rows, cidx, r0 = [], [], 0
    for d in todo:
        n_px = int(models[d].model.mask.sum())
        rr, cc = np.meshgrid(np.arange(r0, r0 + n_px), cols[d], indexing="ij")
        rows.append(rr.ravel())
        cidx.append(cc.ravel())
        r0 += n_px
    for c in shared:
        both = np.concatenate([cols[int(contacts.a[c])], cols[int(contacts.b[c])]])
        for k in range(2):
            rows.append(np.full(both.size, r0 + k))
            cidx.append(both)
        r0 += 2
    rows, cidx = np.concatenate(rows), np.concatenate(cidx)
    return sparse.csr_matrix((np.ones(rows.size), (rows, cidx)), shape=(r0, n_cols))


def _dense_jacobian(fun, z, scale):
    f0 = fun(z)
    out = np.empty((f0.size, z.size))
    for k in range(z.size):
        h = 1e-4 * max(abs(z[k]), scale)
        step = z.copy()
        step[k] += h
        out[:, k] = (fun(step) - f0) / h
    return out


def _covariance(jac, res, n) -> np.ndarray:
    """s^2 (J^T J)^-1, s^2 the residual variance: the unknowns' covariance of a least-squares fit."""
    jtj = (jac.T @ jac)
    jtj = jtj.toarray() if sparse.issparse(jtj) else np.asarray(jtj)
    dof = max(res.size - n, 1)
    return float(res @ res) / dof * np.linalg.pinv(jtj)


def flatten(fringe: np.ndarray, particles: np.ndarray, disks: Disks) -> np.ndarray:
    """The fringe image divided by each disk's lighting, read off the particle image.

    Under uneven light a disk's particle-image brightness and its fringes' full
    scale fall together; each disk's pixels are divided by its median particle
    brightness over the brightest disk's, so sin^2 (pi N) again spans 0..1.
    """
    img = np.asarray(fringe, float).copy()
    rows, cols = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    light = np.zeros(disks.n)
    masks = []
    for d in range(disks.n):
        win = (slice(max(0, int(disks.centres[d, 1] - disks.radii[d]) - 1), int(disks.centres[d, 1] + disks.radii[d]) + 2),
               slice(max(0, int(disks.centres[d, 0] - disks.radii[d]) - 1), int(disks.centres[d, 0] + disks.radii[d]) + 2))
        inside = np.hypot(cols[win] - disks.centres[d, 0], rows[win] - disks.centres[d, 1]) < 0.9 * disks.radii[d]
        masks.append((win, inside))
        light[d] = np.median(particles[win][inside]) if inside.any() else np.nan
    top = np.nanmax(light)
    if not top > 0:
        raise ValueError("flatten: the particle image is dark inside every disk; check the particle channel")
    for (win, inside), li in zip(masks, light):
        if li > 0:
            img[win][inside] = fringe[win][inside] * top / li
    return np.clip(img, 0.0, 1.0)


def solve_photograph(particles: np.ndarray, fringe: np.ndarray, radius_px: tuple[float, float] | None,
                     optics: Optics, disks: Disks | None = None, walls: np.ndarray | None = None,
                     dynamic: bool = False, flat: bool = True, progress=None, **solve_kw) -> Network:
    """The whole pipeline on a photograph's two channels (or two images): detect, contact, solve, reconcile.

    Give ``radius_px = (min, max)`` to detect the disks, or ``disks`` to use known
    ones.  ``flat`` divides out uneven lighting (:func:`flatten`).
    """
    particles = np.asarray(particles, float)
    fringe = np.asarray(fringe, float)
    if particles.shape != fringe.shape:
        raise ValueError(f"the particle image {particles.shape} and the fringe image {fringe.shape} differ in "
                         "size; give two images of the same scene, or one colour photograph")
    if disks is None:
        if radius_px is None:
            raise ValueError("give the disks' radius range in pixels, or a disk file")
        disks = detect.detect_disks(particles, radius_px)
    image = flatten(fringe, particles, disks) if flat else fringe
    contacts = find_contacts(disks, image, walls=walls)
    if contacts.n == 0:
        raise ValueError(f"{disks.n} disks but no loaded contact: the fringe image shows no load above its noise; "
                         "check the fringe channel, or the gap tolerance")
    return solve(image, disks, contacts, optics, dynamic=dynamic, progress=progress, **solve_kw)


def fringe_value_from_load(network: Network, contacts, known_load: float) -> float:
    """Calibration: the fringe value that makes the named contacts carry ``known_load`` (N) in all.

    Fringe order scales with F / f_sigma, so refitting is not needed: the value
    used times the known load over the fitted one.  The contacts of a Brazil disk's
    two loading points (give their mean: half their sum), or the walls' contacts
    against a measured total wall force.
    """
    fitted = float(np.nansum(network.normal[np.asarray(contacts, int)]))
    if not fitted > 0 or not known_load > 0:
        raise ValueError(f"calibration: the fitted load {fitted:.4g} N and the known load {known_load:.4g} N must "
                         "both be > 0")
    return network.optics.fringe_value * known_load / fitted


def figures(network: Network, photo: np.ndarray, fringe: np.ndarray, folder: str | Path) -> list[Path]:
    """detection.png (the disks found, over the photograph), network.png (contact forces as lines whose width
    grows with force) and fringes.png (observed and fitted fringes side by side)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    d, c = network.disks, network.contacts
    show = np.asarray(photo)
    paths = []
    fig, ax = plt.subplots(figsize=(8, 8 * show.shape[0] / show.shape[1]))
    ax.imshow(show, cmap="gray")
    for k in range(d.n):
        ax.add_patch(Circle(d.centres[k], d.radii[k], fill=False, color="cyan", lw=1))
        ax.text(*d.centres[k], str(k), color="yellow", ha="center", va="center", fontsize=7)
    ax.set_axis_off()
    ax.set_title(f"{d.n} disks detected")
    paths.append(folder / "detection.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(8, 8 * show.shape[0] / show.shape[1]))
    ax.imshow(show, cmap="gray", alpha=0.6)
    top = np.nanmax(np.abs(network.normal)) if c.n else 1.0
    for k in range(c.n):
        if not np.isfinite(network.normal[k]) or network.normal[k] <= 0:
            continue
        a = int(c.a[k])
        start = d.centres[a]
        if c.b[k] >= 0:
            end = d.centres[int(c.b[k])]
        else:
            end = start + d.radii[a] * np.array([np.cos(c.angle_a[k]), -np.sin(c.angle_a[k])])
        ax.plot([start[0], end[0]], [start[1], end[1]], color="red", lw=0.5 + 6 * network.normal[k] / top,
                solid_capstyle="round")
    ax.set_axis_off()
    ax.set_title(f"contact forces (widest line {top:.3g} N)")
    paths.append(folder / "network.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(12, 6 * show.shape[0] / show.shape[1]))
    axes[0].imshow(fringe, cmap="gray", vmin=0, vmax=1)
    axes[0].set_title("observed fringes")
    axes[1].imshow(np.nan_to_num(network.fitted_image, nan=0.0), cmap="gray", vmin=0, vmax=1)
    axes[1].set_title("fitted fringes")
    for ax in axes:
        ax.set_axis_off()
    paths.append(folder / "fringes.png")
    fig.savefig(paths[-1], dpi=120, bbox_inches="tight")
    plt.close(fig)
    return paths

"""From a photograph of a packing to its contact-force network (what PeGS and pepe do, and the dynamic case).

The pipeline, each step usable alone:

1. ``detect.detect_disks`` on the particle image (or ``detect.read_disks_csv``),
   and ``detect.detect_walls``, the frame's straight edges (or a wall mask);
2. :func:`find_contacts`: neighbours within a gap tolerance, kept where the
   fringe image shows a loaded contact (its G^2 above the noise's), plus
   contacts with the walls;
3. :func:`solve`: every disk fitted alone (``inversion.fit_disk``, in parallel,
   started from the G^2 at its contacts, within the limits of a dry contact),
   then the network reconciled.  A contact seen from both its disks gets two
   estimates; Newton's third law says they are one force.  The joint solve is a
   bounded least squares over all disks' images, warm-started from the single
   fits, with one force per contact shared by its two disks, one light for the
   whole image, and each disk's balance as weighted rows (or its acceleration
   free, ``dynamic``).  The mismatch of the two sides before it, what is left of
   each disk's balance after it, the load across cuts and the wall totals are
   ``Network.checks``.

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
from scipy import ndimage
from scipy.spatial import cKDTree

from granwave.files import atomic_write
from granwave.photoelastic import detect, inversion
from granwave.photoelastic.detect import Disks
from granwave.photoelastic.inversion import bounded_lsq, covariance, force_jacobian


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
    blur_px: float = 0.0          # the lens's blur, a Gaussian sigma in pixels

    def kwargs(self) -> dict:
        return dict(px_per_m=self.px_per_m, thickness=self.thickness, fringe_value=self.fringe_value,
                    youngs=self.youngs, poisson=self.poisson, field=self.field, blur_px=self.blur_px)


@dataclass
class Contacts:
    """Contacts of a packing: disk ``a[c]`` with disk ``b[c]``, or with wall ``-1 - b[c]`` where ``b[c] < 0``.

    ``angle_a`` / ``angle_b``: the contact's direction seen from each side (radians,
    y up; ``angle_b`` is nan for walls); ``signal``: its G^2; ``rejected``: the
    neighbour pairs whose fringe signal was below ``threshold``; ``walls``: what
    each wall is (``wall_kind``).
    """

    a: np.ndarray
    b: np.ndarray
    angle_a: np.ndarray
    angle_b: np.ndarray
    signal: np.ndarray
    threshold: float
    rejected: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), int))
    walls: list = field(default_factory=list)     # per wall: source (mask, edge), kind, inward normal (x, y up)
    hidden: np.ndarray | None = None               # per contact: its point lies behind a wall's edge, out of sight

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

    sigma from Immerkaer's Laplacian-difference (Comput. Vis. Image Underst. 64,
    1996), blind to the image's smooth content, taken by its median rather than
    its mean (std = 1.4826 median |.| for Gaussian noise) so that disk edges, dust
    and scratches do not count as noise."""
    img = np.asarray(fringe, float)
    kernel = np.array([[1.0, -2.0, 1.0], [-2.0, 4.0, -2.0], [1.0, -2.0, 1.0]])
    lap = ndimage.convolve(img, kernel)[1:-1, 1:-1]
    sigma = 1.4826 * np.median(np.abs(lap)) / 6.0
    return float(sigma) ** 2


CONTACT_REACH = 0.1        # the G^2 that validates a contact is taken within this many radii of it, where a
                           # load below one fringe still shows (farther, the disk's own field dilutes it)


def wall_kind(normal_xy) -> str:
    """floor, platen, left or right from a wall's inward normal (x, y up); "wall" when it is slanted."""
    nx, ny = normal_xy
    if abs(ny) >= 0.9:
        return "floor" if ny > 0 else "platen"
    if abs(nx) >= 0.9:
        return "left" if nx > 0 else "right"
    return "wall"


def find_contacts(disks: Disks, fringe: np.ndarray, gap_px: float | None = None, walls: np.ndarray | None = None,
                  signal_factor: float = 4.0, lines: list | None = None) -> Contacts:
    """Touching neighbours (rims within ``gap_px``) and disk-wall contacts, validated by the fringe signal.

    ``gap_px`` defaults to 0.15 of the median radius: generous, since detected
    radii err by a pixel or so and the fringe signal weeds out open gaps.

    A candidate is kept when the larger G^2 of its two sides
    (``inversion.contact_signal`` within CONTACT_REACH radii of the contact)
    exceeds ``signal_factor`` times the noise's.
    ``walls`` is a boolean mask (True on walls and frames); each connected part is
    one wall, touching a disk whose rim comes within ``gap_px`` of it.  ``lines``:
    straight walls (``detect.Wall``, from ``detect.detect_walls``), touching a disk
    whose rim comes within ``gap_px`` of the line, or crosses it.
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
    info = []
    if walls is not None:
        mask = np.asarray(walls, bool)
        if mask.shape != np.shape(fringe)[:2]:
            raise ValueError(f"--mask: the wall mask is {mask.shape[1]} x {mask.shape[0]} px but the photograph "
                             f"{np.shape(fringe)[1]} x {np.shape(fringe)[0]}; give a mask of the photograph's size")
        labels, n_walls = ndimage.label(mask)
        for w in range(1, n_walls + 1):
            dist, (iy, ix) = ndimage.distance_transform_edt(labels != w, return_indices=True)
            dirs = []
            for i in range(disks.n):
                col, row = (int(np.clip(round(v), 0, s - 1)) for v, s in zip(c[i], mask.shape[::-1]))
                if dist[row, col] <= r[i] + gap_px:
                    a = _direction(c[i], (ix[row, col], iy[row, col]))
                    cand.append((i, -len(info) - 1, a, np.nan))
                    dirs.append((np.cos(a), np.sin(a)))
            inward = -np.mean(dirs, axis=0) if dirs else np.array([np.nan, np.nan])
            inward = inward / np.hypot(*inward) if dirs and np.hypot(*inward) > 0 else inward
            info.append({"source": "mask", "kind": wall_kind(inward) if dirs else "wall",
                         "normal_xy": inward.tolist()})
    behind = set()
    for wall in lines or []:
        dist = wall.distance(c) - r
        t = wall.along(c)
        near = (dist <= gap_px) & (t >= -r) & (t <= wall.length + r)
        a = float(np.arctan2(wall.normal[1], -wall.normal[0]))      # towards the wall, y up
        for i in np.flatnonzero(near):
            cand.append((int(i), -len(info) - 1, a, np.nan))
            if dist[i] < -1.0:                     # the wall's edge covers the disk's rim there
                behind.add((int(i), -len(info) - 1))
        inward = [float(wall.normal[0]), float(-wall.normal[1])]
        info.append({"source": "edge", "kind": wall_kind(inward), "normal_xy": inward,
                     "p0_px": wall.p0.tolist(), "p1_px": wall.p1.tolist()})
    img = np.asarray(fringe, float)

    def signal(d, angle):             # on the disk's own window: the cost does not grow with the image
        win, centre, _ = _crop(img, c[d], r[d])
        return inversion.contact_signal(win, centre, r[d], [angle], reach=CONTACT_REACH)[0]
    keep, rejected, sig = [], [], []
    for i, j, ai, aj in cand:
        s = signal(i, ai)
        if j >= 0:
            s = max(s, signal(j, aj))
        (keep if s > threshold else rejected).append((i, j, ai, aj))
        if s > threshold:
            sig.append(s)
    k = np.array(keep, float).reshape(-1, 4)
    hidden = np.array([(int(i), int(j)) in behind for i, j, _, _ in keep], bool)
    return Contacts(k[:, 0].astype(int), k[:, 1].astype(int), k[:, 2], k[:, 3], np.array(sig), threshold,
                    np.array([(i, j) for i, j, _, _ in rejected], int).reshape(-1, 2), info, hidden)


JOINT_BALANCE = 1.0
UNCERTAIN = 0.25           # a force whose standard uncertainty exceeds this share of it is flagged "uncertain"
MOST_AT_BOUND = 0.5        # above this share of contacts on a bound, the fit warns
MISFIT = 5.0               # a disk whose rms exceeds this many times the median disk's is flagged "misfit"
NOISE_SHARE = 0.03         # network.png draws no chain for a force below this share of the largest


@dataclass
class Network:
    """The force network: per contact its normal and tangential force (N) with their standard uncertainties.

    ``mismatch_before`` / ``mismatch_after``: |difference| (N) of the force a
    contact carries as seen from its two disks, from the single-disk fits and
    after the joint solve (which shares one force per contact, so 0; nan for wall
    contacts and unfitted disks).  ``bound`` per contact: "normal" (no load
    within the limits), "coulomb" (sliding) or "".  Per disk: ``fitted`` (False
    where it has too few contacts to solve), ``rms`` of its residual image,
    ``balance_before`` / ``balance_after`` its net force (x, y) and moment / R (N)
    from the single fit and the joint solve (the d'Alembert force when
    ``dynamic``), its fitted ``light`` and ``background``; ``fitted_image`` the
    model.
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
    limits: inversion.Limits = field(default_factory=inversion.Limits)
    bound: list = field(default_factory=list)
    balance_before: np.ndarray | None = None
    balance_after: np.ndarray | None = None
    light: np.ndarray | None = None
    background: np.ndarray | None = None
    missed: list = field(default_factory=list)

    def status(self) -> list[str]:
        """Per contact what granwave can tell of it: "ok"; "no load" (F_n on its lower bound); "sliding" (F_t on
        the Coulomb bound: the friction is the bound, not a measurement); "uncertain" (uncertainty above
        UNCERTAIN of the force); "hidden" (its point lies behind a frame's edge: the force is read from the rest
        of the disk); "misfit" (a disk of it is one the model cannot draw, ``disk_flags``: its force is no
        measurement); "unsolved" (neither disk fitted)."""
        out = []
        hidden = self.contacts.hidden
        misfit = {d for d, f in enumerate(self.disk_flags()) if f == "misfit"}
        for k in range(self.contacts.n):
            b = self.bound[k] if k < len(self.bound) else ""
            if not np.isfinite(self.normal[k]):
                out.append("unsolved")
            elif {int(self.contacts.a[k]), int(self.contacts.b[k])} & misfit:
                out.append("misfit")
            elif hidden is not None and hidden[k]:
                out.append("hidden")
            elif b == "normal":
                out.append("no load")
            elif self.sigma_normal[k] > UNCERTAIN * abs(self.normal[k]):
                out.append("uncertain")
            elif b == "coulomb":
                out.append("sliding")
            else:
                out.append("ok")
        return out

    def disk_flags(self) -> list[str]:
        """Per disk: "not solved" (too few contacts to fit), "misfit" (its rms above MISFIT times the median
        solved disk's: a load the model does not know of, a bad outline, a wrong contact) or ""."""
        solved = self.fitted & np.isfinite(self.rms)
        med = float(np.median(self.rms[solved])) if solved.any() else np.nan
        return ["not solved" if not solved[d] else ("misfit" if self.rms[d] > MISFIT * med else "")
                for d in range(self.disks.n)]

    def failures(self) -> list[str]:
        """What did not work, one line each, for the terminal: disks the model cannot draw (also ``warnings``),
        disks not solved, contacts on a bound, uncertain contacts."""
        out = self._disk_failures()
        status = self.status()
        for which, word in (("normal", "no load"), ("coulomb", "sliding")):
            ks = [k for k in range(self.contacts.n) if k < len(self.bound) and self.bound[k] == which
                  and np.isfinite(self.normal[k])]
            if ks:
                out.append(f"{len(ks)} contacts on the {'F_n >= -cohesion' if which == 'normal' else 'Coulomb'} "
                           f"bound ({word}): contacts " + ", ".join(map(str, ks)))
        n_unsure = status.count("uncertain")
        if n_unsure:
            out.append(f"{n_unsure} of {self.contacts.n} contacts uncertain (uncertainty above "
                       f"{UNCERTAIN:.0%} of the force)")
        return out

    def _disk_failures(self) -> list[str]:
        flags = self.disk_flags()
        out = []
        bad = [d for d, f in enumerate(flags) if f == "misfit"]
        if bad:
            med = float(np.median(self.rms[[f != "not solved" for f in flags]]))
            out.append(f"{len(bad)} disks fit badly (rms above {MISFIT:g}x the median {med:.3g}): "
                       + ", ".join(f"disk {d} rms {self.rms[d]:.3g}" for d in bad)
                       + "; their contacts are marked misfit, not measured (a load, contact or outline the model "
                       "does not know of)")
        lost = [d for d, f in enumerate(flags) if f == "not solved"]
        if lost:
            out.append(f"{len(lost)} disks not solved (too few loaded contacts found): disks "
                       + ", ".join(map(str, lost)))
        return out

    def force_on_disk_a(self, k: int) -> np.ndarray:
        """The force (x, y up; N) contact k exerts on its disk ``a``."""
        a = self.contacts.angle_a[k]
        u, t = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
        return -self.normal[k] * u + self.tangential[k] * t

    def rows(self) -> list[dict]:
        out = []
        status = self.status()
        for k in range(self.contacts.n):
            a, b = int(self.contacts.a[k]), int(self.contacts.b[k])
            out.append({"contact": k, "disk_a": a, "disk_b": b if b >= 0 else None, "wall": -1 - b if b < 0 else None,
                        "angle_a_deg": float(np.degrees(self.contacts.angle_a[k])),
                        "normal_N": float(self.normal[k]), "sigma_normal_N": float(self.sigma_normal[k]),
                        "tangential_N": float(self.tangential[k]),
                        "sigma_tangential_N": float(self.sigma_tangential[k]),
                        "mismatch_before_N": float(self.mismatch_before[k]),
                        "mismatch_after_N": float(self.mismatch_after[k]),
                        "bound": self.bound[k] if k < len(self.bound) else "", "status": status[k]})
        return out

    def cut_loads(self, n_cuts: int = 7) -> dict:
        """The load carried across horizontal and vertical cuts between the disks' centres.

        A horizontal cut at row y parts the disks whose centres lie above it from
        those below; the load across it is the sum of the vertical forces the lower
        part exerts on the upper through the contacts that cross it (N, pushing up
        > 0), with its uncertainty from the contacts' (added in quadrature).  In a
        packing compressed between a platen and a floor, with light disks and
        frictionless sides, statics asks the same load at every height.  Vertical
        cuts likewise, the horizontal load (pushing left > 0).
        """
        c, d = self.contacts, self.disks
        ok = [k for k in range(c.n) if c.b[k] >= 0 and np.isfinite(self.normal[k])]
        forces = {k: self.force_on_disk_a(k) for k in ok}
        out = {}
        for name, axis, comp in (("horizontal", 1, 1), ("vertical", 0, 0)):
            pos = d.centres[:, axis]
            lines = np.linspace(pos.min(), pos.max(), n_cuts + 2)[1:-1] if d.n > 1 else []
            table = []
            for y in lines:
                load, var, n = 0.0, 0.0, 0
                for k in ok:
                    pa, pb = pos[c.a[k]], pos[c.b[k]]
                    if (pa - y) * (pb - y) >= 0:
                        continue
                    # the upper (left) part: rows (columns) below the cut line's
                    sign = 1.0 if pa < y else -1.0
                    f = sign * forces[k][comp] * (1.0 if axis == 1 else -1.0)
                    load += f
                    var += self.sigma_normal[k] ** 2 + self.sigma_tangential[k] ** 2
                    n += 1
                if n:
                    table.append({("row_px" if axis == 1 else "col_px"): float(y),
                                  ("height_m" if axis == 1 else "x_m"): float(
                                      ((d.centres[:, 1].max() - y) if axis == 1 else (y - d.centres[:, 0].min()))
                                      / self.optics.px_per_m),
                                  "load_N": float(load), "sigma_N": float(np.sqrt(var)), "contacts": n})
            loads = np.array([r["load_N"] for r in table])
            out[name] = {"cuts": table, "spread": float(np.ptp(loads) / abs(loads.mean()))
                         if loads.size and loads.mean() != 0 else None}
        return out

    def wall_totals(self) -> list[dict]:
        """Per wall: its contacts, the total force the disks put on it (x, y up; N) and its part along the wall's
        inward normal (N, pressing the wall > 0)."""
        c = self.contacts
        out = []
        for w, info in enumerate(c.walls):
            ks = [k for k in range(c.n) if c.b[k] == -1 - w and np.isfinite(self.normal[k])]
            total = -sum((self.force_on_disk_a(k) for k in ks), np.zeros(2))
            var = sum(self.sigma_normal[k] ** 2 for k in ks)
            normal = np.asarray(info.get("normal_xy", [np.nan, np.nan]), float)
            out.append(info | {"wall": w, "contacts": len(ks), "force_N": total.tolist(),
                               "load_N": float(-(total @ normal)) if np.isfinite(normal).all() else
                               float(np.hypot(*total)), "sigma_N": float(np.sqrt(var))})
        return out

    def weight(self, gravity: float = 9.81) -> float:
        """The disks' weight (N), from their radii, the thickness and the density."""
        r = self.disks.radii / self.optics.px_per_m
        return float(np.sum(self.optics.density * np.pi * r ** 2 * self.optics.thickness) * gravity)

    def checks(self) -> dict:
        """What a referee asks of a force network first (``network.json``'s ``checks``): the share of contacts
        on a bound, the third-law mismatch before and after the joint solve, what is left of each disk's balance,
        the load across cuts, the wall totals and the weight, and warnings."""
        c = self.contacts
        solved = np.isfinite(self.normal)
        flags = [self.bound[k] for k in range(c.n) if solved[k]]
        n_normal, n_coulomb = flags.count("normal"), flags.count("coulomb")
        share = (n_normal + n_coulomb) / max(len(flags), 1)
        top = float(np.nanmax(np.abs(self.normal))) if solved.any() else 0.0
        both = np.isfinite(self.mismatch_before)
        bal = np.hypot(self.balance_after[:, 0], self.balance_after[:, 1]) if self.balance_after is not None else \
            np.zeros(0)
        bal0 = np.hypot(self.balance_before[:, 0], self.balance_before[:, 1]) if self.balance_before is not None \
            else np.zeros(0)
        walls = self.wall_totals()
        kinds = {w["kind"]: w for w in walls}
        out = {"contacts": int(c.n), "solved": int(solved.sum()),
               "at_bound": {"normal": n_normal, "coulomb": n_coulomb, "share": share},
               "status": {s: self.status().count(s) for s in ("ok", "no load", "sliding", "uncertain", "hidden",
                                                              "misfit", "unsolved")},
               "disks": {f: [d for d, g in enumerate(self.disk_flags()) if g == f] for f in ("misfit", "not solved")}
               | {"rms_median": _nanstat(np.nanmedian, self.rms[self.fitted])},
               "third_law": {"contacts_seen_from_both_disks": int(both.sum()),
                             "mismatch_before_median_N": _nanstat(np.nanmedian, self.mismatch_before),
                             "mismatch_before_max_N": _nanstat(np.nanmax, self.mismatch_before),
                             "mismatch_after_max_N": _nanstat(np.nanmax, self.mismatch_after)},
               ("dalembert" if self.dynamic else "balance"): {
                   "net_force_before_max_N": _nanstat(np.nanmax, bal0), "net_force_after_median_N":
                   _nanstat(np.nanmedian, bal), "net_force_after_max_N": _nanstat(np.nanmax, bal),
                   "largest_contact_force_N": top},
               "cuts": self.cut_loads(), "walls": walls, "weight_N": self.weight(),
               "detection": {"disks": int(self.disks.n), "score_min": float(self.disks.score.min()) if self.disks.n
                             else None, "possible_missed": self.missed},
               "warnings": self.warnings()}
        if "platen" in kinds and "floor" in kinds:
            p, f = kinds["platen"]["load_N"], kinds["floor"]["load_N"]
            out["uniaxial"] = {"platen_N": p, "floor_N": f, "weight_N": self.weight(),
                               "floor_minus_platen_minus_weight_N": f - p - self.weight()}
        return out

    def warnings(self) -> list[str]:
        """Signs that the optics given do not fit the photograph."""
        out = []
        flags = [b for b, v in zip(self.bound, self.normal) if np.isfinite(v)]
        share = sum(1 for b in flags if b) / max(len(flags), 1)
        if flags and share > MOST_AT_BOUND:
            out.append(f"{share:.0%} of the contacts ended on a bound (no load or sliding): the fringe value, the "
                       "thickness or the field (dark/light) given are likely wrong for this photograph, or mu too "
                       "small")
        out += [line for line in self._disk_failures() if "fit badly" in line]     # unsolved: maybe a rattler
        if self.missed:
            out.append(f"{len(self.missed)} bright regions of the particle image hold no detected disk (see "
                       "detection.png): check the radius range")
        return out

    def write(self, folder: str | Path) -> dict[str, Path]:
        """network.csv (one row per contact), network.json (optics, limits, disks, contacts and ``checks``)."""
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
        disks = []
        flags = self.disk_flags()
        for d in range(self.disks.n):
            row = {"disk": d, "x_px": float(self.disks.centres[d, 0]), "y_px": float(self.disks.centres[d, 1]),
                   "r_px": float(self.disks.radii[d]), "r_m": float(self.disks.radii[d] / ppm),
                   "detection_score": float(self.disks.score[d]), "fitted": bool(self.fitted[d]),
                   "rms": float(self.rms[d]), "flag": flags[d]}
            if self.balance_after is not None:
                row |= {("dalembert" if self.dynamic else "balance_residual") + "_N": self.balance_after[d, :2].tolist(),
                        ("dalembert" if self.dynamic else "balance_residual") + "_moment_over_R_N":
                        float(self.balance_after[d, 2]), "light": float(self.light[d]),
                        "background": float(self.background[d])}
            disks.append(row)
        doc = {"optics": self.optics.__dict__, "limits": self.limits.__dict__, "dynamic": self.dynamic,
               "checks": self.checks(), "disks": disks, "contacts": rows}
        atomic_write(folder / "network.json", lambda p: p.write_text(json.dumps(_plain(doc), indent=1)))
        return {"csv": folder / "network.csv", "json": folder / "network.json"}


def _plain(x):
    """JSON-ready: numpy to Python, nan and inf to null."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, np.integer, float)):
        return float(x) if np.isfinite(x) else None
    return x.item() if isinstance(x, np.generic) else x


def _nanstat(f, a):
    a = np.asarray(a, float)
    return float(f(a)) if np.isfinite(a).any() else None


def _crop(image, centre, radius, pad: int = 3):
    """The disk's window of the image, and its centre in the window's pixels."""
    c0 = max(0, int(np.floor(centre[0] - radius)) - pad)
    r0 = max(0, int(np.floor(centre[1] - radius)) - pad)
    c1 = min(image.shape[1], int(np.ceil(centre[0] + radius)) + pad + 1)
    r1 = min(image.shape[0], int(np.ceil(centre[1] + radius)) + pad + 1)
    return image[r0:r1, c0:c1], (centre[0] - c0, centre[1] - r0), (r0, c0)


def solve(fringe: np.ndarray, disks: Disks, contacts: Contacts, optics: Optics, dynamic: bool = False,
          tangential: bool = True, joint: bool = True, threads: int = 2, max_force: float = 5000.0,
          limits: inversion.Limits | None = None, hidden: np.ndarray | None = None, progress=None) -> Network:
    """Every disk's contact forces from the fringe image, then the network reconciled (module docstring).

    ``dynamic``: disks may accelerate (a frame taken during a pulse); static
    disks need two contacts, dynamic ones one.  ``limits``: what a contact can
    carry (default dry, mu = 0.5).  ``hidden``: pixels (boolean image) where no
    disk can be seen, such as the frame, left out of every fit.
    ``progress(done, total)`` is called as disks are fitted.
    """
    limits = limits or inversion.Limits()
    img = np.asarray(fringe, float)
    need = 1 if dynamic else 2
    per_disk = [contacts.of_disk(d) for d in range(disks.n)]
    todo = [d for d in range(disks.n) if len(per_disk[d]) >= need]
    windows = {}
    for d in todo:
        win, centre, _ = _crop(img, disks.centres[d], disks.radii[d])
        seen = None if hidden is None else ~_crop(np.asarray(hidden, bool), disks.centres[d], disks.radii[d])[0]
        windows[d] = inversion.DiskImage(win, centre, float(disks.radii[d]), np.array([a for _, a in per_disk[d]]),
                                         seen)
    kw = optics.kwargs() | dict(tangential=tangential, dynamic=dynamic)
    models = {d: inversion.disk_model(windows[d], **kw) for d in todo}      # for the single fits and the joint solve
    done = [0]

    def fit(d):
        f = inversion.fit_model(windows[d], models[d], limits, max_force=max_force)
        done[0] += 1
        if progress:
            progress(done[0], len(todo))
        return f

    pool = ThreadPoolExecutor(max_workers=threads)
    try:
        fits = dict(zip(todo, pool.map(fit, todo)))
        return _solve(img, disks, contacts, optics, limits, dynamic, joint, per_disk,
                      todo, models, fits, pool, max_force)
    finally:
        pool.shutdown()


def _solve(img, disks, contacts, optics, limits, dynamic, joint, per_disk, todo, models, fits, pool, max_force):
    """The joint solve and the network, from the single-disk fits and their models (see :func:`solve`).

    Its unknowns are one (F_n, F_t) per contact, shared by the contact's two disks
    (so Newton's third law holds exactly) as coordinates whose bounds keep the
    limits (``Limits.cone``), one light intensity for the whole flattened image,
    and each disk's background, in a bounded least squares
    (``inversion.bounded_lsq``); each disk's balance is three weighted rows, and
    what is left of it is reported.
    One light for all disks is what lets a disk whose fringe orders stay below 1/2
    -- whose own light and load trade off, I ~ light F^2 -- take its load's size
    from the disks that show a whole fringe."""
    slot = {(c, d): k for d in todo for k, (c, _) in enumerate(per_disk[d])}
    seen = sorted({c for d in todo for c, _ in per_disk[d]})
    index = {c: i for i, c in enumerate(seen)}
    nc = len(seen)
    tang = bool(todo) and models[todo[0]].tangential and limits.mu > 0
    t_all, off_all = limits.cone(nc, tang)
    nf = t_all.shape[1]
    n = nf + len(todo)
    bg_col = {d: nf + i for i, d in enumerate(todo)}
    cols = {d: np.array([index[c] for c, _ in per_disk[d]], int) for d in todo}
    both = {d: np.concatenate([cols[d], nc + cols[d]]) for d in todo}               # its forces' rows of t_all
    mine = {d: np.concatenate([cols[d], nc + cols[d]]) if tang else cols[d] for d in todo}    # its coordinates

    def sides(c):
        return [d for d in (int(contacts.a[c]), int(contacts.b[c])) if d >= 0 and (c, d) in slot]

    # the one light: that of the disks that show at least half a fringe, held through the joint solve (freed, it
    # drifts where light and load trade off: up, and every load down, on a light field below a fringe); each
    # disk's loads rescaled to it
    lights = np.array([fits[d].light for d in todo])
    sure = np.array([fits[d].max_order >= 0.5 for d in todo])
    light0 = float(np.median(lights[sure] if sure.any() else lights)) if todo else 1.0
    rescale = {d: 1.0 if fits[d].max_order >= 0.5 else float(np.sqrt(fits[d].light / light0)) for d in todo}
    # the disks' own lights scatter about the one light fitted, and below a fringe a load goes as light^-1/2:
    # half that scatter is a share of every force granwave cannot tell
    spread = 0.5 * float(np.std(lights[sure]) / np.mean(lights[sure])) if sure.sum() > 1 else 0.0

    def single(c, d):
        k, f = slot[(c, d)], fits[d]
        return np.array([f.normal[k], f.tangential[k]])
    fn0 = np.array([np.mean([single(c, d)[0] * rescale[d] for d in sides(c)]) for c in seen])
    ft0 = np.array([np.mean([single(c, d)[1] * rescale[d] for d in sides(c)]) for c in seen])
    x0 = np.concatenate([limits.coordinates(fn0, ft0, tang), [fits[d].background for d in todo]])
    scale = max(float(np.median(fn0[fn0 > 0])) if np.any(fn0 > 0) else 1.0, 1e-6)

    def forces(x, d):
        p = t_all[both[d]] @ x[:nf] + off_all[both[d]]
        return p[:cols[d].size], p[cols[d].size:]

    # balance rows weighted so that a share of a disk's load unbalanced costs what the same share of error in its
    # load's size costs its image (JOINT_BALANCE: 1 is parity): balance settles what the image leaves open, and a
    # disk whose image says little of its load's size -- below a fringe, or with a contact not found -- bends
    # towards balance instead of pulling the network's size down with it
    # each disk's pixels weighted by its own fit's rms against the median disk's: a disk the model cannot draw
    # -- a load it does not know of, a bad outline -- does not drag the forces it shares with good ones
    med = float(np.median([fits[d].residual_rms for d in todo])) if todo else 1.0
    trust = {d: min(1.0, med / max(fits[d].residual_rms, 1e-12)) for d in todo}
    weight = {d: JOINT_BALANCE * trust[d] * _scale_sensitivity(models[d], fits[d]) if models[d].balanced and joint
              else 0.0 for d in todo}
    a_bal = {d: models[d].eqn @ t_all[both[d]] for d in todo}
    b_bal = {d: models[d].rhs - models[d].eqn @ off_all[both[d]] for d in todo}

    def disk_residual(x, d):
        r = trust[d] * (x[bg_col[d]] + light0 * models[d].shade(*forces(x, d)) - models[d].data)
        return np.concatenate([r, weight[d] * (a_bal[d] @ x[:nf] - b_bal[d])]) if weight[d] else r

    def fun(x):
        parts = list(pool.map(lambda d: disk_residual(x, d), todo))
        return np.concatenate(parts) if parts else np.zeros(0)
    rows = {}
    r0 = 0
    for d in todo:
        rows[d] = slice(r0, r0 + models[d].data.size)
        r0 += models[d].data.size + (3 if weight[d] else 0)

    def block(x, f, d):
        """This disk's part of J^T J and J^T f, on its own unknowns (its contacts' coordinates, its
        background)."""
        m = models[d]
        fn, ft = forces(x, d)
        k = fn.size
        jf = force_jacobian(m, fn, ft, light0, 2 * k if tang else k)
        j = trust[d] * np.column_stack([jf @ t_all[both[d]][:jf.shape[1]][:, mine[d]], np.ones(m.data.size)])
        idx = np.concatenate([mine[d], [bg_col[d]]])
        return idx, j.T @ j, j.T @ f[rows[d]]

    def normal(x, f):
        h, g = np.zeros((n, n)), np.zeros(n)
        for idx, hd, gd in pool.map(lambda d: block(x, f, d), todo):
            h[np.ix_(idx, idx)] += hd
            g[idx] += gd
        for d in todo:
            if weight[d]:
                a = weight[d] * a_bal[d]
                h[:nf, :nf] += a.T @ a
                g[:nf] += a.T @ (a @ x[:nf] - weight[d] * b_bal[d])
        return h, g
    cap = 2 * max(limits.mu, 1.0) * max_force
    lo = np.concatenate([np.zeros(nf), np.full(len(todo), inversion.BACKGROUND_BOUNDS[0])])
    hi = np.concatenate([np.full(nf, cap), np.full(len(todo), inversion.BACKGROUND_BOUNDS[1])])
    xscale = np.concatenate([np.full(nf, scale), np.full(len(todo), 0.05)])
    if joint and todo:
        x, f, h, _ = bounded_lsq(fun, normal, x0, xscale, lo, hi)
    else:
        x = x0
        f = fun(x)
        h = normal(x, f)[0] if todo else np.zeros((n, n))
    p_all = t_all @ x[:nf] + off_all
    fn_all, ft_all = p_all[:nc], p_all[nc:]
    top = max(float(np.abs(fn_all).max()), 1e-9) if nc else 1.0
    nn = contacts.n
    normal_f, tang_f, sn, st, before = (np.full(nn, np.nan) for _ in range(5))
    bound = [""] * nn
    if todo:
        area = float(np.median([fits[d].correlation_px for d in todo]))
        free = np.concatenate([x[:nf] > 1e-6 * top, np.ones(n - nf, bool)])
        cov = covariance(h, float(f @ f) / max(f.size - n, 1) * area, free)
        tf = np.hstack([t_all, np.zeros((2 * nc, n - nf))])
        var = np.maximum(np.einsum("ij,jk,ik->i", tf, cov, tf), 0.0)
        flags = limits.bound(fn_all, ft_all, top)
    for i, c in enumerate(seen):
        normal_f[c], tang_f[c] = fn_all[i], ft_all[i]
        got = np.array([single(c, d) for d in sides(c)])
        model_err = max(fits[d].sigma_normal[slot[(c, d)]] for d in sides(c))
        model_err_t = max(fits[d].sigma_tangential[slot[(c, d)]] for d in sides(c))
        half = np.abs(got[0] - got[-1]) / 2            # the two sides' disagreement: an error the model made
        sn[c] = np.sqrt(var[i] + model_err ** 2 + half[0] ** 2 + (spread * fn_all[i]) ** 2)
        st[c] = np.sqrt(var[nc + i] + model_err_t ** 2 + half[1] ** 2 + (spread * ft_all[i]) ** 2)
        if len(got) == 2:
            before[c] = float(np.hypot(*(got[0] - got[1])))
        bound[c] = flags[i]
    after = np.where(np.isfinite(before), 0.0, np.nan) if joint else before
    rms = np.full(disks.n, np.nan)
    bal0, bal1 = np.full((disks.n, 3), np.nan), np.full((disks.n, 3), np.nan)
    light, background = np.full(disks.n, np.nan), np.full(disks.n, np.nan)
    fitted_image = np.full(img.shape, np.nan)
    for d in todo:
        m, fd = models[d], fits[d]
        if joint:
            fs, ts = forces(x, d)
            li, bg = light0, x[bg_col[d]]
        else:                              # without a joint solve, each disk's own fit
            fs, ts, li, bg = fd.normal, fd.tangential, fd.light, fd.background
        model = bg + li * m.shade(fs, ts)
        rms[d] = float(np.sqrt(np.mean((model - m.data) ** 2)))
        bal0[d], bal1[d] = fd.balance, m.balance(fs, ts)
        light[d], background[d] = li, bg
        _, _, (r0, c0) = _crop(img, disks.centres[d], disks.radii[d])
        rr, cc = np.nonzero(m.mask)
        fitted_image[r0 + rr, c0 + cc] = model
    fitted = np.zeros(disks.n, bool)
    fitted[todo] = True
    return Network(disks, contacts, optics, normal_f, tang_f, sn, st, before, after, fitted, rms, fitted_image,
                   dynamic, limits, bound, bal0, bal1, light, background)


def _scale_sensitivity(m, fit) -> float:
    """|d image / d log(load)| over |load| (1/N): what a share of error in the size of a disk's fitted loads costs
    its image, per newton."""
    p = np.concatenate([fit.normal, fit.tangential])
    size = float(np.linalg.norm(p))
    if not size > 0:
        return 0.0
    k = fit.normal.size
    step = m.shade(1.01 * p[:k], 1.01 * p[k:]) - m.shade(p[:k], p[k:])
    return float(fit.light * np.linalg.norm(step) / 0.01 / size)


def flatten(fringe: np.ndarray, particles: np.ndarray, disks: Disks) -> np.ndarray:
    """The fringe image divided by each disk's lighting, read off the particle image.

    Under uneven light a disk's particle-image brightness and its fringes' full
    scale fall together; each disk's pixels (out to its rim) are divided by its
    median particle brightness (within 0.9 of its radius) over the brightest
    disk's, so sin^2 (pi N) again spans about 0..1 on every disk.  Nothing is
    clipped: a light field's bright disks may rise above 1, and the fitted light
    takes them as they are.
    """
    img = np.asarray(fringe, float).copy()
    rows, cols = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    light = np.zeros(disks.n)
    masks = []
    for d in range(disks.n):
        win = (slice(max(0, int(disks.centres[d, 1] - disks.radii[d]) - 2), max(0, int(disks.centres[d, 1] + disks.radii[d]) + 3)),
               slice(max(0, int(disks.centres[d, 0] - disks.radii[d]) - 2), max(0, int(disks.centres[d, 0] + disks.radii[d]) + 3)))
        dist = np.hypot(cols[win] - disks.centres[d, 0], rows[win] - disks.centres[d, 1])
        core = dist < 0.9 * disks.radii[d]
        masks.append((win, dist < disks.radii[d] + 1.0))
        light[d] = np.median(particles[win][core]) if core.any() else np.nan
    top = np.nanmax(light)
    if not top > 0:
        raise ValueError("flatten: the particle image is dark inside every disk; check the particle channel")
    for (win, disk_px), li in zip(masks, light):
        if li > 0:
            img[win][disk_px] = fringe[win][disk_px] * top / li
    return np.maximum(img, 0.0)


def solve_photograph(particles: np.ndarray, fringe: np.ndarray, radius_px: tuple[float, float] | None,
                     optics: Optics, disks: Disks | None = None, walls: np.ndarray | None = None,
                     dynamic: bool = False, flat: bool = True, find_walls: bool = True, progress=None,
                     **solve_kw) -> Network:
    """The whole pipeline on a photograph's two channels (or two images): detect, contact, solve, reconcile.

    Give ``radius_px = (min, max)`` to detect the disks, or ``disks`` to use known
    ones.  Walls: the frame's straight edges (``detect.detect_walls``) unless
    ``walls``, a mask of them, is given or ``find_walls`` is off; what lies beyond a
    wall is left out of the fits.  ``flat`` divides out uneven lighting
    (:func:`flatten`).
    """
    particles = np.asarray(particles, float)
    fringe = np.asarray(fringe, float)
    if particles.shape != fringe.shape:
        raise ValueError(f"the particle image {particles.shape} and the fringe image {fringe.shape} differ in "
                         "size; give two images of the same scene, or one colour photograph")
    if disks is None:
        if radius_px is None:
            raise ValueError("--radius: give the disks' radius range in pixels, or a disk file")
        disks = detect.detect_disks(particles, radius_px)
    lines = detect.detect_walls(particles, disks) if walls is None and find_walls else []
    hidden = None
    if walls is not None:
        hidden = np.asarray(walls, bool)
    elif lines:
        rows, cols = np.mgrid[0:particles.shape[0], 0:particles.shape[1]]
        pts = np.stack([cols, rows], -1).reshape(-1, 2)
        hidden = np.any([w.distance(pts) < 0 for w in lines], axis=0).reshape(particles.shape)
    image = flatten(fringe, particles, disks) if flat else fringe
    contacts = find_contacts(disks, image, walls=walls, lines=lines)
    if contacts.n == 0:
        raise ValueError(f"{disks.n} disks but no loaded contact: the fringe image shows no load above its noise; "
                         "check the fringe channel, or the gap tolerance")
    net = solve(image, disks, contacts, optics, dynamic=dynamic, progress=progress, hidden=hidden, **solve_kw)
    net.missed = detect.missed(particles, disks, lines)
    return net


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


def figures(network: Network, photo: np.ndarray, fringe: np.ndarray) -> dict:
    """The figures of a solve, as matplotlib Figures (the caller saves them):

    - ``detection``: every disk found over the photograph, coloured by its
      detection score, the walls found, and -- boxed in red -- the bright regions no
      disk covers (``Network.missed``), so that what was missed shows at once;
    - ``network``: contact forces as lines whose width grows with force, dotted
      where granwave cannot tell the force (``Network.status``), crossed where on a
      bound, none for noise-level forces (below NOISE_SHARE of the largest or their
      uncertainty); disks that fit badly or were not solved circled (``disk_flags``);
    - ``fringes``: observed and fitted fringes side by side;
    - ``cuts``: the load across horizontal and vertical cuts, with the wall totals.
    """
    from matplotlib import colormaps
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle, Rectangle

    d, c = network.disks, network.contacts
    show = np.asarray(photo)
    aspect = show.shape[0] / show.shape[1]
    out = {}
    fig = Figure(figsize=(8, 8 * aspect))
    ax = fig.add_subplot()
    ax.imshow(show, cmap="gray")
    colours = colormaps["viridis"]
    for k in range(d.n):
        ax.add_patch(Circle(d.centres[k], d.radii[k], fill=False, color=colours(float(np.clip(d.score[k], 0, 1))),
                            lw=1.5))
        ax.text(*d.centres[k], f"{k}\n{d.score[k]:.2f}", color="yellow", ha="center", va="center", fontsize=6)
    for w in c.walls:
        if "p0_px" in w:
            (x0, y0), (x1, y1) = w["p0_px"], w["p1_px"]
            ax.plot([x0, x1], [y0, y1], color="orange", lw=2)
            ax.text((x0 + x1) / 2, (y0 + y1) / 2, w["kind"], color="orange", fontsize=7)
    rmin = float(d.radii.min()) if d.n else 10.0
    for col, row, area in network.missed:
        half = max(np.sqrt(area) / 2, rmin / 2)
        ax.add_patch(Rectangle((col - half, row - half), 2 * half, 2 * half, fill=False, color="red", lw=2))
    ax.set_axis_off()
    ax.set_title(f"{d.n} disks detected (colour and number: detection score); "
                 f"{len(network.missed)} possible misses boxed in red")
    out["detection"] = fig

    fig = Figure(figsize=(8, 8 * aspect))
    ax = fig.add_subplot()
    ax.imshow(show, cmap="gray", alpha=0.6)
    top = np.nanmax(np.abs(network.normal)) if c.n and np.isfinite(network.normal).any() else 1.0
    status = network.status()
    for k in range(c.n):
        f = network.normal[k]
        # noise: below a few per cent of the largest force, or below its own uncertainty, no chain is drawn
        if not np.isfinite(f) or f <= NOISE_SHARE * top or f <= network.sigma_normal[k]:
            continue
        a = int(c.a[k])
        start = d.centres[a]
        point = start + d.radii[a] * np.array([np.cos(c.angle_a[k]), -np.sin(c.angle_a[k])])
        end = d.centres[int(c.b[k])] if c.b[k] >= 0 else point
        ax.plot([start[0], end[0]], [start[1], end[1]], color="red", lw=0.5 + 6 * f / top,
                solid_capstyle="round", ls="-" if status[k] in ("ok", "sliding") else ":", gid=f"contact {k}")
        if network.bound[k] if k < len(network.bound) else "":
            ax.plot(*point, marker="x", color="yellow", ms=6, gid=f"bound {k}")
    for k, flag in enumerate(network.disk_flags()):
        if flag:
            ax.add_patch(Circle(d.centres[k], d.radii[k], fill=False, color="magenta", lw=2, ls="--",
                                gid=f"{flag} {k}"))
            ax.text(*d.centres[k], flag, color="magenta", ha="center", va="center", fontsize=7)
    ax.set_axis_off()
    ax.set_title(f"contact forces (widest line {top:.3g} N; dotted: not sure; x: on a bound; none below "
                 f"{NOISE_SHARE:.0%} of it or its uncertainty; dashed magenta: disks misfit or not solved)",
                 fontsize=8)
    out["network"] = fig

    fig = Figure(figsize=(12, 6 * aspect))
    axes = fig.subplots(1, 2)
    axes[0].imshow(fringe, cmap="gray", vmin=0, vmax=1)
    axes[0].set_title("observed fringes")
    axes[1].imshow(np.nan_to_num(network.fitted_image, nan=0.0), cmap="gray", vmin=0, vmax=1)
    axes[1].set_title("fitted fringes")
    for ax in axes:
        ax.set_axis_off()
    out["fringes"] = fig

    cuts = network.cut_loads()
    fig = Figure(figsize=(10, 4))
    axes = fig.subplots(1, 2)
    for ax, name, key, label in ((axes[0], "horizontal", "height_m", "height above the lowest centre (mm)"),
                                 (axes[1], "vertical", "x_m", "distance from the leftmost centre (mm)")):
        rows = cuts[name]["cuts"]
        if rows:
            pos = 1e3 * np.array([r[key] for r in rows])
            load = np.array([r["load_N"] for r in rows])
            err = np.array([r["sigma_N"] for r in rows])
            ax.errorbar(load, pos, xerr=err, marker="o", color="k", label="across the cut")
        for w in network.wall_totals():
            if (name == "horizontal") == (w["kind"] in ("floor", "platen")) and w["kind"] != "wall":
                ax.axvline(w["load_N"], ls="--", color="C0" if w["kind"] in ("floor", "left") else "C1",
                           label=f"{w['kind']} {w['load_N']:.3g} N")
        ax.set_xlabel(f"{'vertical' if name == 'horizontal' else 'horizontal'} load across the cut (N)")
        ax.set_ylabel(label)
        ax.set_title(f"{name} cuts")
        if ax.get_legend_handles_labels()[1]:        # no cut and no wall: nothing to name
            ax.legend(fontsize=7)
    fig.tight_layout()
    out["cuts"] = fig
    return out

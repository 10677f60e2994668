"""The contact-force fit: every frame inverted into contact forces, then the DEM's histories fitted to them.

1. :func:`invert`: each frame, flattened by its particle image, is solved for its contacts' normal forces in
   dynamic mode (``photoelastic.network.solve``: the disks may accelerate), with their uncertainties; the pulse's
   point on the charge disk is one more contact, so the frames see the charge's force too.
2. :func:`fit`: the free parameters minimise sum ((F_DEM(t_k) - F_k) / sigma_k)^2 over every frame k and contact
   (``scipy.optimize.least_squares``), each contact's sigma the inversion's, at least :data:`FLOOR` of the largest
   force (the inversion's own model error: a few per cent, as PeGS reports) and at most :data:`CAP` (the
   inversion's sigma of an unloaded disk is the spread of the loads whose aliased fringes look alike, which the
   joint solve of the frame has already told apart); started from the spec's values and from the contact
   stiffness :data:`STIFFNESS_STARTS` times them, the best kept; a soft-L1 loss, and outliers (:data:`OUTLIER`)
   reported and left out of the residual test.
3. :func:`statistics`: uncertainties from the Jacobian (s^2 (J^T J)^-1, s^2 the reduced chi^2, at least 1) and
   from a bootstrap over frames, the correlation matrix, the prediction error of frames left out of the fit, and
   the identifiability verdict per parameter: a parameter whose standard uncertainty exceeds
   :data:`IDENTIFIED` of its value, from the Jacobian or the bootstrap, is *not identified*.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats as sps
from scipy.optimize import least_squares

from granwave.photoelastic import inversion, network
from granwave.photoelastic.detect import Disks
from granwave.sequence.frames import Sequence
from granwave.sequence.model import PARAMETERS, ContactRef, Model

INVERT_RADIUS = 25    # frames are inverted at no more than about this many pixels a disk radius (see invert)
FLOOR = 0.02          # a sample's sigma is at least this share of the largest force the frames show
CAP = 0.1             # and at most this share: the inversion's sigma of an unloaded disk is its aliasing ambiguity
IDENTIFIED = 0.25     # a standard uncertainty above this share of the value: not identified
SIGNIFICANCE = 0.01   # the residual test: chi^2 above its 99th percentile fails
STIFFNESS_STARTS = (0.25, 4.0)
OUTLIER = 6.0         # a sample this many sigma off the fit is an outlier (a frame whose fringes aliased) ...
OUTLIERS = 0.03       # ... at most this share of the samples, the worst first; the rest is the test's chi^2


@dataclass
class Samples:
    """The frames' contact forces: ``force`` and ``sigma`` (frame, contact) in N, each frame's image ``rms``."""

    force: np.ndarray
    sigma: np.ndarray
    rms: np.ndarray
    networks: list = field(default_factory=list, repr=False)

    def weights(self) -> np.ndarray:
        """The sigma each residual is divided by: the inversion's, within :data:`FLOOR` and :data:`CAP` of the
        largest force the frames show."""
        top = max(float(np.nanmax(self.force)) if np.isfinite(self.force).any() else 1.0, 1e-9)
        return np.clip(np.nan_to_num(self.sigma, nan=top), FLOOR * top, CAP * top)


def network_contacts(contacts: list[ContactRef]) -> network.Contacts:
    """The model's contacts in the inversion's terms (a wall or the pulse: disk ``a`` against ``b`` < 0)."""
    a = np.array([c.i for c in contacts], int)
    b = np.array([c.j for c in contacts], int)
    return network.Contacts(a, b, np.array([c.angle_i for c in contacts]), np.array([c.angle_j for c in contacts]),
                            np.ones(len(contacts)), 0.0)


def invert(seq: Sequence, disks: Disks, contacts: list[ContactRef], optics: network.Optics,
           limits: inversion.Limits | None = None, tangential: bool = False, threads: int = 2,
           max_force: float = 5000.0, progress=None) -> Samples:
    """Every frame's contact forces and their uncertainties, the disks free to accelerate (dynamic mode).

    Frames whose disks span more than :data:`INVERT_RADIUS` pixels are inverted reduced by an integer factor
    (local means): a disk's forces are told by its whole field, and the fit's cost goes with its pixels."""
    from skimage.transform import downscale_local_mean

    nc = network_contacts(contacts)
    f = max(1, int(float(np.median(disks.radii)) // INVERT_RADIUS))
    if f > 1:
        rows, cols = seq.shape[0] // f * f, seq.shape[1] // f * f
        disks = Disks((disks.centres - 0.5 * (f - 1)) / f, disks.radii / f, disks.score)
        optics = replace(optics, px_per_m=optics.px_per_m / f, blur_px=optics.blur_px / f)
    force, sigma, rms, nets = [], [], [], []
    for k in range(seq.n):
        fr, pa = seq.fringes[k], seq.particles[k]
        if f > 1:
            fr = downscale_local_mean(fr[:rows, :cols], (f, f))
            pa = downscale_local_mean(pa[:rows, :cols], (f, f))
        img = network.flatten(fr, pa, disks)
        net = network.solve(img, disks, nc, optics, dynamic=True, tangential=tangential, threads=threads,
                            max_force=max_force, limits=limits)
        force.append(net.normal)
        sigma.append(one_sided(net))
        rms.append(float(np.nanmedian(net.rms)))
        nets.append(net)
        if progress:
            progress(k + 1, seq.n)
    return Samples(np.array(force), np.array(sigma), np.array(rms), nets)


def one_sided(net: network.Network) -> np.ndarray:
    """The inversion's sigmas, those of contacts seen from one disk only (the pulse's point, a wall) widened by
    the frame's typical disagreement of the two sides of its disk-disk contacts (the median of half their
    mismatch): the term the inversion's sigma of a two-sided contact holds and a one-sided one cannot (a disk
    whose own waves the quasi-static model draws as a load at its one-sided contact shows it there)."""
    sig = np.array(net.sigma_normal, float)
    two = np.isfinite(net.mismatch_before)
    if two.any():
        extra = 0.5 * float(np.median(net.mismatch_before[two]))
        sig[~two] = np.hypot(sig[~two], extra)
    return sig


@dataclass
class Fit:
    """One least-squares fit: coordinates ``x``, ``values`` (every parameter), the weighted residual vector and
    its chi^2, degrees of freedom, the Jacobian at ``x``, whether it converged and, if not, why."""

    x: np.ndarray
    values: dict
    residual: np.ndarray
    chi2: float
    dof: int
    jac: np.ndarray
    converged: bool
    message: str
    evaluations: int
    shape: str = ""
    outliers: np.ndarray | None = None      # indices into ``residual`` left out of chi^2

    @property
    def reduced_chi2(self) -> float:
        return self.chi2 / max(self.dof, 1)

    @property
    def p_value(self) -> float:
        """P(chi^2 >= this) for ``dof`` degrees of freedom: the residual test's."""
        return float(sps.chi2.sf(self.chi2, max(self.dof, 1)))

    @property
    def passes(self) -> bool:
        """The residual test: the model explains the samples within their uncertainties (p >= SIGNIFICANCE)."""
        return self.p_value >= SIGNIFICANCE


def check_count(n_frames: int, free) -> None:
    if n_frames < len(free):
        raise ValueError(f"frames: {n_frames} frames for {len(free)} free parameters ({', '.join(free)}); give at "
                         "least as many frames as free parameters, or fix some (--free)")


def fit(model: Model, samples: Samples, frames=None, x0=None, max_nfev: int | None = None) -> Fit:
    """The DEM's contact forces fitted to the frames' (``frames``: the indices used; default all)."""
    spec = model.spec
    k = np.arange(samples.force.shape[0]) if frames is None else np.asarray(frames, int)
    check_count(np.unique(k).size, spec.free)
    obs = np.nan_to_num(samples.force[k])
    w = samples.weights()[k]
    times = model.times[k]
    lo, hi = model.bounds()

    def fun(x):
        return ((model.forces(spec.at(x), times) - obs) / w).ravel()
    nfev = max_nfev or 100 * (len(spec.free) + 1)
    if x0 is None:
        # from the spec's start, and with the contact stiffness a factor STIFFNESS_STARTS either side: a wave that
        # arrives a frame late is matched as well by a stiffer chain as by a weaker pulse, a local minimum
        starts = [spec.x0()]
        for name in ("kn", "modulus"):
            if name in spec.free:
                i = spec.free.index(name)
                for fac in STIFFNESS_STARTS:
                    x = spec.x0()
                    x[i] += np.log(fac)
                    starts.append(np.clip(x, lo + 1e-9, hi - 1e-9))
    else:
        starts = [np.clip(np.asarray(x0, float), lo + 1e-9, hi - 1e-9)]
    # soft_l1: a sample far off (a frame whose fringes aliased at a loaded contact) pulls the fit linearly, not
    # quadratically
    r = min((least_squares(fun, x, bounds=(lo, hi), diff_step=1e-4, x_scale=1.0, max_nfev=nfev, loss="soft_l1",
                           f_scale=2.0) for x in starts), key=lambda q: q.cost)
    conv = bool(r.success and r.status > 0)
    vals = spec.at(r.x)
    res = fun(r.x)
    out = outliers(res)
    keep = np.setdiff1d(np.arange(res.size), out)
    chi2 = float(res[keep] @ res[keep])
    msg = "" if conv else (f"the fit did not converge after {r.nfev} evaluations ({r.message}): last parameters "
                           + ", ".join(f"{n} = {vals[n]:.4g}" for n in spec.free) + f", chi^2 {chi2:.4g}")
    jac = least_squares(fun, r.x, bounds=(lo, hi), diff_step=1e-4, max_nfev=1).jac if r.nfev else r.jac
    return Fit(r.x, vals, res, chi2, int(keep.size - len(spec.free)), jac[keep], conv, msg, int(r.nfev), spec.shape,
               out)


def outliers(res: np.ndarray) -> np.ndarray:
    """The residuals beyond :data:`OUTLIER` sigma, the worst first, at most :data:`OUTLIERS` of them all."""
    big = np.flatnonzero(np.abs(res) > OUTLIER)
    big = big[np.argsort(-np.abs(res[big]))]
    return np.sort(big[:int(OUTLIERS * res.size)])


def covariance(f: Fit) -> np.ndarray:
    """s^2 (J^T J)^+ in the fit's coordinates, s^2 = max(1, reduced chi^2)."""
    return max(1.0, f.reduced_chi2) * np.linalg.pinv(f.jac.T @ f.jac)


def correlation(cov: np.ndarray) -> np.ndarray:
    s = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        c = cov / np.outer(s, s)
    return np.where(np.isfinite(c), c, 0.0)


def bootstrap(model: Model, samples: Samples, best: Fit, n: int = 20, seed: int = 0) -> np.ndarray:
    """(resample, parameter) coordinates of fits to frames drawn with replacement, each started from the best
    fit (a resample with fewer distinct frames than parameters is drawn again)."""
    rng = np.random.default_rng(seed)
    m = samples.force.shape[0]
    out = []
    while len(out) < n:
        k = np.sort(rng.integers(0, m, m))
        if np.unique(k).size < len(model.spec.free):
            continue
        out.append(fit(model, samples, k, best.x, max_nfev=30 * (len(model.spec.free) + 1)).x)
    return np.array(out).reshape(n, len(model.spec.free))


def leave_out(model: Model, samples: Samples, best: Fit, folds: int = 4) -> dict:
    """Fit on all frames but every ``folds``-th (each offset in turn), predict those left out: the rms of their
    weighted residuals (1 is the samples' own uncertainty) and of their force errors as a share of the largest
    force."""
    m = samples.force.shape[0]
    folds = int(min(folds, m))
    w = samples.weights()
    top = float(np.nanmax(samples.force))
    errs, rel, per = [], [], []
    for j in range(folds):
        out = np.arange(j, m, folds)
        keep = np.setdiff1d(np.arange(m), out)
        if np.unique(keep).size < len(model.spec.free):
            continue
        f = fit(model, samples, keep, best.x, max_nfev=30 * (len(model.spec.free) + 1))
        pred = model.forces(f.values, model.times[out])
        d = pred - np.nan_to_num(samples.force[out])
        errs.append((d / w[out]).ravel())
        rel.append(d.ravel() / top)
        per += [(int(k), float(np.sqrt(np.mean((dk / w[k]) ** 2)))) for k, dk in zip(out, d)]
    if not errs:
        return {"folds": 0}
    e, r = np.concatenate(errs), np.concatenate(rel)
    return {"folds": folds, "weighted_rms": float(np.sqrt(np.mean(e ** 2))), "relative_rms": float(np.sqrt(np.mean(r ** 2))),
            "per_frame": dict(sorted(per))}


def statistics(model: Model, samples: Samples, best: Fit, n_boot: int = 20, folds: int = 4, seed: int = 0) -> dict:
    """Uncertainties (Jacobian and bootstrap), correlations, the conditioning of the Jacobian, identifiability
    and the leave-frames-out prediction error of the fit ``best`` (module docstring)."""
    spec = model.spec
    cov = covariance(best)
    sx = np.sqrt(np.maximum(np.diag(cov), 0.0))
    sv = np.linalg.svd(best.jac, compute_uv=False) if best.jac.size else np.zeros(0)
    cond = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    boot = bootstrap(model, samples, best, n_boot, seed) if n_boot else np.zeros((0, len(spec.free)))
    params = {}
    for i, name in enumerate(spec.free):
        p, v = PARAMETERS[name], best.values[name]
        rel_j = p.relative(v, sx[i])
        vals = [p.to_value(b) for b in boot[:, i]]
        rel_b = p.relative(v, float(np.std(boot[:, i]))) if boot.shape[0] > 1 else None
        worst = max(rel_j, rel_b or 0.0)
        why = []
        if rel_j > IDENTIFIED:
            why.append(f"the Jacobian leaves it {rel_j:.0%} uncertain")
        if rel_b is not None and rel_b > IDENTIFIED:
            why.append(f"the bootstrap over frames spreads it by {rel_b:.0%}")
        params[name] = {
            "value": v, "unit": p.unit,
            "sigma_jacobian": abs(v) * sx[i] if p.log else sx[i] * p.scale,
            "sigma_bootstrap": float(np.std(vals)) if len(vals) > 1 else None,
            "bootstrap_range": [float(np.percentile(vals, 5)), float(np.percentile(vals, 95))] if vals else None,
            "relative_uncertainty": worst,
            "identified": bool(np.isfinite(worst) and worst <= IDENTIFIED),
            "why": "; ".join(why) or f"uncertain by {worst:.0%} at most",
        }
    return {"parameters": params, "correlation": correlation(cov).tolist(), "names": list(spec.free),
            "condition_number": cond, "singular_values": sv.tolist(), "leave_out": leave_out(model, samples, best, folds)
            if folds else {"folds": 0}, "bootstrap_samples": int(boot.shape[0])}


PULSE_SHAPE = ("rise", "duration")


def shape_verdict(params: dict, families: dict | None = None) -> dict:
    """Whether the frames pin the pulse's shape: its free shape parameters all identified, and, where both shape
    families were fitted, the worse one's chi^2 above the better one's by more than 9 s^2 (three sigma; s^2 the
    better one's reduced chi^2, at least 1, as in :func:`covariance`)."""
    free = [n for n in PULSE_SHAPE if n in params]
    lost = [n for n in free if not params[n]["identified"]]
    out = {"free": free, "identified": bool(free) and not lost}
    reasons = [f"{n}: {params[n]['why']}" for n in lost]
    if families and len(families) > 1:
        ranked = sorted(families.items(), key=lambda kv: kv[1]["chi2"])
        (best, b), (other, o) = ranked[0], ranked[1]
        gap = (o["chi2"] - b["chi2"]) / max(1.0, b["chi2"] / max(b["dof"], 1))
        out["family"] = best
        out["family_gap"] = gap
        if gap <= 9.0:
            out["identified"] = False
            reasons.append(f"the {other} pulse fits the frames as well as the {best} (chi^2 gap {gap:.3g} s^2, "
                           "at most 9)")
    if not free and not (families and len(families) > 1):
        out["identified"] = None
        reasons.append("the pulse's shape was held fixed, not fitted")
    out["why"] = "; ".join(reasons) if reasons else "every free shape parameter is identified"
    return out

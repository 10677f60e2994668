"""The whole calibration of one sequence: both fits, side by side, and which one the data support."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from granwave.assembly.core import Assembly
from granwave.photoelastic import inversion, network
from granwave.sequence import forcefit, imagefit
from granwave.sequence.frames import Sequence
from granwave.sequence.layout import disks_in_frame
from granwave.sequence.model import PARAMETERS, Model, Spec
from granwave.sequence.render import View


@dataclass
class Calibration:
    """Everything a calibration found (``outputs.write`` writes it): the samples, the force fit of each pulse
    family tried and the best one's statistics, the shape verdict, the image fit and the support verdict."""

    spec: Spec
    model: Model
    samples: forcefit.Samples
    force: forcefit.Fit
    stats: dict
    families: dict
    shape: dict
    image: forcefit.Fit | None = None
    image_stats: dict = field(default_factory=dict)
    support: dict = field(default_factory=dict)
    frame_rms: dict = field(default_factory=dict)       # per-frame residuals: forces (weighted), pixels (noise units)
    view: View | None = None
    images: imagefit.ImageModel | None = None

    @property
    def converged(self) -> bool:
        return self.force.converged and (self.image is None or self.image.converged)

    def messages(self) -> list[str]:
        return [f.message for f in (self.force, self.image) if f is not None and f.message]


def force_residual_of(model: Model, samples: forcefit.Samples, values: dict) -> forcefit.Fit:
    """The force samples' residual test at given values (no fitting): chi^2 over the inliers, as ``forcefit.fit``
    counts it."""
    w = samples.weights()
    r = ((model.forces(values) - np.nan_to_num(samples.force)) / w).ravel()
    out = forcefit.outliers(r)
    keep = np.setdiff1d(np.arange(r.size), out)
    x = model.spec.with_values(values).x0()
    return forcefit.Fit(x, values, r, float(r[keep] @ r[keep]), int(keep.size - len(model.spec.free)),
                        np.zeros((0, x.size)), True, "", 0, model.spec.shape, out)


def calibrate(seq: Sequence, assembly: Assembly, view: View, spec: Spec, opt: network.Optics, shapes=None,
              image: bool = True, n_boot: int = 20, folds: int = 4, walls=(), fixed=(), threads: int = 2,
              limits: inversion.Limits | None = None, samples: forcefit.Samples | None = None,
              progress=None) -> Calibration:
    """Invert the frames, fit the DEM's contact forces to them for each pulse family in ``shapes`` (default the
    spec's; ``model.FAMILIES`` for both), then, if ``image``, fit the DEM drawn through the camera to the pixels
    from the best force fit; ``samples`` skips the inversion (frames already inverted)."""
    forcefit.check_count(seq.n, spec.free)
    shapes = tuple(shapes or (spec.shape,))
    # a half-sine has no rise: its fit frees the rest
    models = {s: Model(assembly, replace(spec, shape=s, free=tuple(n for n in spec.free if s == "triangular"
                                                                    or n != "rise")), seq.times, walls, fixed)
              for s in shapes}
    first = models[shapes[0]]
    if samples is None:
        samples = forcefit.invert(seq, disks_in_frame(assembly, view.place), first.contacts, opt, limits,
                                  tangential=spec.values.get("kt_ratio", 0.0) > 0, threads=threads,
                                  progress=progress)
    fits = {s: forcefit.fit(m, samples) for s, m in models.items()}
    best = min(fits, key=lambda s: fits[s].chi2)
    model, ff = models[best], fits[best]
    stats = forcefit.statistics(model, samples, ff, n_boot=n_boot, folds=folds)
    families = {s: {"chi2": f.chi2, "dof": f.dof, "p_value": f.p_value, "passes": f.passes,
                    "converged": f.converged} for s, f in fits.items()}
    shape = forcefit.shape_verdict(stats["parameters"], families)
    frame_force = np.sqrt(np.mean(ff.residual.reshape(seq.n, -1) ** 2, axis=1))
    im = imagefit.ImageModel(model, seq, view, opt)       # the frames beside the fit's drawing, fitted or not
    cal = Calibration(model.spec, model, samples, ff, stats, families, shape, view=view, images=im,
                      frame_rms={"force_fit_forces": frame_force.tolist()})
    if image:
        fi = imagefit.fit(im, ff.values)
        cov = max(1.0, fi.reduced_chi2) * np.linalg.pinv(fi.jac.T @ fi.jac)
        sx = np.sqrt(np.maximum(np.diag(cov), 0.0))
        cal.image = fi
        cal.image_stats = {"parameters": {n: {"value": fi.values[n], "unit": PARAMETERS[n].unit,
                                              "sigma_jacobian": abs(fi.values[n]) * sx[i] if PARAMETERS[n].log else
                                              sx[i] * PARAMETERS[n].scale,
                                              "relative_uncertainty": PARAMETERS[n].relative(fi.values[n], sx[i])}
                                          for i, n in enumerate(model.spec.free)},
                           "correlation": forcefit.correlation(cov).tolist(), "evaluations": fi.evaluations}
        cal.frame_rms["force_fit_pixels"] = imagefit.per_frame_rms(im, ff.values).tolist()
        cal.frame_rms["image_fit_pixels"] = imagefit.per_frame_rms(im, fi.values).tolist()
        at_image = force_residual_of(model, samples, fi.values)
        cal.frame_rms["image_fit_forces"] = np.sqrt(np.mean(at_image.residual.reshape(seq.n, -1) ** 2,
                                                            axis=1)).tolist()
        cal.support = support(ff, fi, at_image, np.array(cal.frame_rms["force_fit_pixels"]),
                              np.array(cal.frame_rms["image_fit_pixels"]))
    else:
        cal.support = {"fit": "contact forces", "why": "the image fit was not run (--no-image)"}
    return cal


def support(ff: forcefit.Fit, fi: forcefit.Fit, at_image: forcefit.Fit, px_force, px_image) -> dict:
    """Which fit the data support.  The image fit is preferred when it converged, draws the pixels closer than the
    force fit's parameters do (its mean squared pixel residual at least 5 % lower) and still explains the force
    samples (their residual test passes at its parameters, or fails for the force fit too: the law does not
    explain the frames either way); otherwise the contact-force fit."""
    gain = 1.0 - float(np.mean(px_image ** 2) / max(np.mean(px_force ** 2), 1e-300))
    keeps = at_image.passes or not ff.passes
    nums = (f"pixel residual (noise units, rms over frames) {np.sqrt(np.mean(px_force ** 2)):.3g} at the force fit, "
            f"{np.sqrt(np.mean(px_image ** 2)):.3g} at the image fit; the force samples' reduced chi^2 "
            f"{ff.reduced_chi2:.3g} at the force fit, {at_image.reduced_chi2:.3g} at the image fit")
    if fi.converged and gain >= 0.05 and keeps:
        return {"fit": "images", "why": f"the image fit lowers the pixels' squared residual by {gain:.0%} and "
                f"still explains the force samples: {nums}", "pixel_gain": gain}
    why = ("the image fit did not converge" if not fi.converged else
           f"the image fit lowers the pixels' squared residual by only {gain:.0%} (under 5 %)" if gain < 0.05 else
           "at the image fit's parameters the force samples fail their residual test")
    return {"fit": "contact forces", "why": f"{why}: {nums}", "pixel_gain": gain}

"""What a calibration writes: calibration.json, histories.nc (xarray + h5netcdf) and the figures.

The figures are ``matplotlib.figure.Figure`` objects made without pyplot (no backend chosen); :func:`write`
saves them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from granwave.files import atomic_write
from granwave.sequence.calibrate import Calibration


def _contact_names(cal: Calibration) -> list[str]:
    ids = cal.model.assembly.ids
    out = []
    for c in cal.model.contacts:
        if c.kind == "disk":
            out.append(f"{ids[c.i]}-{ids[c.j]}")
        elif c.kind == "wall":
            out.append(f"{ids[c.i]}-wall{-1 - c.j}")
        else:
            out.append(f"{ids[c.i]}-pulse")
    return out


def _fit_json(f) -> dict:
    return {"values": {n: f.values[n] for n in f.values}, "chi2": f.chi2, "dof": f.dof,
            "reduced_chi2": f.reduced_chi2, "p_value": f.p_value, "passes_residual_test": f.passes,
            "converged": f.converged, "message": f.message, "evaluations": f.evaluations,
            "outliers": [int(i) for i in (f.outliers if f.outliers is not None else [])]}


def summary(cal: Calibration) -> dict:
    """calibration.json's content."""
    names = _contact_names(cal)
    out = {
        "law": cal.spec.law, "free": list(cal.spec.free), "pulse_shape": cal.spec.shape,
        "load_on": [int(d) for d in cal.spec.load_on], "frames": int(cal.model.times.size),
        "frame_times_s": cal.model.times.tolist(), "contacts": names,
        "converged": cal.converged, "messages": cal.messages(),
        "force_fit": _fit_json(cal.force) | cal.stats,
        "pulse_families": cal.families, "pulse_shape_identified": cal.shape,
        "supported_fit": cal.support, "residual_per_frame": cal.frame_rms,
        "samples": {"force_N": np.nan_to_num(cal.samples.force).tolist(), "sigma_N": cal.samples.weights().tolist(),
                    "inversion_rms": cal.samples.rms.tolist()},
    }
    if cal.image is not None:
        out["image_fit"] = _fit_json(cal.image) | cal.image_stats
    return out


def histories(cal: Calibration, values: dict | None = None):
    """The fitted contact-force histories (run on the frames' clock) with the frame samples, as a Dataset."""
    import xarray as xr

    v = cal.force.values if values is None else values
    res, start = cal.model.run(v)
    t = res.contact_time + start
    names = _contact_names(cal)
    hist = cal.model.forces(v, t)
    fitted = cal.model.forces(v)
    ds = xr.Dataset(
        {"force": (("time", "contact"), hist, {"units": "N", "long_name": "fitted contact normal force"}),
         "sample": (("frame", "contact"), np.nan_to_num(cal.samples.force),
                    {"units": "N", "long_name": "contact force inverted from the frame"}),
         "sample_sigma": (("frame", "contact"), cal.samples.weights(), {"units": "N"}),
         "fitted_at_frame": (("frame", "contact"), fitted, {"units": "N"}),
         "residual": (("frame",), np.asarray(cal.frame_rms["force_fit_forces"]),
                      {"long_name": "rms weighted force residual per frame"})},
        coords={"time": ("time", t, {"units": "s"}), "frame_time": ("frame", cal.model.times, {"units": "s"}),
                "contact": ("contact", names)},
        attrs={"law": cal.spec.law, "fit": "contact forces",
               "parameters": json.dumps({n: v[n] for n in cal.spec.free})})
    if cal.image is not None:
        ds["image_fit_force"] = (("time", "contact"), cal.model.forces(cal.image.values, t), {"units": "N"})
        ds["pixel_residual"] = (("frame",), np.asarray(cal.frame_rms["image_fit_pixels"]))
    return ds


def history_figure(cal: Calibration, ds):
    """Each contact's fitted history with the frame samples (and their sigma) on it."""
    from matplotlib.figure import Figure

    n = ds.sizes["contact"]
    cols = min(4, n)
    rows = int(np.ceil(n / cols))
    fig = Figure(figsize=(3.2 * cols, 2.4 * rows), dpi=100)
    axes = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    t_us = ds.time.values * 1e6
    for c in range(n):
        ax = axes[c]
        ax.plot(t_us, ds.force.values[:, c], "C0-", lw=1, label="force fit")
        if "image_fit_force" in ds:
            ax.plot(t_us, ds.image_fit_force.values[:, c], "C2--", lw=1, label="image fit")
        ax.errorbar(ds.frame_time.values * 1e6, ds.sample.values[:, c], ds.sample_sigma.values[:, c], fmt="k.",
                    ms=3, lw=0.6, label="frames")
        ax.set_title(f"contact {ds.contact.values[c]}", fontsize=8)
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=6)
    for ax in axes[n:]:
        ax.set_visible(False)
    fig.supxlabel("time (us)", fontsize=8)
    fig.supylabel("normal force (N)", fontsize=8)
    fig.tight_layout()
    return fig


def frames_figure(cal: Calibration, values: dict | None = None):
    """Every frame observed (flattened) beside the DEM drawn at the fit."""
    from matplotlib.figure import Figure

    im = cal.images
    if im is None:
        return None
    v = (cal.image or cal.force).values if values is None else values
    model = im.draw(v)
    n = model.shape[0]
    per = min(10, n)
    rows = int(np.ceil(n / per))
    aspect = im.view.rows / max(im.view.cols, 1)
    fig = Figure(figsize=(per * 2 * 0.9, rows * min(8.0, 1.8 * aspect)), dpi=100)
    axes = fig.subplots(rows, 2 * per, squeeze=False)
    for k in range(n):
        r, c = divmod(k, per)
        for j, img in enumerate((im.observed[k], model[k])):
            ax = axes[r, 2 * c + j]
            ax.imshow(np.where(im.inside, img, np.nan), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            ax.set_title(f"{k + 1} {'obs' if j == 0 else 'fit'}\n{cal.model.times[k] * 1e6:.0f} us", fontsize=6)
    for k in range(n, rows * per):
        r, c = divmod(k, per)
        axes[r, 2 * c].set_visible(False)
        axes[r, 2 * c + 1].set_visible(False)
    fig.tight_layout()
    return fig


def residual_figure(cal: Calibration):
    """The residual per frame of each fit."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3), dpi=100)
    ax = fig.subplots()
    k = np.arange(1, cal.model.times.size + 1)
    labels = {"force_fit_forces": "force fit, forces (sigma units)", "image_fit_forces": "image fit, forces",
              "force_fit_pixels": "force fit, pixels (noise units)", "image_fit_pixels": "image fit, pixels"}
    for key, lab in labels.items():
        if key in cal.frame_rms:
            ax.plot(k, cal.frame_rms[key], "o-" if "forces" in key else "s--", ms=3, label=lab)
    ax.set_xlabel("frame")
    ax.set_ylabel("rms residual")
    ax.set_yscale("log")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def write(cal: Calibration, out: str | Path) -> dict[str, Path]:
    """calibration.json, histories.nc, histories.png, frames.png (observed beside fitted, every frame) and
    residuals.png into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"json": out / "calibration.json", "nc": out / "histories.nc"}
    atomic_write(paths["json"], lambda p: p.write_text(json.dumps(summary(cal), indent=1, default=float)))
    ds = histories(cal)
    atomic_write(paths["nc"], lambda p: ds.to_netcdf(p, engine="h5netcdf"))
    figs = {"histories.png": history_figure(cal, ds), "frames.png": frames_figure(cal),
            "residuals.png": residual_figure(cal)}
    for name, fig in figs.items():
        if fig is not None:
            paths[name] = out / name
            fig.savefig(paths[name], dpi=100)
    return paths



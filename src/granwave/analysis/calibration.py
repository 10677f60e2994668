"""Calibration of the DEM on a single chain (Papers B and C).

Fit K_n (hence alpha, eq. 2.9) and C_n so that the DEM chain reproduces a
measured wave speed and peak-load attenuation -- the report's figures or the
user's own chain data -- by nonlinear least squares (scipy).  The fitted values
are then kept for every other geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import least_squares

from granwave.analysis import experiments as E
from granwave.analysis import waves


@dataclass
class Calibration:
    parameters: E.DemParameters
    target_speed: float
    target_drop: float
    speed: float
    drop: float
    residual: np.ndarray
    evaluations: int
    history: list[tuple[float, float, float, float]]   # (Kn, Cn, speed, drop) per evaluation


def chain_targets(t, forces, distances, start: int = 1, over: int = 5):
    """Wave speed and the peak drop over ``over`` contacts from contact ``start``, from measured chain histories.

    ``forces`` is (time, contact) for consecutive contacts down a chain, ``distances``
    their positions along it (m).  Arrival is the time of each contact's peak.
    """
    f = np.asarray(forces, float)
    arr = [waves.arrival_time(t, f[:, k]) for k in range(f.shape[1])]
    speed = waves.wave_speed(distances, arr).speed
    peaks = f.max(axis=0)
    return speed, float(1 - peaks[start + over] / peaks[start])


def calibrate(target_speed: float = 1000.0, target_drop: float = 0.20, start: E.DemParameters | None = None,
              n_disks: int = 16) -> Calibration:
    """Least-squares fit of (K_n, C_n) to the chain's speed and 5D drop (relative residuals)."""
    if not target_speed > 0 or not 0 < target_drop < 1:
        raise ValueError("calibrate: the target speed must be > 0 and the drop lie in (0, 1)")
    p0 = start or E.DemParameters()
    history = []

    def measures(x):
        p = replace(p0, normal_stiffness=x[0] * 1e6, normal_damping=x[1])
        res, chain = E.chain_run(p, n_disks)
        m = E.chain_measures(res, chain)
        history.append((p.normal_stiffness, p.normal_damping, m["speed"], m["drop_5D"]))
        return m

    def residual(x):
        m = measures(x)
        return np.array([m["speed"] / target_speed - 1, m["drop_5D"] / target_drop - 1])

    fit = least_squares(residual, [p0.normal_stiffness / 1e6, p0.normal_damping], bounds=([0.5, 0.0], [50.0, 500.0]),
                        x_scale=[1.0, 10.0], diff_step=1e-3, xtol=1e-6, ftol=1e-6)
    best = replace(p0, normal_stiffness=fit.x[0] * 1e6, normal_damping=fit.x[1])
    m = measures(fit.x)
    return Calibration(best, target_speed, target_drop, m["speed"], m["drop_5D"], fit.fun, fit.nfev, history)


def plot(cal: Calibration, path):
    """The fit: speed and drop of every evaluation, and the chain's peaks with the fitted parameters."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    h = np.array(cal.history)
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.4))
    ax[0].scatter(h[:, 2], h[:, 3], c=np.arange(len(h)), cmap="viridis", s=12, label="evaluations")
    ax[0].plot([cal.target_speed], [cal.target_drop], "r*", ms=12, label="report (target)")
    ax[0].plot([cal.speed], [cal.drop], "kx", ms=10, label="fit")
    ax[0].set_xlabel("chain wave speed (m/s)")
    ax[0].set_ylabel("peak drop over 5D")
    ax[0].legend(fontsize=7)
    res, chain = E.chain_run(cal.parameters)
    pk = E.peaks_of(res, waves.chain_contacts(chain))
    ax[1].plot(np.arange(1, len(pk) + 1), pk / cal.parameters.peak, "o-")
    ax[1].set_xlabel("contact down the chain")
    ax[1].set_ylabel("peak / input")
    ax[1].set_title(f"Kn = {cal.parameters.normal_stiffness:.3g} N/m, Cn = {cal.parameters.normal_damping:.3g} N s/m, "
                    f"residual {np.hypot(*cal.residual):.2g}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)

"""Calibration of contact stiffness and damping on a single chain (Papers B and C).

Fit K_n and C_n so that a simulated chain reproduces a measured wave speed and
peak-load attenuation -- the report's figures or the user's own chain data -- by
nonlinear least squares (scipy).  The simulation is the caller's: any function
``measure(normal_stiffness, normal_damping) -> (speed, drop)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import least_squares

from granwave.analysis import waves


@dataclass
class Calibration:
    normal_stiffness: float
    normal_damping: float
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


def calibrate(measure: Callable[[float, float], tuple[float, float]], target_speed: float, target_drop: float,
              start: tuple[float, float] = (6.4e6, 32.0), diff_step: float = 1e-3) -> Calibration:
    """Least-squares fit of (K_n, C_n) to a chain's speed and peak drop (relative residuals).

    ``diff_step``: relative step of the finite-difference Jacobian; widen it for a
    measure that moves in steps (a front read off pixels).
    """
    if not target_speed > 0 or not 0 < target_drop < 1:
        raise ValueError("calibrate: the target speed must be > 0 and the drop lie in (0, 1)")
    history = []

    def run(x):
        speed, drop = measure(x[0] * 1e6, x[1])
        history.append((x[0] * 1e6, x[1], speed, drop))
        return speed, drop

    def residual(x):
        speed, drop = run(x)
        return np.array([speed / target_speed - 1, drop / target_drop - 1])

    fit = least_squares(residual, [start[0] / 1e6, start[1]], bounds=([0.5, 0.0], [50.0, 500.0]),
                        x_scale=[1.0, 10.0], diff_step=diff_step, xtol=1e-6, ftol=1e-6)
    speed, drop = run(fit.x)
    return Calibration(fit.x[0] * 1e6, fit.x[1], target_speed, target_drop, speed, drop, fit.fun, fit.nfev, history)


def plot(cal: Calibration, peaks: np.ndarray | None = None):
    """The fit: speed and drop of every evaluation, and (if given) the chain's peaks / input with the fit.

    Returns a ``matplotlib.figure.Figure`` made without pyplot (no backend chosen, nothing left open)."""
    from matplotlib.figure import Figure

    h = np.array(cal.history)
    fig = Figure(figsize=(9, 3.4), dpi=110)
    ax = fig.subplots(1, 2 if peaks is not None else 1, squeeze=False)
    ax = ax[0]
    ax[0].scatter(h[:, 2], h[:, 3], c=np.arange(len(h)), cmap="viridis", s=12, label="evaluations")
    ax[0].plot([cal.target_speed], [cal.target_drop], "r*", ms=12, label="target")
    ax[0].plot([cal.speed], [cal.drop], "kx", ms=10, label="fit")
    ax[0].set_xlabel("chain wave speed (m/s)")
    ax[0].set_ylabel("peak drop")
    ax[0].legend(fontsize=7)
    if peaks is not None:
        ax[1].plot(np.arange(1, len(peaks) + 1), peaks, "o-")
        ax[1].set_xlabel("contact down the chain")
        ax[1].set_ylabel("peak / input")
        ax[1].set_title(f"Kn = {cal.normal_stiffness:.3g} N/m, Cn = {cal.normal_damping:.3g} N s/m, "
                        f"residual {np.hypot(*cal.residual):.2g}", fontsize=8)
    fig.tight_layout()
    return fig

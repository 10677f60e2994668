"""The report's photoelastic set-up: its high-speed camera, and wave speeds read off its frames.

Paper B: a multiple-spark-gap (Cranz-Schardin) camera, 20 frames; the papers
print frame numbers with their times in the figure captions, which give the
interframe time.  Speeds were read as the position of the fringe front against
frame time (Papers C, E, G); Paper G's front is the half-order isochromatic.
"""

from __future__ import annotations

import numpy as np

from granwave.analysis import fringes
from granwave.results import SimulationResult
from granwave.photoelastic import camera

# (frame number, time s) printed in the figure captions of Paper C (lines ~684-696) and Paper F (Fig. 2)
PRINTED_FRAMES = {"Paper C": [(1, 131e-6), (6, 158e-6), (11, 188e-6), (19, 233e-6)],
                  "Paper F": [(3, 55.5e-6), (9, 93.5e-6), (14, 133e-6), (19, 164.5e-6)]}
PX_PER_M = 2000.0          # 0.5 mm pixels: a 3 x 3 patch of the half-order fringe marks a contact of ~20 N
# (frame, time s) printed in Paper G's captions: Fig. 5 (dry) and Fig. 16 (saturated)
PAPER_G_FRAMES = [(7, 52.0e-6), (10, 69.5e-6), (15, 106.0e-6), (7, 49.5e-6), (10, 63.0e-6), (14, 91.5e-6)]


def paper_g_camera_times(n: int = 20) -> np.ndarray:
    """The 20 frame times of Paper G's camera: the least-squares line of its printed (frame, time) pairs."""
    slope, t0 = np.polyfit(*np.array(PAPER_G_FRAMES).T, 1)
    return t0 + slope * np.arange(1, n + 1)


def frame_interval() -> float:
    """The camera's interframe time: the mean slope of frame time against frame number in the printed captions."""
    slopes = [np.polyfit(*np.array(v).T, 1)[0] for v in PRINTED_FRAMES.values()]
    return float(np.mean(slopes))


def frames(res: SimulationResult, increment: bool = False):
    """Frames every :func:`frame_interval` over the whole run, as if the camera were fired at successive delays.

    ``increment``: draw the change of the contact forces since t = 0, so that a
    prestressed block, lit everywhere by its static fringes, shows the wave's own
    fringes; wall contacts too.  Contacts that unload below their static force are then not drawn.
    The frames are drawn as they are first read, once (:class:`camera.Frames`).
    """
    if increment:
        res = res.replace(contact_normal=res.contact_normal - res.contact_normal[0],
                          contact_tangential=res.contact_tangential - res.contact_tangential[0],
                          wall_contact_normal=res.wall_contact_normal - res.wall_contact_normal[:1],
                          wall_contact_tangential=res.wall_contact_tangential - res.wall_contact_tangential[:1])
    times = np.arange(frame_interval(), res.contact_time[-1], frame_interval())
    return camera.Frames(res, times, px_per_m=PX_PER_M)


def fringe_speed(res: SimulationResult, direction=(0.0, -1.0), origin=None, window=None, band=None,
                 increment: bool = False) -> float:
    """Speed of the first visible fringe in the report's frames (least squares of front position vs time).

    ``origin`` defaults to the top of the charge disk; ``window`` = (near, far)
    keeps the fronts that far (m) along ``direction``; ``band`` follows one path.
    """
    return fringe_speeds(res, [None], direction, origin, window, band, increment)[None]


def fringe_speeds(res: SimulationResult, loads, direction=(0.0, -1.0), origin=None, window=None, band=None,
                  increment: bool = False) -> dict:
    """:func:`fringe_speed` as if the charge's peak were each of ``loads`` (N; None: the run's own), from one set
    of frames.

    A linear contact law's loads scale with the input, so a charge of P' draws the
    half-order fringe where this run draws order 0.5 P / P': the absolute fringe's
    front depends on an amplitude a linear model leaves arbitrary.
    """
    a = res.assembly
    if origin is None:
        k = a.index_of(a.tags["charge"])[0]
        origin = a.positions[k] + np.array([0.0, a.radii[k]])
    shots = frames(res, increment)
    own = max(p.max_force for p in res.loading.pulses)
    orders = [0.5 * (1 if load is None else own / load) for load in loads]
    fits = fringes.fringe_front_speeds(shots, orders, direction, origin, window=window, band=band)
    return {load: fit.speed for load, fit in zip(loads, fits)}

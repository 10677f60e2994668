"""One Paper G plate, simulated and measured as the report did: shared by `granwave porous` and the report.

Mesh (:mod:`~granwave.porous.mesh`), assemble and step (:mod:`~granwave.porous.solver`, on
``granwave.elastodynamics``), then read the
isochromatic frames (:mod:`~granwave.porous.measure`): the half-order fringe front's speed along each ray,
and, with holes, k of the hole column's peak fringe orders (Paper G, "Analysis", Table 4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave.porous import measure as Me
from granwave.porous import mesh as M
from granwave.porous import solver as S
from granwave.porous.geometry import Plate

RECORD_EVERY = 100      # steps between the energy books' samples (no probes here)


@dataclass
class PlateRun:
    """A simulated plate and what was read off it."""

    plate: Plate
    nodes: int
    dt_critical: float
    result: S.Result
    frames: list                        # photoelastic.camera.Frame per frame time
    speeds: dict[float, float | None]   # m/s by ray angle (degrees); None where the front never crossed the zone
    errors: dict[float, str]            # why, for those rays
    attenuation: Me.Attenuation | None  # plates with holes
    attenuation_error: str | None = None   # why a plate with holes has none (fewer than two holes down theta = 0)


def run_plate(plate: Plate, charge: S.Charge, frame_times, angles=(0.0, 15.0, 30.0), mesh_size: float = 2e-3,
              stage=None, progress=None, rim_size: float | None = None) -> PlateRun:
    """Mesh, run to just past the last frame time, and measure one plate.

    ``rim_size``: the elements on the rims of the column below the charge (default: the hole radius / 20,
    :func:`granwave.porous.mesh.rim_element_size`).  ``stage(name)`` names each stage ("meshing", "stepping (N
    nodes)", "measuring"); ``progress(done, total)`` follows the stepping."""
    stage = stage or (lambda name: None)
    stage("meshing")
    pm = M.build(plate, mesh_size, rim_size=rim_size)
    model = S.assemble(pm, plate)
    times = np.asarray(frame_times, float)
    stage(f"stepping ({pm.p.shape[1]} nodes)")
    r = S.run(model, charge, times[-1] + 1e-7, frame_times=times, every=RECORD_EVERY, progress=progress)
    stage("measuring")
    frames = Me.frame_images(r)
    speeds, errors = {}, {}
    for th in angles:
        try:
            speeds[th] = Me.front_speed(r, frames, th)
        except ValueError as exc:          # the front never crossed the zone along this ray
            speeds[th], errors[th] = None, str(exc)
    att, why = None, None
    if plate.holes is not None:
        try:
            att = Me.hole_attenuation(r)
        except ValueError as exc:          # one hole down the column: no k to fit, the rest still stands
            why = str(exc)
    return PlateRun(plate, int(pm.p.shape[1]), model.dt_critical, r, frames, speeds, errors, att, why)

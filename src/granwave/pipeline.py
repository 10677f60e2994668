"""One scenario-to-result pipeline, shared by ``granwave run`` and every point of a sweep.

:func:`prepare` turns a parsed scenario into a simulation ready to step (built, settled when asked, its
recorders attached); the caller steps it (``run`` in checkpointed chunks, a sweep point at once); then
:func:`write_run` writes what a run writes: results.nc, summary.json, vtk/, contact_forces.png (through
``io.results.write_outputs``) and waves.json, the wave speeds of ``analysis.waves.run_waves``.
"""

from __future__ import annotations

import json
from pathlib import Path

from granwave.analysis.waves import run_waves
from granwave.io import scenario as scn
from granwave.files import atomic_write


def prepare(sc: scn.Scenario, base: Path = Path(".")):
    """The scenario's simulation at step 0: built, settled if ``run.settle``, recording as ``[record]`` asks."""
    sim = scn.build_simulation(sc, base)
    if sc.run.settle:
        sim.settle()
    scn.attach_recorders(sim, sc)
    return sim


def write_run(res, out: Path) -> tuple[dict[str, Path], dict]:
    """Write a run's outputs into ``out``; returns (the paths by kind, the wave speeds)."""
    from granwave.io.results import write_outputs

    out = Path(out)
    waves = run_waves(res)
    paths = write_outputs(res, out, extra={"waves": waves})
    paths["waves"] = out / "waves.json"
    atomic_write(paths["waves"], lambda p: p.write_text(json.dumps(waves, indent=1)))
    return paths, waves

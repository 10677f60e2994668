"""The suite's numba kernels compiled once between the pytest-xdist workers, not once a worker.

Every worker process compiles what its tests call unless numba's disk cache
already holds it.  The workers start together and soon need the same loops, so
on a cold cache each compiled every one of them (about 12 s a loop).  Here each
worker first runs the jobs of :data:`WARM`, a tiny run of each compiled
variant, holding a file lock a job: it begins with its own share and then takes
the others' from their far end, so a job is compiled once, by whichever worker
reaches it first, and the other loads it from the cache.  Nothing changes what
a test runs or asserts.  Only a whole-suite run on several workers warms
(a few tests, or one process, compile what they use as before).
"""

from __future__ import annotations

import os
import tempfile
import warnings
from contextlib import contextmanager
from pathlib import Path

WHOLE_SUITE = 300          # tests collected: below this, a selection, which compiles only what it uses


def _dem(contact: dict, inclusions=(), parallel: bool = False) -> None:
    """Run a 3 x 3 HCP block in its frame a few steps with every recorder: the compiled loop of this law (or,
    ``parallel``, the threaded kernels), with one disk material or, given ``inclusions``, two."""
    from granwave.dem import threads
    from granwave.io import scenario as scn

    sc = scn.parse({"assembly": {"kind": "hcp", "rows": 3, "cols": 3, "inclusions": list(inclusions)},
                    "contact": contact, "load": [{"disks": ["charge"], "peak": "1 kN"}],
                    "supports": {"frame": True}, "run": {"duration": "1 us", "dt": "0.1 us"}})
    before = (threads.PARALLEL_MIN_DISKS, threads.chosen())
    if parallel:
        threads.PARALLEL_MIN_DISKS = 1
        threads.set_threads(min(2, threads.available()))
    try:
        sim = scn.build_simulation(sc)
        scn.attach_recorders(sim, sc)
        sim.run(steps=5)
        sim.result()
    finally:
        threads.PARALLEL_MIN_DISKS = before[0]
        threads.set_threads(before[1])


def _without_dem() -> None:
    """The kernels that need no DEM run: the camera's, a disk fit's and the transfer predictor's (a worker
    compiles these first while the other compiles the engine's, which it then loads)."""
    import numpy as np

    from granwave import assembly as asm
    from granwave.materials import HOMALITE_100 as H
    from granwave.photoelastic import camera, inversion, kernels
    from granwave.transfer import predict

    r, h = 0.0127, 6.35e-3
    centres = np.array([[0.0, 0.0], [0.0, -2 * r]])
    fpos = np.array([[0.0, r], [0.0, -r], [0.0, -r], [0.0, -3 * r]])
    fvec = np.array([[0.0, -100.0], [0.0, 100.0], [0.0, -100.0], [0.0, 100.0]])
    camera.render_forces(centres, np.full(2, r), np.array([0, 2, 4]), fpos, fvec, h, H.fringe_value,
                         H.youngs_modulus, H.poisson_ratio, 2000.0)
    kernels.disk_stress(np.zeros((1, 2)), 0.0, 0.0, r, h, fpos[:2], fvec[:2], np.full(2, 1e-4))
    d = inversion.DiskImage(np.zeros((41, 41)), (20.0, 20.0), 20.0, np.array([0.5 * np.pi, -0.5 * np.pi]))
    inversion.disk_model(d, 20.0 / r, h, H.fringe_value, H.youngs_modulus, H.poisson_ratio).shade(
        np.array([100.0, 100.0]), np.zeros(2))
    a = asm.hcp(3, 3)
    predict.predict(a, 0, 1.0, lambda j, t1, t2, t3: np.full(np.shape(j), 0.5))


LINEAR = {"kind": "linear", "normal_stiffness": "6.4e6 N/m", "normal_damping": "32 N*s/m"}
HERTZ = {"kind": "hertz"}
WARM = {
    "linear": lambda: _dem(LINEAR),
    "without the engine": _without_dem,
    "hertz": lambda: _dem(HERTZ),
    "hertz+tsuji": lambda: _dem({"kind": "hertz", "damping": "tsuji", "damping_coefficient": 0.5}),
    "law read at run time": lambda: _dem({"kind": "linear", "damping": "tsuji", "damping_coefficient": 0.5}),
    "linear, two materials": lambda: _dem(LINEAR, inclusions=[4]),
    "hertz, two materials": lambda: _dem(HERTZ, inclusions=[4]),
    "linear, threaded": lambda: _dem(LINEAR, parallel=True),
}


@contextmanager
def _locked(name: str):
    import fcntl

    folder = Path(tempfile.gettempdir()) / f"granwave-warm-{os.getuid()}"
    folder.mkdir(exist_ok=True)
    with open(folder / f"{name.replace(' ', '_').replace(',', '')}.lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def pytest_collection_finish(session):
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if worker is None or count < 2 or len(session.items) < WHOLE_SUITE or os.name != "posix":
        return
    w = int(worker.removeprefix("gw"))
    names = list(WARM)
    mine = names[w::count]
    theirs = [n for n in reversed(names) if n not in mine]
    for name in mine + theirs:
        with _locked(name):
            try:
                WARM[name]()
            except Exception as exc:     # the tests that use it will fail on their own, with their own message
                warnings.warn(f"warming {name!r} failed: {exc!r}")

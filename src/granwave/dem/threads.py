"""How many threads the engine uses: by the size of the work, unless the user says.

A parallel region waits for every thread at its end.  On a small assembly that
wait is most of a step, and on a shared machine a descheduled thread stalls
every region, so below ``PARALLEL_MIN_DISKS`` the engine runs its compiled
serial loop (``dem.loop``), whatever the thread count.  Above, it steps the
parallel kernels on every core numba may use, or on the count that
``NUMBA_NUM_THREADS`` in the environment, :func:`set_threads` or ``run.threads``
fixes.  The path depends on the size alone, and the parallel kernels sum in an
order fixed by their stripes, so results are bit-identical whatever the count.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numba

from granwave.errors import GranwaveError

PARALLEL_MIN_DISKS = 4000      # below: serial kernels (benchmarks/small_assemblies.py measures the crossover)

_chosen: int | None = int(os.environ["NUMBA_NUM_THREADS"]) if os.environ.get("NUMBA_NUM_THREADS") else None


def available() -> int:
    return int(numba.config.NUMBA_NUM_THREADS)


def set_threads(n: int | None) -> None:
    """Fix the thread count (1 .. the cores numba may use), or None to choose by size again."""
    global _chosen
    if n is not None and not (isinstance(n, int | float) and int(n) == n and 1 <= n <= available()):
        raise GranwaveError(f"threads = {n!r}: give a whole number from 1 to {available()} (the cores available), "
                            "or leave it out to choose by the size of the assembly", "threads")
    _chosen = None if n is None else int(n)


def chosen() -> int | None:
    """The fixed thread count, or None while the engine chooses by size."""
    return _chosen


def parallel_path(n_disks: int) -> bool:
    """Whether a run of this size steps the parallel kernels (else the compiled serial loop)."""
    return n_disks >= PARALLEL_MIN_DISKS


def threads_for(n_disks: int) -> int:
    """Threads a run of this size uses: 1 on the serial path; the user's choice, else all, on the parallel one."""
    if not parallel_path(n_disks):
        return 1
    return _chosen if _chosen is not None else available()


@contextmanager
def using(n: int):
    """Run the enclosed kernels on ``n`` threads, then restore the count."""
    before = numba.get_num_threads()
    numba.set_num_threads(n)
    try:
        yield
    finally:
        numba.set_num_threads(before)

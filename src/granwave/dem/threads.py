"""How many threads the engine uses: by the size of the work, unless the user says.

A parallel region waits for every thread at its end.  On a small assembly that
wait is most of a step, and on a shared machine a descheduled thread stalls
every region, so below ``PARALLEL_MIN_DISKS`` the engine runs its compiled
serial loop (``dem.loop``), whatever the thread count.  Above, it steps the
parallel kernels on every core numba may use, or on the count that
``NUMBA_NUM_THREADS`` in the environment, :func:`set_threads` or ``run.threads``
fixes.  The path depends on the size alone, and the parallel kernels sum in an
order fixed by their stripes, so results are bit-identical whatever the count.

When the count is left to the engine, a :class:`Tuner` times a few steps on all
threads and on one now and then, and runs on whichever was faster: on a machine
whose cores other work holds, every parallel region waits for a descheduled
thread, and one thread is then faster (benchmarks/thread_scaling.py).
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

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


@dataclass
class Tuner:
    """Chooses the thread count of the parallel path by timing it: about ``PROBE_S`` of wall time of steps on
    each of ``counts`` (after one untimed step, which may start the threads), then the faster on average until
    the next probe.  On average, not by the median step: on a shared machine most parallel steps are fast, and
    the few in which a thread was descheduled cost more than the rest together.  Probes come 1 s apart at
    first, then twice as far each time, up to ``EVERY_S``; between them the count runs in chunks of about
    ``CHUNK_S``, so a machine that turns busy is seen at the next probe.  A count fixed by the user is used as
    it is, untimed.  ``clock`` is for tests."""

    counts: tuple[int, ...]
    PROBE_S: float = 0.05
    EVERY_S: float = 4.0
    CHUNK_S: float = 0.1
    clock: object = time.perf_counter
    best: int = 0
    per_step: dict = field(default_factory=dict)     # count -> seconds a step, at its last probe
    _probe_at: float = -float("inf")
    _interval: float = 1.0
    _queue: list = field(default_factory=list)        # counts still to probe
    _spent: list = field(default_factory=lambda: [-1, 0.0])   # steps (-1: the untimed one next) and seconds

    def __post_init__(self):
        self.best = self.counts[0]

    def plan(self, left: int) -> tuple[int, int]:
        """(steps, threads) to run next, of the ``left`` still to run."""
        if _chosen is not None or len(self.counts) < 2:
            return left, _chosen if _chosen is not None else self.counts[0]
        now = self.clock()
        if not self._queue and now >= self._probe_at:
            self._queue = list(self.counts)
        if self._queue:
            if self._spent[0] < 0:
                return 1, self._queue[0]
            guess = self.per_step.get(self._queue[0], self.per_step.get(self.best, 0.0))
            want = self.PROBE_S - self._spent[1]
            return min(left, max(1, int(want / guess) if guess > 0 else 1)), self._queue[0]
        guess = self.per_step[self.best]
        until = min(self._probe_at - now, self.CHUNK_S)
        return min(left, max(1, int(until / guess) if guess > 0 else left)), self.best

    def record(self, count: int, steps: int, seconds: float) -> None:
        """What a planned run took."""
        if not self._queue or self._queue[0] != count:
            return
        if self._spent[0] < 0:
            self._spent = [0, 0.0]
            return
        self._spent[0] += steps
        self._spent[1] += seconds
        if self._spent[1] < self.PROBE_S:
            return
        self.per_step[count] = self._spent[1] / self._spent[0]
        self._spent = [-1, 0.0]
        self._queue.pop(0)
        if not self._queue:
            self.best = min(self.counts, key=lambda c: self.per_step[c])
            self._probe_at = self.clock() + self._interval
            self._interval = min(2 * self._interval, self.EVERY_S)


def tuner() -> Tuner:
    """A tuner for the parallel path: all the threads numba may use, and one."""
    n = available()
    return Tuner((n, 1) if n > 1 else (1,))

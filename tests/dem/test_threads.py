"""The thread count of the parallel path: timed by the tuner, fixed by the user, never in the bits."""

import numba
import pytest

from granwave.dem import threads
from test_engine_loop import block_sim, same


class Clock:
    """A fake clock that each planned run moves on by what that thread count costs a step."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def drive(tuner, clock, cost, steps):
    """Run ``steps`` steps through the tuner's plan, each costing ``cost[count]`` seconds; the counts used."""
    used = []
    left = steps
    while left:
        k, count = tuner.plan(left)
        clock.t += k * cost[count]
        tuner.record(count, k, k * cost[count])
        used += [count] * k
        left -= k
    return used


@pytest.fixture(autouse=True)
def engine_chooses():
    before = threads.chosen()
    threads.set_threads(None)
    yield
    threads.set_threads(before)


@pytest.mark.parametrize("cost, best", [({2: 1e-3, 1: 1.9e-3}, 2), ({2: 5e-3, 1: 2e-3}, 1)])
def test_the_tuner_runs_on_the_faster_count(cost, best):
    clock = Clock()
    t = threads.Tuner((2, 1), clock=clock)
    used = drive(t, clock, cost, 20000)
    assert t.best == best and t.per_step == pytest.approx(cost)
    # the slower count runs only while it is probed: one probe's worth every EVERY_S at most
    slow = 3 - best
    probes = 1 + clock.t / t.EVERY_S + 3          # the early ones closer than EVERY_S
    assert used.count(slow) * cost[slow] <= probes * 1.5 * t.PROBE_S


def test_the_tuner_follows_a_machine_that_becomes_busy():
    clock = Clock()
    t = threads.Tuner((2, 1), clock=clock)
    drive(t, clock, {2: 1e-3, 1: 1.9e-3}, 5000)
    assert t.best == 2
    busy = {2: 6e-3, 1: 2.2e-3}                     # another job holds a core: every parallel step waits
    used = drive(t, clock, busy, 10000)
    assert t.best == 1
    # it found out at its next probe: within EVERY_S of wall time, and a chunk run 6x slower than planned
    first = used.index(1)
    assert sum(busy[c] for c in used[:first]) <= t.EVERY_S + 6 * t.CHUNK_S + 2 * t.PROBE_S


def test_a_users_count_is_used_untimed():
    threads.set_threads(1)
    clock = Clock()
    t = threads.Tuner((2, 1), clock=clock)
    assert t.plan(1234) == (1234, 1)
    t.record(1, 1234, 1.0)
    assert t.per_step == {}


class Alternating:
    """A tuner that changes the count every 3 steps."""

    best, per_step = 1, {}          # what a result's parameters read

    def __init__(self):
        self.seen = []

    def plan(self, left):
        count = 2 if len(self.seen) % 2 else 1
        self.seen.append(count)
        return min(left, 3), count

    def record(self, count, steps, seconds):
        pass


@pytest.mark.skipif(threads.available() < 2, reason="needs 2 threads")
def test_switching_counts_mid_run_keeps_the_bits(monkeypatch):
    """The tuner may change the count every few steps; the stripes keep the bits those of one thread."""
    monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10)
    threads.set_threads(1)
    fixed = block_sim().run(steps=60).result()
    threads.set_threads(None)
    sim = block_sim()
    sim._tuner = Alternating()
    ran_on = []
    step = sim._step_threaded

    def counted():
        ran_on.append(numba.get_num_threads())
        step()

    sim._step_threaded = counted
    switching = sim.run(steps=60).result()
    assert ran_on == [c for c in sim._tuner.seen for _ in range(3)] and set(ran_on) == {1, 2}
    same(fixed, switching)


@pytest.mark.skipif(threads.available() < 2, reason="needs 2 threads")
def test_the_run_reports_the_count_the_tuner_chose(monkeypatch):
    """The parameters a result carries name the count the run settled on, and what each count cost a step."""
    monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10)
    clock = Clock()
    sim = block_sim()
    sim._tuner = threads.Tuner((2, 1), clock=clock)
    cost = {2: 3e-3, 1: 1e-3}          # one thread faster: a busy machine
    step = sim._step_threaded

    def timed():
        clock.t += cost[numba.get_num_threads()]
        step()

    sim._step_threaded = timed
    monkeypatch.setattr(threads.time, "perf_counter", clock)
    sim.run(steps=200)
    p = sim.parameters()
    assert p["threads"] == 1
    assert p["seconds_per_step_by_threads"] == pytest.approx({"2": 3e-3, "1": 1e-3})


@pytest.mark.skipif(threads.available() < 2, reason="needs 2 threads")
@pytest.mark.parametrize("parallel", [False, True])
def test_a_small_assembly_calls_no_parallel_kernel_on_several_threads(parallel, monkeypatch):
    """Below the size of the parallel path, the kernels called from Python (the first neighbour list, the
    recorded contact forces) run on one thread, as the loop does: on a busy machine a parallel region waits
    for a descheduled thread.  Above it, they run on all."""
    from granwave.dem import kernels as K

    if parallel:
        monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10)
    seen = {}
    for name in ("build_pairs", "merge_history", "pair_forces"):
        kernel = getattr(K, name)

        def spy(*args, _kernel=kernel, _name=name):
            seen.setdefault(_name, set()).add(numba.get_num_threads())
            return _kernel(*args)
        monkeypatch.setattr(K, name, spy)
    sim = block_sim()
    sim.contact_forces()
    assert set(seen) == {"build_pairs", "merge_history", "pair_forces"}
    assert all(s == ({threads.available()} if parallel else {1}) for s in seen.values()), seen

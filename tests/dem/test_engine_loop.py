"""The compiled loop, recorders as parts, append-only checkpoints and the thread choice."""

import numpy as np
import pytest
import xarray as xr

from granwave import assembly as asm
from granwave.dem import ContactLaw, Loading, Pulse, Simulation, Wall, set_threads
from granwave.dem import checkpoint as ckpt
from granwave.dem import threads
from granwave.dem.recorders import Recorder, Rows
from granwave.errors import GranwaveError

LAW = ContactLaw(normal_stiffness=6.4e6, normal_damping=32.0, friction=0.4)


def block_sim(skin=None, dt=1e-6, law=LAW):
    """An HCP block on a floor under two pulses (triangular and tabulated): walls, friction, every recorder."""
    a = asm.hcp(6, 7)
    floor = float((a.positions[:, 1] - a.radii).min())
    table = (np.array([0.0, 10e-6, 30e-6, 50e-6]), np.array([0.0, 400.0, 150.0, 0.0]))
    load = Loading(pulses=[Pulse(a.tags["charge"], 900.0, 60e-6, direction=(0.3, -1.0)),
                           Pulse([int(a.ids[0])], 1.0, shape="table", table=table, direction=(1.0, 0.0))],
                   walls=[Wall((-0.5, floor), (0.5, floor))])
    sim = Simulation(a, law, load, dt=dt, skin=skin)
    sim.record_contacts(stride=1)
    sim.record_disks(stride=7)
    sim.record_energy(stride=3)
    return sim


def same(r1, r2):
    for name in ("contact_normal", "contact_tangential", "peak_normal", "peak_time", "wall_contact_normal",
                 "wall_contact_tangential", "disk_position", "disk_velocity", "disk_rotation"):
        assert np.array_equal(getattr(r1, name), getattr(r2, name)), name
    for k in r1.energy:
        assert np.array_equal(r1.energy[k], r2.energy[k]), k


def test_one_compiled_call_equals_step_by_step_and_any_chunking():
    whole = block_sim().run(steps=120).result()
    stepped = block_sim()
    for _ in range(120):
        stepped.step()
    same(whole, stepped.result())
    seen = []
    chunked = block_sim().run(steps=120, progress=lambda d, n: seen.append(d), every=17)
    assert seen == [17, 34, 51, 68, 85, 102, 119, 120]
    same(whole, chunked.result())
    called = block_sim().run(steps=120, callback=lambda s: seen.append(s.step_count))
    assert seen[-120:] == list(range(1, 121))
    same(whole, called.result())


@pytest.mark.parametrize("law", [LAW, ContactLaw(kind="hertz", tangential_stiffness_ratio=1.0, friction=0.4),
                                 ContactLaw(kind="hertz", damping="tsuji", damping_coefficient=0.6, friction=0.4)],
                         ids=["linear", "hertz", "hertz-tsuji"])
def test_the_loop_that_reads_its_law_gives_the_frozen_loops_results(law, monkeypatch):
    """Laws other than the presets share one loop that reads the law's codes at run time; run a preset
    through it and it must give the preset's own loop's results (walls, friction, pulses, every recorder) to
    round-off: the two vectorise the contact loop differently, so the last bits may differ."""
    from granwave.dem import loop as L

    frozen = block_sim(law=law).run(steps=120).result()
    monkeypatch.setattr(L, "FROZEN_LAWS", ())
    monkeypatch.setattr(L, "_LOOPS", {})
    runtime = block_sim(law=law).run(steps=120).result()
    for name in ("contact_normal", "contact_tangential", "peak_normal", "wall_contact_normal", "disk_position",
                 "disk_velocity", "disk_rotation"):
        a, b = getattr(frozen, name), getattr(runtime, name)
        assert np.max(np.abs(a - b)) <= 1e-12 * np.max(np.abs(a)) and np.max(np.abs(a)) > 0, name
    for k in ("kinetic", "elastic", "work_of_loads", "friction"):
        assert np.allclose(frozen.energy[k], runtime.energy[k], rtol=1e-12, atol=1e-12 * np.max(frozen.energy[k])), k


def test_rebuilds_inside_the_loop_change_nothing():
    """A tiny skin forces list rebuilds, each leaving the compiled loop halfway through a step; a skin of a
    radius never rebuilds in this run.  Pairs outside contact add exact zeros, so the bits agree."""
    runs = {}
    for skin in (2e-7, 5e-3):
        sim = block_sim(skin=skin)
        calls, rebuild = [], sim._rebuild
        sim._rebuild = lambda calls=calls, rebuild=rebuild: (calls.append(1), rebuild())
        runs[skin] = (sim.run(steps=150).result(), len(calls))
    assert runs[2e-7][1] > 20 and runs[5e-3][1] == 0
    same(runs[2e-7][0], runs[5e-3][0])


def test_pulses_in_the_loop_are_the_pulse_shapes():
    a = asm.chain(4)
    table = (np.array([0.0, 5e-6, 20e-6, 25e-6]), np.array([0.0, 3.0, -1.0, 0.0]))
    pulses = [Pulse([0], 2.0, 40e-6, shape="triangular", rise=10e-6, start=5e-6, direction=(0.0, -1.0)),
              Pulse([1, 2], 1.5, 30e-6, shape="half-sine", direction=(1.0, 1.0)),
              Pulse([3], 2.0, shape="table", table=table, start=3e-6, direction=(1.0, 0.0))]
    sim = Simulation(a, LAW, Loading(pulses=pulses), dt=1e-7)
    for t in np.linspace(-5e-6, 60e-6, 261):
        sim._apply_pulses(t)
        want = np.zeros((4, 2))
        for p in pulses:
            want[a.index_of(p.disks)] += p.amplitude(t) * np.asarray(p.direction)
        assert np.allclose(sim.fext[sim.rank], want, rtol=1e-13, atol=1e-13), t


class SpinRecorder(Recorder):
    """A recorder of its own kind, sampled from Python: the spin of one disk."""

    def __init__(self, disk, stride):
        super().__init__(stride)
        self.disk = disk
        self.rows = {"time": Rows(), "spin": Rows()}

    def bind(self, sim):
        self.i = int(sim.rank[sim.assembly.index_of([self.disk])][0])

    def sample(self, sim):
        self.rows["time"].append(sim.time)
        self.rows["spin"].append(sim.omega[self.i])

    def fields(self, sim):
        return xr.Dataset({"spin_of_one": ("spin_time", self.rows["spin"].view().copy())},
                          coords={"spin_time": self.rows["time"].view().copy()})


def test_a_new_recorder_is_one_class():
    sim = block_sim()
    rec = sim.attach(SpinRecorder(int(sim.assembly.tags["charge"][0]), stride=11))
    sim.run(steps=99)
    res = sim.result()
    assert np.allclose(res.dataset["spin_time"].values, np.arange(0, 100, 11) * sim.dt, rtol=1e-12, atol=0)
    assert rec.count == 10 and res.dataset["spin_of_one"].values[-1] == sim.omega[rec.i]
    same(res, block_sim().run(steps=99).result())       # sampling it from Python changed no other bit


def test_checkpoints_append_and_resume_bit_for_bit(tmp_path):
    path = tmp_path / "checkpoint.npz"
    whole = block_sim().run(steps=90).result()
    sim = block_sim()
    sizes = []
    for _ in range(3):
        sim.run(steps=30)
        sim.save_checkpoint(path, {"k": 1})
        sizes.append(np.load(ckpt.parts_folder(path) / f"{len(sizes) + 1:06d}.npz")["r0_time"].size)
    assert sizes == [31, 30, 30]         # each piece holds only what is new: the first also the t = 0 sample
    back = block_sim()
    back.run(steps=5)                    # whatever it did is overwritten by the restore
    assert back.load_checkpoint(path) == {"k": 1}
    same(whole, back.result())
    more = block_sim().run(steps=120).result()
    back.run(steps=30)
    same(more, back.result())


def test_a_damaged_or_missing_piece_is_refused(tmp_path):
    path = tmp_path / "c.npz"
    sim = block_sim()
    sim.run(steps=10)
    sim.save_checkpoint(path)
    (ckpt.parts_folder(path) / "000001.npz").write_bytes(b"not a zip")
    with pytest.raises(GranwaveError, match="record piece"):
        block_sim().load_checkpoint(path)


def test_a_format_1_checkpoint_still_loads(tmp_path):
    """Format 1 held the whole record in one file; built here from a run's arrays in that layout."""
    sim = block_sim()
    sim.run(steps=40)
    res = sim.result()
    e = res.energy
    data = {k: getattr(sim, k) for k in ("state", "theta", "ft_spring", "peak", "ft_wall", "wall_peak", "fext")}
    contacts = sim.recorders[0]
    disks = sim.recorders[2]
    walls = sim.recorders[1]
    data.update(granwave_checkpoint=np.array(1), metadata=np.array("{}"), time=np.array(sim.time),
                step_count=np.array(sim.step_count), first=np.array(False), work_loads=np.array(sim.work_loads),
                travel=np.array(sim.travel), row_ptr=sim.row_ptr, ci=sim.ci, cj=sim.cj, wall_d=sim.wall_state[0],
                wall_w=sim.wall_state[1], contact_pairs=contacts.pairs, contact_time=res.contact_time,
                contact_stride=np.array(1), contact_i=contacts.i, contact_j=contacts.j,
                contact_normal=res.contact_normal, contact_tangential=res.contact_tangential,
                disk_idx=disks.idx, disk_stride=np.array(7), disk_time=res.disk_time, disk_pos=res.disk_position,
                disk_vel=res.disk_velocity, disk_omega=res.disk_omega, disk_theta=res.disk_rotation,
                energy_stride=np.array(3), energy_time=res.energy_time,
                **{f"energy_{k}": v for k, v in e.items()}, **sim.peak_rec.state(),
                **{f"dissipated_{k}": np.array(v) for k, v in sim.dissipated.items()})
    for name, v in zip(("keys", "normal", "tangential", "direction"),
                       (walls.rows[k].view() for k in ("keys", "normal", "tangential", "direction"))):
        data[f"wall_rec_{name}"] = v
    data["wall_rec_counts"] = walls.rows["counts"].view()
    path = tmp_path / "old.npz"
    np.savez(path, **data)
    back = block_sim()
    back.load_checkpoint(path)
    back.run(steps=40)
    ref = block_sim().run(steps=80).result()
    got = back.result()
    assert np.array_equal(got.contact_time, ref.contact_time)
    assert np.allclose(got.contact_normal, ref.contact_normal, rtol=1e-9, atol=1e-9 * ref.contact_normal.max())
    assert np.allclose(got.energy["kinetic"], ref.energy["kinetic"], rtol=1e-8)


def test_a_newer_checkpoint_format_is_refused(tmp_path):
    path = tmp_path / "c.npz"
    np.savez(path, granwave_checkpoint=np.array(99), metadata=np.array("{}"))
    with pytest.raises(GranwaveError, match="format 99"):
        block_sim().load_checkpoint(path)


def test_threads_by_size_and_the_users_choice():
    threads.set_threads(None)
    assert threads.threads_for(20) == 1 and threads.threads_for(10 ** 6) == threads.available()
    set_threads(1)
    try:
        assert threads.threads_for(10 ** 6) == 1
    finally:
        threads.set_threads(None)
    for bad in (0, -1, threads.available() + 1, 1.5):
        with pytest.raises(GranwaveError, match="threads"):
            set_threads(bad)


@pytest.mark.skipif(threads.available() < 2, reason="one thread allowed (NUMBA_NUM_THREADS=1): nothing to compare")
def test_the_threaded_path_gives_the_same_bits_on_any_thread_count(monkeypatch):
    """Large assemblies step the parallel kernels; made to take that path here, on 1 and 2 threads."""
    monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10)
    res = {}
    for n in (1, 2):
        set_threads(n)
        try:
            res[n] = block_sim().run(steps=60).result()
        finally:
            threads.set_threads(None)
    same(res[1], res[2])
    serial = block_sim()
    monkeypatch.setattr(threads, "PARALLEL_MIN_DISKS", 10 ** 9)
    assert np.allclose(serial.run(steps=60).result().contact_normal, res[1].contact_normal, rtol=1e-9, atol=1e-6)


def test_the_contact_pass_gets_arrays_that_do_not_overlap():
    """``kernels.serial_disk_forces`` is compiled with its arrays declared apart (no aliasing): the simulation
    must hand it buffers that share no element, or LLVM may reorder their reads and writes."""
    sim = block_sim()
    sim.run(steps=5)
    arrays = {"state": sim.state, "material": sim.material, "row_ptr": sim.row_ptr, "ci": sim.ci, "cj": sim.cj,
              "pair_params": sim.pair_params, "ft_spring": sim.ft_spring, "peak_f": sim.peak[:, 0],
              "peak_t": sim.peak[:, 1], "force": sim.force}
    names = list(arrays)
    for a in range(len(names)):
        for b in range(a + 1, len(names)):
            assert not np.shares_memory(arrays[names[a]], arrays[names[b]]), (names[a], names[b])

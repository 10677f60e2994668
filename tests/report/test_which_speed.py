"""One headline speed for a run (issue 26): peak arrival with its fit range, free-end contacts left out."""

import numpy as np
import pytest

from granwave import assembly as asm
from granwave.analysis import waves
from granwave.report import granular as G

D = asm.lattices.DIAMETER


@pytest.fixture(scope="module")
def chain20():
    a = asm.chain(20)
    return G.run(a, G.REPORT, duration=700e-6)


def test_headline_speed_is_the_steady_mid_chain_spacing(chain20):
    res = chain20
    pairs = waves.chain_contacts(list(range(20)))
    t = np.array([waves.arrival_time(res.contact_time, res.history(*q)) for q in pairs])
    mid = slice(6, 13)                  # contacts 6..12 of 0..18: far from both free ends
    steady = D * (mid.stop - 1 - mid.start) / (t[mid.stop - 1] - t[mid.start])
    out = waves.run_waves(res)
    head = out["headline"]
    assert head["method"] == "peak arrival" and head["contacts_fitted"] == [2, 16]
    assert "free end" in head["fit"] and head["disks"] == list(range(20))
    assert head["speed_m_per_s"] == pytest.approx(steady, rel=0.01)
    # the fit through every contact, the last two beside the free end among them, runs fast
    every = waves.path_fit(res, list(range(20)), skip=0, stop=0).speed
    assert every > steady * 1.02
    # the other measures are in waves.json, each named by its method
    path = out["loads"][0]["paths"][0]
    assert set(path) >= {"peak_arrival", "half_peak_front", "contacts_fitted", "left_out"}
    assert path["peak_arrival"]["speed_m_per_s"] == head["speed_m_per_s"]


def test_a_path_ending_on_a_wall_keeps_its_contacts():
    from granwave.dem.supports import frame_walls
    a = asm.hcp(6, 7)
    res = G.run(a, G.REPORT, walls=frame_walls(a), duration=250e-6)
    chain = G.primary_chain(a, 1.0)
    assert waves.free_end_trim(res, chain) == (0, 0)         # the charge has row neighbours; the end meets a wall
    free = G.run(asm.chain(6), G.REPORT, duration=100e-6)
    assert waves.free_end_trim(free, list(range(6))) == (2, 2)

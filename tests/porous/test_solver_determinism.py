"""A plate's run does not depend on what the process solved before it (the plates run on worker pools)."""

from granwave.porous import geometry as G
from granwave.porous import mesh as M
from granwave.porous import solver as S


def test_the_stable_step_of_a_plate_is_the_same_every_time_it_is_assembled():
    plate = G.Plate()
    pm = M.build(plate, 4e-3)
    first, second, third = (S.assemble(pm, plate).dt_critical for _ in range(3))
    assert first == second == third

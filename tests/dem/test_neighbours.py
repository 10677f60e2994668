"""The neighbour list: every pair within the skin, once, on a dense grid and on a hashed one."""

import numpy as np
import pytest

from granwave.dem import kernels as K


def brute_force(pos, r, skin):
    pairs = set()
    for i in range(len(pos)):
        d = np.hypot(*(pos[i + 1:] - pos[i]).T)
        pairs |= {(i, i + 1 + j) for j in np.nonzero(d < r[i] + r[i + 1:] + skin)[0]}
    return pairs


@pytest.mark.parametrize("flung", [0.0, 1e4], ids=["dense grid", "one pair flung 10 km: hashed cells"])
def test_neighbour_list_is_every_pair_within_the_skin_once(flung):
    rng = np.random.default_rng(3)
    pos = rng.uniform(0, 0.2, (600, 2))
    r = rng.uniform(0.004, 0.006, 600)
    pos[7] = [flung, -flung / 3]
    pos[8] = pos[7] + [0.011, 0.0]                # touching its partner, far from the rest
    skin = 0.002
    cell = 2 * r.max() + skin
    *_, nbucket, cell_x, cell_y, start, members = K.bin_disks(pos, cell)
    assert (nbucket > 0) == (flung > 0)
    assert start.size <= 2 * 1024 + 1               # lists stay O(n) however far disks fly
    ptr, ci, cj = K.build_pairs(pos, r, skin, cell)
    got = list(zip(ci.tolist(), cj.tolist()))
    assert len(got) == len(set(got))                # no pair twice
    assert set(got) == brute_force(pos, r, skin)
    assert (7, 8) in set(got)
    assert np.all(np.diff(cj[ptr[7]:ptr[8]]) > 0)    # rows sorted, as the history merge needs

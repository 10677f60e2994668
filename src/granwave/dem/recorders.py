"""Recorders: what a run keeps of itself, each a part of its own.

A recorder owns its stride, its preallocated buffers, its slice of the result
(keyword fields of :class:`granwave.results.SimulationResult`) and its
checkpoint state.  The compiled loop (``dem.loop``) writes the built-in
recorders' buffers at their stride without returning to Python; a recorder
whose ``slot`` is None is sampled from Python, and the loop stops at its
sample steps for it.

The protocol, for a new recorded quantity (one class in one file):

* ``stride``, and ``slot`` (the loop's sampler that fills it, or None);
* ``bind(sim)`` once, when attached; ``sample(sim)`` takes one sample now;
* ``clear()``; ``fields(sim)`` its slice of the result: keyword fields of
  ``SimulationResult``, or an ``xarray.Dataset`` merged into the result's;
* ``count``; ``piece(start)`` the samples from ``start`` on, as named arrays
  (an append-only checkpoint writes only what is new), and
  ``restore(pieces)`` joins them back.
"""

from __future__ import annotations

import numpy as np

from granwave.dem import loop as L


class Rows:
    """A growing array of rows (doubling capacity): ``data[:n]`` holds the samples."""

    def __init__(self, shape=(), dtype=float):
        self.shape, self.dtype = tuple(shape), dtype
        self.data = np.zeros((16, *self.shape), dtype)
        self.n = 0

    def reserve(self, more: int) -> np.ndarray:
        need = self.n + more
        if need > self.data.shape[0]:
            grown = np.zeros((max(need, 2 * self.data.shape[0]), *self.shape), self.dtype)
            grown[:self.n] = self.data[:self.n]
            self.data = grown
        return self.data

    def append(self, row) -> None:
        self.reserve(1)[self.n] = row
        self.n += 1

    def extend(self, rows) -> None:
        rows = np.asarray(rows, self.dtype)
        rows = rows.reshape((rows.shape[0] if rows.ndim > len(self.shape) else 1, *self.shape))   # (k, 0) too
        self.reserve(rows.shape[0])[self.n:self.n + rows.shape[0]] = rows
        self.n += rows.shape[0]

    def view(self, start: int = 0) -> np.ndarray:
        return self.data[start:self.n]

    def clear(self) -> None:
        self.n = 0


def check_stride(stride) -> int:
    if int(stride) != stride or stride < 1:
        raise ValueError(f"stride = {stride!r} must be a whole number of steps >= 1")
    return int(stride)


class Recorder:
    """Base of the recorders: counting, clearing and checkpoint pieces over named :class:`Rows`."""

    slot: str | None = None

    def __init__(self, stride: int = 1):
        self.stride = check_stride(stride)
        self.rows: dict[str, Rows] = {}

    @property
    def count(self) -> int:
        return next(iter(self.rows.values())).n

    def clear(self) -> None:
        for r in self.rows.values():
            r.clear()

    def piece(self, start: int) -> dict[str, np.ndarray]:
        return {k: r.view(start).copy() for k, r in self.rows.items()}

    def restore(self, pieces: list[dict]) -> None:
        self.clear()
        for p in pieces:
            for k, r in self.rows.items():
                r.extend(p[k])

    def bind(self, sim) -> None:
        """Called once when attached to a simulation."""

    def sample(self, sim) -> None:
        raise NotImplementedError

    def fields(self, sim) -> dict:
        raise NotImplementedError


class ContactRecorder(Recorder):
    """Normal and tangential force histories of chosen contacts (user disk ids), ordered by (disk_a, disk_b)."""

    slot = "contacts"

    def __init__(self, pairs=None, stride: int = 1):
        super().__init__(stride)
        self.requested = pairs

    def bind(self, sim) -> None:
        if self.requested is None:
            internal = np.stack([sim.ci, sim.cj], axis=1).astype(np.int64)
        else:
            p = np.asarray(self.requested, np.int64).reshape(-1, 2)
            a = sim.rank[sim.assembly.index_of(p[:, 0])]
            b = sim.rank[sim.assembly.index_of(p[:, 1])]
            internal = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)
        ids = np.sort(np.stack([sim.ids[internal[:, 0]], sim.ids[internal[:, 1]]], 1), axis=1)
        order = np.lexsort((ids[:, 1], ids[:, 0]))      # one order everywhere: (disk_a, disk_b) ascending
        self.pairs = ids[order]
        self.i = np.ascontiguousarray(internal[order, 0])
        self.j = np.ascontiguousarray(internal[order, 1])
        c = self.pairs.shape[0]
        self.rows = {"time": Rows(), "normal": Rows((c,)), "tangential": Rows((c,))}

    def sample(self, sim) -> None:
        fn, ft = sim.contact_forces((self.i, self.j))
        self.rows["time"].append(sim.time)
        self.rows["normal"].append(fn)
        self.rows["tangential"].append(ft)

    def fields(self, sim) -> dict:
        return {"contact_pairs": self.pairs, "contact_time": self.rows["time"].view(),
                "contact_normal": self.rows["normal"].view(), "contact_tangential": self.rows["tangential"].view()}


class WallContactRecorder(Recorder):
    """Every disk-wall contact that carries force at the contact samples: F_n, F_t and the direction n.

    Only loaded contacts, so the record depends neither on the neighbour skin nor on when the
    list was rebuilt.  Contacts close and open during a run, so each sample keeps the
    (disk id, wall index) keys of its loaded ones (ragged rows, with a count per sample);
    :meth:`fields` aligns them by (disk id, wall index).
    """

    slot = "walls"

    def __init__(self, stride: int = 1):
        super().__init__(stride)
        self.rows = {"counts": Rows((), np.int64), "keys": Rows((2,), np.int64), "normal": Rows(),
                     "tangential": Rows(), "direction": Rows((2,))}

    @property
    def count(self) -> int:
        return self.rows["counts"].n

    def piece(self, start: int) -> dict[str, np.ndarray]:
        first = int(self.rows["counts"].view()[:start].sum())
        out = {k: r.view(first).copy() for k, r in self.rows.items() if k != "counts"}
        out["counts"] = self.rows["counts"].view(start).copy()
        return out

    def add_block(self, sim, block: np.ndarray) -> None:
        """Samples (S, candidates, 4) of the loop's ``wall_sample`` over the current wall candidates."""
        rows, cols = np.nonzero((block[:, :, 2] != 0.0) | (block[:, :, 3] != 0.0))
        d, w = sim.wall_state
        self.rows["counts"].extend(np.bincount(rows, minlength=block.shape[0]))
        self.rows["keys"].extend(np.stack([sim.ids[d[cols]], w[cols]], axis=1))
        self.rows["normal"].extend(block[rows, cols, 0])
        self.rows["tangential"].extend(block[rows, cols, 1])
        self.rows["direction"].extend(block[rows, cols, 2:4])

    def sample(self, sim) -> None:
        out = np.zeros((sim.wall_state[0].size, 4))
        L.wall_sample(sim.pos, sim.wall_a, sim.wall_b, sim.wall_state[0], sim.wall_state[1], sim.wforce, out)
        self.add_block(sim, out[None])

    def fields(self, sim) -> dict:
        nt = self.count
        pairs, col = _unique_rows(self.rows["keys"].view().reshape(-1, 2))          # by (disk id, wall index)
        row = np.repeat(np.arange(nt), self.rows["counts"].view())
        w = pairs.shape[0]
        fn, ft = np.zeros((nt, w)), np.zeros((nt, w))
        direction = np.zeros((nt, w, 2))      # zero while open: no NaN in any output
        fn[row, col] = self.rows["normal"].view()
        ft[row, col] = self.rows["tangential"].view()
        direction[row, col] = self.rows["direction"].view()
        return {"wall_contact_pairs": pairs.reshape(-1, 2), "wall_contact_normal": fn,
                "wall_contact_tangential": ft, "wall_contact_direction": direction}


def _unique_rows(keys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distinct rows of (k, 2) integer ``keys`` in lexicographic order, and each row's place among them:
    ``np.unique(keys, axis=0, return_inverse=True)`` by one lexsort (np.unique sorts the rows as bytes, 6x
    slower on a run's wall samples)."""
    order = np.lexsort((keys[:, 1], keys[:, 0]))
    ordered = keys[order]
    new = np.ones(ordered.shape[0], bool)
    np.any(ordered[1:] != ordered[:-1], axis=1, out=new[1:])
    place = np.empty(ordered.shape[0], np.int64)
    place[order] = np.cumsum(new) - 1
    return ordered[new], place


class DiskRecorder(Recorder):
    """Position, velocity (at the force time), spin and rotation of chosen disks, in the assembly's order."""

    slot = "disks"

    def __init__(self, disks=None, stride: int = 1):
        super().__init__(stride)
        self.requested = disks

    def bind(self, sim) -> None:
        n = sim.pos.shape[0]
        user = np.arange(n) if self.requested is None else np.sort(sim.assembly.index_of(self.requested))
        self.idx = np.ascontiguousarray(sim.rank[user])
        nd = self.idx.size
        self.rows = {"time": Rows(), "pos": Rows((nd, 2)), "vel": Rows((nd, 2)), "omega": Rows((nd,)),
                     "theta": Rows((nd,))}

    def sample(self, sim) -> None:
        v, w = sim.full_step_velocities()
        i = self.idx
        for k, value in (("time", sim.time), ("pos", sim.pos[i]), ("vel", v[i]), ("omega", w[i]),
                         ("theta", sim.theta[i])):
            self.rows[k].append(value)

    def fields(self, sim) -> dict:
        r = self.rows
        return {"disk_ids": sim.ids[self.idx], "disk_time": r["time"].view(), "disk_position": r["pos"].view(),
                "disk_velocity": r["vel"].view(), "disk_omega": r["omega"].view(), "disk_rotation": r["theta"].view()}


class EnergyRecorder(Recorder):
    """The energy budget: kinetic, elastic, work of the loads and what damping and friction dissipated."""

    slot = "energy"

    def __init__(self, stride: int = 1):
        super().__init__(stride)
        self.rows = {"energy": Rows((len(L.ENERGY_COLUMNS),))}

    def sample(self, sim) -> None:
        v, w = sim.full_step_velocities()
        row = np.zeros(len(L.ENERGY_COLUMNS))
        row[L.E_TIME] = sim.time
        row[L.E_KINETIC] = L.kinetic_energy(sim.mass, sim.fixed, v, w, sim.radius)
        row[L.E_ELASTIC] = sim.elastic_energy()
        row[L.E_WORK] = sim.work_loads
        row[L.E_LOCAL] = sim.dissipated["local_damping"]
        row[L.E_FRICTION] = sim.dissipated["friction"]
        row[L.E_GLOBAL] = sim.dissipated["global_damping"]
        self.rows["energy"].append(row)

    def fields(self, sim) -> dict:
        e = self.rows["energy"].view()
        return {"energy_time": e[:, L.E_TIME].copy(),
                "energy": {k: e[:, c].copy() for c, k in enumerate(L.ENERGY_COLUMNS) if c != L.E_TIME}}


def _keep_max(table: dict, key, peak) -> None:
    """Keep the larger (peak, time) of a contact that left the neighbour list."""
    prev = table.get(key)
    if prev is None or peak[0] > prev[0]:
        table[key] = np.array(peak, float)


def _peak_list(retired: dict, keys, peaks) -> tuple[np.ndarray, np.ndarray]:
    """Sorted (keys, (peak, time)) of the retired contacts and the live ones."""
    table = {k: v.copy() for k, v in retired.items()}
    for key, pk in zip(keys, peaks):
        _keep_max(table, key, pk)
    keys = sorted(table)
    return np.array(keys, np.int64).reshape(-1, 2), np.array([table[k] for k in keys]).reshape(-1, 2)


class PeakRecorder:
    """Peak normal force and its time of every contact that ever closed, disk pairs and disk-wall.

    The kernels keep the live contacts' peaks in the neighbour list's tables; a contact that
    leaves the list is retired here with its peak.  Peak times are refined between steps where
    the contact was recorded at every step.
    """

    def __init__(self):
        self.retired: dict[tuple[int, int], np.ndarray] = {}        # (disk id, disk id) -> peak, time
        self.wall_retired: dict[tuple[int, int], np.ndarray] = {}   # (disk id, wall index) -> peak, time

    def retire(self, key, peak, wall: bool = False) -> None:
        _keep_max(self.wall_retired if wall else self.retired, key, peak)

    def clear(self) -> None:
        self.retired.clear()
        self.wall_retired.clear()

    def pairs(self, sim):
        live = np.nonzero(sim.peak[:, 0] > 0)[0]
        return _peak_list(self.retired, [sim.pair_key(sim.ci[k], sim.cj[k]) for k in live], sim.peak[live])

    def walls(self, sim):
        live = np.nonzero(sim.wall_peak[:, 0] > 0)[0]
        d, w = sim.wall_state
        return _peak_list(self.wall_retired, [(int(sim.ids[d[k]]), int(w[k])) for k in live], sim.wall_peak[live])

    def fields(self, sim, contacts: ContactRecorder | None) -> dict:
        pairs, vals = self.pairs(sim)
        if contacts is not None and contacts.stride == 1 and contacts.count >= 3:
            vals = self._refine(pairs, vals, contacts, sim.dt)
        wpairs, wvals = self.walls(sim)
        return {"peak_pairs": pairs, "peak_normal": vals[:, 0], "peak_time": vals[:, 1], "wall_peak_pairs": wpairs,
                "wall_peak_normal": wvals[:, 0], "wall_peak_time": wvals[:, 1]}

    @staticmethod
    def _refine(pairs, vals, rec: ContactRecorder, dt: float):
        """Peak times between steps: a parabola through the three recorded samples around each maximum.

        Only for contacts whose recorded maximum is the peak the kernel kept; the peak force stays
        the largest force the run reached.
        """
        from granwave.results import parabolic_peak_times

        t = rec.rows["time"].view()
        fn = rec.rows["normal"].view()
        where = {(int(a), int(b)): k for k, (a, b) in enumerate(rec.pairs)}
        col = np.array([where.get((int(a), int(b)), -1) for a, b in pairs], np.int64)
        out = vals.copy()
        n = np.nonzero(col >= 0)[0]
        if n.size == 0:
            return out
        k = col[n]
        j = np.argmax(fn[:, k], axis=0)
        kept = (fn[j, k] == vals[n, 0]) & (np.abs(t[j] - vals[n, 1]) <= 0.5 * dt)
        out[n[kept], 1] = parabolic_peak_times(t, fn[:, k[kept]])
        return out

    def state(self) -> dict[str, np.ndarray]:
        data = {}
        for name, table in (("retired", self.retired), ("wall_retired", self.wall_retired)):
            keys = sorted(table)
            data[f"{name}_keys"] = np.array(keys, np.int64).reshape(-1, 2)
            data[f"{name}_values"] = np.array([table[k] for k in keys], float).reshape(-1, 2)
        return data

    def restore(self, data) -> None:
        self.retired = {tuple(map(int, k)): v.copy() for k, v in zip(data["retired_keys"], data["retired_values"])}
        self.wall_retired = {tuple(map(int, k)): v.copy()
                             for k, v in zip(data["wall_retired_keys"], data["wall_retired_values"])}

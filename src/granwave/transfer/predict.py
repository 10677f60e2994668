"""Peak contact loads of a whole assembly from transfer coefficients (Paper D, eqs. 3-4, Fig. 7).

Paper D's hybrid method: the charge's load enters one disk; each disk passes on
``C_j(theta1, theta2, theta3) P_in`` through its output contact j (eq. 3), the
outputs of several inputs add (superposition, Fig. 7), and the wave moves at a
constant speed, so a disk's inputs are the outputs of the disks reached before it.
For a chain this is P_n = C^(n-1) P_1 (eq. 4).

Order of arrival: the shortest path along branch vectors from the charge disk
(Dijkstra); at constant speed, arrival time = path length / speed.  A contact
carries load from the earlier of its two disks to the later one.  Contacts
between disks reached at the same time (within ``tie_tol``) carry nothing: the
report's scheme gives neither disk precedence.  They, and contacts with earlier
disks, still count in a disk's geometry (numbering and theta1..3, absent = 90)
but receive no output.

Numbering of a disk's transmitting contacts (theta < 90) as 1, 2, 3: see
:func:`granwave.transfer.kernels.feed_triples`; a disk with more than three
within 90 degrees of an input is an error (Paper D's models have at most three).

``superpose="time"`` is the improvement the report proposes (Paper D, Summary;
Paper F, Fig. 12: the contact load lasts longer behind larger branch angles).
Each input's contribution to an output is a triangular pulse of height
``C_j P_in``, starting when that input reaches the disk (the feeding disk's
arrival plus the branch length over the speed) and lasting ``duration(theta)``;
the output's peak is the maximum of the summed pulses, not the sum of their
peaks.  The duration is that behind the branch angle theta alone: pulses do not
carry their own length on from disk to disk.

``tangential`` (an extension, not in the report, whose 19 % error on the random
packing it blames on tangential loads): a callable ``f(theta)`` giving the extra
fraction of an input passed to every later contact at branch angle theta,
including those at theta >= 90 that normal loads cannot reach.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from granwave.analysis.fabric import touching_branches
from granwave.assembly.core import Assembly
from granwave.transfer import kernels

DEFAULT_SPEED = 1000.0  # m/s; order of the wave speed in the report's Homalite disk assemblies
# Contacts this close to 90 degrees do not transmit: float rounding of lattice
# positions must not turn a side contact into an output.
ANGLE_TOL_DEG = 1e-6


@dataclass
class Prediction:
    """Predicted peak loads (Paper D, eq. 3): one per contact, with each disk's arrival time.

    ``pairs`` holds user disk ids, each row ascending and rows in ascending order;
    ``peaks`` is in the unit of ``input_peak``; ``arrival`` (s, ``inf`` where the
    wave never arrives) is per disk, in the order of ``disk_ids``.
    """

    pairs: np.ndarray
    peaks: np.ndarray
    disk_ids: np.ndarray
    arrival: np.ndarray

    def peak(self, a: int, b: int) -> float:
        """Peak load of the contact between disks ``a`` and ``b`` (ids, either order)."""
        lo, hi = min(int(a), int(b)), max(int(a), int(b))
        start, stop = np.searchsorted(self.pairs[:, 0], lo, "left"), np.searchsorted(self.pairs[:, 0], lo, "right")
        k = start + np.searchsorted(self.pairs[start:stop, 1], hi)
        if k >= stop or self.pairs[k, 1] != hi:
            raise KeyError(f"disks {a} and {b} are not in contact")
        return float(self.peaks[k])


def predict(assembly: Assembly, source: int, input_peak: float, coefficient: Callable, speed: float | None = None,
            superpose: str = "space", source_direction=(0.0, -1.0), duration: Callable | None = None,
            tangential: Callable | None = None, touch_tol: float = 1e-6, tie_tol: float = 1e-6,
            arrival: str = "path") -> Prediction:
    """Peak load at every contact from the charge's ``input_peak`` on disk ``source`` (Paper D, eqs. 3-4, Fig. 7).

    ``coefficient(j, theta1, theta2, theta3)`` returns C_j (eq. 2), vectorised
    over numpy arrays (angles in degrees, j in 1..3); it is called once.  The
    charge enters ``source`` travelling along ``source_direction`` (default
    straight down, from a charge on top).  ``speed`` (m/s, default 1000) turns
    path lengths into arrival times.  ``superpose`` is ``"space"`` (the report's
    scheme) or ``"time"`` (pulses of ``duration(theta)`` seconds, see the module
    docstring).  ``touch_tol`` is fabric's gap tolerance for contacts;
    ``tie_tol`` the fraction of the mean branch length within which two disks
    count as reached together.  ``arrival`` is ``"path"`` (shortest path along
    branch vectors, the default) or ``"straight"`` (straight-line distance from
    the charge disk: a circular front, which breaks the ties of equal paths).
    """
    if arrival not in ("path", "straight"):
        raise ValueError(f"predict: arrival = {arrival!r}; give 'path' (along branch vectors) or 'straight'")
    if superpose not in ("space", "time"):
        raise ValueError(f"predict: superpose = {superpose!r}; give 'space' (Paper D) or 'time'")
    if superpose == "time" and duration is None:
        raise ValueError("predict: superpose='time' needs duration(theta_deg) -> pulse duration in s")
    speed = DEFAULT_SPEED if speed is None else float(speed)
    if not speed > 0:
        raise ValueError(f"predict: speed = {speed} m/s must be > 0")
    if not np.isfinite(input_peak):
        raise ValueError(f"predict: input_peak = {input_peak} must be a finite number")
    d_in = np.asarray(source_direction, float).reshape(2)
    if not np.hypot(*d_in) > 0:
        raise ValueError("predict: source_direction must be a non-zero 2-vector")
    src = np.flatnonzero(assembly.ids == source)
    if not src.size:
        raise ValueError(f"predict: source disk {source} is not in the assembly")
    src = int(src[0])
    pos, n = assembly.positions, assembly.n

    pairs, branch, length = touching_branches(assembly, touch_tol)
    m = pairs.shape[0]
    graph = csr_matrix((length, (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    dist = dijkstra(graph, directed=False, indices=src)
    if arrival == "straight":           # the same reach (a disk no path gets to stays unreached)
        dist = np.where(np.isfinite(dist), np.hypot(*(pos - pos[src]).T), np.inf)
    tol = tie_tol * (length.mean() if m else 1.0)
    rank = np.empty(n, np.int64)
    rank[np.argsort(dist, kind="stable")] = np.arange(n)

    # half-edges: each contact seen from both of its disks, grouped by disk
    h_from = np.concatenate([pairs[:, 0], pairs[:, 1]])
    by_disk = np.argsort(h_from, kind="stable")
    h_from = h_from[by_disk]
    h_to = np.concatenate([pairs[:, 1], pairs[:, 0]])[by_disk]
    h_contact = np.concatenate([np.arange(m), np.arange(m)])[by_disk]
    step = np.take(np.concatenate([branch, 0.0 - branch]), by_disk, axis=0)  # pos[h_to] - pos[h_from] (+0, not -0)
    h_angle = np.degrees(np.arctan2(step[:, 1], step[:, 0]))
    degree = np.bincount(h_from, minlength=n)
    first = np.concatenate([[0], np.cumsum(degree)[:-1]])

    # feeds in order of arrival: the charge (virtual contact m) and every contact from an earlier neighbour
    fed = np.flatnonzero(dist[h_to] < dist[h_from] - tol)
    f_disk = np.concatenate([[src], h_from[fed]])
    f_contact = np.concatenate([[m], h_contact[fed]])
    f_angle = np.concatenate([[np.degrees(np.arctan2(d_in[1], d_in[0]))], h_angle[fed] + 180.0])
    f_start = np.concatenate([[0.0], (dist[h_to[fed]] + length[h_contact[fed]]) / speed])
    by_arrival = np.argsort(rank[f_disk], kind="stable")
    f_disk, f_contact, f_angle, f_start = (v[by_arrival] for v in (f_disk, f_contact, f_angle, f_start))

    t_feed, t_half, number, theta, theta123, too_many = kernels.feed_triples(
        f_disk, f_contact, f_angle, first, degree, h_to, h_contact, h_angle, dist, tol, ANGLE_TOL_DEG,
        tangential is not None)
    if too_many >= 0:
        raise ValueError(f"predict: disk {assembly.ids[f_disk[too_many]]} has more than 3 contacts within 90 "
                         "degrees of an input; Paper D's models have at most 3")
    weight = np.zeros(theta.size)
    numbered = number > 0
    ang = np.take(theta123, t_feed[numbered], axis=0)          # take: rows 5x faster than fancy indexing
    weight[numbered] = _values(coefficient(number[numbered], ang[:, 0], ang[:, 1], ang[:, 2]),
                               int(numbered.sum()), "coefficient")
    if tangential is not None:
        weight += _values(tangential(theta), theta.size, "tangential")

    peak0 = np.zeros(m + 1)
    peak0[m] = input_peak
    in_c, out_c = f_contact[t_feed], h_contact[t_half]
    if superpose == "space":
        peak = kernels.accumulate_space(in_c, out_c, weight, peak0)
    else:
        tau = _values(duration(theta), theta.size, "duration")
        if np.any(tau <= 0):
            raise ValueError("predict: duration(theta) must be > 0 s")
        group = np.lexsort((out_c, rank[f_disk[t_feed]]))
        in_c, out_c, weight, tau, start = (v[group] for v in (in_c, out_c, weight, tau, f_start[t_feed]))
        group_ptr = np.concatenate([np.flatnonzero(np.diff(out_c, prepend=-1)), [out_c.size]])
        peak = kernels.accumulate_time(group_ptr, in_c, out_c, weight, start, tau, peak0)

    if np.all(np.diff(assembly.ids) > 0):       # ids ascend with the index: the pairs are already in id order
        return Prediction(assembly.ids[pairs], peak[:m], assembly.ids.copy(), dist / speed)
    id_pairs = np.sort(assembly.ids[pairs], axis=1)
    rows = np.lexsort((id_pairs[:, 1], id_pairs[:, 0]))
    return Prediction(id_pairs[rows], peak[:m][rows], assembly.ids.copy(), dist / speed)


def _values(v, size: int, name: str) -> np.ndarray:
    """A user callable's result as a finite float array of ``size``, or a clear error."""
    v = np.array(np.broadcast_to(np.asarray(v, float), (size,)))
    if not np.all(np.isfinite(v)):
        raise ValueError(f"predict: {name} returned non-finite values")
    return v

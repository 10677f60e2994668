"""Numba kernels of the transfer-coefficient predictor (Paper D, eqs. 3-4, Fig. 7).

Pure functions over flat arrays.  A *feed* is one input contact of one disk (the
charge counts as one); a *triple* is a feed and one other contact of its disk.
Each contact is seen from both its disks as two *half-edges*, grouped by disk.
Angles are degrees; ``phi`` is signed from straight on and positive clockwise
(the right of a traveller moving along the input).
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _wrap(angle):
    """Angle in degrees brought into [-180, 180)."""
    return (angle + 180.0) % 360.0 - 180.0


@njit(cache=True)
def feed_triples(feed_disk, feed_contact, feed_angle, first, degree, h_to, h_contact, h_angle, dist, tie, angle_tol,
                 all_later):
    """The triples (feed, half-edge) that can carry load, numbered as in Paper D (eq. 2, Fig. 3).

    Half-edges ``first[i] .. first[i] + degree[i]`` are disk i's contacts, towards
    ``h_to`` at direction ``h_angle``; a feed enters ``feed_disk`` through
    ``feed_contact`` travelling at ``feed_angle`` (degrees, anticlockwise from +x).
    phi = feed_angle - h_angle is then clockwise positive.  A contact transmits if
    theta = |phi| < 90 - ``angle_tol``.  One transmitting contact is 2; three are
    1, 2, 3 and two are 1, 2, from left to right (increasing phi), as
    ``granwave.transfer.geometry.numbering`` numbers them.  Absent contacts have theta = 90.

    Kept: contacts to disks reached later (``dist`` more than ``tie`` above the
    feed's disk) that are numbered, or all of those if ``all_later``.  Returns per
    triple its feed, half-edge, number (0: not numbered) and theta; per feed
    (theta1, theta2, theta3); and the first feed with more than three
    transmitting contacts, or -1.
    """
    n_feed = feed_disk.size
    cap = 0
    for f in range(n_feed):
        cap += degree[feed_disk[f]]
    t_feed = np.empty(cap, np.int64)
    t_half = np.empty(cap, np.int64)
    number = np.empty(cap, np.int64)
    theta = np.empty(cap)
    theta123 = np.full((n_feed, 3), 90.0)
    idx = np.empty(3, np.int64)
    width = degree.max() if degree.size else 0
    num = np.zeros(width, np.int64)
    phi = np.empty(width)           # each half-edge's phi, wrapped once per feed
    n = 0
    for f in range(n_feed):
        i = feed_disk[f]
        lo = first[i]
        k = 0
        for h in range(lo, lo + degree[i]):
            num[h - lo] = 0
            phi[h - lo] = _wrap(feed_angle[f] - h_angle[h])
            if h_contact[h] != feed_contact[f] and abs(phi[h - lo]) < 90.0 - angle_tol:
                if k == 3:
                    return t_feed[:n], t_half[:n], number[:n], theta[:n], theta123, f
                idx[k] = h
                k += 1
        # left to right: insertion sort of at most 3 by phi
        for a in range(1, k):
            b = a
            while b > 0 and phi[idx[b - 1] - lo] > phi[idx[b] - lo]:
                idx[b - 1], idx[b] = idx[b], idx[b - 1]
                b -= 1
        if k == 1:
            num[idx[0] - lo] = 2
        elif k == 2:                # the three-contact model: theta3 = 90 (granwave.transfer.geometry.numbering)
            num[idx[0] - lo], num[idx[1] - lo] = 1, 2
        elif k == 3:
            num[idx[0] - lo], num[idx[1] - lo], num[idx[2] - lo] = 1, 2, 3
        for a in range(k):
            theta123[f, num[idx[a] - lo] - 1] = abs(phi[idx[a] - lo])
        far = dist[i] + tie
        for h in range(lo, lo + degree[i]):
            if h_contact[h] == feed_contact[f] or not dist[h_to[h]] > far:
                continue
            if num[h - lo] > 0 or all_later:
                t_feed[n] = f
                t_half[n] = h
                number[n] = num[h - lo]
                theta[n] = abs(phi[h - lo])
                n += 1
    return t_feed[:n], t_half[:n], number[:n], theta[:n], theta123, -1


@njit(cache=True)
def accumulate_space(in_contact, out_contact, weight, peak0):
    """Superposition in space (Paper D, eq. 3, Fig. 7): P[out] += w P[in] over triples in order of arrival.

    Triples must come ordered by the arrival of their disk: an input contact's
    peak is final once the earlier disk that feeds it has been processed.
    """
    peak = peak0.copy()
    for t in range(in_contact.size):
        peak[out_contact[t]] += weight[t] * peak[in_contact[t]]
    return peak


@njit(cache=True)
def _triangle(t, start, duration):
    """Unit-peak symmetric triangle from ``start`` to ``start + duration``."""
    half = 0.5 * duration
    return max(0.0, 1.0 - abs(t - start - half) / half)


@njit(cache=True)
def accumulate_time(group_ptr, in_contact, out_contact, weight, start, duration, peak0):
    """Superposition in time: each output's peak is the maximum of its summed triangular pulses.

    Triples are grouped by output contact (``group_ptr``), groups ordered by the
    arrival of their disk.  Triple t adds a triangle of height w P[in], starting at
    ``start[t]`` and lasting ``duration[t]``.  The sum is piecewise linear, so its
    maximum lies on one of the triangles' start, apex or end times.
    """
    peak = peak0.copy()
    for g in range(group_ptr.size - 1):
        lo, hi = group_ptr[g], group_ptr[g + 1]
        best = 0.0
        for s in range(lo, hi):
            for frac in (0.0, 0.5, 1.0):
                when = start[s] + frac * duration[s]
                total = 0.0
                for t in range(lo, hi):
                    total += weight[t] * peak[in_contact[t]] * _triangle(when, start[t], duration[t])
                best = max(best, total)
        peak[out_contact[lo]] += best
    return peak

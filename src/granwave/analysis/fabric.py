"""Fabric of an assembly (Papers B, D, F): contacts, branch vectors, branch angles, the fabric tensor."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from granwave.assembly.core import Assembly


def touching_pairs(a: Assembly, tol: float = 1e-6) -> np.ndarray:
    """Index pairs (i < j), in ascending order, of disks whose gap is below ``tol`` times the sum of radii."""
    return touching_branches(a, tol)[0]


def touching_branches(a: Assembly, tol: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`touching_pairs`, each pair's branch vector x_j - x_i and its length."""
    tree = cKDTree(a.positions, balanced_tree=False)       # the sliding-midpoint tree builds 3x faster here
    found = tree.query_pairs(2 * a.radii.max() * (1 + tol), output_type="ndarray").astype(np.int64, copy=False)
    key = np.sort(found[:, 0] * a.n + found[:, 1])          # rows ascending, as (i, j) tuples sort
    pairs = np.stack(np.divmod(key, a.n), axis=1).reshape(-1, 2)
    v = np.take(a.positions, pairs[:, 1], axis=0) - np.take(a.positions, pairs[:, 0], axis=0)   # take: 6x fancy
    d = np.hypot(v[:, 0], v[:, 1])
    keep = d <= (a.radii[pairs[:, 0]] + a.radii[pairs[:, 1]]) * (1 + tol)
    return pairs[keep], v[keep], d[keep]


def coordination(a: Assembly, tol: float = 1e-6) -> np.ndarray:
    """Number of contacts of each disk."""
    p = touching_pairs(a, tol)
    return np.bincount(p.ravel(), minlength=a.n)


def branch_vectors(a: Assembly, pairs: np.ndarray | None = None) -> np.ndarray:
    """Unit branch vectors between the mass centres of contacting disks (Paper F, Fig. 1)."""
    p = touching_pairs(a) if pairs is None else np.asarray(pairs)
    v = a.positions[p[:, 1]] - a.positions[p[:, 0]]
    return v / np.hypot(v[:, 0], v[:, 1])[:, None]


def fabric_tensor(vectors: np.ndarray) -> np.ndarray:
    """F_ij = (1/M) sum_n l_i^(n) l_j^(n) (Paper F, eq. 1); each contact counted once, so the sign of l is moot."""
    v = np.asarray(vectors, float).reshape(-1, 2)
    if not v.size:
        raise ValueError("fabric_tensor: no branch vectors (the assembly has no contacts)")
    return v.T @ v / v.shape[0]


def branch_angle(p_in, p_mid, p_out) -> float:
    """Branch angle (degrees) at disk ``p_mid`` between the incoming and outgoing branch vectors; 0 = straight on."""
    u = np.asarray(p_mid, float) - np.asarray(p_in, float)
    w = np.asarray(p_out, float) - np.asarray(p_mid, float)
    c = np.dot(u, w) / (np.hypot(*u) * np.hypot(*w))
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def contact_angles(a: Assembly, disk: int, entry: int) -> dict[int, float]:
    """Branch angle from the contact with ``entry`` to each other contact of ``disk`` (ids), degrees."""
    k, e = a.index_of([disk, entry])
    out = {}
    for i, j in touching_pairs(a):
        other = j if i == k else (i if j == k else None)
        if other is None or other == e:
            continue
        out[int(a.ids[other])] = branch_angle(a.positions[e], a.positions[k], a.positions[other])
    return out

"""Stress at points: element stresses recovered to the nodes, interpolated linearly inside each triangle.

Linear triangles give one constant stress per element.  Averaging it onto the
nodes, weighted by element area, over the elements of the node's own body
(bodies share no nodes, so no average crosses a contact), gives a continuous
field whose boundary values converge at the element size's rate: the stress
"recovered to the boundary".  The operator from displacements to point stresses
is one sparse matrix, built once per set of points.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from granwave.elastodynamics.model import Model


def nodal_average(model: Model) -> sp.csr_matrix:
    """(n_nodes, n_elements): area-weighted average of the elements round each node."""
    nel = model.t.shape[1]
    w = sp.csr_matrix((np.tile(model.area, 3), (model.t.ravel(), np.tile(np.arange(nel), 3))),
                      shape=(model.p.shape[1], nel))
    return sp.diags(1.0 / np.asarray(w.sum(axis=1)).ravel()) @ w


def locate(model: Model, points, tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """(element per point, barycentric weights (3, n)); a point outside every body is refused.

    The triangle is sought among the 12 whose centroids are nearest (a KD-tree): a point on a boundary or a
    contact still finds its element; of several, the one it lies deepest in."""
    q = _points(points)
    el, bary = _search(model, q, tol)
    bad = np.flatnonzero(el < 0)
    if bad.size:
        raise ValueError(f"points: {q[bad[0]].tolist()} (m) lies outside every body; give points inside a body")
    return el, bary


def inside(model: Model, points, tol: float = 1e-9) -> np.ndarray:
    """Whether each point lies in some body's mesh."""
    return _search(model, _points(points), tol)[0] >= 0


def _points(points) -> np.ndarray:
    q = np.atleast_2d(np.asarray(points, float))
    if q.ndim != 2 or q.shape[1] != 2 or not np.all(np.isfinite(q)):
        raise ValueError(f"points: give an (n, 2) array of finite (x, y) in m, not shape {q.shape}")
    return q


def _search(model: Model, q: np.ndarray, tol: float, k: int = 12) -> tuple[np.ndarray, np.ndarray]:
    a = model.p[:, model.t]                                       # (2, 3, nel)
    _, cand = cKDTree(a.mean(axis=1).T).query(q, k=min(k, model.t.shape[1]))
    cand = cand.reshape(q.shape[0], -1)
    c = a[:, :, cand]                                             # (2, 3, n, k)
    d1, d2, dq = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0], q.T[:, :, None] - c[:, 0]
    det = d1[0] * d2[1] - d1[1] * d2[0]
    l1 = (dq[0] * d2[1] - dq[1] * d2[0]) / det
    l2 = (d1[0] * dq[1] - d1[1] * dq[0]) / det
    lam = np.stack([1 - l1 - l2, l1, l2])                         # (3, n, k)
    depth = lam.min(axis=0)
    best = depth.argmax(axis=1)
    r = np.arange(q.shape[0])
    el = np.where(depth[r, best] >= -tol, cand[r, best], -1)
    return el, np.clip(lam[:, r, best], 0.0, 1.0)


def interpolation(model: Model, points) -> sp.csr_matrix:
    """(n_points, n_nodes): linear interpolation of a nodal field at ``points``."""
    el, bary = locate(model, points)
    n = bary.shape[1]
    return sp.csr_matrix((bary.T.ravel(), (np.repeat(np.arange(n), 3), model.t[:, el].T.ravel())),
                         shape=(n, model.p.shape[1]))


def displacement_operator(model: Model, points) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(Ux, Uy): sparse (n_points, n_dofs) maps from the dofs to the displacement at ``points``."""
    P = interpolation(model, points).tocoo()
    nd = model.n_dofs
    return tuple(sp.csr_matrix((P.data, (P.row, 2 * P.col + k)), shape=(P.shape[0], nd)) for k in (0, 1))


def _gradient_maps(model: Model) -> tuple[sp.csr_matrix, ...]:
    """(dux/dx, duy/dy, dux/dy, duy/dx): sparse (n_elements, n_dofs) maps from the interleaved dofs."""
    nd = model.n_dofs
    ex = sp.csr_matrix(model.Dx)
    ey = sp.csr_matrix(model.Dy)
    to_x = sp.csr_matrix((np.ones(nd // 2), (np.arange(0, nd, 2), np.arange(nd // 2))), shape=(nd, nd // 2)).T
    to_y = sp.csr_matrix((np.ones(nd // 2), (np.arange(1, nd, 2), np.arange(nd // 2))), shape=(nd, nd // 2)).T
    return ex @ to_x, ey @ to_y, ey @ to_x, ex @ to_y


def stress_operator(model: Model, points) -> tuple[sp.csr_matrix, sp.csr_matrix, sp.csr_matrix]:
    """(Sxx, Syy, Sxy): sparse (n_points, n_dofs) maps from displacements to the recovered stress at ``points``."""
    P = interpolation(model, points) @ nodal_average(model)       # (n, nel)
    exx, eyy, uxy, uyx = _gradient_maps(model)
    gxy = uxy + uyx
    lam, mu = sp.diags(model.lam), sp.diags(model.mu)
    sxx = lam @ (exx + eyy) + 2 * mu @ exx
    syy = lam @ (exx + eyy) + 2 * mu @ eyy
    return (P @ sxx).tocsr(), (P @ syy).tocsr(), (P @ (mu @ gxy)).tocsr()


def rotation_operator(model: Model, points) -> sp.csr_matrix:
    """Sparse (n_points, n_dofs) map from displacements to the recovered rotation duy/dx - dux/dy at ``points``:
    zero in a P wave, so it shows where shear (S, head) waves have arrived."""
    P = interpolation(model, points) @ nodal_average(model)
    _, _, uxy, uyx = _gradient_maps(model)
    return (P @ (uyx - uxy)).tocsr()


def element_stress_at(model: Model, u: np.ndarray, points) -> np.ndarray:
    """(3, n) the raw element stress of the triangle holding each point (no recovery)."""
    el, _ = locate(model, points)
    return model.stress(u)[:, el]

"""Unilateral contact, node to segment: the forward-increment Lagrange multiplier (Carpenter, Taylor & Katona 1991).

The slave body's boundary nodes may not cross the master body's boundary
segments.  Each step, the displacement u*_{n+1} predicted by central
differences without contact gives each slave node s a gap
g_s = (x_s - x_a) . n (n the master segment's outward normal, x_a its first
end; g < 0: penetration).  The multipliers lambda >= 0 (contact forces, N)
then move the predicted configuration so that every active gap closes:

    u_{n+1} = u*_{n+1} + dt^2 M^-1 G^T lambda,   g* + G dt^2 M^-1 G^T lambda = 0,

G's row for s being +n on s and -(1 - xi) n, -xi n on the segment's ends
(xi the projection's position on it).  Nodes in tension leave the active set
and penetrating ones join it until neither is left: impenetrability is exact
at the slave nodes and the step is the unconstrained one (no penalty
stiffness).  Coulomb friction adds a tangential row per active node: stick
(no tangential slip over the step) while |lambda_t| <= mu lambda_n, else
lambda_t = -mu lambda_n sign(slip) (slip).

The same geometry gives the static contact (:func:`static_solve`): the saddle
system [K, -G^T; G, 0] [u; lambda] = [f; -g0] on an active set updated the
same way (frictionless).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve
from scipy.spatial import cKDTree

from granwave.elastodynamics.model import Model

MAX_SWEEPS = 30
# bodies meshed to touch at a point meet there to ~1e-18 m: without a floor that node would count as in
# contact with a ~1e-70 N force before any wave arrives (and add its tributary length to a(t))
ROUND_OFF = 1e-12


@dataclass(frozen=True)
class Pair:
    """Contact of ``slave``'s ``slave_edge`` nodes on ``master``'s ``master_edge`` segments.  ``reach`` (m): slave
    nodes farther than this from every master node at the start are never candidates (default: 0.2 x the slave
    body's size); ``friction``: Coulomb's mu (0: frictionless)."""

    slave: str
    master: str
    slave_edge: str = "rim"
    master_edge: str = "rim"
    friction: float = 0.0
    reach: float | None = None

    def __post_init__(self):
        if not (np.isfinite(self.friction) and self.friction >= 0):
            raise ValueError(f"contact.friction = {self.friction!r}: give Coulomb's coefficient >= 0")
        if self.reach is not None and not (np.isfinite(self.reach) and self.reach > 0):
            raise ValueError(f"contact.reach = {self.reach!r}: give a positive distance in m")


@dataclass
class Surface:
    """A pair's fixed data, numbered locally: the candidate slave nodes and the master segments near them.

    ``nodes``: the model nodes involved (slave candidates first); ``dofs`` their dofs (2i, 2i + 1 per node), the
    only ones the contact touches."""

    pair: Pair
    nodes: np.ndarray
    n_slave: int
    tributary: np.ndarray        # m, half the slave boundary edges next to each candidate
    thickness: float
    seg: np.ndarray              # (2, ns) local node pairs of master segments (master body on the left)
    seg_of_node: np.ndarray      # (n_master, 2) the (up to two) segments at each master node, -1 when none
    touch: float = 0.0           # m, a gap above -touch is round-off of the meshed geometry, not a penetration

    @property
    def dofs(self) -> np.ndarray:
        return np.stack([2 * self.nodes, 2 * self.nodes + 1], axis=1).ravel()

    @property
    def slave(self) -> np.ndarray:
        return self.nodes[:self.n_slave]


def surface(model: Model, pair: Pair) -> Surface:
    if pair.slave == pair.master:
        raise ValueError(f"contact: slave and master are both {pair.slave!r}; give two bodies")
    slave_pairs = model.edge(pair.slave, pair.slave_edge)
    seg = model.edge(pair.master, pair.master_edge)
    nodes = np.unique(slave_pairs)
    length = np.hypot(*(model.p[:, slave_pairs[1]] - model.p[:, slave_pairs[0]]))
    trib = np.zeros(model.p.shape[1])
    for end in (0, 1):
        np.add.at(trib, slave_pairs[end], 0.5 * length)
    body = model.bodies[model.body_index(pair.slave)]
    reach = pair.reach if pair.reach is not None else 0.2 * max(body.size)
    d, _ = cKDTree(model.p[:, np.unique(seg)].T).query(model.p[:, nodes].T)
    nodes = nodes[d <= reach]
    if nodes.size == 0:
        raise ValueError(f"contact {pair.slave}/{pair.master}: no node of {pair.slave} lies within reach = {reach:.4g} m "
                         "of the master; bring the bodies together or give a larger reach")
    # master segments with an end within reach of a candidate (plus one segment's length of slack)
    d, _ = cKDTree(model.p[:, nodes].T).query(model.p[:, seg].reshape(2, -1).T)
    near = (d.reshape(2, -1) <= 2 * reach).any(axis=0)
    seg = seg[:, near]
    master = np.unique(seg)
    local = np.full(model.p.shape[1], -1)
    local[nodes] = np.arange(nodes.size)
    local[master] = nodes.size + np.arange(master.size)
    seg = local[seg]
    seg_of_node = -np.ones((master.size, 2), int)
    for j, (a, b) in enumerate(seg.T):
        seg_of_node[a - nodes.size, 1] = j          # the segment leaving a
        seg_of_node[b - nodes.size, 0] = j          # the segment arriving at b
    return Surface(pair, np.concatenate([nodes, master]), nodes.size, trib[nodes], body.thickness, seg, seg_of_node,
                   ROUND_OFF * max(body.size))


@dataclass
class Gaps:
    """Projection of the slave candidates on the master segments in a configuration (local numbering)."""

    gap: np.ndarray              # m, per candidate slave node
    xi: np.ndarray
    a: np.ndarray                # master segment ends (local nodes)
    b: np.ndarray
    normal: np.ndarray           # (2, ns) outward normal of the master segment
    tangent: np.ndarray


def gaps(s: Surface, x: np.ndarray) -> Gaps:
    """Gaps of each slave candidate to its nearest master segment; ``x`` (2, len(s.nodes)) the local positions."""
    xs, xm = x[:, :s.n_slave], x[:, s.n_slave:]
    near = (((xs[:, :, None] - xm[:, None, :]) ** 2).sum(axis=0)).argmin(axis=1)
    best = None
    for slot in (0, 1):
        j = s.seg_of_node[near, slot]
        ok = j >= 0
        j = np.where(ok, j, 0)
        a, b = s.seg[0, j], s.seg[1, j]
        d = x[:, b] - x[:, a]
        ln = np.hypot(*d)
        tan = d / ln
        nrm = np.stack([tan[1], -tan[0]])
        xi = np.sum((xs - x[:, a]) * tan, axis=0) / ln
        g = np.sum((xs - x[:, a]) * nrm, axis=0)
        # how far the projection falls off the segment: 0 on it
        off = np.where(ok, np.maximum(np.maximum(-xi, xi - 1), 0.0), np.inf)
        cand = (off, g, np.clip(xi, 0.0, 1.0), a, b, nrm, tan)
        if best is None:
            best = cand
        else:
            take = (off < best[0]) | ((off == best[0]) & (np.abs(g) < np.abs(best[1])))
            best = tuple(np.where(take, c, o) for c, o in zip(cand, best))
    _, g, xi, a, b, nrm, tan = best
    return Gaps(g, xi, a.astype(int), b.astype(int), nrm, tan)


def rows(s: Surface, gp: Gaps, which: np.ndarray, tangential: bool = False) -> np.ndarray:
    """Dense G (or the tangential T) rows (len(which), len(s.dofs)) of the slave candidates ``which``."""
    d = gp.tangent[:, which] if tangential else gp.normal[:, which]
    xi = gp.xi[which]
    out = np.zeros((which.size, 2 * s.nodes.size))
    r = np.arange(which.size)
    for node, w in ((which, 1.0), (gp.a[which], -(1 - xi)), (gp.b[which], -xi)):
        for k in (0, 1):
            np.add.at(out, (r, 2 * node + k), w * d[k])
    return out


@dataclass
class State:
    """One step's contact: active candidates, their normal and tangential forces (N)."""

    active: np.ndarray
    normal: np.ndarray
    tangential: np.ndarray


NONE = State(np.zeros(0, int), np.zeros(0), np.zeros(0))


def correct(s: Surface, x_pred: np.ndarray, du_pred: np.ndarray, minv: np.ndarray, dt: float) -> tuple[State, np.ndarray]:
    """The multipliers that close every penetrating gap of the predicted local positions ``x_pred`` (2, k);
    ``du_pred`` the predicted increment u*_{n+1} - u_n on ``s.dofs`` (for the friction's slip), ``minv`` the
    inverse masses there.  Returns the state and the correction dt^2 M^-1 (G^T lambda_n + T^T lambda_t) on
    ``s.dofs``."""
    gp = gaps(s, x_pred)
    active = np.flatnonzero(gp.gap < -s.touch)
    if active.size == 0:
        return NONE, None
    mu = s.pair.friction
    slip = np.zeros(0, int)           # positions in ``active`` that slide, with the sign of their friction force
    sign = np.zeros(0)
    scale = max(1e-300, float(np.abs(gp.gap).max()))
    for _ in range(MAX_SWEEPS):
        G = rows(s, gp, active)
        stick = np.setdiff1d(np.arange(active.size), slip) if mu > 0 else np.zeros(0, int)
        B = G.copy()
        if slip.size:
            B[slip] += (mu * sign)[:, None] * rows(s, gp, active[slip], tangential=True)
        T = rows(s, gp, active[stick], tangential=True)
        B = np.vstack([B, T])                     # rows: the forces' directions
        C = np.vstack([G, T])                     # rows: the constraints
        # einsum, not BLAS: a threaded BLAS on systems this small waits on its threads (100x slower when loaded)
        A = dt * dt * np.einsum("ij,j,kj->ik", C, minv, B)
        lam = _solve(A, -np.concatenate([gp.gap[active], np.einsum("ij,j->i", T, du_pred)]))
        ln = lam[:active.size]
        lt = np.zeros(active.size)
        lt[stick] = lam[active.size:]
        lt[slip] = mu * sign * ln[slip]
        if np.any(ln < 0):
            keep = ln >= 0
            newpos = np.cumsum(keep) - 1
            sl = keep[slip]
            active, slip, sign = active[keep], newpos[slip[sl]], sign[sl]
            if active.size == 0:
                return NONE, None
            continue
        over = stick[np.abs(lt[stick]) > mu * ln[stick] * (1 + 1e-9)] if mu > 0 else np.zeros(0, int)
        if over.size:
            slip = np.concatenate([slip, over])
            sign = np.concatenate([sign, np.sign(lt[over])])
            order = np.argsort(slip)
            slip, sign = slip[order], sign[order]
            continue
        du = dt * dt * minv * np.einsum("ij,i->j", B, lam)
        inactive = np.setdiff1d(np.arange(s.n_slave), active)
        moved = np.einsum("ij,j->i", rows(s, gp, inactive), du)
        enter = inactive[gp.gap[inactive] + moved < -1e-12 * scale]
        if enter.size == 0:
            return State(active, ln, lt), du
        old = active
        active = np.union1d(active, enter)
        slip = np.searchsorted(active, old[slip])
    raise RuntimeError(f"contact {s.pair.slave}/{s.pair.master}: the active set did not settle in {MAX_SWEEPS} sweeps")


def _solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x = b; a least-squares x where two slave nodes share a constraint (a singular a)."""
    try:
        return np.linalg.solve(a, b)
    except np.linalg.LinAlgError:
        return np.linalg.lstsq(a, b, rcond=None)[0]


def summary(s: Surface, st: State) -> tuple[float, float, float]:
    """(total normal force N, total tangential force N, contact length m: the tributary lengths of active nodes)."""
    return float(st.normal.sum()), float(st.tangential.sum()), float(s.tributary[st.active].sum())


def pressure(s: Surface, st: State, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(positions (2, k) of the active slave nodes in the model's positions ``x`` (2, n), their contact pressure
    Pa: lambda / (tributary x thickness))."""
    return x[:, s.slave[st.active]], st.normal / (s.tributary[st.active] * s.thickness)


@dataclass
class StaticContact:
    u: np.ndarray
    states: list = field(default_factory=list)


def static_solve(model: Model, free: np.ndarray, force: np.ndarray, surfaces: list[Surface]) -> StaticContact:
    """Static frictionless contact: K u = f + G^T lambda, G_A u = -g0_A, lambda >= 0, on active sets updated until
    no node is in tension and none penetrates (small displacements: gaps in the reference configuration)."""
    f = np.flatnonzero(free)
    where = np.full(model.n_dofs, -1)
    where[f] = np.arange(f.size)
    K = model.K.tocsr()[f][:, f]
    geo = [gaps(s, model.p[:, s.nodes]) for s in surfaces]
    active = [np.array([int(np.argmin(g.gap))]) for g in geo]

    def sparse_rows(s, g, which):
        dense = rows(s, g, which)[:, free[s.dofs]]
        return sp.csr_matrix(dense), where[s.dofs[free[s.dofs]]]

    for _ in range(MAX_SWEEPS):
        blocks = []
        for s, g, a in zip(surfaces, geo, active):
            d, cols = sparse_rows(s, g, a)
            blocks.append(sp.csr_matrix((d.data, cols[d.indices], d.indptr), shape=(a.size, f.size)))
        G = sp.vstack(blocks).tocsr()
        A = sp.bmat([[K, -G.T], [G, None]], format="csc")
        rhs = np.concatenate([force[f], -np.concatenate([g.gap[a] for g, a in zip(geo, active)])])
        sol = spsolve(A, rhs)
        u = np.zeros(model.n_dofs)
        u[f] = sol[:f.size]
        lam = np.split(sol[f.size:], np.cumsum([a.size for a in active])[:-1])
        change = False
        for i, (s, g) in enumerate(zip(surfaces, geo)):
            if np.any(lam[i] < 0):
                active[i] = active[i][lam[i] >= 0]
                change = True
                continue
            inactive = np.setdiff1d(np.arange(s.n_slave), active[i])
            enter = inactive[g.gap[inactive] + rows(s, g, inactive) @ u[s.dofs] < 0]
            if enter.size:
                active[i] = np.union1d(active[i], enter)
                change = True
        if not change:
            return StaticContact(u, [State(a, l, np.zeros_like(l)) for a, l in zip(active, lam)])
    raise RuntimeError(f"static contact: the active set did not settle in {MAX_SWEEPS} sweeps")

"""Boundary conditions: free (nothing), fixed, rollers, a mirror plane (and its antisymmetric twin), and
Lysmer-Kuhlemeyer dashpots.

The dashpots make a finite block act as a half-plane: on an edge of outward
normal n, the traction -rho c_p v_n n - rho c_s v_t t absorbs plane P and S
waves arriving along n exactly (Lysmer & Kuhlemeyer 1969; c_p, c_s the plate's
plane-stress speeds), and most of any other wave.  They are lumped onto the
nodes (half of each edge to each end) and kept to edges along x or y, so the
damping is diagonal and the central-difference step stays explicit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from granwave.elastodynamics.loads import outward_normals
from granwave.elastodynamics.model import Model


@dataclass
class Supports:
    """``free``: bool per dof (False: held at zero); ``damping``: dashpot coefficient per dof (N s/m)."""

    free: np.ndarray
    damping: np.ndarray


def _axis(model: Model, body: str, edge: str, pairs: np.ndarray) -> int:
    """The normal's component (0: x, 1: y) of an edge along y or x; others are refused."""
    n = outward_normals(model, pairs)
    for k in (0, 1):
        if np.all(np.abs(n[k]) > 1 - 1e-9):
            return k
    raise ValueError(f"{body}.{edge}: rollers and dashpots need an edge along x or y; this one is curved or oblique")


def _pairs(model: Model, spec) -> tuple[str, str, np.ndarray]:
    try:
        body, edge = spec
    except (TypeError, ValueError):
        raise ValueError(f"boundary {spec!r}: give (body name, edge name)") from None
    return body, edge, model.edge(body, edge)


def supports(model: Model, fixed=(), rollers=(), mirror=(), dashpots=(), antimirror=()) -> Supports:
    """Hold the dofs of each (body, edge) in ``fixed``; the normal dof of each in ``rollers`` and ``mirror``
    (a mirror plane is a roller: u_n = 0 on a symmetry line); the tangential dof of each in ``antimirror`` (the
    symmetry line of a load that is antisymmetric about it: u_t = 0); dashpots on each (body, edge) in
    ``dashpots``."""
    free = np.ones(model.n_dofs, bool)
    damping = np.zeros(model.n_dofs)
    for spec in fixed:
        _, _, pairs = _pairs(model, spec)
        nodes = np.unique(pairs)
        free[2 * nodes] = free[2 * nodes + 1] = False
    for spec in (*rollers, *mirror):
        body, edge, pairs = _pairs(model, spec)
        k = _axis(model, body, edge, pairs)
        free[2 * np.unique(pairs) + k] = False
    for spec in antimirror:
        body, edge, pairs = _pairs(model, spec)
        free[2 * np.unique(pairs) + 1 - _axis(model, body, edge, pairs)] = False
    for spec in dashpots:
        body, edge, pairs = _pairs(model, spec)
        k = _axis(model, body, edge, pairs)
        b = model.bodies[model.body_index(body)]
        cp, cs = b.material.plate_wave_speeds()
        half = 0.5 * np.hypot(*(model.p[:, pairs[1]] - model.p[:, pairs[0]])) * b.thickness * b.material.density
        for end in (0, 1):
            np.add.at(damping, 2 * pairs[end] + k, cp * half)
            np.add.at(damping, 2 * pairs[end] + 1 - k, cs * half)
    return Supports(free, damping)

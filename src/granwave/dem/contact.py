"""Contact laws: stiffness from the materials (Paper C eqs. 2.9-2.10), friction, damping.

Two normal laws:

* ``linear`` -- the report's law, F_n = K_n * overlap (Paper B eq. 5), tangential
  spring K_t, Coulomb limit mu*F_n + c (eq. 7), local dashpots C_n, C_t (eq. 8).
* ``hertz`` -- the 3D Hertz sphere law F_n = 4/3 E* sqrt(R*) overlap^(3/2) with the
  Mindlin no-slip tangential stiffness k_t = 8 G* sqrt(R* overlap).  We use the
  sphere law, not the 2D line-contact law, because a 2D Hertz line contact has no
  local force-approach relation: the approach of two cylinders depends on their
  whole size through a logarithm and is nearly linear, which is the report's
  linear law already (eq. 2.10 is that line-contact stiffness with a factor alpha).
  The sphere law is the "more sophisticated" stiffening law Paper C asks for, is
  what LAMMPS, YADE and LIGGGHTS call Hertzian, and has Johnson's closed-form
  collision time to test against.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwave.dem import kernels as K
from granwave.materials import Material

NO_FRICTION_LIMIT = 1e250   # finite: the kernels are compiled with fastmath


def dynamic_stiffness(e1: float, e2: float, thickness: float, alpha: float = 0.27) -> float:
    """Dynamic contact stiffness K_n = alpha * pi*h*E1*E2 / (2*(E1+E2)) (Paper C eqs. 2.9-2.10)."""
    return alpha * np.pi * thickness * e1 * e2 / (2.0 * (e1 + e2))


def effective_modulus(m1: Material, m2: Material) -> float:
    """Hertz contact modulus E* = 1 / ((1-nu1^2)/E1 + (1-nu2^2)/E2)."""
    return 1.0 / ((1 - m1.poisson_ratio ** 2) / m1.youngs_modulus + (1 - m2.poisson_ratio ** 2) / m2.youngs_modulus)


def effective_shear_modulus(m1: Material, m2: Material) -> float:
    """Mindlin G* = 1 / ((2-nu1)/G1 + (2-nu2)/G2)."""
    return 1.0 / ((2 - m1.poisson_ratio) / m1.shear_modulus + (2 - m2.poisson_ratio) / m2.shear_modulus)


def hertz_collision_time(m1: float, m2: float, r1: float, r2: float, estar: float, v_rel: float) -> float:
    """Johnson (Contact Mechanics, eq. 11.24): t = 2.868 (m*^2 / (R* E*^2 v))^(1/5)."""
    mstar = m1 * m2 / (m1 + m2)
    rstar = r1 * r2 / (r1 + r2)
    return 2.868 * (mstar ** 2 / (rstar * estar ** 2 * v_rel)) ** 0.2


@dataclass
class PairOverride:
    """Contact constants given directly for one pair of materials (SI)."""

    normal_stiffness: float | None = None
    tangential_stiffness: float | None = None
    friction: float | None = None
    normal_damping: float | None = None
    tangential_damping: float | None = None


@dataclass
class ContactLaw:
    """Contact constants; stiffness from eq. 2.10 unless given.

    ``tangential_stiffness_ratio`` sets K_t = ratio * K_n (the report uses 1; 0
    switches tangential loading off, as the report's reproductions did).
    ``friction = None`` removes the Coulomb limit.
    """

    kind: str = "linear"
    alpha: float = 0.27
    normal_stiffness: float | None = None
    tangential_stiffness_ratio: float = 1.0
    friction: float | None = 0.5
    cohesion: float = 0.0
    normal_damping: float = 0.0
    tangential_damping: float = 0.0
    global_damping: float = 0.0
    pairs: dict[tuple[str, str], PairOverride] = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in ("linear", "hertz"):
            raise ValueError(f"contact.kind = {self.kind!r}: use 'linear' or 'hertz'")
        checks = [("alpha", self.alpha), ("tangential_stiffness_ratio", self.tangential_stiffness_ratio),
                  ("cohesion", self.cohesion), ("normal_damping", self.normal_damping),
                  ("tangential_damping", self.tangential_damping), ("global_damping", self.global_damping)]
        if self.friction is not None:
            checks.append(("friction", self.friction))
        if self.normal_stiffness is not None:
            checks.append(("normal_stiffness", self.normal_stiffness))
        for name, value in checks:
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"contact.{name} = {value!r} must be a finite number >= 0")

    @property
    def law_code(self) -> int:
        return K.LAW_LINEAR if self.kind == "linear" else K.LAW_HERTZ

    def pair_table(self, materials: list[Material], thickness: np.ndarray) -> np.ndarray:
        """(n_mat, n_mat, 8) table of pair constants for the kernels.

        ``thickness[m]`` is the disk thickness used for material m in eq. 2.10
        (the thinner of two disks sets the contact length).
        """
        n = len(materials)
        table = np.zeros((n, n, K.N_PAIR_PARAMS))
        for a, ma in enumerate(materials):
            for b, mb in enumerate(materials):
                h = min(thickness[a], thickness[b])
                kn = self.normal_stiffness if self.normal_stiffness is not None else dynamic_stiffness(
                    ma.youngs_modulus, mb.youngs_modulus, h, self.alpha)
                kt = self.tangential_stiffness_ratio * kn
                mu = self.friction
                cn, ct = self.normal_damping, self.tangential_damping
                ov = self.pairs.get((ma.name, mb.name)) or self.pairs.get((mb.name, ma.name))
                if ov is not None:
                    kn = ov.normal_stiffness if ov.normal_stiffness is not None else kn
                    kt = ov.tangential_stiffness if ov.tangential_stiffness is not None else self.tangential_stiffness_ratio * kn
                    mu = ov.friction if ov.friction is not None else mu
                    cn = ov.normal_damping if ov.normal_damping is not None else cn
                    ct = ov.tangential_damping if ov.tangential_damping is not None else ct
                table[a, b, K.P_KN] = kn
                table[a, b, K.P_KT] = kt
                table[a, b, K.P_CN] = cn
                table[a, b, K.P_CT] = ct
                table[a, b, K.P_MU] = NO_FRICTION_LIMIT if mu is None else mu
                table[a, b, K.P_COH] = NO_FRICTION_LIMIT if mu is None else self.cohesion
                table[a, b, K.P_ESTAR] = effective_modulus(ma, mb)
                # Mindlin k_t = 8 G* sqrt(R* d), scaled by the user's K_t/K_n ratio (0 switches it off)
                table[a, b, K.P_GSTAR] = effective_shear_modulus(ma, mb) * self.tangential_stiffness_ratio
        return table

"""Contact sub-models in the manner of LAMMPS GRANULAR (``granular_model.cpp``, ``gran_sub_mod_*.cpp``).

A contact law is one sub-model per role: ``normal``, ``damping`` and ``tangential``.  Each sub-model is a
frozen dataclass that owns its coefficients and their validation, fills its columns of the per-material-pair
table the kernels read (``kernels.P_*``, which is where mixing between materials happens), estimates its
stiffness or damping for the critical step, declares its per-contact history and writes its words for
``pair_style granular``.  Its force and energy live in ``kernels.py`` under its code, branched on as a
compile-time constant.  A new law is one class here with ``@register`` (and, if its force is new, one
branch in the kernel's role function).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from granwave.dem import kernels as K
from granwave.errors import GranwaveError
from granwave.materials import Material

NO_FRICTION_LIMIT = 1e250   # finite: the kernels are compiled with fastmath

REGISTRY: dict[str, dict[str, type]] = {"normal": {}, "damping": {}, "tangential": {}}


def register(cls):
    """Make a sub-model class available by its ``name`` in its ``role``."""
    REGISTRY[cls.role][cls.name] = cls
    return cls


def model_class(role: str, name: str) -> type:
    """The sub-model class registered as ``name`` in ``role``, or a one-line refusal naming the choices."""
    try:
        return REGISTRY[role][name]
    except KeyError:
        raise GranwaveError(f"contact.{role} = {name!r}: use one of {', '.join(map(repr, REGISTRY[role]))}",
                            field=f"contact.{role}") from None


def check_nonnegative(field: str, value, upper: float | None = None) -> None:
    """Refuse a coefficient that is not a finite number >= 0 (and <= ``upper``), naming the field."""
    ok = isinstance(value, (int, float, np.floating, np.integer)) and np.isfinite(value) and value >= 0
    if not ok or (upper is not None and value > upper):
        span = f"in [0, {upper:g}]" if upper is not None else ">= 0"
        raise GranwaveError(f"contact.{field} = {value!r} must be a finite number {span}", field=f"contact.{field}")


# ----------------------------------------------------------------- mixing between materials
def dynamic_stiffness(e1: float, e2: float, thickness: float, alpha: float = 0.27) -> float:
    """Dynamic contact stiffness K_n = alpha * pi*h*E1*E2 / (2*(E1+E2)) (Paper C eqs. 2.9-2.10)."""
    return alpha * np.pi * thickness * e1 * e2 / (2.0 * (e1 + e2))


def effective_modulus(m1: Material, m2: Material) -> float:
    """Hertz contact modulus E* = 1 / ((1-nu1^2)/E1 + (1-nu2^2)/E2) (LAMMPS mix_stiffnessE)."""
    return 1.0 / ((1 - m1.poisson_ratio ** 2) / m1.youngs_modulus + (1 - m2.poisson_ratio ** 2) / m2.youngs_modulus)


def effective_shear_modulus(m1: Material, m2: Material) -> float:
    """Mindlin G* = 1 / ((2-nu1)/G1 + (2-nu2)/G2) (LAMMPS mix_stiffnessG)."""
    return 1.0 / ((2 - m1.poisson_ratio) / m1.shear_modulus + (2 - m2.poisson_ratio) / m2.shear_modulus)


def _g(x) -> str:
    """A number as LAMMPS reads it back exactly."""
    return repr(float(x))


# ----------------------------------------------------------------- normal
@dataclass(frozen=True)
class NormalModel:
    """Elastic normal force F(overlap); fills P_KN (a linear stiffness, N/m) and P_ESTAR (E*, Pa)."""

    normal_stiffness: float | None = None
    alpha: float = 0.27
    role: ClassVar[str] = "normal"
    name: ClassVar[str]
    code: ClassVar[int]
    stiffens: ClassVar[bool]        # stiffer with load: the engine re-checks the time step as it runs
    tangential: ClassVar[str]       # the tangential model it comes with unless another is named
    history: ClassVar[int] = 0

    def fill(self, row, ma: Material, mb: Material, h: float, override) -> None:
        kn = self.normal_stiffness if self.normal_stiffness is not None else dynamic_stiffness(
            ma.youngs_modulus, mb.youngs_modulus, h, self.alpha)
        if override is not None and override.normal_stiffness is not None:
            kn = override.normal_stiffness
        row[K.P_KN] = kn
        row[K.P_ESTAR] = self.modulus(ma, mb)

    def __post_init__(self):
        check_nonnegative("alpha", self.alpha)
        if self.normal_stiffness is not None:
            check_nonnegative("normal_stiffness", self.normal_stiffness)

    def modulus(self, ma: Material, mb: Material) -> float:
        """E* of the pair."""
        return effective_modulus(ma, mb)

    def shear_modulus(self, ma: Material, mb: Material) -> float:
        """G* for a Mindlin tangential model over this normal model."""
        return effective_shear_modulus(ma, mb)

    def overlap_at(self, p: np.ndarray, rstar: float, force: float) -> np.ndarray:
        """Overlap at which one contact carries ``force`` (per table entry)."""
        raise NotImplementedError

    def stiffness(self, p: np.ndarray, rstar: float, overlap) -> np.ndarray:
        """Tangent stiffness dF/d(overlap) at ``overlap`` (per table entry)."""
        raise NotImplementedError

    def secant(self, p: np.ndarray, rstar: float, overlap) -> np.ndarray:
        """F/overlap at ``overlap``, the stiffness Tsuji's damping scales with."""
        raise NotImplementedError

    def lammps(self, p: np.ndarray, damp: float) -> str:
        """``pair_style granular`` normal words with the damping model's coefficient ``damp``."""
        raise NotImplementedError


@register
@dataclass(frozen=True)
class Hooke(NormalModel):
    """F_n = K_n overlap (Paper B eq. 5), K_n given or from eq. 2.10 (Paper C eqs. 2.9-2.10) per material pair."""

    name: ClassVar[str] = "hooke"
    code: ClassVar[int] = K.NORMAL_HOOKE
    stiffens: ClassVar[bool] = False
    tangential: ClassVar[str] = "linear_history"

    def overlap_at(self, p, rstar, force):
        with np.errstate(divide="ignore"):
            return force / p[..., K.P_KN]

    def stiffness(self, p, rstar, overlap):
        return p[..., K.P_KN]

    secant = stiffness

    def lammps(self, p, damp):
        return f"hooke {_g(p[K.P_KN])} {_g(damp)}"


@register
@dataclass(frozen=True)
class Hertz(NormalModel):
    """The 3D Hertz sphere law F_n = 4/3 E* sqrt(R*) overlap^(3/2), E* mixed from the two materials.

    We use the sphere law, not the 2D line-contact law, because a 2D Hertz line contact has no local
    force-approach relation: the approach of two cylinders depends on their whole size through a logarithm
    and is nearly linear, which is the report's linear law already (eq. 2.10 is that line-contact stiffness
    with a factor alpha).  The sphere law is the "more sophisticated" stiffening law Paper C asks for, is what
    LAMMPS, YADE and LIGGGHTS call Hertzian, and has Johnson's closed-form collision time to test against.
    P_KN keeps the linear stiffness (given or eq. 2.10: the settle's damping scale); the force uses only E*.
    """

    name: ClassVar[str] = "hertz"
    code: ClassVar[int] = K.NORMAL_HERTZ
    stiffens: ClassVar[bool] = True
    tangential: ClassVar[str] = "mindlin"

    def overlap_at(self, p, rstar, force):
        return (3 * force / (4 * p[..., K.P_ESTAR] * np.sqrt(rstar))) ** (2 / 3)

    def stiffness(self, p, rstar, overlap):
        return 2 * p[..., K.P_ESTAR] * np.sqrt(rstar * overlap)

    def secant(self, p, rstar, overlap):
        return 4 / 3 * p[..., K.P_ESTAR] * np.sqrt(rstar * overlap)

    def lammps(self, p, damp):
        return f"hertz {_g(4.0 / 3.0 * p[K.P_ESTAR])} {_g(damp)}"


@register
@dataclass(frozen=True)
class HertzMaterial(Hertz):
    """Hertz with the contact's own Young's modulus E and Poisson ratio nu, as LAMMPS's ``hertz/material``.

    Both bodies of every contact (disk-disk and disk-wall) take the law's E and nu, whatever the disks'
    materials: E* = E / (2 (1 - nu^2)) and, for Mindlin, G* = E / (4 (2 - nu)(1 + nu)), LAMMPS's
    mix_stiffnessE/G of a material with itself (and its wall convention).  DEM modellers use it for a contact
    modulus apart from the disks' (e.g. a softened one for a longer step); the disks keep their density.
    """

    youngs_modulus: float | None = None
    poisson_ratio: float | None = None
    name: ClassVar[str] = "hertz/material"

    def __post_init__(self):
        super().__post_init__()
        if self.youngs_modulus is None or self.poisson_ratio is None:
            raise GranwaveError("contact.normal = 'hertz/material' needs contact.youngs_modulus and "
                                "contact.poisson_ratio (the contact's E and nu), e.g. '4 GPa' and 0.3",
                                field="contact.youngs_modulus")
        check_nonnegative("youngs_modulus", self.youngs_modulus)
        if not self.youngs_modulus > 0:
            raise GranwaveError(f"contact.youngs_modulus = {self.youngs_modulus!r} must be > 0 (Pa)",
                                field="contact.youngs_modulus")
        check_nonnegative("poisson_ratio", self.poisson_ratio, upper=0.5)

    def modulus(self, ma, mb):
        return self.youngs_modulus / (2 * (1 - self.poisson_ratio ** 2))

    def shear_modulus(self, ma, mb):
        return self.youngs_modulus / (4 * (2 - self.poisson_ratio) * (1 + self.poisson_ratio))

    def lammps(self, p, damp):
        return f"hertz/material {_g(self.youngs_modulus)} {_g(damp)} {_g(self.poisson_ratio)}"


# ----------------------------------------------------------------- damping
class DampingModel:
    """Normal dashpot C (N s/m) = a function of its coefficient c (P_CN), m*, a and F/overlap (kernels)."""

    role: ClassVar[str] = "damping"
    name: ClassVar[str]
    code: ClassVar[int]
    mass_dependent: ClassVar[bool] = True
    history: ClassVar[int] = 0
    coefficient_help: ClassVar[str] = ""
    unit: ClassVar[str] = "N*s/m"          # of the coefficient, for the scenario's damping_coefficient

    def table_coefficient(self) -> float:
        raise NotImplementedError

    def fill(self, row, override) -> None:
        if override is not None and override.normal_damping is not None:
            raise GranwaveError(f"contact.pairs normal_damping is a 'velocity' dashpot (N s/m); damping "
                                f"{self.name!r} takes one coefficient for every pair: drop the pair's "
                                "normal_damping", field="contact.pairs")
        row[K.P_CN] = self.table_coefficient()

    def rate(self, p: np.ndarray, m_min: float, a, ksec) -> np.ndarray:
        """An upper bound of C/m over the disks (1/s) for the critical step; a = contact radius, ksec = F/overlap."""
        raise NotImplementedError

    def lammps(self, p: np.ndarray, normal: NormalModel) -> tuple[float, str]:
        """(coefficient for the normal model's damp slot, damping words)."""
        return p[K.P_CN], f"damping {self.name}"


@register
@dataclass(frozen=True)
class Velocity(DampingModel):
    """A constant dashpot C_n (N s/m): Paper B eq. 8's local damping, LAMMPS ``damping velocity``."""

    normal_damping: float = 0.0
    name: ClassVar[str] = "velocity"
    code: ClassVar[int] = K.DAMPING_VELOCITY
    mass_dependent: ClassVar[bool] = False

    def __post_init__(self):
        check_nonnegative("normal_damping", self.normal_damping)

    def table_coefficient(self):
        return self.normal_damping

    def fill(self, row, override):
        row[K.P_CN] = self.normal_damping
        if override is not None and override.normal_damping is not None:
            row[K.P_CN] = override.normal_damping

    def rate(self, p, m_min, a, ksec):
        return p[..., K.P_CN] / m_min


@dataclass(frozen=True)
class ScaledDamping(DampingModel):
    """A dashpot that scales its one coefficient c (``damping_coefficient``) with the contact."""

    damping_coefficient: float = 0.0

    def __post_init__(self):
        check_nonnegative("damping_coefficient", self.damping_coefficient)

    def table_coefficient(self):
        return self.damping_coefficient


@register
@dataclass(frozen=True)
class MassVelocity(ScaledDamping):
    """C = c m* with c in 1/s (LAMMPS ``damping mass_velocity``): e is constant on a linear spring."""

    name: ClassVar[str] = "mass_velocity"
    code: ClassVar[int] = K.DAMPING_MASS_VELOCITY
    coefficient_help: ClassVar[str] = "1/s: C = c m*"
    unit: ClassVar[str] = "1/s"

    def rate(self, p, m_min, a, ksec):
        return p[..., K.P_CN]          # m* <= m of either disk


@register
@dataclass(frozen=True)
class Viscoelastic(ScaledDamping):
    """C = c m* a, a = sqrt(R* overlap), c in 1/(m s) (LAMMPS ``damping viscoelastic``; Brilliantov et al.'s
    viscoelastic spheres on the Hertz law, where 1 - e grows as v^(1/5))."""

    name: ClassVar[str] = "viscoelastic"
    code: ClassVar[int] = K.DAMPING_VISCOELASTIC
    coefficient_help: ClassVar[str] = "1/(m s): C = c m* sqrt(R* overlap)"
    unit: ClassVar[str] = "1/(m*s)"

    def rate(self, p, m_min, a, ksec):
        return p[..., K.P_CN] * a


def tsuji_alpha(restitution: float) -> float:
    """Tsuji's damping factor alpha(e), Marshall's (2009, eq. 53) fit of Tsuji et al. (1992) Fig. 3."""
    e = restitution
    return (1.2728 - 4.2783 * e + 11.087 * e ** 2 - 22.348 * e ** 3 + 27.467 * e ** 4 - 18.022 * e ** 5
            + 4.8218 * e ** 6)


@register
@dataclass(frozen=True)
class Tsuji(DampingModel):
    """C = sqrt(2) alpha(e) sqrt(m* F/overlap) (LAMMPS ``damping tsuji``; Tsuji et al. 1992, eta = alpha
    sqrt(m k) overlap^(1/4) on Hertz): the coefficient of restitution e does not depend on the impact speed.

    The sqrt(2) is Tsuji's mass convention, which LAMMPS adopted after its 22 Jul 2025 release; with it,
    alpha(e) gives back e for a contact that may pull at its end.  granwave's contacts never pull (LAMMPS's
    limit_damping), which raises e at strong damping (e = 0.3 gives 0.40 on Hertz).
    """

    restitution: float = 1.0
    name: ClassVar[str] = "tsuji"
    code: ClassVar[int] = K.DAMPING_TSUJI
    coefficient_help: ClassVar[str] = "the coefficient of restitution e, 0..1"
    unit: ClassVar[str] = ""

    def __post_init__(self):
        check_nonnegative("damping_coefficient", self.restitution, upper=1.0)

    def table_coefficient(self):
        return np.sqrt(2.0) * tsuji_alpha(self.restitution)

    def rate(self, p, m_min, a, ksec):
        return p[..., K.P_CN] * np.sqrt(ksec / m_min)     # m* <= m of either disk

    def lammps(self, p, normal):
        # the same force through coeff_restitution, the one damping whose prefactor (K L / sqrt(pi^2 + L^2),
        # L = -ln e, times sqrt(m* F/overlap)) every LAMMPS since 2024 shares: tsuji's changed by sqrt(2)
        big = 2.0 if normal.name == "hooke" else np.sqrt(5.0)
        c = p[K.P_CN]
        return np.exp(-c * np.pi / np.sqrt(big * big - c * c)), "damping coeff_restitution"


# ----------------------------------------------------------------- tangential
@dataclass(frozen=True)
class TangentialModel:
    """History spring with a Coulomb limit mu F_n + c (Paper B eqs. 6-7) and a tangential dashpot C_t."""

    ratio: float = 1.0
    friction: float | None = 0.5
    cohesion: float = 0.0
    damping: float = 0.0
    role: ClassVar[str] = "tangential"
    name: ClassVar[str]
    code: ClassVar[int]
    history: ClassVar[int] = 1          # the spring's force, one value a contact (kernels' ft_spring)
    lammps_name: ClassVar[str]

    def __post_init__(self):
        check_nonnegative("tangential_stiffness_ratio", self.ratio)
        check_nonnegative("cohesion", self.cohesion)
        check_nonnegative("tangential_damping", self.damping)
        if self.friction is not None:
            check_nonnegative("friction", self.friction)

    def fill(self, row, ma, mb, normal: NormalModel, override) -> None:
        kt = self.ratio * row[K.P_KN]
        mu, ct = self.friction, self.damping
        if override is not None:
            kt = override.tangential_stiffness if override.tangential_stiffness is not None else kt
            mu = override.friction if override.friction is not None else mu
            ct = override.tangential_damping if override.tangential_damping is not None else ct
        row[K.P_KT] = kt
        row[K.P_CT] = ct
        row[K.P_MU] = NO_FRICTION_LIMIT if mu is None else mu
        row[K.P_COH] = NO_FRICTION_LIMIT if mu is None else self.cohesion
        # Mindlin k_t = 8 G* a, scaled by the user's K_t/K_n ratio (0 switches it off)
        row[K.P_GSTAR] = normal.shear_modulus(ma, mb) * self.ratio

    def stiffness(self, p: np.ndarray, rstar: float, overlap) -> np.ndarray:
        raise NotImplementedError

    def lammps(self, p: np.ndarray, xgt: float, mu: float) -> str:
        raise NotImplementedError


@register
@dataclass(frozen=True)
class LinearHistory(TangentialModel):
    """F_t += K_t v_t dt, K_t = ratio K_n (Paper B eq. 6), LAMMPS ``linear_history``."""

    name: ClassVar[str] = "linear_history"
    code: ClassVar[int] = K.TANGENTIAL_LINEAR

    def stiffness(self, p, rstar, overlap):
        return p[..., K.P_KT]

    def lammps(self, p, xgt, mu):
        return f"tangential linear_history {_g(p[K.P_KT])} {_g(xgt)} {_g(mu)}"


@register
@dataclass(frozen=True)
class Mindlin(TangentialModel):
    """Mindlin's no-slip stiffness k_t = 8 G* a, a = sqrt(R* overlap), integrated by force increments as
    LAMMPS ``mindlin/force`` does."""

    name: ClassVar[str] = "mindlin"
    code: ClassVar[int] = K.TANGENTIAL_MINDLIN

    def stiffness(self, p, rstar, overlap):
        return 8 * p[..., K.P_GSTAR] * np.sqrt(rstar * overlap)

    def lammps(self, p, xgt, mu):
        return f"tangential mindlin/force {_g(8.0 * p[K.P_GSTAR])} {_g(xgt)} {_g(mu)}"

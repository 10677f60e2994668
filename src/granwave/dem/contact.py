"""Contact laws: a normal, a damping and a tangential sub-model (``contact_models``), with friction and stiffness
from the materials (Paper C eqs. 2.9-2.10).

``ContactLaw`` is the user's composition.  Its two presets are today's laws:

* ``kind = "linear"`` -- the report's law: ``hooke`` F_n = K_n * overlap (Paper B eq. 5), ``linear_history``
  tangential spring K_t with the Coulomb limit mu*F_n + c (eq. 7), ``velocity`` dashpots C_n, C_t (eq. 8).
* ``kind = "hertz"`` -- ``hertz`` F_n = 4/3 E* sqrt(R*) overlap^(3/2) with ``mindlin`` k_t = 8 G* sqrt(R* overlap)
  and the same dashpots (see ``contact_models.Hertz`` for why the sphere law).

``normal``, ``damping`` and ``tangential`` name other sub-models (``contact_models.REGISTRY``): normal
``hertz/material`` (with ``youngs_modulus``, ``poisson_ratio``), damping ``mass_velocity``, ``viscoelastic``
or ``tsuji`` (with ``damping_coefficient``: 1/s, 1/(m s), or the coefficient of restitution).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granwave.dem import contact_models as CM
from granwave.dem import kernels as K
from granwave.dem.contact_models import (dynamic_stiffness, effective_modulus,  # noqa: F401  (re-exported)
                                         effective_shear_modulus)
from granwave.errors import GranwaveError
from granwave.materials import Material

PRESETS = {"linear": "hooke", "hertz": "hertz"}      # kind -> normal model (each names its tangential one)


def hertz_collision_time(m1: float, m2: float, r1: float, r2: float, estar: float, v_rel: float) -> float:
    """Johnson (Contact Mechanics, eq. 11.24): t = 2.868 (m*^2 / (R* E*^2 v))^(1/5)."""
    mstar = m1 * m2 / (m1 + m2)
    rstar = r1 * r2 / (r1 + r2)
    return 2.868 * (mstar ** 2 / (rstar * estar ** 2 * v_rel)) ** 0.2


@dataclass(frozen=True)
class PairOverride:
    """Contact constants given directly for one pair of materials (SI)."""

    normal_stiffness: float | None = None
    tangential_stiffness: float | None = None
    friction: float | None = None
    normal_damping: float | None = None
    tangential_damping: float | None = None


@dataclass(frozen=True)
class ContactLaw:
    """Contact constants and sub-models; stiffness from eq. 2.10 unless given.  Frozen: a new value is a new
    law (``dataclasses.replace``), since the engine builds its tables from the law once.

    ``tangential_stiffness_ratio`` sets K_t = ratio * K_n (the report uses 1; 0
    switches tangential loading off, as the report's reproductions did).
    ``friction = None`` removes the Coulomb limit.  ``kind`` picks a preset normal model, ``normal`` overrides
    it; ``tangential`` defaults to the normal model's (hooke: linear_history, hertz: mindlin); ``damping``
    picks the damping model.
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
    normal: str | None = None
    damping: str = "velocity"
    tangential: str | None = None
    damping_coefficient: float | None = None
    youngs_modulus: float | None = None
    poisson_ratio: float | None = None

    def __post_init__(self):
        if self.kind not in PRESETS:
            raise GranwaveError(f"contact.kind = {self.kind!r}: use 'linear' or 'hertz' (or name contact.normal)",
                                field="contact.kind")
        CM.check_nonnegative("global_damping", self.global_damping)
        normal = CM.model_class("normal", self.normal or PRESETS[self.kind])
        damping = CM.model_class("damping", self.damping)
        tangential = CM.model_class("tangential", self.tangential or normal.tangential)
        material = {"youngs_modulus": self.youngs_modulus, "poisson_ratio": self.poisson_ratio}
        if normal is not CM.HertzMaterial:
            given = [k for k, v in material.items() if v is not None]
            if given:
                raise GranwaveError(f"contact.{given[0]} is a coefficient of normal 'hertz/material'; drop it or "
                                    "set contact.normal = 'hertz/material'", field=f"contact.{given[0]}")
            material = {}
        n = normal(normal_stiffness=self.normal_stiffness, alpha=self.alpha, **material)
        if damping is CM.Velocity:
            if self.damping_coefficient is not None:
                raise GranwaveError("contact.damping_coefficient: damping 'velocity' takes contact.normal_damping "
                                    "(N s/m); drop damping_coefficient", field="contact.damping_coefficient")
            d = damping(self.normal_damping)
        else:
            if self.normal_damping:
                raise GranwaveError(f"contact.normal_damping is the 'velocity' dashpot; damping {self.damping!r} "
                                    "takes contact.damping_coefficient: set normal_damping = 0",
                                    field="contact.normal_damping")
            if self.damping_coefficient is None:
                raise GranwaveError(f"contact.damping = {self.damping!r} needs contact.damping_coefficient "
                                    f"({damping.coefficient_help})", field="contact.damping_coefficient")
            d = damping(self.damping_coefficient)
        t = tangential(ratio=self.tangential_stiffness_ratio, friction=self.friction, cohesion=self.cohesion,
                       damping=self.tangential_damping)
        if sum(m.history for m in (n, d, t)) > 1:
            raise GranwaveError("contact: the engine keeps one history value a contact; this law needs more",
                                field="contact")
        object.__setattr__(self, "models", (n, d, t))

    @property
    def normal_model(self) -> CM.NormalModel:
        return self.models[0]

    @property
    def damping_model(self) -> CM.DampingModel:
        return self.models[1]

    @property
    def tangential_model(self) -> CM.TangentialModel:
        return self.models[2]

    @property
    def name(self) -> str:
        """``normal/damping/tangential`` model names, e.g. 'hertz+tsuji+mindlin'."""
        return "+".join(m.name for m in self.models)

    @property
    def law_code(self) -> tuple[int, int, int]:
        """The kernels' (normal, damping, tangential) codes."""
        return tuple(m.code for m in self.models)

    @property
    def stiffens(self) -> bool:
        """The normal stiffness grows with the load, so a run re-checks its step."""
        return self.normal_model.stiffens

    def pair_table(self, materials: list[Material], thickness: np.ndarray) -> np.ndarray:
        """(n_mat, n_mat, N_PAIR_PARAMS) table of pair constants for the kernels, filled by the sub-models.

        ``thickness[m]`` is the disk thickness used for material m in eq. 2.10
        (the thinner of two disks sets the contact length) and in its disks' mass at walls.
        """
        n = len(materials)
        table = np.zeros((n, n, K.N_PAIR_PARAMS))
        normal, damping, tangential = self.models
        for a, ma in enumerate(materials):
            for b, mb in enumerate(materials):
                ov = self.pairs.get((ma.name, mb.name)) or self.pairs.get((mb.name, ma.name))
                row = table[a, b]
                normal.fill(row, ma, mb, min(thickness[a], thickness[b]), ov)
                damping.fill(row, ov)
                tangential.fill(row, ma, mb, normal, ov)
                row[K.P_RHOH] = ma.density * thickness[a]
        return table


"""Units at the edges: quantities users write ("25.4 mm", "60 us", "4.8 GPa") to SI floats."""

from __future__ import annotations

import math
from functools import lru_cache

import pint

# no SI quantity a user means reaches this: a larger one is a typo, and squaring it would overflow
LARGEST = 1e100


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    ureg = pint.UnitRegistry()
    ureg.define("us = microsecond")
    return ureg


def to_si(value, dimension: str, field: str | None = None) -> float:
    """Convert a number (already SI) or a string with units to an SI float of the given dimension.

    ``dimension`` is a pint unit whose dimensionality the value must have, e.g.
    "m", "s", "N", "Pa", "N/m", "N*s/m", "kg/m**3", "m/s**2" or "" for a pure number.
    A value that is not finite, or larger in SI than ``LARGEST``, is refused.
    """
    pre = f"{field}: " if field else ""
    si = _to_si(value, dimension, pre)
    if not math.isfinite(si):
        raise ValueError(f"{pre}{value!r} is not a finite quantity; give a number, e.g. '25.4 mm'")
    if abs(si) > LARGEST:
        raise ValueError(f"{pre}{value!r} is {si:.3g} in SI, beyond any physical value (at most {LARGEST:.0e}); "
                         "check the exponent and the unit")
    return si


def _to_si(value, dimension: str, pre: str) -> float:
    ureg = registry()
    if isinstance(value, bool):
        raise ValueError(f"{pre}expected a quantity in {dimension or 'no unit'}, got {value!r}")
    if isinstance(value, (int, float)):
        try:
            return float(value)
        except OverflowError:               # an int beyond any float
            return math.inf
    if not isinstance(value, str):
        raise ValueError(f"{pre}expected a number or a string such as '25.4 mm', got {value!r}")
    try:
        q = ureg.Quantity(value)
    except Exception:
        raise ValueError(f"{pre}cannot read {value!r} as a quantity; write e.g. '25.4 mm' or '60 us'") from None
    target = ureg.Quantity(1, dimension) if dimension else ureg.Quantity(1)
    if not isinstance(q, pint.Quantity):
        return float(q)
    if q.dimensionality != target.dimensionality:
        raise ValueError(f"{pre}{value!r} has units of {q.units:~}, but this field takes {dimension or 'no unit'}")
    return float(q.to_base_units().magnitude) if dimension else float(q.to("").magnitude)


def from_si(value: float, unit: str) -> float:
    """An SI value expressed in ``unit``."""
    ureg = registry()
    base = ureg.Quantity(1, unit).to_base_units()
    return float(value / base.magnitude)

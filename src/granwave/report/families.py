"""The registry of the report's granular families (Papers B-F): each id prefix, the experiment it runs with, and
which of the modelling choices the text leaves open can change it.  ``reproduce`` selects ids by these prefixes,
``granular`` groups its runs and its sensitivity study by them."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Family:
    name: str                  # the id prefix: "hcp" for hcp.*
    group: str                 # families of one group run as one experiment (voids and inclusions: the defects)
    supports: bool = False     # the loading frame's side supports touch it
    large_blocks: bool = False  # its block has a larger variant


FAMILIES = (Family("chain", "chain", supports=True), Family("geom1b", "geom1b", supports=True),
            Family("bcc", "bcc", large_blocks=True), Family("hcp", "hcp", large_blocks=True),
            Family("hhcp", "hhcp", large_blocks=True), Family("branch", "branch", supports=True),
            Family("voids", "defects", large_blocks=True), Family("inclusion", "defects", large_blocks=True),
            Family("random", "random", large_blocks=True))
GRANULAR_PREFIXES = tuple(f"{f.name}." for f in FAMILIES)


def groups() -> tuple[tuple[str, ...], ...]:
    """The families run together, in registry order: one progress step each."""
    out: dict[str, list[str]] = {}
    for f in FAMILIES:
        out.setdefault(f.group, []).append(f.name)
    return tuple(tuple(v) for v in out.values())

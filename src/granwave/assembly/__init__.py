"""Disk assemblies: the report's packings, voids and inclusions (geometry only; no engine)."""

from granwave.assembly.core import MAX_COORDINATE, Assembly
from granwave.assembly.defects import centreline, with_inclusions, with_voids
from granwave.assembly.lattices import chain, hcp, square
from granwave.assembly.packings import branch_chain, geometry_1b, hhcp

__all__ = ["Assembly", "chain", "hcp", "square", "geometry_1b", "hhcp", "branch_chain",
           "centreline", "with_voids", "with_inclusions"]

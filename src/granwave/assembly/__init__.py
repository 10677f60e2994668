"""Disk assemblies: the report's packings, random packings, voids and inclusions, supports."""

from granwave.assembly.core import Assembly
from granwave.assembly.defects import centreline, with_inclusions, with_voids
from granwave.assembly.lattices import chain, hcp, square
from granwave.assembly.packings import branch_chain, geometry_1b, hhcp, random_packing
from granwave.assembly.supports import frame_walls

__all__ = ["Assembly", "chain", "hcp", "square", "geometry_1b", "hhcp", "branch_chain", "random_packing",
           "centreline", "with_voids", "with_inclusions", "frame_walls"]

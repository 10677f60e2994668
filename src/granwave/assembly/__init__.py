"""Disk assemblies: the report's packings, random packings, voids and inclusions."""

from granwave.assembly.core import Assembly
from granwave.assembly.lattices import chain, hcp, square

__all__ = ["Assembly", "chain", "hcp", "square"]

"""The report's own experiments and their reproduction, one module per family.

``granular`` (Papers B-F), ``continuum`` (Paper A) and ``reproduce``, which sets
every figure beside the report's.  The generic layers never import this package.
"""

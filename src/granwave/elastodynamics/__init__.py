"""2D elastodynamics of elastic bodies in unilateral contact: plane stress, linear triangles, lumped mass,
central differences (docs/elastodynamics.md)."""

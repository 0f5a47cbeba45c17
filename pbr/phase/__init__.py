"""Phase functions: the directional distribution of scattering in a medium."""

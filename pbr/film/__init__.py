"""The film: filtered accumulation of radiance samples into an image."""
from .hdrfilm import HDRFilm
from .rfilter import BoxFilter, GaussianFilter, ReconstructionFilter, TentFilter

__all__ = ["HDRFilm", "ReconstructionFilter", "BoxFilter", "TentFilter", "GaussianFilter"]

"""Samplers: sources of the uniform random numbers the renderer consumes."""
from .independent import IndependentSampler

__all__ = ["IndependentSampler"]

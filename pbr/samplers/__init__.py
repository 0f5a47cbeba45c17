"""Samplers: sources of the uniform random numbers the renderer consumes."""
from .independent import IndependentSampler
from .ldsampler import LowDiscrepancySampler
from .multijitter import MultijitterSampler
from .orthogonal import OrthogonalSampler
from .stratified import StratifiedSampler

__all__ = ["IndependentSampler", "LowDiscrepancySampler", "MultijitterSampler", "OrthogonalSampler",
           "StratifiedSampler"]

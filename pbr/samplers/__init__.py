"""Samplers: sources of the uniform random numbers the renderer consumes."""
from .halton import HaltonSampler
from .independent import IndependentSampler
from .ldsampler import LowDiscrepancySampler
from .multijitter import MultijitterSampler
from .orthogonal import OrthogonalSampler
from .pmj02bn import PMJ02BNSampler
from .sobol import SobolSampler
from .stratified import StratifiedSampler
from .zsobol import ZSobolSampler

__all__ = ["HaltonSampler", "IndependentSampler", "LowDiscrepancySampler", "MultijitterSampler",
           "OrthogonalSampler", "PMJ02BNSampler", "SobolSampler", "StratifiedSampler", "ZSobolSampler"]

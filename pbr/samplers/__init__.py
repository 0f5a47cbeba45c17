"""Samplers: sources of the uniform random numbers the renderer consumes.

All take ``sample_count`` and ``seed``. Mitsuba's stratifying samplers (``stratified``,
``multijitter``, ``orthogonal``, ``ldsampler``; base.StratifyingSampler) follow Mitsuba's
constructions (Kensler permutations, Bose/Bush orthogonal arrays, shuffled and scrambled
(0, 2)-sequence), per-pixel seeds and jitter streams, bit for bit for ``multijitter`` and
``orthogonal``; each makes one stratified set per pixel whatever passes its samples fall in;
``sample_count``, and a render's spp, are rounded with Mitsuba's warning. pbrt-v4's (``zsobol``, ``sobol``,
``halton``, ``pmj02bn``): ``sample_count``, ``seed`` (hashed with the render's seed: a kernel
parameter), pass-independent numbers, tests/test_samplers_qmc.py.

Differences from Mitsuba:

- pbr's camera always takes an aperture 2D sample (Mitsuba only for sensors that need one),
  so the integrators' dimensions come one 2D draw later than Mitsuba's.
"""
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

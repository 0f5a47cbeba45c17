"""Stratified sampler: one sample in each cell of a √N × √N grid (or of N intervals in 1D)."""
from __future__ import annotations

import math

import numpy as np

from .. import jit as jt
from ..registry import register
from .base import StratifyingSampler, dimension_seed
from .permute import permute_kensler


@register("sampler", "stratified")
class StratifiedSampler(StratifyingSampler):
    """Stratified samples, as Mitsuba's ``stratified``.

    ============  =======  =======  ==========================================================
    Parameter     Type     Default  Meaning
    ============  =======  =======  ==========================================================
    sample_count  integer  4        samples per pixel N; rounded up to a square r² (warning)
    seed          integer  0        seed offset, added to the render's seed
    jitter        boolean  true     a uniform position within the stratum (else its centre)
    ============  =======  =======  ==========================================================

    Dimension d of sample k of a pixel is stratum p = π_d(k) (Kensler's permutation, seeded
    per pixel and dimension): x = (p + ξ) / N in 1D; in 2D the cell (p mod r, p div r) of the
    r × r grid, x = (p mod r + ξ₁, p div r + ξ₂) / r. So the N samples of a pixel put one
    point in each of N intervals (1D) or N cells (2D) of every dimension.

    Mitsuba's numbers bit for bit, except the seed of π_d.

    Differences from Mitsuba:

    - The permutation of dimension d is seeded with tea(pixel seed, d), not Mitsuba's pixel
      seed + d, which correlates nearby dimensions (see base.dimension_seed); with seed + d
      pbr's numbers are Mitsuba's bit for bit (tested).
    """

    dimension_seed = staticmethod(dimension_seed)

    def __init__(self, props):
        self.jitter = props.get_bool("jitter", True)
        self._read_common(props)

    def round_sample_count(self, spp):
        r = 1
        while r * r < spp:
            r += 1
        warning = None if r * r == spp else \
            f"Sample count should be square and power of two, rounding to {r * r}"
        return r * r, warning

    def _prepare(self):
        self.resolution = math.isqrt(self.sample_count)
        self._inv_count = float(np.float32(1) / np.float32(self.sample_count))
        self._inv_resolution = float(np.float32(1) / np.float32(self.resolution))

    def sample_1d(self, stream, dimension, active):
        seed = self.dimension_seed(stream.seed, dimension)
        p = permute_kensler(stream.sample, self.sample_count, seed, active)
        return (jt.Float(p) + stream.jitter(active)) * self._inv_count

    def sample_2d(self, stream, dimension, active):
        seed = self.dimension_seed(stream.seed, dimension)
        p = permute_kensler(stream.sample, self.sample_count, seed, active)
        y = p // self.resolution
        x = p - y * self.resolution
        jx = stream.jitter(active)
        jy = stream.jitter(active)
        return jt.Array2f(jt.Float(x) + jx, jt.Float(y) + jy) * self._inv_resolution

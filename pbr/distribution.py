"""Discrete distributions sampled inside kernels (emitter choice, triangle choice by area)."""
from __future__ import annotations

import drjit as dr
import numpy as np

from . import jit as jt


class DiscreteDistribution:
    """P(i) = w_i / Σw, sampled by binary search over the CDF with sample reuse."""

    def __init__(self, weights, what: str = "distribution"):
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.size == 0:
            raise ValueError(f"{what}: no entries")
        if not np.all(np.isfinite(w)) or (w < 0).any():
            raise ValueError(f"{what}: weights must be finite and >= 0")
        total = w.sum()
        if total <= 0:
            raise ValueError(f"{what}: all weights are zero")
        self.size = w.size
        self.sum = float(total)
        self.normalization = 1.0 / total
        self.pmf_host = w / total
        cdf = np.cumsum(w) / total
        cdf[-1] = 1.0
        self.cdf_host = cdf
        self._pmf = jt.Float(self.pmf_host.astype(np.float32))
        self._cdf = jt.Float(cdf.astype(np.float32))

    def sample_reuse(self, x, active=True):
        """-> (index, x re-scaled to [0,1) within the chosen cell, pmf of the index)."""
        if self.size == 1:
            n = dr.width(x)
            return dr.zeros(jt.UInt32, n), jt.Float(x), dr.full(jt.Float, 1.0, n)
        cdf = self._cdf
        x = jt.Float(x)
        idx = dr.binary_search(0, self.size - 1, lambda i: dr.gather(jt.Float, cdf, i, active) <= x)
        idx = jt.UInt32(idx)
        lo = dr.select(idx > 0, dr.gather(jt.Float, cdf, idx - 1, active & (idx > 0)), 0.0)
        pmf = dr.gather(jt.Float, self._pmf, idx, active)
        x_re = dr.clip((x - lo) / dr.select(pmf > 0, pmf, 1.0), 0.0, dr.one_minus_epsilon(jt.Float))
        return idx, x_re, pmf

    def pmf(self, idx, active=True):
        if self.size == 1:
            return dr.full(jt.Float, 1.0, dr.width(idx))
        return dr.gather(jt.Float, self._pmf, idx, active)

"""Discrete distributions sampled inside kernels (emitter choice, triangle choice by area).

A distribution is a plugin parameter of its owner (a mesh's triangle areas): in a kind's
proxy (pbr.kinds) its pmf and CDF are parts of atlases, found at a per-lane offset, and its
last index is gathered per lane; the number of search steps is the kind's.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from . import jit as jt
from .kinds import Batchable, HostArray, atlas_offset, gather, realize


class DiscreteDistribution(Batchable):
    """P(i) = w_i / Σw, sampled by binary search over the CDF with sample reuse."""
    kind_params = ("_pmf", "_cdf", "_last")
    kind_ignore = ("size", "sum", "normalization", "pmf_host", "cdf_host")
    kind_max = ("_steps",)          # more halvings than a member needs leave its index as it is

    def __init__(self, weights, what: str = "distribution", device: bool = True):
        """``device=False``: pmf and CDF stay host values (kinds.HostArray) until the first
        sample here; a kind of several owners concatenates them into its atlases."""
        w = np.asarray(weights, dtype=np.float64).reshape(-1)
        if w.size == 0:
            raise ValueError(f"{what}: no entries")
        total = w.sum()             # finite only where every weight is (or ±inf overflowed)
        if (not math.isfinite(total) and not np.isfinite(w).all()) or w.min() < 0:
            raise ValueError(f"{what}: weights must be finite and >= 0")
        if total <= 0:
            raise ValueError(f"{what}: all weights are zero")
        self.size = w.size
        self.sum = float(total)
        self.normalization = 1.0 / total
        self.pmf_host = w / total
        cdf = np.cumsum(w) / total
        cdf[-1] = 1.0
        self.cdf_host = cdf
        self._pmf = HostArray(jt.floats, jt.Float, self.pmf_host)
        self._cdf = HostArray(jt.floats, jt.Float, cdf)
        if device:
            realize(self)
        self._last = self.size - 1
        self._steps = self._last.bit_length()     # dr.binary_search's floor(log2(last)) + 1

    def sample_reuse(self, x, active=True):
        """-> (index, x re-scaled to [0,1) within the chosen cell, pmf of the index)."""
        realize(self)
        if self._steps == 0:
            n = dr.width(x)
            return dr.zeros(jt.UInt32, n), jt.Float(x), dr.full(jt.Float, 1.0, n)
        cdf, offset = atlas_offset(self._cdf)
        pmf_all, _ = atlas_offset(self._pmf)       # pmf and CDF atlases have equal offsets
        x = jt.Float(x)
        # dr.binary_search over [offset, offset + last]: the first index whose CDF exceeds x
        start, end = offset, offset + self._last
        for _ in range(self._steps):
            middle = (start + end) >> 1
            cond = dr.gather(jt.Float, cdf, middle, active) <= x
            start = dr.select(cond, dr.minimum(middle + 1, end), start)
            end = dr.select(cond, end, middle)
        idx = jt.UInt32(start)
        inside = idx > offset
        lo = dr.select(inside, dr.gather(jt.Float, cdf, idx - 1, active & inside), 0.0)
        pmf = dr.gather(jt.Float, pmf_all, idx, active)
        x_re = dr.clip((x - lo) / dr.select(pmf > 0, pmf, 1.0), 0.0, dr.one_minus_epsilon(jt.Float))
        return (idx if isinstance(offset, int) else idx - offset), x_re, pmf

    def pmf(self, idx, active=True):
        realize(self)
        if self._steps == 0:
            return dr.full(jt.Float, 1.0, dr.width(idx))
        return gather(jt.Float, self._pmf, idx, active)

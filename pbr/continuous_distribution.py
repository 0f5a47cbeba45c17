"""A piecewise-linear density on an interval (Mitsuba's ContinuousDistribution).

The density is the linear interpolant of ``values`` at regularly spaced points of
``range``; sampling inverts its (piecewise-quadratic) CDF exactly.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from . import jit as jt


class ContinuousDistribution:
    def __init__(self, value_range, values, what: str = "distribution"):
        pdf = np.asarray(values, dtype=np.float32).reshape(-1)
        lo, hi = (float(v) for v in value_range)
        if pdf.size < 2:
            raise ValueError(f"{what}: needs at least two values, got {pdf.size}")
        if not lo < hi:
            raise ValueError(f"{what}: invalid range ({lo}, {hi})")
        if not np.all(np.isfinite(pdf)) or np.any(pdf < 0):
            raise ValueError(f"{what}: values must be finite and >= 0, got {pdf.tolist()}")
        # cdf[i]: integral up to the end of interval i, accumulated in double as Mitsuba's
        # compute_cdf_scalar; valid: the first and last interval of nonzero mass.
        interval = (hi - lo) / (pdf.size - 1)
        mass = 0.5 * interval * (pdf[:-1].astype(np.float64) + pdf[1:].astype(np.float64))
        nonzero = np.nonzero(mass > 0)[0]
        if nonzero.size == 0:
            raise ValueError(f"{what}: no probability mass (all values are zero)")
        cdf = np.cumsum(mass).astype(np.float32)
        self.range = (lo, hi)
        self.size = pdf.size
        self.valid = (int(nonzero[0]), int(nonzero[-1]))
        self.pdf_host, self.cdf_host = pdf, cdf
        self.integral = float(cdf[self.valid[1]])
        self.normalization = float(np.float32(1) / np.float32(self.integral))
        self.interval_size = float(np.float32(interval))
        self.inv_interval_size = float(np.float32(1) / np.float32(interval))
        self._pdf = jt.Float(pdf)
        self._cdf = jt.Float(cdf)

    def eval_pdf(self, x, active=True):
        """The unnormalised density at x (0 outside the range)."""
        lo, hi = self.range
        active = active & (x >= lo) & (x <= hi)
        x = (x - lo) * self.inv_interval_size
        index = dr.clip(jt.UInt32(x), 0, self.size - 2)
        y0 = dr.gather(jt.Float, self._pdf, index, active)
        y1 = dr.gather(jt.Float, self._pdf, index + 1, active)
        w1 = x - jt.Float(index)
        return dr.fma(1.0 - w1, y0, w1 * y1)

    def eval_pdf_normalized(self, x, active=True):
        return self.eval_pdf(x, active) * self.normalization

    def sample(self, u, active=True):
        """The point whose CDF is u in [0, 1]."""
        u = u * self.integral
        cdf, integral = self._cdf, self.integral

        def before(i):
            c = dr.gather(jt.Float, cdf, i, active)
            return ((c < u) | (c == 0)) & (c != integral)

        index = jt.UInt32(dr.binary_search(self.valid[0], self.valid[1], before))
        y0 = dr.gather(jt.Float, self._pdf, index, active)
        y1 = dr.gather(jt.Float, self._pdf, index + 1, active)
        c0 = dr.gather(jt.Float, cdf, index - 1, active & (index > 0))
        u = (u - c0) * self.inv_interval_size
        t_linear = (y0 - dr.safe_sqrt(dr.fma(y0, y0, 2.0 * u * (y1 - y0)))) * dr.rcp(y0 - y1)
        t_const = u * dr.rcp(y0)
        t = dr.select(y0 == y1, t_const, t_linear)
        return dr.fma(jt.Float(index) + t, self.interval_size, self.range[0])

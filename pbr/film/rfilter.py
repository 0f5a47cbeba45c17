"""Reconstruction filters: the 1D kernel w(x) the film splats a sample with, as w(dx)·w(dy).

x is the offset from the sample position to a pixel centre, in pixels. A filter vanishes
beyond ``radius``, so a sample touches the pixels whose centres lie within it.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..ray import RAY_EPSILON
from ..registry import register


class ReconstructionFilter:
    radius: float

    def eval(self, x):
        """w(x) for a jt.Float offset x (pixels)."""
        raise NotImplementedError

    @property
    def is_box(self) -> bool:
        # Mitsuba's test (ReconstructionFilter::is_box_filter): any filter of radius 1/2 is
        # taken for the box, and the film adds each sample to the one pixel it falls in.
        return self.radius == 0.5

    @property
    def border_size(self) -> int:
        """Pixels outside the image whose samples still reach it: ceil(r - 1/2), less a margin."""
        return math.ceil(self.radius - 0.5 - 2.0 * RAY_EPSILON)


@register("rfilter", "box")
class BoxFilter(ReconstructionFilter):
    """w(x) = 1 on [-1/2, 1/2): each pixel is the plain mean of its own samples."""

    radius = 0.5

    def __init__(self, props):
        self.id = props.id

    def eval(self, x):
        return dr.select((x >= -0.5) & (x < 0.5), 1.0, 0.0)


@register("rfilter", "tent")
class TentFilter(ReconstructionFilter):
    """w(x) = max(0, 1 - |x|/r)."""

    def __init__(self, props):
        self.id = props.id
        self.radius = props.get_float("radius", 1.0, min=0.0, min_exclusive=True)

    def eval(self, x):
        w = 1.0 - dr.abs(x) * (1.0 / self.radius)
        return dr.select(w > 0.0, w, 0.0)


# Minimax polynomial q(t) ≈ exp(-t/2) on t in [0, 16] (least maximal relative error, 4.04e-4),
# coefficients of t^0 .. t^9. Obtained with a Remez exchange; it is the fit Mitsuba 3's LLVM
# and scalar variants evaluate the Gaussian with (gaussian.cpp), so filtered images match.
_EXP_HALF_MINIMAX = np.polynomial.Polynomial((
    9.9959581500870098e-01, -4.9770252469862941e-01, 1.2222485500627139e-01,
    -1.9324062819053970e-02, 2.1367130610590213e-03, -1.6798738603433905e-04,
    9.2021452503441732e-06, -3.3294174344414632e-07, 7.1283827974206662e-09,
    -6.8211932849918315e-11,
))
# The same polynomial in powers of u = t - 8: in float32 the powers of t cancel (terms up to
# ~170 for a result below 1, ~1e-5 of rounding error); those of u do not (~2e-7).
_EXP_HALF_MINIMAX_U = _EXP_HALF_MINIMAX(np.polynomial.Polynomial((8.0, 1.0))).coef.tolist()


@register("rfilter", "gaussian")
class GaussianFilter(ReconstructionFilter):
    """w(x) = max(0, g(x) - g(r)) with g(x) = exp(-x²/2σ²), r = 4σ: shifted to reach zero at r.

    As Mitsuba 3: on the CPU g is the minimax polynomial q(x²/σ²); on CUDA the exponential.
    """

    def __init__(self, props):
        self.id = props.id
        self.stddev = props.get_float("stddev", 0.5, min=0.0, min_exclusive=True)
        self.radius = 4.0 * self.stddev

    def eval(self, x):
        t = dr.square(x) * (1.0 / self.stddev ** 2)    # t = 16 at the radius
        if jt.backend == "cuda":
            w = dr.exp(-0.5 * t) - math.exp(-8.0)
        else:
            w = _horner(_EXP_HALF_MINIMAX_U, t - 8.0) - float(_EXP_HALF_MINIMAX(16.0))
        return dr.select((t < 16.0) & (w > 0.0), w, 0.0)


def _horner(coeffs, u):
    """sum_i coeffs[i] u^i."""
    acc = jt.Float(coeffs[-1])
    for c in coeffs[-2::-1]:
        acc = dr.fma(acc, u, c)
    return acc

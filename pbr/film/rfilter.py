"""Reconstruction filters: the 1D kernel w(x) the film splats a sample with, as w(dx)·w(dy).

x is the offset from the sample position to a pixel centre, in pixels. A filter vanishes
beyond ``radius``, so a sample touches the pixels whose centres lie within it.

As Mitsuba's JIT variants (llvm_*, cuda_*), the film evaluates ``eval`` itself at every
offset. Mitsuba's scalar variants look w up instead in a table of 31 values w(r·i/31),
i = floor(|x|·31/r) (``eval_discretized``, MI_FILTER_RESOLUTION): a step function, which pbr
does not reproduce.

Filters with negative lobes (mitchell, catmullrom, lanczos) give some samples negative
weights; the film still develops Σ w·v / Σ w (0 where Σ w = 0), as hdrfilm does.

Parameters: box and catmullrom none; tent ``radius`` (1); gaussian ``stddev`` (0.5);
mitchell ``B`` and ``C`` (1/3 each); lanczos ``lobes`` (3): see each filter below.
"""
from __future__ import annotations

import functools
import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..ray import RAY_EPSILON
from ..registry import register


class ReconstructionFilter:
    modes = ALL_MODES
    radius: float

    def eval(self, x):
        """w(x) for a jt.Float offset x (pixels)."""
        raise NotImplementedError

    #: Whether w(x) < 0 anywhere: a pixel is then a signed weighted mean of its samples.
    has_negative_lobes: bool = False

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
_EXP_HALF_MINIMAX_COEF = (
    9.9959581500870098e-01, -4.9770252469862941e-01, 1.2222485500627139e-01,
    -1.9324062819053970e-02, 2.1367130610590213e-03, -1.6798738603433905e-04,
    9.2021452503441732e-06, -3.3294174344414632e-07, 7.1283827974206662e-09,
    -6.8211932849918315e-11,
)


@functools.cache
def exp_half_minimax():
    """q as a numpy Polynomial (numpy.polynomial is imported on first use: ~12 ms)."""
    import numpy.polynomial
    return numpy.polynomial.Polynomial(_EXP_HALF_MINIMAX_COEF)


@functools.cache
def _exp_half_minimax_u() -> tuple[list[float], float]:
    """(q's coefficients in powers of u = t - 8, q(16)). In float32 the powers of t cancel
    (terms up to ~170 for a result below 1, ~1e-5 of rounding error); those of u do not (~2e-7)."""
    import numpy.polynomial
    q = exp_half_minimax()
    return q(numpy.polynomial.Polynomial((8.0, 1.0))).coef.tolist(), float(q(16.0))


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
            coef, at_radius = _exp_half_minimax_u()
            w = _horner(coef, t - 8.0) - at_radius
        return dr.select((t < 16.0) & (w > 0.0), w, 0.0)


def _negative_somewhere(f, samples: int = 4097) -> bool:
    """Whether w(x) < 0 for some x in [0, r] (a dense float32 evaluation)."""
    x = jt.floats(np.linspace(0.0, f.radius, samples, dtype=np.float32))
    return bool(np.min(f.eval(x).numpy()) < -1e-6)     # below float32 noise (~2e-7)


def _cubic(x, coeffs):
    """Mitsuba's piecewise cubic family (Mitchell & Netravali 1988), w = q(|x|)/6 with
    q = a3 x³ + a2 x² + a0 on [0, 1) and b3 x³ + b2 x² + b1 x + b0 on [1, 2), 0 beyond."""
    a3, a2, a0, b3, b2, b1, b0 = coeffs
    x = dr.abs(x)
    x2 = dr.square(x)
    x3 = x2 * x
    q = dr.select(x < 1.0, dr.fma(a3, x3, dr.fma(a2, x2, a0)),
                  dr.fma(b3, x3, dr.fma(b2, x2, dr.fma(b1, x, b0))))
    return dr.select(x < 2.0, (1.0 / 6.0) * q, 0.0)


def cubic_coefficients(b: float, c: float) -> tuple[float, ...]:
    """(a3, a2, a0, b3, b2, b1, b0) of the (B, C) cubic in float32, rounded as Mitsuba's
    compiled C++ rounds them: its compiler contracts ``k0 + k1·B + k2·C`` into
    fma(k2, C, fma(k1, B, k0)) and ``k1·B + k2·C`` into fma(k1, B, round(k2·C)) (found by
    matching its values bit for bit over a grid of B and C; plain float32 arithmetic puts b3
    one ulp off at the default B = C = 1/3, and w by 3e-7 near |x| = 2)."""
    b, c = float(np.float32(b)), float(np.float32(c))

    def fma(x, y, z):           # x·y is exact in float64 for float32 x, y
        return float(np.float32(x * y + z))

    def rnd(x):
        return float(np.float32(x))

    return (fma(-6, c, fma(-9, b, 12)), fma(6, c, fma(12, b, -18)), fma(-2, b, 6),
            fma(-6, c, -b), fma(6, b, rnd(30 * c)), fma(-12, b, rnd(-48 * c)), fma(8, b, rnd(24 * c)))


@register("rfilter", "mitchell")
class MitchellFilter(ReconstructionFilter):
    """Mitchell-Netravali cubic of radius 2.

    ====  =====  =======  =====================================================
    Name  Type   Default  Meaning
    ====  =====  =======  =====================================================
    B     float  1/3      blur: B = 1, C = 0 is the cubic B-spline
    C     float  1/3      ringing: B = 0, C = 1/2 is the Catmull-Rom spline
    ====  =====  =======  =====================================================

    w(x) = q(|x|)/6, q(x) = (12 - 9B - 6C) x³ + (-18 + 12B + 6C) x² + (6 - 2B) for |x| < 1,
    (-B - 6C) x³ + (6B + 30C) x² + (-12B - 48C) x + (8B + 24C) for 1 <= |x| < 2, else 0.
    Every (B, C) gives ∫w = 1. pbr accepts B and C in [0, 1], the square Mitchell and
    Netravali studied (their recommendation B = C = 1/3 is the default); Mitsuba 3.9.1
    takes any value unchecked (B = 5 gives w(0) < 0, a pixel weight sum near 0 or negative).
    """

    radius = 2.0

    def __init__(self, props):
        self.id = props.id
        self.b = props.get_float("B", 1.0 / 3.0, min=0.0, max=1.0)
        self.c = props.get_float("C", 1.0 / 3.0, min=0.0, max=1.0)
        self._coeffs = cubic_coefficients(self.b, self.c)
        self.has_negative_lobes = _negative_somewhere(self)

    def eval(self, x):
        return _cubic(x, self._coeffs)


@register("rfilter", "catmullrom")
class CatmullRomFilter(ReconstructionFilter):
    """Catmull-Rom spline of radius 2: the Mitchell-Netravali cubic with B = 0, C = 1/2
    (no parameters). w(x) = (9|x|³ - 15x² + 6)/6 for |x| < 1, (-3|x|³ + 15x² - 24|x| + 12)/6
    for 1 <= |x| < 2, else 0; negative on 1 < |x| < 2.
    """

    radius = 2.0
    has_negative_lobes = True

    def __init__(self, props):
        self.id = props.id

    def eval(self, x):
        # Mitsuba writes this one as products and sums, not fused multiply-adds.
        x = dr.abs(x)
        x2 = dr.square(x)
        x3 = x2 * x
        q = dr.select(x < 1.0, 9.0 * x3 + (-15.0) * x2 + 6.0,
                      (-3.0) * x3 + 15.0 * x2 + (-24.0) * x + 12.0)
        return dr.select(x < 2.0, (1.0 / 6.0) * q, 0.0)


@register("rfilter", "lanczos")
class LanczosFilter(ReconstructionFilter):
    """Lanczos-windowed sinc.

    =====  =======  =======  ====================================================
    Name   Type     Default  Meaning
    =====  =======  =======  ====================================================
    lobes  integer  3        lobes of the sinc kept (>= 1); it is also the radius
    =====  =======  =======  ====================================================

    w(x) = sinc(x) sinc(x/a) = sin(πx) sin(πx/a) / (π²x²/a) for 0 < |x| <= a, 1 near 0
    (|x| < 2^-24), 0 beyond a = lobes. Mitsuba 3.9.1 also takes lobes <= 0 unchecked
    (radius 0: w is 1 only at the sample itself, a film of black pixels; negative: an
    overflowing border size); pbr refuses them.
    """

    def __init__(self, props):
        self.id = props.id
        self.lobes = props.get_int("lobes", 3, min=1)
        self.radius = float(self.lobes)
        self.has_negative_lobes = _negative_somewhere(self)     # all but lobes = 1

    def eval(self, x):
        x = dr.abs(x)
        x1 = dr.pi * x
        x2 = x1 / self.radius
        w = (dr.sin(x1) * dr.sin(x2)) / (x1 * x2)
        return dr.select(x < dr.epsilon(jt.Float), 1.0, dr.select(x > self.radius, 0.0, w))


class SquaredFilter(ReconstructionFilter):
    """w(x)²: a film splatting with it accumulates Σ w²·v and Σ w² for the base filter's w,
    since w(dx)²·w(dy)² = (w(dx)·w(dy))². Same radius, so the same pixels are visited."""

    def __init__(self, base: ReconstructionFilter):
        self.base = base
        self.id = None
        self.radius = base.radius

    @property
    def is_box(self) -> bool:
        return self.base.is_box

    def eval(self, x):
        return dr.square(self.base.eval(x))


def _horner(coeffs, u):
    """sum_i coeffs[i] u^i."""
    acc = jt.Float(coeffs[-1])
    for c in coeffs[-2::-1]:
        acc = dr.fma(acc, u, c)
    return acc

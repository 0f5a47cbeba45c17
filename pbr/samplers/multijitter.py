"""Correlated multi-jittered sampler: stratified in 2D and in both 1D projections."""
from __future__ import annotations


import numpy as np

from .. import jit as jt
from ..registry import register
from .base import StratifyingSampler
from .permute import permute_kensler


@register("sampler", "multijitter")
class MultijitterSampler(StratifyingSampler):
    """Correlated multi-jittered samples (Kensler 2013), as Mitsuba's ``multijitter``.

    ============  =======  =======  ==========================================================
    Parameter     Type     Default  Meaning
    ============  =======  =======  ==========================================================
    sample_count  integer  4        samples per pixel N; rounded up to m·n with n = ⌊√N⌋,
                                    m = ⌈N / n⌉ (warning when that changes it)
    seed          integer  0        seed offset, added to the render's seed
    jitter        boolean  true     a uniform position within the substratum (else its centre)
    ============  =======  =======  ==========================================================

    In 2D, sample k of a pixel takes cell s = π(k) of the m × n grid, (x, y) = (s mod m,
    s div m), and within the cell the substratum given by permutations of the row and the
    column: u = (x + (π_y(y) + ξ₁)/n)/m, v = (y + (π_x(x) + ξ₂)/m)/n. Each of the m·n columns
    of width 1/(m·n) and each of the rows gets one sample (Latin hypercube) as well as each cell.
    1D dimensions are stratified into N intervals. Permutations are seeded per pixel and
    dimension, with Mitsuba's constants.

    Differences from Mitsuba:

    - ``sample_count`` 0 is refused (Mitsuba divides by zero).
    """

    def __init__(self, props):
        self.jitter = props.get_bool("jitter", True)
        self._read_common(props)

    def round_sample_count(self, spp):
        if spp == 0:     # Mitsuba divides by ⌊√0⌋ = 0 here (and crashes)
            return 0, None
        n = int(np.sqrt(np.float32(spp)))       # Mitsuba takes √ in float32
        m = (spp + n - 1) // n
        return m * n, None if m * n == spp else f"Sample count rounded up to {m * n}"

    def _set_sample_count(self, spp, error):
        if spp == 0:
            error("sample_count must be >= 1, got 0 (Mitsuba's multijitter divides by zero)")
        super()._set_sample_count(spp, error)

    def _prepare(self):
        n = int(np.sqrt(np.float32(self.sample_count)))
        self.resolution = (self.sample_count // n, n)      # (m, n): columns, rows
        f32 = np.float32
        self._inv_count = float(f32(1) / f32(self.sample_count))
        self._inv_resolution = tuple(float(f32(1) / f32(r)) for r in self.resolution)

    def sample_1d(self, stream, dimension, active):
        seed = stream.seed + dimension
        p = permute_kensler(stream.sample, self.sample_count, seed * 0x45FBE943, active)
        return (jt.Float(p) + stream.jitter(active)) * self._inv_count

    def sample_2d(self, stream, dimension, active):
        seed = stream.seed + dimension
        (m, n), (inv_m, inv_n) = self.resolution, self._inv_resolution
        s = permute_kensler(stream.sample, self.sample_count, seed * 0x51633E2D, active)
        y = s // m
        x = s - y * m
        sx = permute_kensler(x, m, seed * 0x68BC21EB, active)
        sy = permute_kensler(y, n, seed * 0x02E5BE93, active)
        jx = stream.jitter(active)
        jy = stream.jitter(active)
        return jt.Array2f((jt.Float(x) + (jt.Float(sy) + jx) * inv_n) * inv_m,
                          (jt.Float(y) + (jt.Float(sx) + jy) * inv_m) * inv_n)

"""Low-discrepancy sampler: each pair of dimensions a scrambled, shuffled (0, 2)-sequence."""
from __future__ import annotations

from .. import jit as jt
from ..registry import register
from .base import StratifyingSampler, dimension_seed
from .permute import permute, sample_tea_32
from .qmc import radical_inverse_2, sobol_2


@register("sampler", "ldsampler")
class LowDiscrepancySampler(StratifyingSampler):
    """(0, 2)-sequence samples (Kollig, Keller 2002), as Mitsuba's ``ldsampler``.

    ============  =======  =======  ==========================================================
    Parameter     Type     Default  Meaning
    ============  =======  =======  ==========================================================
    sample_count  integer  4        samples per pixel; rounded up to a square power of two
                                    4^k ≥ 4 (warning when that changes it)
    seed          integer  0        seed offset, added to the render's seed
    ============  =======  =======  ==========================================================

    Sample k of a pixel is point i = π_d(k) of the first N points of the (0, 2)-sequence
    (Φ₂(i), Sobol₂(i)), each axis XOR-scrambled per pixel; π_d is a shuffle-network
    permutation seeded per pixel and dimension d. The N points of every 2D dimension of a pixel
    form a (0, m, 2)-net: each elementary interval [a/2^k, (a+1)/2^k) × [b/2^(m−k), (b+1)/2^(m−k))
    holds one point. 1D dimensions take Φ₂ alone. No random jitter.

    Mitsuba's numbers bit for bit, except as below.

    Differences from Mitsuba:

    - The permutation π_d is seeded with tea(pixel seed, d), not Mitsuba's pixel seed + d,
      whose permutations correlate dimensions d and d + 2 (x₀, x₂ at −0.25) and bias
      Mitsuba's renders by up to 5 % in soft shadows, with indirect light at 4096 spp (see
      base.dimension_seed); with seed + d pbr's numbers are Mitsuba's bit for bit (tested).
    - Where Mitsuba's ``sobol_2`` rounds to 1.0, pbr gives the largest float below 1
      (pbr.samplers.qmc.sobol_2).
    """

    uses_rng = False
    jitter = False

    dimension_seed = staticmethod(dimension_seed)

    def __init__(self, props):
        self._read_common(props)

    def round_sample_count(self, spp):
        r = 2
        while r * r < spp:
            r = 1 << r.bit_length()       # Mitsuba: round_to_power_of_two(r + 1)
        warning = None if r * r == spp else \
            f"Sample count should be square and power of two, rounding to {r * r}"
        return r * r, warning

    def sample_1d(self, stream, dimension, active):
        i = permute(stream.sample, self.sample_count, self.dimension_seed(stream.seed, dimension))
        scramble = sample_tea_32(stream.seed, jt.UInt32(0x48BC48EB))[0]
        return radical_inverse_2(i, scramble)

    def sample_2d(self, stream, dimension, active):
        i = permute(stream.sample, self.sample_count, self.dimension_seed(stream.seed, dimension))
        sx, sy = sample_tea_32(stream.seed, jt.UInt32(0x98BC51AB))
        return jt.Array2f(radical_inverse_2(i, sx), sobol_2(i, sy))

"""ZSobol sampler: Owen-scrambled Sobol' points indexed in Morton order over the pixels."""
from __future__ import annotations

from .. import jit as jt
from ..registry import register
from .base import PixelSampler
from .bits import (SCRAMBLES, encode_morton_2, hash_words, high, low, permute_base4_digits, scramble,
                   sobol_0, sobol_1, to_unit_float)


def round_to_power_of_two(spp: int) -> tuple[int, str | None]:
    """The least power of two ≥ spp, and a warning when that is not spp."""
    count = 1 << (spp - 1).bit_length()
    return count, None if count == spp else f"Sample count should be a power of two, rounding to {count}"


@register("sampler", "zsobol")
class ZSobolSampler(PixelSampler):
    """Sobol' samples in Morton order (Ahmed and Wonka 2020), as pbrt-v4's ``ZSobolSampler``.

    ============  =======  ========  =========================================================
    Parameter     Type     Default   Meaning
    ============  =======  ========  =========================================================
    sample_count  integer  4         samples per pixel; rounded up to a power of two (warning)
    seed          integer  0         seed of the scrambles, combined with the render's seed
    randomize     string   fastowen  scramble of the Sobol' digits: ``none``,
                                     ``permutedigits`` (random digital shift), ``fastowen``
                                     (Laine-Karras hash) or ``owen`` (nested uniform)
    ============  =======  ========  =========================================================

    The image is one sequence: sample k of pixel (x, y) has index m = Morton(x, y)·N + k
    (N = sample_count). Each draw (coordinate d) permutes the base-4 digits of m, each digit by
    one of the 24 permutations of {0..3} chosen by a hash of the digits above it, d and the
    seed (pbrt: d alone; with the seed, ``randomize`` none still varies with the seed), and
    takes the 2D Sobol' point (dimensions 0 and 1) of the permuted index, scrambled with seeds
    hashed from (d, seed); 1D draws take dimension 0. The digits of the pixel stay above those of
    the sample, so the N samples of a pixel are an aligned block of 2^k indices, a (0, k, 2)-net
    in every 2D draw; and neighbouring pixels' blocks are the quadrants of coarser blocks, whose
    union is again a net (aligned 2×2 pixel blocks a (0, k + 2, 2)-net): the error is blue
    noise across pixels. The number of base-4 digits
    covers the sample window: ⌈log₂ max(width, height)⌉ + ⌈log₄ N⌉.
    """

    def __init__(self, props):
        self.randomize = props.get_string("randomize", "fastowen", choices=SCRAMBLES)
        self._read_common(props)

    def round_sample_count(self, spp):
        return round_to_power_of_two(spp)

    def _prepare(self, error):
        self.log2_spp = self.sample_count.bit_length() - 1

    def _prepare_window(self):
        resolution = max(self.window)
        self.base4_digits = (resolution - 1).bit_length() + (self.log2_spp + 1) // 2

    def sample_index(self, x, y, sample):
        return (encode_morton_2(x, y) << self.log2_spp) | jt.UInt64(sample)

    def _permuted_index(self, stream, dimension):
        return permute_base4_digits(stream.index, self.base4_digits, self.log2_spp % 2 == 1,
                                    (jt.UInt32(dimension) * 0x55555555) ^ stream.seed)

    def sample_1d(self, stream, dimension):
        index = self._permuted_index(stream, dimension)
        h = low(hash_words(dimension, stream.seed))
        return to_unit_float(scramble(sobol_0(index), h, self.randomize))

    def sample_2d(self, stream, dimension):
        index = self._permuted_index(stream, dimension)
        h = hash_words(dimension, stream.seed)
        return jt.Array2f(to_unit_float(scramble(sobol_0(index), low(h), self.randomize)),
                          to_unit_float(scramble(sobol_1(index), high(h), self.randomize)))

    def _parameters(self):
        return f", randomize={self.randomize!r}"

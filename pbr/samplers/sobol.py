"""Sobol' sampler (padded): a scrambled 2D Sobol' point set per pixel, its order shuffled per dimension."""
from __future__ import annotations


from .. import jit as jt
from ..registry import register
from .base import PixelSampler
from .bits import SCRAMBLES, hash_words, high, low, mix_bits, scramble, sobol_0, sobol_1, to_unit_float
from .permute import permute_kensler


@register("sampler", "sobol")
class SobolSampler(PixelSampler):
    """Padded Sobol' samples, as pbrt-v4's ``PaddedSobolSampler``.

    ============  =======  ========  =========================================================
    Parameter     Type     Default   Meaning
    ============  =======  ========  =========================================================
    sample_count  integer  4         samples per pixel N (a power of two keeps the net
                                     property; others warn, as pbrt)
    seed          integer  0         seed of the scrambles, combined with the render's seed
    scramble      string   fastowen  scramble of the Sobol' digits: ``none``,
                                     ``permutedigits`` (random digital shift), ``fastowen``
                                     (Laine-Karras hash) or ``owen`` (nested uniform)
    ============  =======  ========  =========================================================

    Draw d of sample k of pixel (x, y) hashes h = hash(x, y, d, seed) and takes point
    i = π_h(k) (Kensler's permutation of 0 .. N−1) of the 2D Sobol' sequence (dimensions 0 and
    1: van der Corput and the Pascal matrix), each coordinate scrambled with its own 32 bits of
    h; 1D draws take dimension 0. The N points of a pixel form a (0, log₂ N, 2)-net in every 2D
    draw, and the per-dimension shuffles decorrelate the draws ("padding", Kollig and Keller
    2002). pbrt-v4's global ``SobolSampler`` uses Sobol' dimensions up to 1024, whose direction
    numbers are tabulated data: this sampler is the padded one.
    """

    def __init__(self, props):
        self.randomize = props.get_string("scramble", "fastowen", choices=SCRAMBLES)
        self._read_common(props)

    def round_sample_count(self, spp):
        warning = None if spp & (spp - 1) == 0 else \
            f"Sobol' sampling with a sample count ({spp}) that is not a power of two is suboptimal"
        return spp, warning

    def _shuffled(self, stream, dimension):
        h = hash_words(stream.x, stream.y, dimension, stream.seed)
        return permute_kensler(stream.sample, self.sample_count, low(h)), h

    def sample_1d(self, stream, dimension):
        index, h = self._shuffled(stream, dimension)
        return to_unit_float(scramble(sobol_0(index), high(h), self.randomize))

    def sample_2d(self, stream, dimension):
        index, h = self._shuffled(stream, dimension)
        return jt.Array2f(to_unit_float(scramble(sobol_0(index), high(h), self.randomize)),
                          to_unit_float(scramble(sobol_1(index), low(mix_bits(h)), self.randomize)))

    def _parameters(self):
        return f", scramble={self.randomize!r}"

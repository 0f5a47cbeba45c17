"""Halton sampler: the Halton sequence over the image, its digits randomly permuted per base."""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..registry import register
from .base import PixelSampler
from .bits import hash_words, low, mix_bits, permutation_element
from .qmc import ONE_MINUS_EPSILON

#: Primes, one base per coordinate (pbrt-v4's PrimeTableSize).
PRIME_COUNT = 1000
#: The pixel pattern repeats every 128 pixels (pbrt-v4's MaxHaltonResolution).
MAX_RESOLUTION = 128
RANDOMIZE = ("permutedigits", "none", "owen")


def first_primes(n: int) -> np.ndarray:
    """The first n primes (sieve of Eratosthenes)."""
    limit = 16
    while True:
        sieve = np.ones(limit, dtype=bool)
        sieve[:2] = False
        for p in range(2, int(limit ** 0.5) + 1):
            if sieve[p]:
                sieve[p * p::p] = False
        primes = np.flatnonzero(sieve)
        if len(primes) >= n:
            return primes[:n].astype(np.uint32)
        limit *= 2


def inverse_radical_inverse(digits, base: int, n_digits: int):
    """The integer whose ``n_digits`` base-``base`` digits are those of ``digits`` reversed."""
    index = jt.UInt64(0)
    digits = jt.UInt64(digits)
    for _ in range(n_digits):
        index = index * base + digits % base
        digits = digits // base
    return index


@register("sampler", "halton")
class HaltonSampler(PixelSampler):
    """Halton samples over the image, as pbrt-v4's ``HaltonSampler``.

    ============  =======  =============  =====================================================
    Parameter     Type     Default        Meaning
    ============  =======  =============  =====================================================
    sample_count  integer  4              samples per pixel (any count)
    seed          integer  0              seed of the digit permutations, combined with the
                                          render's seed
    randomize     string   permutedigits  ``permutedigits`` (a random permutation of each digit
                                          of each base), ``none`` or ``owen`` (each digit
                                          permuted by a hash of the digits before it)
    ============  =======  =============  =====================================================

    Coordinate j of the sequence is the radical inverse Φ_b(i) in the j-th prime base b. The
    first two cover the image: with 2^e₀ ≥ min(width, 128) and 3^e₁ ≥ min(height, 128), the
    indices i ≡ the index of pixel (x mod 2^e₀, y mod 3^e₁) modulo 2^e₀·3^e₁ (Chinese remainder
    theorem) are those whose (Φ₂(i)·2^e₀, Φ₃(i)·3^e₁) falls in that pixel; sample k of the pixel
    is the k-th of them, and coordinates 0, 1 (the first next_2d: the position in the pixel) are
    Φ₂(i >> e₀), Φ₃(i div 3^e₁), unscrambled. Coordinates j ≥ 2 are scrambled radical inverses:
    digit l of base b maps through Kensler's permutation of 0 .. b−1 seeded by hash(b, l, seed),
    for the digits that reach float precision ((b − 1)·b^−l ≥ 2^−24), computed in the kernel.
    The first 1000 primes are computed, not tabled; after the 1000th prime
    the bases start again at 5 (coordinate 2). With ``randomize`` none the seed has no effect,
    and the positions in the pixel never depend on it (as pbrt's).
    """

    def __init__(self, props):
        self.randomize = props.get_string("randomize", "permutedigits", choices=RANDOMIZE)
        self._primes = jt.uints(first_primes(PRIME_COUNT))
        self._read_common(props)

    def _prepare_window(self):
        self.scales, self.exponents = [], []
        for base, size in zip((2, 3), self.window):
            scale, exponent = 1, 0
            while scale < min(size, MAX_RESOLUTION):
                scale, exponent = scale * base, exponent + 1
            self.scales.append(scale)
            self.exponents.append(exponent)
        s0, s1 = self.scales
        # the multiplicative inverses of s1 mod s0 and of s0 mod s1 (coprime)
        self.inverses = (pow(s1, -1, s0) if s0 > 1 else 0, pow(s0, -1, s1) if s1 > 1 else 0)

    def sample_index(self, x, y, sample):
        (s0, s1), (e0, e1) = self.scales, self.exponents
        stride = s0 * s1
        index = jt.UInt64(0)
        if stride > 1:
            offset_x = inverse_radical_inverse(jt.UInt32(x) % MAX_RESOLUTION, 2, e0)
            offset_y = inverse_radical_inverse(jt.UInt32(y) % MAX_RESOLUTION, 3, e1)
            index = (offset_x * (s1 * self.inverses[0]) + offset_y * (s0 * self.inverses[1])) % stride
        return index + jt.UInt64(sample) * stride

    def _coordinate(self, stream, dimension):
        """Coordinate ``dimension`` (jt.UInt32) of the lanes' samples."""
        d = jt.UInt32(dimension)
        d = dr.select(d < PRIME_COUNT, d, 2 + (d - 2) % (PRIME_COUNT - 2))
        base = dr.gather(jt.UInt32, self._primes, d)
        base = dr.select(base >= 2, base, 2)    # a gather in a masked lane gives 0: no division by 0
        index = dr.select(d == 0, stream.index >> self.exponents[0],
                          dr.select(d == 1, stream.index // self.scales[1], stream.index))
        return radical_inverse(index, base, d >= 2, self.randomize, stream.seed, d)

    def sample_1d(self, stream, dimension):
        return self._coordinate(stream, dimension)

    def sample_2d(self, stream, dimension):
        return jt.Array2f(self._coordinate(stream, dimension), self._coordinate(stream, dimension + 1))

    def _parameters(self):
        return f", randomize={self.randomize!r}"


def radical_inverse(index, base, scrambled, mode: str, seed, dimension):
    """Φ_b(i) (jt.UInt64 i, jt.UInt32 b) as a float32, its digits permuted where ``scrambled``
    (mode ``permutedigits``: digit l by π_{hash(b, l, seed)}; ``owen``: by π_{hash(digits
    before it, d, seed)}; ``none``: not at all). Unscrambled, the digits end with i's; scrambled,
    all digits that reach float precision are permuted (leading zeros of i too)."""
    index, base = jt.UInt64(index), jt.UInt32(base)
    n = max(dr.width(index), dr.width(base))
    scrambled = jt.Bool(scrambled) & (mode != "none") | dr.zeros(jt.Bool, n)
    base64 = jt.UInt64(base)
    inv_base = 1.0 / jt.Float(base)
    limit = jt.UInt64(0xFFFFFFFFFFFFFFFF) // base64 - base64
    owen_seed = low(hash_words(dimension, seed))

    def more(a, reversed_digits, inv_m, digit_index):
        digits_left = dr.select(scrambled, 1.0 - jt.Float(base - 1) * inv_m < 1.0, a != 0)
        return digits_left & (reversed_digits < limit)

    def body(a, reversed_digits, inv_m, digit_index):
        nxt = a // base64
        digit = low(a - nxt * base64)
        if mode == "owen":
            digit_seed = low(mix_bits(jt.UInt64(owen_seed) ^ reversed_digits))
        else:
            digit_seed = low(hash_words(base, digit_index, seed))
        if mode != "none":
            digit = dr.select(scrambled, permutation_element(digit, base, digit_seed), digit)
        return nxt, reversed_digits * base64 + jt.UInt64(digit), inv_m * inv_base, digit_index + 1

    state = (index + dr.zeros(jt.UInt64, n), dr.zeros(jt.UInt64, n), dr.full(jt.Float, 1.0, n),
             dr.zeros(jt.UInt32, n))
    _, reversed_digits, inv_m, _ = dr.while_loop(state, more, body, label="radical_inverse")
    x = jt.Float(reversed_digits) * inv_m
    return dr.select(x < 1.0, x, ONE_MINUS_EPSILON)

"""Bit manipulation for the quasi-Monte Carlo samplers (pbrt-v4's util/hash.h, math.h and
lowdiscrepancy.h): hashing, Morton codes, Sobol' dimensions 0 and 1, Owen scrambling and
permutations of any size.

Integers are jt.UInt32 / jt.UInt64 arrays and wrap modulo 2^32 / 2^64; the same functions
take Python ints where noted (table construction, tests).
"""
from __future__ import annotations

from itertools import permutations

import drjit as dr

from .. import jit as jt
from .permute import _kensler_hash
from .qmc import ONE_MINUS_EPSILON, reverse_bits

_M64 = (1 << 64) - 1
_M32 = (1 << 32) - 1

#: The start of the hash chain of :func:`hash_words` (2^64 / φ).
HASH_START = 0x9E3779B97F4A7C15


def mix_bits(v):
    """pbrt-v4's MixBits (Stafford's Mix 13 finaliser): a bijection of 64-bit integers,
    v ^= v >> 31; v *= 0x7fb5d329728ea185; v ^= v >> 27; v *= 0x81dadef4bc2dd44d; v ^= v >> 33.
    For jt.UInt64 arrays and Python ints."""
    if isinstance(v, int):
        v ^= v >> 31
        v = (v * 0x7FB5D329728EA185) & _M64
        v ^= v >> 27
        v = (v * 0x81DADEF4BC2DD44D) & _M64
        return v ^ (v >> 33)
    v = jt.UInt64(v)
    v ^= v >> 31
    v *= 0x7FB5D329728EA185
    v ^= v >> 27
    v *= 0x81DADEF4BC2DD44D
    return v ^ (v >> 33)


def hash_words(*words):
    """A 64-bit hash of 32-bit words w₁ … w_k: h₀ = HASH_START, h_i = mix_bits(h_{i−1} ⊕ w_i),
    a bijection of h for each word (pbrt-v4 hashes the words' bytes with MurmurHash64A)."""
    h = jt.UInt64(HASH_START)
    for w in words:
        h = mix_bits(h ^ jt.UInt64(w))
    return h


def low(v):
    """The low 32 bits of jt.UInt64 ``v``."""
    return jt.UInt32(v & _M32)


def high(v):
    """The high 32 bits of jt.UInt64 ``v``."""
    return jt.UInt32(v >> 32)


def left_shift_2(x):
    """The bits of the low 32 bits of x spread to the even bit positions of a 64-bit integer."""
    x = jt.UInt64(x) & _M32
    x = (x ^ (x << 16)) & 0x0000FFFF0000FFFF
    x = (x ^ (x << 8)) & 0x00FF00FF00FF00FF
    x = (x ^ (x << 4)) & 0x0F0F0F0F0F0F0F0F
    x = (x ^ (x << 2)) & 0x3333333333333333
    return (x ^ (x << 1)) & 0x5555555555555555


def encode_morton_2(x, y):
    """The Morton (Z-order) code of (x, y): bit i of x at bit 2i, bit i of y at bit 2i + 1."""
    return (left_shift_2(y) << 1) | left_shift_2(x)


def sobol_0(index):
    """Sobol' dimension 0 (van der Corput) as 32 fraction bits: the bits of i mirrored.
    Index bits 32 and up fall below 2^-32."""
    return reverse_bits(low(index) if isinstance(index, jt.UInt64) else jt.UInt32(index))


def _pascal(index):
    """Σ_k b_k v_k for the 32 bits b_k of jt.UInt32 i, v₀ = 2^31, v_{k+1} = v_k ⊕ (v_k >> 1): bit
    31 − r of v_k is C(k, r) mod 2 (Pascal's triangle)."""
    index = jt.UInt32(index)
    n = dr.width(index)

    def body(v, s, index):
        s = dr.select((index & 1) == 1, s ^ v, s)
        return v ^ (v >> 1), s, index >> 1

    _, s, _ = dr.while_loop((dr.full(jt.UInt32, 1 << 31, n), dr.zeros(jt.UInt32, n), index),
                            lambda v, s, index: index != 0, body, label="sobol_1")
    return s


def sobol_1(index):
    """Sobol' dimension 1 as 32 fraction bits: the upper-triangular Pascal matrix mod 2 times
    the bits of i. For a 64-bit index, column 32 + k equals column k in the top 32 rows (Lucas:
    C(32 + k, r) ≡ C(k, r) mod 2 for r < 32), so the two halves are multiplied alike."""
    if isinstance(index, jt.UInt64):
        return _pascal(low(index)) ^ _pascal(high(index))
    return _pascal(index)


def to_unit_float(bits):
    """32 fraction bits as a float32 in [0, 1): bits · 2^-32, rounded, at most 1 − 2^-24."""
    x = jt.Float(jt.UInt32(bits)) * (2.0 ** -32)
    return dr.select(x < 1.0, x, ONE_MINUS_EPSILON)     # dr.minimum: LLVM cannot select fminimum


# -- randomisation of 32 fraction bits (pbrt-v4's scramblers) ------------------------------------

def owen_scramble(v, seed):
    """Owen's nested uniform scramble: digit b (b = 0 the most significant) is flipped by a hash of
    the digits above it and the seed, bit b of mix_bits((v & top_b) ⊕ seed) (digit 0: seed & 1)."""
    v, seed = jt.UInt32(v), jt.UInt32(seed)
    n = max(dr.width(v), dr.width(seed))
    v = dr.select((seed & 1) == 1, v ^ (1 << 31), v) + dr.zeros(jt.UInt32, n)

    def body(b, v):
        mask = jt.UInt32(_M32) << (32 - b)
        flip = (low(mix_bits(jt.UInt64((v & mask) ^ seed))) & (jt.UInt32(1) << b)) != 0
        return b + 1, dr.select(flip, v ^ (jt.UInt32(1 << 31) >> b), v)

    _, v = dr.while_loop((dr.full(jt.UInt32, 1, n), v), lambda b, v: b < 32, body, label="owen_scramble")
    return v


def fast_owen_scramble(v, seed):
    """Laine and Karras' hash-based Owen scramble (with Vegdahl's constants, as pbrt-v4's
    FastOwenScrambler): on the reversed bits, a hash in which each bit depends only on the
    bits below it, so each digit is flipped by a function of the digits above it."""
    seed = jt.UInt32(seed)
    v = reverse_bits(jt.UInt32(v))
    v ^= v * 0x3D20ADEA
    v += seed
    v *= (seed >> 16) | 1
    v ^= v * 0x05526C56
    v ^= v * 0x53A22864
    return reverse_bits(v)


SCRAMBLES = ("none", "permutedigits", "fastowen", "owen")


def scramble(v, seed, kind: str):
    """Randomise 32 fraction bits ``v`` with ``kind`` (one of SCRAMBLES): none; a random
    digital shift v ⊕ seed (pbrt's BinaryPermuteScrambler); fast or full Owen scrambling."""
    if kind == "none":
        return jt.UInt32(v)
    if kind == "permutedigits":
        return jt.UInt32(v) ^ jt.UInt32(seed)
    if kind == "fastowen":
        return fast_owen_scramble(v, seed)
    if kind == "owen":
        return owen_scramble(v, seed)
    raise ValueError(f"unknown scramble {kind!r}: expected one of {', '.join(SCRAMBLES)}")


# -- permutations of any size -----------------------------------------------------------------------

def _next_pow2_mask(n):
    """2^⌈log₂ n⌉ − 1 for jt.UInt32 n ≥ 1."""
    w = n - 1
    for s in (1, 2, 4, 8, 16):
        w |= w >> s
    return w


def permutation_element(index, count, seed):
    """Element ``index`` of a pseudorandom permutation of 0 .. count − 1 (pbrt-v4's
    PermutationElement, Kensler 2013), for a per-lane ``count`` (jt.UInt32): Kensler's hash on
    the bits of the next power of two, repeated until below ``count`` (cycle walking), then
    shifted by the seed modulo the count. Equals permute.permute_kensler for a fixed count."""
    index, count, seed = jt.UInt32(index), jt.UInt32(count), jt.UInt32(seed)
    n = max(dr.width(index), dr.width(count), dr.width(seed))
    # padding lanes of a kernel's last packet (and masked gathers) read 0: never divide by it
    count = dr.select(count > 0, count, 1)
    w = _next_pow2_mask(count)
    first = _kensler_hash(index + dr.zeros(jt.UInt32, n), seed, w)

    def body(i):
        return (_kensler_hash(i, seed, w),)

    (i,) = dr.while_loop((first,), lambda i: i >= count, body, label="permutation_element")
    return (i + seed) % count


# -- hashed permutations of base-4 digits (Ahmed and Wonka 2020; pbrt-v4's ZSobol, BlueNoiseSample) -

def _perm4_codes() -> tuple[int, int, int]:
    """The 24 permutations of (0, 1, 2, 3) in lexicographic order, permutation p packed as
    8 bits (its image of digit d at bits 2d, 2d + 1) into bits 8(p mod 8) of word p div 8."""
    words = [0, 0, 0]
    for p, perm in enumerate(permutations(range(4))):
        code = sum(v << (2 * d) for d, v in enumerate(perm))
        words[p // 8] |= code << (8 * (p % 8))
    return tuple(words)


_PERM4 = _perm4_codes()


def permute_digit_4(p, digit):
    """Digit ``digit`` (0..3) under permutation ``p`` (0..23) of the 24 (jt.UInt32 each)."""
    word = dr.select(p < 8, jt.UInt64(_PERM4[0]), dr.select(p < 16, jt.UInt64(_PERM4[1]), jt.UInt64(_PERM4[2])))
    code = low(word >> jt.UInt64(8 * (p % 8)))
    return (code >> (2 * digit)) & 3


def permute_base4_digits(code, n_digits: int, odd_bit: bool, salt):
    """``code`` (jt.UInt64) with each base-4 digit permuted by one of the 24 permutations of
    {0, 1, 2, 3}, chosen by hashing the digits above it and ``salt`` (jt.UInt32):
    p = (mix_bits(higher digits ⊕ salt) >> 24) mod 24. Digits are taken from the top: a
    digit's permutation depends only on the (unpermuted) digits above it, so codes that share
    their high digits keep sharing them and the map is a bijection. With ``odd_bit`` the
    lowest digit is a single bit, flipped by a hash of the bits above it."""
    code, salt = jt.UInt64(code), jt.UInt64(jt.UInt32(salt))
    out = dr.zeros(jt.UInt64, max(dr.width(code), dr.width(salt)))
    shift_0 = 1 if odd_bit else 0
    for i in reversed(range(1 if odd_bit else 0, n_digits)):
        shift = 2 * i - shift_0
        digit = low(code >> shift) & 3
        p = low((mix_bits((code >> (shift + 2)) ^ salt) >> 24) % 24)
        out |= jt.UInt64(permute_digit_4(p, digit)) << shift
    if odd_bit:
        out |= (code & 1) ^ (mix_bits((code >> 1) ^ salt) & 1)
    return out


def blue_noise(x, y, salt):
    """A value in [0, 1) per pixel whose values over pixels are blue noise (pbrt-v4's
    BlueNoiseSample): the Morton code of (x mod 256, y mod 256), its 8 base-4 digits permuted by
    :func:`permute_base4_digits`, mirrored into a fraction."""
    code = encode_morton_2(jt.UInt32(x) & 255, jt.UInt32(y) & 255)
    index = low(permute_base4_digits(code, 8, False, salt))
    return jt.Float(reverse_bits(index)) * (2.0 ** -32)

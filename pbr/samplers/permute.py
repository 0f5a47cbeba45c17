"""Hashes and pseudorandom permutations of sample indices (Mitsuba's core/random.h).

All arithmetic is on 32-bit unsigned integers and wraps modulo 2^32, as in Mitsuba; the
functions take jt.UInt32 arrays (or Python ints where noted) and give the same bits.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt


def sample_tea_32(v0, v1, rounds: int = 4):
    """The Tiny Encryption Algorithm (Wheeler, Needham 1994) on (v0, v1): -> (v0', v1').

    Each round adds a multiple of δ = 0x9e3779b9 and mixes each half into the other:
    v0 += ((v1 << 4) + k0) ^ (v1 + sum) ^ ((v1 >> 5) + k1), likewise v1 from v0 with k2, k3.
    Used as a hash of two 32-bit integers.
    """
    v0, v1 = jt.UInt32(v0), jt.UInt32(v1)
    s = 0
    for _ in range(rounds):
        s = (s + 0x9E3779B9) & 0xFFFFFFFF
        v0 += ((v1 << 4) + 0xA341316C) ^ (v1 + s) ^ ((v1 >> 5) + 0xC8013EA4)
        v1 += ((v0 << 4) + 0xAD90777D) ^ (v0 + s) ^ ((v0 >> 5) + 0x7E95761E)
    return v0, v1


def permute(index, size: int, seed, rounds: int = 2):
    """The element at ``index`` of a pseudorandom permutation of 0 .. size-1, size = 2^n.

    A shuffle network (Kollig, Keller 2002): at level l = 0 .. n-1 the pair of indices that
    differ in bit 2^l is swapped where a hash of (index | 2^l, seed) has that bit set; both
    members of a pair hash the same value, so every level is a bijection.
    """
    n = size.bit_length() - 1
    if size < 1 or 1 << n != size:
        raise ValueError(f"permute: size must be a power of 2, got {size}")
    index = jt.UInt32(index)
    for level in range(n):
        bit = 1 << level
        r = sample_tea_32(index | bit, seed, rounds)[0]
        index = dr.select((r & bit) == bit, index ^ bit, index)
    return index


def _kensler_hash(index, seed, w: int):
    """Kensler's (2013) invertible hash of index on the bits of mask w (w = 2^k − 1)."""
    t = index ^ seed
    t *= 0xE170893D
    t ^= seed >> 16
    t ^= (t & w) >> 4
    t ^= seed >> 8
    t *= 0x0929EB3F
    t ^= seed >> 23
    t ^= (t & w) >> 1
    t *= 1 | seed >> 27
    t *= 0x6935FA69
    t ^= (t & w) >> 11
    t *= 0x74DCB303
    t ^= (t & w) >> 2
    t *= 0x9E501CC3
    t ^= (t & w) >> 2
    t *= 0xC860A3DF
    t &= w
    t ^= t >> 5
    return t


def permute_kensler(index, sample_count: int, seed, active=True):
    """The element at ``index`` of a pseudorandom permutation of 0 .. sample_count-1, any count.

    Kensler, "Correlated multi-jittered sampling" (Pixar 2013): a bijection of 0 .. w (w + 1
    the next power of two) is applied until the index falls below sample_count ("cycle
    walking" stays a bijection of the smaller set), then shifted by the seed modulo the count.
    Lanes outside ``active`` are only shifted, as in Mitsuba.
    """
    index, seed = jt.UInt32(index), jt.UInt32(seed)
    n = max(dr.width(index), dr.width(seed))
    if sample_count == 1:
        return dr.zeros(jt.UInt32, n)
    w = (1 << (sample_count - 1).bit_length()) - 1
    index = index + dr.zeros(jt.UInt32, n)      # loop state at the full width

    def body(active, index):
        index = dr.select(active, _kensler_hash(index, seed, w), index)
        return active & (index >= sample_count), index

    active = jt.Bool(active) | dr.zeros(jt.Bool, n)
    _, index = dr.while_loop((active, index), lambda active, index: active, body, label="permute_kensler")
    return (index + seed) % sample_count

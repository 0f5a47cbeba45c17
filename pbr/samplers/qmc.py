"""Base-2 radical inverses: the van der Corput and Sobol' components of a (0, 2)-sequence
(Mitsuba's core/qmc.h, single precision).

Both take an index i < 2^32 and a 32-bit scramble s; the scramble is XORed into the binary
digits (a random digital shift, which keeps every elementary interval's point count).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt


def reverse_bits(i):
    """The 32 bits of jt.UInt32 ``i`` in reverse order."""
    i = (i << 16) | (i >> 16)
    i = ((i & 0x00FF00FF) << 8) | ((i & 0xFF00FF00) >> 8)
    i = ((i & 0x0F0F0F0F) << 4) | ((i & 0xF0F0F0F0) >> 4)
    i = ((i & 0x33333333) << 2) | ((i & 0xCCCCCCCC) >> 2)
    return ((i & 0x55555555) << 1) | ((i & 0xAAAAAAAA) >> 1)


def radical_inverse_2(index, scramble=0):
    """Φ₂(i) ⊕ s = 0.b₀b₁b₂… (the digits of i mirrored about the binary point, XOR s), in
    [0, 1): the top 23 bits become the mantissa of a float in [1, 2), minus 1."""
    bits = reverse_bits(jt.UInt32(index)) ^ jt.UInt32(scramble)
    return dr.reinterpret_array(jt.Float, (bits >> 9) | 0x3F800000) - 1.0


def sobol_2(index, scramble=0):
    """The second Sobol' component ⊕ s: Σ_k b_k v_k with generator v₀ = 2^31, v_{k+1} = v_k ⊕ (v_k >> 1)
    (Pascal's triangle mod 2), as a fraction of 2^32.

    Mitsuba converts the 32-bit integer to float32 by rounding to nearest, which gives 1.0 for
    integers within 2^7 of 2^32; those round down here to the largest float below 1 (else the
    values are Mitsuba's bit for bit).
    """
    index, s = jt.UInt32(index), jt.UInt32(scramble)
    n = max(dr.width(index), dr.width(s))
    index, s = index + dr.zeros(jt.UInt32, n), s + dr.zeros(jt.UInt32, n)

    def body(v, s, index):
        s = dr.select((index & 1) == 1, s ^ v, s)
        return v ^ (v >> 1), s, index >> 1

    _, s, _ = dr.while_loop((dr.full(jt.UInt32, 1 << 31, n), s, index),
                            lambda v, s, index: index != 0, body, label="sobol_2")
    x = jt.Float(s) / float(1 << 32)
    return dr.select(x < 1.0, x, ONE_MINUS_EPSILON)


#: The largest float32 below 1.
ONE_MINUS_EPSILON = float.fromhex("0x1.fffffep-1")

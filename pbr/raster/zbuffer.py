"""The z-buffer: one 64-bit key per sample, depth test and write in one atomic minimum.

A fragment's key packs its depth z_ndc ∈ [0, 1] above its triangle index:

    key = bits(z_ndc) · 2³² + triangle     (forward depth: smaller is nearer)
    key = (~bits(z_ndc)) · 2³² + triangle  (reversed depth: larger is nearer),

where bits() is the IEEE-754 pattern, monotonic for non-negative floats, so that the
nearest fragment has the smallest key and equal depths are broken by the smaller
triangle index. ``scatter_reduce(Min)`` then performs the depth test and the write of
depth and id together, in any order of the fragments (the result is deterministic).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt

EMPTY = 0xFFFFFFFFFFFFFFFF
NO_TRIANGLE = 0xFFFFFFFF


def pack(z_ndc, triangle, reversed_depth: bool):
    zbits = dr.reinterpret_array(jt.UInt32, dr.maximum(z_ndc, 0.0))
    return (jt.UInt64(~zbits if reversed_depth else zbits) << 32) | jt.UInt64(triangle)


@dataclass
class ZBuffer:
    width: int
    height: int
    samples: int
    reversed_depth: bool = True
    keys: object = None    # jt.UInt64, (pixel row-major, sample) order

    def __post_init__(self):
        if self.keys is None:
            self.keys = dr.full(jt.UInt64, EMPTY, self.width * self.height * self.samples)

    def test_and_write(self, z_ndc, triangle, sample_index, active):
        """Keep, per sample, the nearest fragment with its triangle."""
        dr.scatter_reduce(dr.ReduceOp.Min, self.keys, pack(z_ndc, triangle, self.reversed_depth), sample_index, active)

    def triangle(self):
        """Per sample: the visible raster triangle, NO_TRIANGLE where nothing was drawn."""
        return jt.UInt32(self.keys & 0xFFFFFFFF)

    def z_ndc(self):
        """Per sample: the depth of the visible fragment (undefined where empty)."""
        zbits = jt.UInt32(self.keys >> 32)
        if self.reversed_depth:
            zbits = ~zbits
        return dr.reinterpret_array(jt.Float, zbits)

    def covered(self):
        return self.keys != EMPTY

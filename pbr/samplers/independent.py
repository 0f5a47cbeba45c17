"""Independent sampler: uniform random numbers from one PCG32 stream per lane and pass.

============ ======= ======= ===============================================================
Parameter    Type    Default Meaning
============ ======= ======= ===============================================================
sample_count integer 4       samples per pixel, >= 1 (a render's spp overrides it)
seed         integer 0       seed of the random streams, in [0, 2^32 - 1]
============ ======= ======= ===============================================================
"""
from __future__ import annotations

import copy

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import opaque_u32

_MASK64 = (1 << 64) - 1


def mix64(z):
    """SplitMix64's finaliser (Steele, Lea, Flood 2014): a bijection of 64-bit integers that
    scatters nearby inputs across the whole range. For Python ints and jt.UInt64 arrays."""
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


@register("sampler", "independent")
class IndependentSampler:
    """``sample_count`` samples per pixel; ``seed`` selects the random sequence."""
    modes = ALL_MODES

    spp_free = True    # a sample's numbers do not depend on sample_count: renders may stop at any spp

    def __init__(self, props):
        self.id = props.id
        self.sample_count = props.get_int("sample_count", 4, min=1)
        self.seed = props.get_int("seed", 0, min=0, max=2 ** 32 - 1)

    def with_sample_count(self, spp: int) -> "IndependentSampler":
        """This sampler for a render of ``spp`` samples per pixel (any count will do)."""
        if spp == self.sample_count:
            return self
        other = copy.copy(self)
        other.sample_count = int(spp)
        return other

    @staticmethod
    def rng(n_lanes: int, seed: int, pass_index: int, lanes=None, *, pixel=None, sample=None,
            resolution=None):
        """A jt.PCG32 of ``n_lanes`` generators for render pass ``pass_index``.

        ``lanes``: the lanes' ids i (jt.UInt64), default 0 .. n_lanes - 1. The renderer passes
        each sample's global id with pass 0, so a sample's numbers do not depend on how the
        render is cut into passes. ``pixel``, ``sample`` and ``resolution`` (the stratifying and
        pixel samplers') are unused.

        Lane i uses stream (increment) i, so lanes never share a sequence. It starts at state
        mix64(mix64(seed·2^32 + pass) + i): for a given lane a bijection of (seed, pass), so
        passes and seeds never start a lane at the same point of its sequence, and hashed per
        lane, so the offset between two passes' states differs from lane to lane (a common
        offset correlates the outputs).
        """
        for name, value in (("seed", seed), ("pass_index", pass_index)):
            if isinstance(value, int) and not 0 <= value < 2 ** 32:
                raise ValueError(f"{name} must be in [0, 2^32), got {value}")
        if not 0 < n_lanes <= 2 ** 32:
            raise ValueError(f"n_lanes must be in [1, 2^32], got {n_lanes}")
        lane = dr.arange(jt.UInt64, n_lanes) if lanes is None else jt.UInt64(lanes)
        # opaque: a kernel parameter, not a literal, so that a new seed or pass reuses the kernel
        # (and a frozen pass replays: the renderer gives the seed as a jt.UInt32 input)
        start = mix64((jt.UInt64(opaque_u32(seed)) << 32) | pass_index)
        rng = jt.PCG32(n_lanes)
        rng.seed(initstate=mix64(start + lane), initseq=lane)
        return rng

    def __repr__(self):
        return f"IndependentSampler(sample_count={self.sample_count}, seed={self.seed})"

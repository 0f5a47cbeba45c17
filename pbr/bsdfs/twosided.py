"""Two-sided adapter: the back side sees a mirrored copy of the front (or a second) BSDF.

========= ==== ========== ==================================================================
Parameter Type Default    Meaning
========= ==== ========== ==================================================================
(bsdfs)   bsdf (required) one nested BSDF (both sides) or two (front, back); not a twosided
========= ==== ========== ==================================================================
"""
from __future__ import annotations

from dataclasses import replace

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample


def _flip_z(v):
    return jt.Array3f(v.x, v.y, -v.z)


@register("bsdf", "twosided")
class TwoSided(BSDF):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        children = props.get_objects("bsdf")
        if len(children) not in (1, 2):
            props.error(f"twosided needs one or two nested BSDFs, got {len(children)}")
        self.front = children[0]
        self.back = children[-1]
        for b in children:
            if isinstance(b, TwoSided):
                props.error("a twosided BSDF cannot nest another twosided BSDF")
        front_flags = self.front.flags & ~int(BSDFFlags.BackSide)
        self.flags = front_flags | self.back.flags | int(BSDFFlags.FrontSide | BSDFFlags.BackSide)

    @staticmethod
    def _with_wi(si, wi):
        return replace(si, wi=wi)

    def sample(self, ctx, si, sample1, sample2, active=True):
        front = si.wi.z > 0
        back = ~front
        si_b = self._with_wi(si, _flip_z(si.wi))
        bs_f, w_f = self.front.sample(ctx, si, sample1, sample2, active & front)
        bs_b, w_b = self.back.sample(ctx, si_b, sample1, sample2, active & back)
        bs_b.wo = _flip_z(bs_b.wo)
        bs = _select_sample(front, bs_f, bs_b)
        return bs, dr.select(front, w_f, w_b)

    def eval(self, ctx, si, wo, active=True):
        front = si.wi.z > 0
        f = self.front.eval(ctx, si, wo, active & front)
        b = self.back.eval(ctx, self._with_wi(si, _flip_z(si.wi)), _flip_z(wo), active & ~front)
        return dr.select(front, f, b)

    def pdf(self, ctx, si, wo, active=True):
        front = si.wi.z > 0
        f = self.front.pdf(ctx, si, wo, active & front)
        b = self.back.pdf(ctx, self._with_wi(si, _flip_z(si.wi)), _flip_z(wo), active & ~front)
        return dr.select(front, f, b)

    def albedo(self, si, active=True):
        front = si.wi.z > 0
        return dr.select(front, self.front.albedo(si, active),
                         self.back.albedo(self._with_wi(si, _flip_z(si.wi)), active))


def _select_sample(mask, a, b):
    return BSDFSample(dr.select(mask, a.wo, b.wo), dr.select(mask, a.pdf, b.pdf),
                      dr.select(mask, a.eta, b.eta), dr.select(mask, a.sampled_type, b.sampled_type),
                      dr.select(mask, a.sampled_component, b.sampled_component))

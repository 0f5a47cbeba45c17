"""The null BSDF (Mitsuba's `null`): light passes straight through, unchanged.

Parameters: none.

Its one lobe is a Null delta: sampling returns wo = −wi with probability 1 and weight 1;
eval and pdf are 0 (no direction but −wi carries energy). A shape with it is invisible
except to shadow rays (the path integrator, like Mitsuba's, does not trace through it
for next-event estimation).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample, has_flag

NULL_FLAGS = int(BSDFFlags.Null | BSDFFlags.FrontSide | BSDFFlags.BackSide)


def null_sample(si, active) -> BSDFSample:
    """The pass-through sample wo = −wi (pdf 1 where active, 0 elsewhere)."""
    n = dr.width(si.wi)
    return BSDFSample(wo=-si.wi, pdf=dr.select(active, 1.0, dr.zeros(jt.Float, n)),
                      eta=dr.full(jt.Float, 1.0, n),
                      sampled_type=dr.full(jt.UInt32, int(BSDFFlags.Null), n),
                      sampled_component=dr.zeros(jt.UInt32, n))


@register("bsdf", "null")
class Null(BSDF):
    flags = NULL_FLAGS
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode

    def sample(self, ctx, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & has_flag(ctx.type_mask, BSDFFlags.Null)
        return null_sample(si, active), dr.select(active, self.mode.Spectrum(1.0), 0.0)

    def eval(self, ctx, si, wo, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(wo))

    def pdf(self, ctx, si, wo, active=True):
        return dr.zeros(jt.Float, dr.width(wo))

    def eval_null_transmission(self, si, active=True):
        return dr.full(self.mode.Spectrum, 1.0, dr.width(si.p))

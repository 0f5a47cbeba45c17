"""Opacity mask (Mitsuba's `mask`): a nested BSDF covering a fraction α of the surface.

========= ======= ========== ===============================================================
Parameter Type    Default    Meaning
========= ======= ========== ===============================================================
opacity   texture 0.5        opacity α, in [0, 1] (clipped there per lookup)
(bsdf)    bsdf    (required) exactly one nested BSDF
========= ======= ========== ===============================================================

With α = clip(opacity(si), 0, 1), the surface scatters as the nested BSDF scaled by α
and lets the rest pass straight through:

    f = α f_nested,   plus a Null lobe (wo = −wi) of probability 1 − α.

Sampling picks the nested BSDF with probability α (reusing sample1 as sample1/α), so
the weights are those of the nested BSDF (and 1 for pass-through); pdfs of the nested
lobes are scaled by α. A context without the Null lobe samples the nested BSDF only.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags, has_flag
from .null import NULL_FLAGS, null_sample


@register("bsdf", "mask")
class Mask(BSDF):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.opacity = props.get_texture("opacity", 0.5)
        if self.opacity.is_constant and ((self.opacity.value < 0) | (self.opacity.value > 1)).any():
            props.error(f"opacity {self.opacity.value.tolist()} must lie in [0, 1]")
        children = props.get_objects("bsdf")
        if len(children) != 1:
            props.error(f"mask needs exactly one nested BSDF, got {len(children)}")
        self.nested = children[0]
        self.flags = self.nested.flags | NULL_FLAGS

    def eval_opacity(self, si, active):
        return dr.clip(self.opacity.eval_1(si, active), 0.0, 1.0)

    def sample(self, ctx, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        if has_flag(ctx.type_mask, BSDFFlags.Null):
            opacity = self.eval_opacity(si, active)
        else:
            opacity = dr.full(jt.Float, 1.0, n)
        nested = active & (sample1 < opacity)
        bs, weight = self.nested.sample(ctx, si, sample1 / dr.select(nested, opacity, 1.0), sample2, nested)
        bs.pdf = bs.pdf * opacity
        passing = null_sample(si, active)
        passing.pdf = dr.select(active, 1.0 - opacity, 0.0)
        bs = dr.select(nested, bs, passing)
        return bs, dr.select(nested, weight, dr.select(active, self.mode.Spectrum(1.0), 0.0))

    def eval(self, ctx, si, wo, active=True):
        return self.nested.eval(ctx, si, wo, active) * self.eval_opacity(si, active)

    def pdf(self, ctx, si, wo, active=True):
        pdf = self.nested.pdf(ctx, si, wo, active)
        if has_flag(ctx.type_mask, BSDFFlags.Null):
            pdf = pdf * self.eval_opacity(si, active)
        return pdf

    def eval_pdf(self, ctx, si, wo, active=True):
        value, pdf = self.nested.eval_pdf(ctx, si, wo, active)
        opacity = self.eval_opacity(si, active)
        if has_flag(ctx.type_mask, BSDFFlags.Null):
            pdf = pdf * opacity
        return value * opacity, pdf

    def eval_null_transmission(self, si, active=True):
        """1 − α (1 − t_nested): what passes the mask, and what passes its nested BSDF."""
        opacity = self.eval_opacity(si, active)
        return 1.0 - opacity * (1.0 - self.nested.eval_null_transmission(si, active))

    def albedo(self, si, active=True):
        return self.nested.albedo(si, active)

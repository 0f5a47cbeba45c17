"""Linear blend of two BSDFs (Mitsuba's `blendbsdf`):

========= ======= ========== ===============================================================
Parameter Type    Default    Meaning
========= ======= ========== ===============================================================
weight    texture (required) blend weight w of the second BSDF, in [0, 1] (clipped there per
                             lookup)
(bsdfs)   bsdf    (required) exactly two nested BSDFs, f₀ then f₁
========= ======= ========== ===============================================================

    f = (1 − w) f₀ + w f₁,   w = clip(weight(si), 0, 1).

Sampling picks BSDF 1 with probability w (sample1 < w, rescaled to [0, 1)) and BSDF 0
otherwise, then weighs the sampled direction by the mixture, as Mitsuba 3.9 does:

    pdf = (1 − w) p₀(wo) + w p₁(wo),   weight = f(wo)·cos θo / pdf,

where the sampled lobe contributes its own pdf and f·cos = weight·pdf (so a delta lobe
keeps its discrete probability and weight). When the chosen BSDF's sample fails (pdf 0),
so does the blend's: pdf() of each BSDF is the density of its successful samples, so the
mixture pdf is that of the blend's successful samples. (Mitsuba 3.9 goes on with the
failed sample's direction, where its pdf() may be positive, and weighs the other BSDF's
value there: a small bias, visible only where that direction has value for the other.)
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags


@register("bsdf", "blendbsdf")
class BlendBSDF(BSDF):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.weight = props.get_texture("weight")
        if self.weight.is_constant and ((self.weight.value < 0) | (self.weight.value > 1)).any():
            props.error(f"weight {self.weight.value.tolist()} must lie in [0, 1]")
        children = props.get_objects("bsdf")
        if len(children) != 2:
            props.error(f"blendbsdf needs exactly two nested BSDFs, got {len(children)}")
        self.bsdf0, self.bsdf1 = children
        self.flags = self.bsdf0.flags | self.bsdf1.flags

    def eval_weight(self, si, active):
        return dr.clip(self.weight.eval_1(si, active), 0.0, 1.0)

    def sample(self, ctx, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        w = self.eval_weight(si, active)
        first = active & (sample1 > w)
        second = active & (sample1 <= w)

        bs0, w0 = self.bsdf0.sample(ctx, si, (sample1 - w) / dr.select(first, 1.0 - w, 1.0), sample2, first)
        f1, p1 = self.bsdf1.eval_pdf(ctx, si, bs0.wo, first)
        # (w = 0 picks BSDF 1 only for sample1 = 0, which then stays 0 rather than 0/0)
        bs1, w1 = self.bsdf1.sample(ctx, si, sample1 / dr.select(second & (w > 0), w, 1.0), sample2, second)
        f0, p0 = self.bsdf0.eval_pdf(ctx, si, bs1.wo, second)

        pdf_first = dr.fma(w, p1, (1.0 - w) * bs0.pdf)
        f_first = w * f1 + (1.0 - w) * w0 * bs0.pdf
        pdf_second = dr.fma(w, bs1.pdf, (1.0 - w) * p0)
        f_second = w * w1 * bs1.pdf + (1.0 - w) * f0

        bs = dr.select(first, bs0, bs1)
        pdf = dr.select(first, pdf_first, pdf_second)
        # (a BSDF of weight 0 can be picked for sample1 = 0: its direction has mixture pdf 0)
        ok = active & dr.select(first, bs0.pdf > 0, bs1.pdf > 0) & (pdf > 0)
        bs.pdf = dr.select(ok, pdf, 0.0)
        f = dr.select(first, f_first, f_second)
        weight = dr.select(ok, f / dr.select(ok, bs.pdf, 1.0), 0.0)
        return bs, self.mode.Spectrum(weight)

    def eval(self, ctx, si, wo, active=True):
        w = self.eval_weight(si, active)
        return self.bsdf0.eval(ctx, si, wo, active) * (1.0 - w) + self.bsdf1.eval(ctx, si, wo, active) * w

    def pdf(self, ctx, si, wo, active=True):
        w = self.eval_weight(si, active)
        return self.bsdf0.pdf(ctx, si, wo, active) * (1.0 - w) + self.bsdf1.pdf(ctx, si, wo, active) * w

    def eval_pdf(self, ctx, si, wo, active=True):
        w = self.eval_weight(si, active)
        f0, p0 = self.bsdf0.eval_pdf(ctx, si, wo, active)
        f1, p1 = self.bsdf1.eval_pdf(ctx, si, wo, active)
        return f0 * (1.0 - w) + f1 * w, p0 * (1.0 - w) + p1 * w

    def eval_null_transmission(self, si, active=True):
        if not self.flags & BSDFFlags.Null:
            return dr.zeros(self.mode.Spectrum, dr.width(si.p))
        w = self.eval_weight(si, active)
        return (self.bsdf0.eval_null_transmission(si, active) * (1.0 - w)
                + self.bsdf1.eval_null_transmission(si, active) * w)

    def albedo(self, si, active=True):
        w = self.eval_weight(si, active)
        return self.bsdf0.albedo(si, active) * (1.0 - w) + self.bsdf1.albedo(si, active) * w

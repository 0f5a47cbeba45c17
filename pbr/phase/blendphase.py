"""Blend of two phase functions (Mitsuba's ``blendphase``).

==============  ======================  ==========  ===========================================
Parameter       Type                    Default     Meaning
==============  ======================  ==========  ===========================================
weight          float, texture, volume  (required)  blend weight w, clipped to [0, 1], looked up
                                                    at mei.p: (1 - w) first + w second
(two children)  phase                   (required)  the phase functions, in the order given
==============  ======================  ==========  ===========================================

p = (1 - w) p0 + w p1. Sampling picks the second with probability w (reusing
sample1), then weights the direction by the blend over the blended pdf, so the
returned pdf is the mixture's and the weight is p / pdf, as Mitsuba's. A context
naming one component (ctx.component) samples and evaluates that component alone.
"""
from __future__ import annotations

import dataclasses

import drjit as dr

from ..registry import register
from .base import ALL_COMPONENTS, PhaseFunction


@register("phase", "blendphase")
class BlendPhase(PhaseFunction):
    def __init__(self, props):
        self.mode = props.mode
        phases = props.get_objects("phase")
        if len(phases) != 2:
            props.error(f"blendphase needs exactly two nested phase functions, got {len(phases)}")
        self.weight = props.get_volume("weight")
        self.nested = tuple(phases)
        self.components = tuple(c for p in self.nested for c in p.components)
        self.flags = self.nested[0].flags | self.nested[1].flags

    def eval_weight(self, mei, active=True):
        return dr.clip(self.weight.eval_1(mei, active), 0.0, 1.0)

    def _component(self, ctx):
        """(nested index, context for it, whether the weight is 1 - w) for ctx.component."""
        n0 = self.nested[0].component_count()
        first = ctx.component < n0
        ctx2 = dataclasses.replace(ctx, component=ctx.component if first else ctx.component - n0)
        return (0 if first else 1), ctx2, first

    def sample(self, ctx, mei, sample1, sample2, active=True):
        weight = self.eval_weight(mei, active)
        if ctx.component != ALL_COMPONENTS:
            i, ctx2, first = self._component(ctx)
            if first:
                weight = 1.0 - weight
            wo, w, pdf = self.nested[i].sample(ctx2, mei, sample1, sample2, active)
            return wo, w * weight, pdf * weight

        phase0, phase1 = self.nested
        m0 = active & (sample1 > weight)
        m1 = active & (sample1 <= weight)
        # m0: sample the first phase function, evaluate the second.
        wo0, w0, pdf0 = phase0.sample(ctx, mei, (sample1 - weight) / (1.0 - weight), sample2, m0)
        eval1, pdf1 = phase1.eval_pdf(ctx, mei, wo0, m0)
        pdf_a = weight * pdf1 + (1.0 - weight) * pdf0
        w_a = (weight * eval1 + (1.0 - weight) * w0 * pdf0) * dr.select(pdf_a > 0, dr.rcp(pdf_a), 0.0)
        # m1: sample the second, evaluate the first.
        wo1, w1, pdf1b = phase1.sample(ctx, mei, sample1 / weight, sample2, m1)
        eval0, pdf0b = phase0.eval_pdf(ctx, mei, wo1, m1)
        pdf_b = weight * pdf1b + (1.0 - weight) * pdf0b
        w_b = (weight * w1 * pdf1b + (1.0 - weight) * eval0) * dr.select(pdf_b > 0, dr.rcp(pdf_b), 0.0)

        wo = dr.select(m0, wo0, dr.select(m1, wo1, 0.0))
        w = dr.select(m0, w_a, dr.select(m1, w_b, 0.0))
        pdf = dr.select(m0, pdf_a, dr.select(m1, pdf_b, 0.0))
        return wo, w, pdf

    def eval_pdf(self, ctx, mei, wo, active=True):
        weight = self.eval_weight(mei, active)
        if ctx.component != ALL_COMPONENTS:
            i, ctx2, first = self._component(ctx)
            if first:
                weight = 1.0 - weight
            val, pdf = self.nested[i].eval_pdf(ctx2, mei, wo, active)
            return weight * val, weight * pdf
        val0, pdf0 = self.nested[0].eval_pdf(ctx, mei, wo, active)
        val1, pdf1 = self.nested[1].eval_pdf(ctx, mei, wo, active)
        return dr.lerp(val0, val1, weight), dr.lerp(pdf0, pdf1, weight)

    def projected_area(self, mei, active=True):
        """As Mitsuba 3.9.1, whose blendphase does not override it: 1."""
        return super().projected_area(mei, active)

    def __repr__(self):
        return f"BlendPhase(weight={self.weight!r}, {self.nested[0]!r}, {self.nested[1]!r})"

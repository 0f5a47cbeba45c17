"""Isotropic phase function (Mitsuba's ``isotropic``): no parameters.

Parameters: none.

p(wo) = 1 / (4 pi), sampled uniformly on the sphere.
"""
from __future__ import annotations

import drjit as dr

from .. import warp
from ..registry import register
from .base import PhaseFunction, PhaseFunctionFlags, grey, unit_weight


@register("phase", "isotropic")
class IsotropicPhase(PhaseFunction):
    flags = int(PhaseFunctionFlags.Isotropic)
    components = (int(PhaseFunctionFlags.Isotropic),)

    def __init__(self, props=None):
        if props is not None:
            self.mode = props.mode

    def sample(self, ctx, mei, sample1, sample2, active=True):
        wo = warp.square_to_uniform_sphere(sample2)
        pdf = warp.square_to_uniform_sphere_pdf(wo)
        return wo, unit_weight(dr.width(wo), self.mode), pdf

    def eval_pdf(self, ctx, mei, wo, active=True):
        pdf = warp.square_to_uniform_sphere_pdf(wo)
        return grey(pdf, self.mode), pdf

    def __repr__(self):
        return "IsotropicPhase()"

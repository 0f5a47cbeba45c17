"""Rayleigh phase function (Mitsuba's ``rayleigh``, unpolarised): no parameters.

Parameters: none.

p(wo) = 3 / (16 pi) (1 + cos²) with cos = dot(wo, wi); sampled by solving the cubic
of its CDF in closed form (Cardano): cos = A + B, A, B = cbrt(z ± sqrt(z² + 1)),
z = 2 (2 u - 1).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from .base import PhaseFunction, PhaseFunctionFlags, grey, unit_weight


def rayleigh(cos_theta):
    return (3.0 / 16.0) * dr.inv_pi * (1.0 + dr.square(cos_theta))


@register("phase", "rayleigh")
class RayleighPhase(PhaseFunction):
    flags = int(PhaseFunctionFlags.Anisotropic)
    components = ()          # Mitsuba's rayleigh declares no component

    def __init__(self, props=None):
        if props is not None:
            self.mode = props.mode

    def sample(self, ctx, mei, sample1, sample2, active=True):
        z = 2.0 * (2.0 * sample2.x - 1.0)
        tmp = dr.sqrt(dr.square(z) + 1.0)
        cos_theta = dr.cbrt(z + tmp) + dr.cbrt(z - tmp)
        sin_theta = dr.safe_sqrt(1.0 - dr.square(cos_theta))
        sin_phi, cos_phi = dr.sincos(dr.two_pi * sample2.y)
        wo = mei.to_world(jt.Array3f(sin_theta * cos_phi, sin_theta * sin_phi, cos_theta))
        return wo, unit_weight(dr.width(wo), self.mode), rayleigh(-cos_theta)

    def eval_pdf(self, ctx, mei, wo, active=True):
        pdf = rayleigh(dr.dot(wo, mei.wi))
        return grey(pdf, self.mode), pdf

    def __repr__(self):
        return "RayleighPhase()"

"""Henyey-Greenstein phase function (Mitsuba's ``hg``).

=========  =====  =======  ==============================================================
Parameter  Type   Default  Meaning
=========  =====  =======  ==============================================================
g          float  0.8      mean cosine of the scattering angle, in (-1, 1): > 0 forward,
                           < 0 backward scattering, 0 isotropic
=========  =====  =======  ==============================================================

p(wo) = (1 - g²) / (4 pi (1 + g² + 2 g cos)^(3/2)) with cos = dot(wo, wi) (so forward
scattering, wo = -wi, is cos = -1). Sampled by inverting its CDF in cos θ.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from .base import PhaseFunction, PhaseFunctionFlags, grey, unit_weight


def hg(g, cos_theta):
    """The Henyey-Greenstein density at dot(wo, wi) = cos_theta."""
    temp = 1.0 + dr.square(g) + 2.0 * g * cos_theta
    return dr.inv_four_pi * (1.0 - dr.square(g)) / (temp * dr.sqrt(temp))


@register("phase", "hg")
class HGPhase(PhaseFunction):
    flags = int(PhaseFunctionFlags.Anisotropic)
    components = (int(PhaseFunctionFlags.Anisotropic),)
    kind_params = ("g_value",)       # gathered in a kind (a kernel input under pbr.traverse)

    def __init__(self, props):
        self.mode = props.mode
        g = props.get_float("g", 0.8)
        if not -1.0 < g < 1.0:
            props.error(f"'g' must lie in the open interval (-1, 1), got {g}")
        self.g_value = g

    @property
    def g(self):
        return jt.Float(self.g_value)

    def sample(self, ctx, mei, sample1, sample2, active=True):
        g = self.g
        sqr_term = (1.0 - dr.square(g)) / (1.0 - g + 2.0 * g * sample2.x)
        cos_theta = (1.0 + dr.square(g) - dr.square(sqr_term)) / (2.0 * g)
        if abs(self.g_value) < dr.epsilon(jt.Float):       # the isotropic limit
            cos_theta = 1.0 - 2.0 * sample2.x
        sin_theta = dr.safe_sqrt(1.0 - dr.square(cos_theta))
        sin_phi, cos_phi = dr.sincos(dr.two_pi * sample2.y)
        wo = mei.to_world(jt.Array3f(sin_theta * cos_phi, sin_theta * sin_phi, -cos_theta))
        return wo, unit_weight(dr.width(wo), self.mode), hg(g, -cos_theta)

    def eval_pdf(self, ctx, mei, wo, active=True):
        pdf = hg(self.g, dr.dot(wo, mei.wi))
        return grey(pdf, self.mode), pdf

    def __repr__(self):
        return f"HGPhase(g={self.g_value})"

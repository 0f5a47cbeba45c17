"""Tabulated phase function (Mitsuba's ``tabphase``).

=========  ======  ==========  ==========================================================
Parameter  Type    Default     Meaning
=========  ======  ==========  ==========================================================
values     string  (required)  comma- or space-separated values of the phase function at
                               regularly spaced cosines from -1 to 1 (at least two, >= 0,
                               not all 0); normalised automatically
=========  ======  ==========  ==========================================================

The table is in the physics convention: its cosine is that between the incoming
propagation direction and wo, cos θ' = -dot(wo, wi), so cos θ' = 1 is forward
scattering. p(wo) = f(cos θ') / (2 pi), f the normalised piecewise-linear interpolant.
"""
from __future__ import annotations

import re

import drjit as dr

from .. import jit as jt
from ..continuous_distribution import ContinuousDistribution
from ..registry import register
from .base import PhaseFunction, PhaseFunctionFlags, grey, unit_weight


@register("phase", "tabphase")
class TabulatedPhase(PhaseFunction):
    flags = int(PhaseFunctionFlags.Anisotropic)
    components = (int(PhaseFunctionFlags.Anisotropic),)

    def __init__(self, props):
        self.mode = props.mode
        text = props.get_string("values")
        values = []
        for token in filter(None, re.split(r"[ ,]+", text.strip())):
            try:
                values.append(float(token))
            except ValueError:
                props.error(f"'values': could not parse {token!r} as a number")
        try:
            self.distr = ContinuousDistribution((-1.0, 1.0), values, "tabphase 'values'")
        except ValueError as e:
            props.error(str(e))

    def sample(self, ctx, mei, sample1, sample2, active=True):
        cos_theta_prime = self.distr.sample(sample2.x, active)     # physics convention
        sin_theta_prime = dr.safe_sqrt(1.0 - cos_theta_prime * cos_theta_prime)
        sin_phi, cos_phi = dr.sincos(dr.two_pi * sample2.y)
        wo = -mei.to_world(jt.Array3f(sin_theta_prime * cos_phi, sin_theta_prime * sin_phi,
                                      cos_theta_prime))
        pdf = self.distr.eval_pdf_normalized(cos_theta_prime, active) * dr.inv_two_pi
        return wo, unit_weight(dr.width(wo), self.mode), pdf

    def eval_pdf(self, ctx, mei, wo, active=True):
        cos_theta = -dr.dot(wo, mei.wi)
        pdf = self.distr.eval_pdf_normalized(cos_theta, active) * dr.inv_two_pi
        return grey(pdf, self.mode), pdf

    def __repr__(self):
        return f"TabulatedPhase({self.distr.pdf_host.tolist()})"

"""Thin optical filters of Mitsuba's polarized variants (`polarizer`, `retarder`,
`circular`) as its RGB variants compute them: a Null lobe (wo = −wi) whose weight is an
unpolarized attenuation c · transmittance, c = ½ for the polarizers (what a perfect
polarizer passes of unpolarized light) and 1 for the retarder (it changes only the
polarization state). eval and pdf are 0, as for `null`. In spectral and mono mode the
transmittance is a reflectance-like spectrum (upsampled colour, or its luminance), as in
Mitsuba's unpolarized spectral and mono variants.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from .base import BSDF
from .null import NULL_FLAGS, null_sample


class NullFilter(BSDF):
    """Base of the filters: ``factor`` is c above, ``transmittance`` the texture."""
    flags = NULL_FLAGS
    factor: float = 1.0
    modes = ALL_MODES          # as Mitsuba's unpolarized spectral and mono variants compute them

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.transmittance = props.get_texture("transmittance", 1.0)
        if self.transmittance.is_constant and (self.transmittance.value < 0).any():
            props.error(f"'transmittance' = {self.transmittance.value.tolist()} must be >= 0")

    def attenuation(self, si, active):
        return self.mode.Spectrum(self.transmittance.eval(si, active)) * self.factor

    def sample(self, ctx, si, sample1, sample2, active=True):
        # (as Mitsuba: the lobe is sampled whatever ctx.type_mask asks)
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        return null_sample(si, active), dr.select(active, self.attenuation(si, active), 0.0)

    def eval(self, ctx, si, wo, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(wo))

    def pdf(self, ctx, si, wo, active=True):
        return dr.zeros(jt.Float, dr.width(wo))

    def eval_null_transmission(self, si, active=True):
        return self.attenuation(si, active) + dr.zeros(self.mode.Spectrum, dr.width(si.p))

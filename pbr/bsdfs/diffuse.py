"""Lambertian reflection: f = ρ/π on the front side, importance-sampled by cos θ.

=========== ======= ======= ================================================================
Parameter   Type    Default Meaning
=========== ======= ======= ================================================================
reflectance texture 0.5     diffuse albedo ρ, >= 0
=========== ======= ======= ================================================================
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample


@register("bsdf", "diffuse")
class Diffuse(BSDF):
    modes = ALL_MODES
    flags = int(BSDFFlags.DiffuseReflection | BSDFFlags.FrontSide)

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.reflectance = props.get_texture("reflectance", 0.5)
        if self.reflectance.is_constant:
            v = self.reflectance.value
            if (v < 0).any():
                props.error(f"reflectance {v.tolist()} is negative")
        if not self.reflectance.is_constant:
            self.flags |= int(BSDFFlags.SpatiallyVarying)

    def sample(self, ctx, si, sample1, sample2, active=True):
        cos_i = si.wi.z
        active = active & (cos_i > 0)
        wo = warp.square_to_cosine_hemisphere(sample2)
        pdf = warp.square_to_cosine_hemisphere_pdf(wo)
        n = dr.width(cos_i)
        bs = BSDFSample(wo, dr.select(active, pdf, 0.0), dr.full(jt.Float, 1.0, n),
                        dr.full(jt.UInt32, int(BSDFFlags.DiffuseReflection), n), dr.zeros(jt.UInt32, n))
        # f·cos/pdf = (ρ/π)·cos / (cos/π) = ρ
        weight = dr.select(active & (pdf > 0), self.reflectance.eval(si, active), 0.0)
        return bs, self.mode.Spectrum(weight)

    def eval(self, ctx, si, wo, active=True):
        active = active & (si.wi.z > 0) & (wo.z > 0)
        return self.mode.Spectrum(dr.select(active, self.reflectance.eval(si, active) * (dr.inv_pi * wo.z), 0.0))

    def pdf(self, ctx, si, wo, active=True):
        active = active & (si.wi.z > 0) & (wo.z > 0)
        return dr.select(active, warp.square_to_cosine_hemisphere_pdf(wo), 0.0)

    def albedo(self, si, active=True):
        return self.mode.Spectrum(self.reflectance.eval(si, active))

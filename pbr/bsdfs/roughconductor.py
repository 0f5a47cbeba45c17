"""Rough conductor, as Mitsuba's `roughconductor`: Torrance–Sparrow microfacet reflection
with the conductor Fresnel term, Beckmann or GGX, isotropic or anisotropic. One-sided.

==================== ======= ======== ======================================================
Parameter            Type    Default  Meaning
==================== ======= ======== ======================================================
material             string  none     a measured conductor of Mitsuba's data/ior folder
                                      (e.g. Au, Cu), or none (not with eta)
eta                  texture 0        real part η of the complex index of refraction (with
                                      material none)
k                    texture 1        imaginary part k (absorption); η = 0, k = 1 is a
                                      perfect mirror
distribution         string  beckmann microfacet distribution: beckmann or ggx (any case)
alpha                texture 0.1      isotropic roughness α, >= 0 (0 is clamped, with a
                                      warning)
alpha_u, alpha_v     texture --       anisotropic roughness along the tangent and bitangent,
                                      both or neither (not with alpha)
sample_visible       boolean true     sample the visible normals (else the whole
                                      distribution)
specular_reflectance texture 1        factor on the Fresnel reflectance
==================== ======= ======== ======================================================

    f(wi, wo) cos θo = F(wi·h) D(h) G(wi, wo, h) / (4 cos θi),   h = (wi + wo)/|wi + wo|

Sampling draws h from the distribution's sampler and reflects wi about it; the
Jacobian of h ↦ wo is 1/(4 wo·h).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag, optional_texture, scale_by
from .fresnel import fresnel_conductor, reflect_about
from .ior import read_conductor_ior
from .microfacet import MicrofacetDistribution, read_alpha_textures, read_type_and_sampling


@register("bsdf", "roughconductor")
class RoughConductor(BSDF):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.eta, self.k = read_conductor_ior(props)
        self.type, self.sample_visible = read_type_and_sampling(props)
        self.alpha_u, self.alpha_v, self.isotropic = read_alpha_textures(props)
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        self.flags = int(BSDFFlags.GlossyReflection | BSDFFlags.FrontSide)
        if not self.isotropic:
            self.flags |= int(BSDFFlags.Anisotropic)

    def distribution(self, si, active) -> MicrofacetDistribution:
        """The microfacet distribution with the roughness at si."""
        alpha_u = self.alpha_u.eval_1(si, active)
        alpha_v = alpha_u if self.isotropic else self.alpha_v.eval_1(si, active)
        return MicrofacetDistribution(self.type, alpha_u, alpha_v, self.sample_visible, self.isotropic)

    def fresnel(self, si, cos_theta, active):
        F = fresnel_conductor(self.mode.Spectrum(cos_theta), self.eta.eval(si, active), self.k.eval(si, active))
        return scale_by(F, self.specular_reflectance, si, active)

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not has_flag(ctx.type_mask, BSDFFlags.GlossyReflection):
            active = dr.zeros(jt.Bool, n)
        distr = self.distribution(si, active)
        m, pdf_m = distr.sample(si.wi, sample2)
        wo = reflect_about(si.wi, m)
        active &= (pdf_m != 0) & (wo.z > 0)

        # weight = f cos θo / pdf: with visible normals, D_wi(m) cancels all but G1(wo, m)
        if self.sample_visible:
            weight = distr.smith_g1(wo, m)
        else:
            weight = distr.G(si.wi, wo, m) * dr.dot(si.wi, m) / (si.wi.z * m.z)
        weight = self.fresnel(si, dr.dot(si.wi, m), active) * weight
        bs = BSDFSample(
            wo=wo,
            pdf=dr.select(active, pdf_m / (4.0 * dr.dot(wo, m)), 0.0),
            eta=dr.full(jt.Float, 1.0, n),
            sampled_type=dr.full(jt.UInt32, int(BSDFFlags.GlossyReflection), n),
            sampled_component=dr.zeros(jt.UInt32, n))
        return bs, dr.select(active, weight, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        n = dr.width(wo)
        if not has_flag(ctx.type_mask, BSDFFlags.GlossyReflection):
            return dr.zeros(self.mode.Spectrum, n), dr.zeros(jt.Float, n)
        h = dr.normalize(wo + si.wi)
        # Both directions above the surface and on the front of the microfacet h
        active = active & (si.wi.z > 0) & (wo.z > 0) & (dr.dot(si.wi, h) > 0) & (dr.dot(wo, h) > 0)
        distr = self.distribution(si, active)
        D = distr.eval(h)
        active &= D != 0
        g1_wi = distr.smith_g1(si.wi, h)
        value = self.fresnel(si, dr.dot(si.wi, h), active) * (D * g1_wi * distr.smith_g1(wo, h) / (4.0 * si.wi.z))
        if self.sample_visible:
            pdf = D * g1_wi / (4.0 * si.wi.z)
        else:
            pdf = distr.pdf(si.wi, h) / (4.0 * dr.dot(wo, h))
        return dr.select(active, value, 0.0), dr.select(active, pdf, 0.0)

    def albedo(self, si, active=True):
        """Mitsuba's default for non-diffuse BSDFs: π·f(wi, +z)·cos."""
        up = dr.zeros(jt.Array3f, dr.width(si.wi))
        up.z = 1.0
        return self.eval(BSDFContext(), si, up, active) * dr.pi

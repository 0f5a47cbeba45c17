"""Rough dielectric interface, as Mitsuba's `roughdielectric` (Walter et al. 2007,
"Microfacet models for refraction through rough surfaces"). Two-sided: from inside
(cos θi < 0) the relative IOR is 1/η.

====================== =============== ======== ============================================
Parameter              Type            Default  Meaning
====================== =============== ======== ============================================
int_ior                float or string bk7      interior index of refraction: a number > 0,
                                                a preset name or a dispersive glass
                                                (glass-bk7, glass-sf11,
                                                glass-fused-silica); must differ from ext_ior
ext_ior                float or string air      exterior index of refraction: a number or a
                                                preset name
cauchy_a, cauchy_b,    float           --       instead of int_ior, a dispersive interior
cauchy_c                                        n(λ) = A + B/λ² + C/λ⁴, λ in µm (B, C
                                                default 0)
sellmeier_b1..b3,      float           --       instead of int_ior, a dispersive interior
sellmeier_c1..c3                                n² = 1 + Σ Bᵢλ²/(λ² − Cᵢ), Cᵢ in µm²
                                                (default 0)
distribution           string          beckmann microfacet distribution: beckmann or ggx
                                                (any case)
alpha                  texture         0.1      isotropic roughness α, >= 0 (0 is clamped,
                                                with a warning)
alpha_u, alpha_v       texture         --       anisotropic roughness along the tangent and
                                                bitangent, both or neither (not with alpha)
sample_visible         boolean         true     sample the visible normals (else the whole
                                                distribution)
specular_reflectance   texture         1        factor on the reflected part (physically 1)
specular_transmittance texture         1        factor on the transmitted part
====================== =============== ======== ============================================

With η the relative IOR seen from wi's side and the generalised half vector
h = ±(wi + η' wo)/|wi + η' wo| (η' = 1 for reflection, η for refraction; h on the +z side):

    reflection    f cos θo = F D G / (4 |cos θi|)
    transmission  f cos θo = (1/η²) (1 − F) D G η² |wi·h| |wo·h| / (|cos θi| (wi·h + η wo·h)²)

(the 1/η² is the radiance compression across the interface; 1 in importance mode).
Sampling picks h, then reflection with probability F(wi·h), refraction otherwise; the
Jacobians of h ↦ wo are 1/(4 |wo·h|) and η² |wo·h| / (wi·h + η wo·h)². Without
visible-normal sampling, the sampled roughness is widened by 1.2 − 0.2 √|cos θi|
(Walter's trick; evaluation keeps the true roughness).

As in Mitsuba 3.9.1, that case's sample weight G |wi·m| / (|cos θi| cos θm) is the one
for the unwidened density: it is f |cos θo| / pdf times D'(m)/D(m) (D' widened), so
the estimator is biased there; kept, so that images match Mitsuba's.

A dispersive interior (pbr.spectral.dispersion) is its n_d (587.56 nm) in RGB and mono mode;
in spectral mode sampling, evaluation and pdf use η(λ₀) of the primary wavelength λ₀, and the
BSDF is flagged Dispersive: the integrator keeps λ₀ alone from this vertex on (pbrt-v4's
TerminateSecondary), its emitter sample included.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import (BSDF, BSDFContext, BSDFFlags, BSDFSample, TransportMode, has_flag,
                   optional_texture, scale_by)
from .fresnel import fresnel, reflect_about, refract_about
from .ior import dielectric_ior, eta_at
from .microfacet import MicrofacetDistribution, read_alpha_textures, read_type_and_sampling


@register("bsdf", "roughdielectric")
class RoughDielectric(BSDF):
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        self.specular_transmittance = optional_texture(props, "specular_transmittance")
        self.eta, self.dispersion = dielectric_ior(props, "bk7", "air")
        if self.eta == 1.0:
            props.error("'int_ior' and 'ext_ior' must differ (a matched interface has no microfacets)")
        self.parameters_changed()
        self.type, self.sample_visible = read_type_and_sampling(props)
        self.alpha_u, self.alpha_v, self.isotropic = read_alpha_textures(props)
        extra = 0 if self.isotropic else int(BSDFFlags.Anisotropic)
        sides = BSDFFlags.FrontSide | BSDFFlags.BackSide
        self.flags = (int(BSDFFlags.GlossyReflection | sides) | extra
                      | int(BSDFFlags.GlossyTransmission | sides | BSDFFlags.NonSymmetric))
        if self.dispersion is not None:
            self.flags |= int(BSDFFlags.Dispersive)

    def parameters_changed(self):
        """1/η (again after pbr.traverse edits)."""
        if self.eta == 1.0:
            raise ValueError("'int_ior' and 'ext_ior' must differ (eta = 1)")
        self.inv_eta = 1.0 / self.eta

    def distribution(self, si, active) -> MicrofacetDistribution:
        alpha_u = self.alpha_u.eval_1(si, active)
        alpha_v = alpha_u if self.isotropic else self.alpha_v.eval_1(si, active)
        return MicrofacetDistribution(self.type, alpha_u, alpha_v, self.sample_visible, self.isotropic)

    def sampling_distribution(self, distr, cos_theta_i):
        """What sample() draws normals from: Walter's widened roughness without visible sampling."""
        if self.sample_visible:
            return distr
        return distr.scaled(1.2 - 0.2 * dr.sqrt(dr.abs(cos_theta_i)))

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_r = has_flag(ctx.type_mask, BSDFFlags.GlossyReflection)
        has_t = has_flag(ctx.type_mask, BSDFFlags.GlossyTransmission)
        n = dr.width(si.wi)
        cos_theta_i = si.wi.z
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (cos_theta_i != 0)
        if not (has_r or has_t):
            active = dr.zeros(jt.Bool, n)

        distr = self.distribution(si, active)
        # Normals are drawn as seen from the +z side
        m, pdf = self.sampling_distribution(distr, cos_theta_i).sample(dr.mulsign(si.wi, cos_theta_i), sample2)
        active &= pdf != 0
        F, cos_theta_t, eta_it, eta_ti = fresnel(dr.dot(si.wi, m), eta_at(self, si))

        if has_r and has_t:
            selected_r = active & (sample1 <= F)
            pdf = pdf * dr.select(selected_r, F, 1.0 - F)
            weight = dr.full(self.mode.Spectrum, 1.0, n)
        else:
            selected_r = active & has_r
            weight = self.mode.Spectrum(F if has_r else 1.0 - F)
        selected_t = active & ~selected_r

        eta = dr.select(selected_r, 1.0, eta_it)
        wo = dr.select(selected_r, reflect_about(si.wi, m), refract_about(si.wi, m, cos_theta_t, eta_ti))
        # a reflection stays on wi's side, a refraction crosses (violated only where wi·m = 0,
        # e.g. visible normals for sample2.x = 0, which Mitsuba 3.9.1 weighs as if valid)
        active &= dr.select(selected_r, wo.z * cos_theta_i > 0, wo.z * cos_theta_i < 0)
        wi_m, wo_m = dr.dot(si.wi, m), dr.dot(wo, m)
        dh_dwo = dr.select(selected_r, dr.rcp(4.0 * wo_m), dr.square(eta) * wo_m / dr.square(wi_m + eta * wo_m))

        w_t = scale_by(weight, self.specular_transmittance, si, selected_t)
        if ctx.mode == TransportMode.Radiance:
            w_t = w_t * dr.square(eta_ti)
        weight = dr.select(selected_r, scale_by(weight, self.specular_reflectance, si, selected_r), w_t)
        if self.sample_visible:
            weight = weight * distr.smith_g1(wo, m)
        else:
            weight = weight * (distr.G(si.wi, wo, m) * wi_m / (cos_theta_i * m.z))

        bs = BSDFSample(
            wo=wo,
            pdf=dr.select(active, pdf * dr.abs(dh_dwo), 0.0),
            eta=eta,
            sampled_type=dr.select(selected_r, jt.UInt32(int(BSDFFlags.GlossyReflection)),
                                   jt.UInt32(int(BSDFFlags.GlossyTransmission))),
            sampled_component=dr.select(selected_r, jt.UInt32(0), jt.UInt32(1)))
        return bs, dr.select(active, weight, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        has_r = has_flag(ctx.type_mask, BSDFFlags.GlossyReflection)
        has_t = has_flag(ctx.type_mask, BSDFFlags.GlossyTransmission)
        cos_theta_i, cos_theta_o = si.wi.z, wo.z
        reflect = cos_theta_i * cos_theta_o > 0
        active = active & (cos_theta_i != 0) & ((reflect & has_r) | (~reflect & has_t))

        outside = cos_theta_i > 0
        eta_v = eta_at(self, si)
        rcp_eta_v = self.inv_eta if eta_v is self.eta else dr.rcp(eta_v)
        eta = dr.select(outside, eta_v, rcp_eta_v)
        inv_eta = dr.select(outside, rcp_eta_v, eta_v)
        m = dr.normalize(si.wi + wo * dr.select(reflect, 1.0, eta))
        m = dr.mulsign(m, m.z)
        wi_m, wo_m = dr.dot(si.wi, m), dr.dot(wo, m)
        # wi and wo each on the side of m they are on of the surface (else G = 0)
        active &= (wi_m * cos_theta_i > 0) & (wo_m * cos_theta_o > 0)

        distr = self.distribution(si, active)
        D = distr.eval(m)
        F = fresnel(wi_m, eta_v)[0]
        G = distr.G(si.wi, wo, m)

        value_r = scale_by(self.mode.Spectrum(F * D * G / (4.0 * dr.abs(cos_theta_i))),
                           self.specular_reflectance, si, active & reflect)
        scale = dr.square(inv_eta) if ctx.mode == TransportMode.Radiance else 1.0
        value_t = dr.abs(scale * (1.0 - F) * D * G * dr.square(eta) * wi_m * wo_m
                         / (cos_theta_i * dr.square(wi_m + eta * wo_m)))
        value_t = scale_by(self.mode.Spectrum(value_t), self.specular_transmittance, si, active & ~reflect)
        value = dr.select(reflect, value_r, value_t)

        pdf = self.sampling_distribution(distr, cos_theta_i).pdf(dr.mulsign(si.wi, cos_theta_i), m)
        if has_r and has_t:
            pdf *= dr.select(reflect, F, 1.0 - F)
        dh_dwo = dr.select(reflect, dr.rcp(4.0 * wo_m), dr.square(eta) * wo_m / dr.square(wi_m + eta * wo_m))
        return dr.select(active, value, 0.0), dr.select(active, pdf * dr.abs(dh_dwo), 0.0)

    def albedo(self, si, active=True):
        """Mitsuba's default for non-diffuse BSDFs: π·f(wi, +z)·cos."""
        up = dr.zeros(jt.Array3f, dr.width(si.wi))
        up.z = 1.0
        return self.eval(BSDFContext(), si, up, active) * dr.pi

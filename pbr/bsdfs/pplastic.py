"""Polarized plastic (Mitsuba's `pplastic`) as Mitsuba's RGB variants render it: a rough
specular coating (Beckmann or GGX, isotropic or anisotropic, textured roughness) over a
diffuse base, the two summed without coupling. One-sided.

==================== =============== ============= =========================================
Parameter            Type            Default       Meaning
==================== =============== ============= =========================================
diffuse_reflectance  texture         0.5           albedo ρ of the diffuse base, >= 0
specular_reflectance texture         1             factor on the coating's reflection
eta                  texture         --            relative IOR η of the coating (instead of
                                                   int_ior/ext_ior)
int_ior              float or string polypropylene interior index of refraction (a number
                                                   > 0 or a preset name); must differ from
                                                   ext_ior
ext_ior              float or string air           exterior index of refraction, likewise
distribution         string          beckmann      beckmann or ggx (any case)
alpha                texture         0.1           isotropic roughness α, >= 0 (0 is clamped,
                                                   with a warning)
alpha_u, alpha_v     texture         --            anisotropic roughness, both or neither
                                                   (not with alpha)
sample_visible       boolean         true          sample the visible normals (else the
                                                   whole distribution)
==================== =============== ============= =========================================

Without polarization state the Mueller matrices of the polarized variants reduce to
Fresnel reflectances (Mitsuba's non-polarized branch):

    f cos θo = specular · F(wi·h, η) D(h) G(wi, wo, h) / (4 cos θi)
             + ρ (1 − F(cos θi, η)) (1 − F(cos θo, η)) cos θo / π

Sampling picks the coating with probability w_s = mean(specular) / (mean(ρ) + mean(specular))
(1 or 0 when the context asks for one lobe), else the cosine-weighted diffuse lobe;
the weight is eval/pdf of the sampled direction. In a one-lobe context pbr's pdf is that
lobe's; Mitsuba 3.9.1 keeps weighing the diffuse pdf by 1 − w_s there (its weight is then
off by 1/(1 − w_s)); in the full context the two agree.
The 'albedo' AOV is π f(wi, n) (Mitsuba's default eval_diffuse_reflectance).

In spectral and mono mode, as Mitsuba's unpolarized spectral and mono variants: the colours
are reflectance spectra (their means, Mitsuba's srgb_model_mean, give w_s), the formula the
same at each wavelength.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag, optional_texture, scale_by
from .fresnel import fresnel, reflect_about
from .ior import relative_ior
from .microfacet import MicrofacetDistribution, read_alpha_textures, read_type_and_sampling
from .plastic_coat import check_reflectance, specular_sampling_weight


def read_eta(props):
    """η as a texture: ``eta``, or int_ior/ext_ior (which must differ)."""
    if props.has("eta"):
        if props.has("int_ior") or props.has("ext_ior"):
            props.error("specify either 'eta' or 'int_ior'/'ext_ior', not both")
        return props.get_texture("eta", unbounded=True)
    eta = relative_ior(props, "polypropylene", "air")
    if eta == 1.0:
        props.error("'int_ior' and 'ext_ior' must differ")
    return props.get_texture("eta", eta, unbounded=True)


@register("bsdf", "pplastic")
class PolarizedPlastic(BSDF):
    kind_params = ("specular_weight",)     # from the colours: gathered per lane in a kind
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.diffuse_reflectance = props.get_texture("diffuse_reflectance", 0.5)
        check_reflectance(props, "diffuse_reflectance", self.diffuse_reflectance)
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        self.eta = read_eta(props)
        self.type, self.sample_visible = read_type_and_sampling(props)
        self.alpha_u, self.alpha_v, self.isotropic = read_alpha_textures(props)
        self.flags = int(BSDFFlags.GlossyReflection | BSDFFlags.DiffuseReflection | BSDFFlags.FrontSide)
        if not self.isotropic:
            self.flags |= int(BSDFFlags.Anisotropic)
        self.specular_weight = specular_sampling_weight(self.diffuse_reflectance, self.specular_reflectance)

    def distribution(self, si, active) -> MicrofacetDistribution:
        alpha_u = self.alpha_u.eval_1(si, active)
        alpha_v = alpha_u if self.isotropic else self.alpha_v.eval_1(si, active)
        return MicrofacetDistribution(self.type, alpha_u, alpha_v, self.sample_visible, self.isotropic)

    def _lobes(self, ctx: BSDFContext) -> tuple[bool, bool, float]:
        """(has specular, has diffuse, probability of sampling the coating)."""
        has_s = bool(has_flag(ctx.type_mask, BSDFFlags.GlossyReflection))
        has_d = bool(has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection))
        prob_s = self.specular_weight if has_s == has_d else (1.0 if has_s else 0.0)
        return has_s, has_d, prob_s

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_s, has_d, prob_s = self._lobes(ctx)
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not (has_s or has_d):
            active = dr.zeros(jt.Bool, n)
        spec = active & (sample1 < prob_s)
        m, _ = self.distribution(si, active).sample(si.wi, sample2)
        wo = dr.select(spec, reflect_about(si.wi, m), warp.square_to_cosine_hemisphere(sample2))
        value, pdf = self.eval_pdf(ctx, si, wo, active)
        active &= pdf > 0
        bs = BSDFSample(
            wo=wo, pdf=dr.select(active, pdf, 0.0), eta=dr.full(jt.Float, 1.0, n),
            sampled_type=dr.select(spec, jt.UInt32(int(BSDFFlags.GlossyReflection)),
                                   jt.UInt32(int(BSDFFlags.DiffuseReflection))),
            sampled_component=dr.select(spec, jt.UInt32(0), jt.UInt32(1)))
        return bs, dr.select(active, value / pdf, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        has_s, has_d, prob_s = self._lobes(ctx)
        n = dr.width(wo)
        if not (has_s or has_d):
            return dr.zeros(self.mode.Spectrum, n), dr.zeros(jt.Float, n)
        cos_theta_i, cos_theta_o = si.wi.z, wo.z
        active = active & (cos_theta_i > 0) & (cos_theta_o > 0)
        eta = self.eta.eval_1(si, active)
        distr = self.distribution(si, active)
        h = dr.normalize(wo + si.wi)
        D = distr.eval(h)
        g1_wi = distr.smith_g1(si.wi, h)
        if self.sample_visible:
            pdf_s = D * g1_wi / (4.0 * cos_theta_i)
        else:
            pdf_s = distr.pdf(si.wi, h) / (4.0 * dr.dot(wo, h))
        pdf_s = dr.select((dr.dot(si.wi, h) <= 0) | (dr.dot(wo, h) <= 0), 0.0, pdf_s)
        pdf = prob_s * pdf_s + (1.0 - prob_s) * warp.square_to_cosine_hemisphere_pdf(wo)

        value = dr.zeros(self.mode.Spectrum, n)
        if has_s:
            F = fresnel(dr.dot(si.wi, h), eta)[0]
            specular = F * D * g1_wi * distr.smith_g1(wo, h) / (4.0 * cos_theta_i)
            value = scale_by(self.mode.Spectrum(specular), self.specular_reflectance, si, active)
        if has_d:
            t_i = 1.0 - fresnel(cos_theta_i, eta)[0]
            t_o = 1.0 - fresnel(cos_theta_o, eta)[0]
            rho = self.diffuse_reflectance.eval(si, active)
            value = value + rho * (t_i * t_o * dr.inv_pi * cos_theta_o)
        return dr.select(active, value, 0.0), dr.select(active, pdf, 0.0)

    def albedo(self, si, active=True):
        """π f(wi, n) cos 0: Mitsuba's default eval_diffuse_reflectance."""
        up = jt.Array3f(0.0, 0.0, 1.0) + dr.zeros(jt.Array3f, dr.width(si.wi))
        return self.eval(BSDFContext(), si, up, active) * dr.pi

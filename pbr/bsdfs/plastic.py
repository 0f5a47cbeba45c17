"""Smooth plastic, as Mitsuba's `plastic`: a diffuse base under a smooth dielectric
coating of relative IOR η. One-sided.

==================== =============== ============= =========================================
Parameter            Type            Default       Meaning
==================== =============== ============= =========================================
int_ior              float or string polypropylene interior (coating) index of refraction: a
                                                   number > 0 or a preset name
ext_ior              float or string air           exterior index of refraction, likewise
diffuse_reflectance  texture         0.5           albedo of the diffuse base, >= 0
specular_reflectance texture         1             factor on the coating's reflection
nonlinear            boolean         false         Mitsuba's nonlinear: account for internal
                                                   scattering, which darkens and saturates
                                                   the diffuse colour
==================== =============== ============= =========================================

The coating reflects F(θi) specularly. The rest enters, scatters diffusely in the base
(albedo ρ), and leaves through the coating with transmittance 1 − F(θo); light reflected
back at the coating's inside (the fraction F_dr,int = F_dr(1/η) of diffuse light)
scatters again, a geometric series:

    f_diffuse·cos θo = (1 − F(θi)) (1 − F(θo)) / η² · ρ / (1 − F_dr,int) · cos θo / π

``nonlinear``: the series uses ρ·F_dr,int in place of F_dr,int, i.e. each internal
bounce is tinted by the base, which saturates colours.

Lobe choice: specular with probability ∝ F(θi)·w_s, diffuse ∝ (1 − F(θi))(1 − w_s),
with the sampling weight w_s = mean(specular) / (mean(diffuse) + mean(specular)).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag, optional_texture, scale_by
from .fresnel import fresnel, fresnel_diffuse_reflectance, reflect
from .ior import relative_ior
from .plastic_coat import check_reflectance, specular_probability, specular_sampling_weight


@register("bsdf", "plastic")
class Plastic(BSDF):
    modes = ALL_MODES
    flags = int(BSDFFlags.DeltaReflection | BSDFFlags.DiffuseReflection | BSDFFlags.FrontSide)
    # Gathered per lane in a kind: instances of other colours and IORs share one code path.
    kind_params = ("eta", "inv_eta_2", "fdr_int", "specular_weight")

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.eta = relative_ior(props, "polypropylene", "air")
        self.diffuse_reflectance = props.get_texture("diffuse_reflectance", 0.5)
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        check_reflectance(props, "diffuse_reflectance", self.diffuse_reflectance)
        self.nonlinear = props.get_bool("nonlinear", False)
        try:
            self.parameters_changed()
        except ValueError as e:
            props.error(str(e))

    def parameters_changed(self):
        """The terms derived from η and the reflectances (again after pbr.traverse edits)."""
        self.inv_eta_2 = 1.0 / (self.eta * self.eta)
        self.fdr_int = fresnel_diffuse_reflectance(1.0 / self.eta)
        if not self.fdr_int < 1.0:   # Mitsuba 3.9.1 renders negative radiance there
            raise ValueError(f"int_ior / ext_ior = {self.eta:g} is outside the internal diffuse "
                             f"reflectance fit: F_dr(1/η) = {self.fdr_int:.4g} >= 1 (η must be below "
                             f"3.8469)")
        self.specular_weight = specular_sampling_weight(self.diffuse_reflectance, self.specular_reflectance)

    def _diffuse(self, si, f_i, f_o, active):
        """ρ/(1 − F_dr,int) (or ρ/(1 − ρF_dr,int)) · (1 − F(θi))(1 − F(θo))/η²  (without cos θo/π)."""
        rho = self.diffuse_reflectance.eval(si, active)
        denom = 1.0 - (rho * self.fdr_int if self.nonlinear else self.fdr_int)
        return rho / denom * (self.inv_eta_2 * (1.0 - f_i) * (1.0 - f_o))

    def _prob_specular(self, ctx, f_i):
        has_s = has_flag(ctx.type_mask, BSDFFlags.DeltaReflection)
        has_d = has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection)
        if has_s != has_d:
            return jt.Float(1.0 if has_s else 0.0)
        return specular_probability(f_i, self.specular_weight)

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_s = has_flag(ctx.type_mask, BSDFFlags.DeltaReflection)
        has_d = has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection)
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not (has_s or has_d):
            active = dr.zeros(jt.Bool, n)
        f_i = fresnel(si.wi.z, self.eta)[0]
        prob_s = self._prob_specular(ctx, f_i)
        prob_d = 1.0 - prob_s
        spec = active & (sample1 < prob_s)
        diff = active & ~spec

        wo_d = warp.square_to_cosine_hemisphere(sample2)
        f_o = fresnel(wo_d.z, self.eta)[0]
        w_s = scale_by(self.mode.Spectrum(f_i / prob_s), self.specular_reflectance, si, spec)
        w_d = self._diffuse(si, f_i, f_o, diff) / prob_d       # f·cos/pdf: the cos/π cancels
        bs = BSDFSample(
            wo=dr.select(spec, reflect(si.wi), wo_d),
            pdf=dr.select(spec, prob_s, dr.select(diff, prob_d * warp.square_to_cosine_hemisphere_pdf(wo_d), 0.0)),
            eta=dr.full(jt.Float, 1.0, n),
            sampled_type=dr.select(spec, jt.UInt32(int(BSDFFlags.DeltaReflection)),
                                   jt.UInt32(int(BSDFFlags.DiffuseReflection))),
            sampled_component=dr.select(spec, jt.UInt32(0), jt.UInt32(1)))
        return bs, dr.select(spec, w_s, dr.select(diff, w_d, 0.0))

    def eval(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self.eval_pdf(ctx, si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        """The diffuse lobe only (the specular one is a delta)."""
        active = active & (si.wi.z > 0) & (wo.z > 0)
        if not has_flag(ctx.type_mask, BSDFFlags.DiffuseReflection):
            return dr.zeros(self.mode.Spectrum, dr.width(wo)), dr.zeros(jt.Float, dr.width(wo))
        f_i = fresnel(si.wi.z, self.eta)[0]
        f_o = fresnel(wo.z, self.eta)[0]
        hemi = warp.square_to_cosine_hemisphere_pdf(wo)
        value = self._diffuse(si, f_i, f_o, active) * hemi
        pdf = hemi * (1.0 - self._prob_specular(ctx, f_i))
        return dr.select(active, value, 0.0), dr.select(active, pdf, 0.0)

    def albedo(self, si, active=True):
        return self.mode.Spectrum(self.diffuse_reflectance.eval(si, active))

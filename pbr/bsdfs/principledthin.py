"""Mitsuba's thin principled BSDF (`principledthin`): Burley's 2015 thin-surface Disney BSDF,
as Mitsuba 3.9's principledthin.cpp. A sheet with no interior: both sides scatter alike
(directions are mirrored to the front side first), and no ray bends (η_t only sets the
Fresnel term and the transmission roughness).

==================================== ======= ======= =======================================
Parameter                            Type    Default Meaning
==================================== ======= ======= =======================================
base_color                           texture 0.5     base colour
roughness                            texture 0.5     roughness, in [0, 1]
spec_trans                           texture 0       specular transmission t, in [0, 1]
diff_trans                           texture 0       diffuse transmission, in [0, 2]
                                                     (d = diff_trans/2)
anisotropic                          texture 0       anisotropy of the specular lobes, in
                                                     [0, 1]
sheen                                texture 0       sheen weight, in [0, 1]
sheen_tint                           texture 0       tint of the sheen by the base colour,
                                                     in [0, 1]
flatness                             texture 0       blend of the diffuse lobe towards fake
                                                     subsurface, in [0, 1]
spec_tint                            texture 0       tint of the specular reflection by the
                                                     base colour, in [0, 1]
eta                                  texture 1.5     index of refraction η_t of the sheet,
                                                     > 0
specular_reflectance_sampling_rate   float   1       relative probability of sampling this
                                                     lobe, >= 0
specular_transmittance_sampling_rate float   1       relative probability of sampling this
                                                     lobe, >= 0
diffuse_reflectance_sampling_rate    float   1       relative probability of sampling this
                                                     lobe, >= 0
diffuse_transmittance_sampling_rate  float   1       relative probability of sampling this
                                                     lobe, >= 0
==================================== ======= ======= =======================================

A lobe parameter (spec_trans, diff_trans, anisotropic, sheen, sheen_tint, flatness,
spec_tint) switches its lobe on when it is given and is not the constant 0 (Mitsuba's
get_flag).

With specular transmission t and diffuse transmission d = diff_trans/2 ∈ [0, 1], the value
f·|cos θo| sums (h = normalize(wi + wo_r), wo_r = wo mirrored to wi's side)

* specular reflection  t·F_thin D G / (4 cos θi),  F_thin = lerp(F(wi·h, η_t), Schlick(tint·R0(η_t)), spec_tint);
* specular transmission t·base·(1 − F) D' G' / (4 cos θi), D', G' the GGX of roughness
  scaled by (0.65 η_t − 0.35) (Burley 2015, fig. 15), wo on the other side;
* diffuse + retro (+ fake subsurface, + sheen) reflection, weighted (1 − t)(1 − d);
* Lambertian transmission (1 − t)·d·base/π·|cos θo|.

Sampling picks specular reflection, specular transmission, diffuse reflection and diffuse
transmission with probabilities ∝ (t r_sr/2, t r_st/2, (1 − t)(1 − d) r_dr, (1 − t) d r_dt),
r_* the *_sampling_rate parameters. Helpers are shared with principled.py.

In spectral and mono mode, as Mitsuba's variants: base_color is a reflectance spectrum and
the tints divide it by its luminance (1/4) Σₖ ȳ(λₖ) base(λₖ) at the path's wavelengths
(mono: the value itself; principledhelpers.spectrum_luminance).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample
from .fresnel import fresnel, reflect_about
from .principledhelpers import (diffuse_terms, ggx, lobe_enabled, microfacet_compatible, sampling_rate,
                         schlick_fresnel, schlick_r0, schlick_weight, sheen_color, spectrum_luminance, tint,
                         weight_texture)


def mirror_z(v):
    return jt.Array3f(v.x, v.y, -v.z)


@register("bsdf", "principledthin")
class PrincipledThin(BSDF):
    OPTIONAL = ("anisotropic", "spec_trans", "sheen", "sheen_tint", "flatness", "spec_tint", "diff_trans")
    kind_params = ("spec_refl_srate", "spec_trans_srate", "diff_trans_srate", "diff_refl_srate")

    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.base_color = props.get_texture("base_color", 0.5)
        self.roughness = weight_texture(props, "roughness", 0.5)
        self.has = {name: lobe_enabled(props, name) for name in self.OPTIONAL}
        self.tex = {name: weight_texture(props, name, 0.0, hi=2.0 if name == "diff_trans" else 1.0)
                    for name in self.OPTIONAL}
        self.eta = props.get_texture("eta", 1.5, unbounded=True)
        if self.eta.is_constant and (self.eta.value <= 0).any():
            props.error(f"'eta' = {self.eta.value.tolist()} must be > 0")
        self.spec_refl_srate = sampling_rate(props, "specular_reflectance_sampling_rate")
        self.spec_trans_srate = sampling_rate(props, "specular_transmittance_sampling_rate")
        self.diff_trans_srate = sampling_rate(props, "diffuse_transmittance_sampling_rate")
        self.diff_refl_srate = sampling_rate(props, "diffuse_reflectance_sampling_rate")
        self.flags = self._lobe_flags()

    def _lobe_flags(self) -> int:
        F = BSDFFlags
        aniso = int(F.Anisotropic) if self.has["anisotropic"] else 0
        both = int(F.FrontSide | F.BackSide)
        flags = int(F.DiffuseReflection | F.DiffuseTransmission | F.GlossyReflection) | both | aniso
        if self.has["spec_trans"]:
            flags |= int(F.GlossyTransmission)
        if not all(t.is_constant for t in [self.base_color, self.roughness, self.eta, *self.tex.values()]):
            flags |= int(F.SpatiallyVarying)
        return flags

    def _value(self, name, si, active):
        return self.tex[name].eval_1(si, active) if self.has[name] else 0.0

    def _probabilities(self, spec_trans, diff_trans):
        """(specular reflection, specular transmission, diffuse reflection, diffuse transmission)."""
        sr = spec_trans * (0.5 * self.spec_refl_srate) if self.has["spec_trans"] else 0.0
        st = spec_trans * (0.5 * self.spec_trans_srate) if self.has["spec_trans"] else 0.0
        dr_ = self.diff_refl_srate * (1.0 - spec_trans) * (1.0 - diff_trans)
        dt = self.diff_trans_srate * (1.0 - spec_trans) * diff_trans if self.has["diff_trans"] else 0.0
        norm = dr.rcp(sr + st + dr_ + dt)
        return sr * norm, st * norm, dr_ * norm, dt * norm

    def _distributions(self, si, active, roughness, eta_t):
        """GGX of the reflection lobe and the IOR-scaled one of the transmission lobe."""
        aniso = self._value("anisotropic", si, active)
        a = self.has["anisotropic"]
        return ggx(aniso, roughness, a), ggx(aniso, (0.65 * eta_t - 0.35) * roughness, a)

    def eval(self, ctx, si, wo, active=True):
        cos_i = si.wi.z
        active = active & (cos_i != 0)
        roughness = self.roughness.eval_1(si, active)
        spec_trans = self._value("spec_trans", si, active)
        diff_trans = 0.5 * self._value("diff_trans", si, active)
        eta_t = self.eta.eval_1(si, active)
        base = self.base_color.eval(si, active)

        wi = dr.mulsign(si.wi, cos_i)          # the front-side view of both directions
        wo_t = dr.mulsign(wo, cos_i)
        cos_i = dr.abs(cos_i)
        cos_o = wo_t.z
        reflect, refract = cos_o > 0, cos_o < 0
        wo_r = jt.Array3f(wo_t.x, wo_t.y, dr.abs(wo_t.z))
        h = dr.normalize(wi + wo_r)
        value = self.mode.Spectrum(0.0)

        if self.has["spec_trans"]:
            F, _, _, _ = fresnel(dr.dot(wi, h), eta_t)
            d_r, d_t = self._distributions(si, active, roughness, eta_t)
            spec_reflect = active & (spec_trans > 0) & reflect & microfacet_compatible(h, wi, wo_t, wi.z, True)
            spec_tint = self._value("spec_tint", si, active)
            F_thin = self._thin_fresnel(F, spec_tint, base, dr.dot(wi, h), eta_t, si.wavelengths)
            value += dr.select(spec_reflect,
                               F_thin * (spec_trans * d_r.eval(h) * d_r.G(wi, wo_t, h) / (4.0 * cos_i)), 0.0)
            spec_trans_on = active & refract & (spec_trans > 0) & microfacet_compatible(h, wi, wo_t, wi.z, False)
            value += dr.select(spec_trans_on,
                               base * (spec_trans * (1.0 - F) * d_t.eval(h) * d_t.G(wi, wo_t, h) / (4.0 * cos_i)), 0.0)

        diffuse = active & reflect & (spec_trans < 1) & (diff_trans < 1)
        cos_d = dr.dot(h, wo_t)
        f_d = diffuse_terms(cos_i, cos_o, cos_d, roughness, self._value("flatness", si, active), self.has["flatness"])
        w_d = (1.0 - spec_trans) * (1.0 - diff_trans)
        value += dr.select(diffuse, base * (w_d * cos_o * dr.inv_pi * f_d), 0.0)
        if self.has["sheen"]:
            sheen = self._value("sheen", si, active)
            c = sheen_color(base, self._value("sheen_tint", si, active), self.has["sheen_tint"], self.mode,
                            si.wavelengths)
            value += dr.select(diffuse, c * (sheen * w_d * schlick_weight(dr.abs(cos_d)) * dr.abs(cos_o)), 0.0)

        if self.has["diff_trans"]:
            transmit = active & refract & (spec_trans < 1) & (diff_trans > 0)
            value += dr.select(transmit, base * ((1.0 - spec_trans) * diff_trans * dr.inv_pi * dr.abs(cos_o)), 0.0)
        return dr.select(active, value, 0.0)

    def _thin_fresnel(self, F, spec_tint, base, cos_theta_i, eta_t, wavelengths):
        """lerp(F, Schlick(tint(base)·R0(η_t)), spec_tint)."""
        if not self.has["spec_tint"]:
            return self.mode.Spectrum(dr.lerp(F, 0.0, spec_tint))
        r0 = tint(base, spectrum_luminance(self.mode, base, wavelengths)) * schlick_r0(eta_t)
        return dr.lerp(self.mode.Spectrum(F), schlick_fresnel(r0, cos_theta_i, eta_t), spec_tint)

    def pdf(self, ctx, si, wo, active=True):
        cos_i = si.wi.z
        active = active & (cos_i != 0)
        roughness = self.roughness.eval_1(si, active)
        spec_trans = self._value("spec_trans", si, active)
        diff_trans = 0.5 * self._value("diff_trans", si, active)
        eta_t = self.eta.eval_1(si, active)
        wi = dr.mulsign(si.wi, cos_i)
        wo_t = dr.mulsign(wo, cos_i)
        reflect, refract = wo_t.z > 0, wo_t.z < 0
        p_sr, p_st, p_dr, p_dt = self._probabilities(spec_trans, diff_trans)
        pdf = dr.select(reflect, p_dr * warp.square_to_cosine_hemisphere_pdf(wo_t), 0.0)
        if self.has["spec_trans"]:
            wo_r = jt.Array3f(wo_t.x, wo_t.y, dr.abs(wo_t.z))
            h = dr.normalize(wi + wo_r)
            dh_dwo = dr.abs(1.0 / (4.0 * dr.dot(wo_r, h)))   # the transmission lobe is a mirrored reflection
            d_r, d_t = self._distributions(si, active, roughness, eta_t)
            pdf += dr.select(microfacet_compatible(h, wi, wo_t, wi.z, True) & reflect,
                             p_sr * d_r.pdf(wi, h) * dh_dwo, 0.0)
            pdf += dr.select(microfacet_compatible(h, wi, wo_t, wi.z, False) & refract,
                             p_st * d_t.pdf(wi, h) * dh_dwo, 0.0)
        if self.has["diff_trans"]:
            pdf += dr.select(refract, p_dt * warp.square_to_cosine_hemisphere_pdf(-wo_t), 0.0)
        return dr.select(active, pdf, 0.0)

    def sample(self, ctx, si, sample1, sample2, active=True):
        cos_i = si.wi.z
        n = dr.width(cos_i)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (cos_i != 0)
        roughness = self.roughness.eval_1(si, active)
        spec_trans = self._value("spec_trans", si, active)
        diff_trans = 0.5 * self._value("diff_trans", si, active)
        wi = dr.mulsign(si.wi, cos_i)
        p_sr, p_st, p_dr, _ = self._probabilities(spec_trans, diff_trans)
        pick_sr = sample1 < p_sr
        pick_st = ~pick_sr & (sample1 < p_sr + p_st)
        pick_dr = (sample1 >= p_sr + p_st) & (sample1 < p_sr + p_st + p_dr)
        pick_dt = sample1 >= p_sr + p_st + p_dr
        if not self.has["spec_trans"]:
            pick_sr = pick_st = jt.Bool(False)
        if not self.has["diff_trans"]:
            pick_dt = jt.Bool(False)

        # Diffuse reflection (component 0) and transmission (component 1)
        wo = warp.square_to_cosine_hemisphere(sample2)
        wo = dr.select(pick_dt, -wo, wo)
        kind = dr.select(pick_dt, int(BSDFFlags.DiffuseTransmission), int(BSDFFlags.DiffuseReflection))
        comp = dr.select(pick_dt, 1, dr.zeros(jt.UInt32, n))
        ok = pick_dr | pick_dt
        if self.has["spec_trans"]:
            eta_t = self.eta.eval_1(si, active)
            d_r, d_t = self._distributions(si, active, roughness, eta_t)
            # Specular reflection (component 3): mirror about a GGX normal
            m_r = d_r.sample(wi, sample2)[0]
            wo_r = reflect_about(wi, m_r)
            ok_r = microfacet_compatible(m_r, wi, wo_r, wi.z, True) & (wo_r.z > 0)
            # Specular transmission (component 2): mirror about the scaled GGX's normal, then
            # continue on the other side (a thin sheet does not bend the ray)
            m_t = d_t.sample(wi, sample2)[0]
            wo_t = mirror_z(reflect_about(wi, m_t))
            ok_t = microfacet_compatible(m_t, wi, wo_t, wi.z, False) & (wo_t.z < 0)
            wo = dr.select(pick_sr, wo_r, dr.select(pick_st, wo_t, wo))
            ok = dr.select(pick_sr, ok_r, dr.select(pick_st, ok_t, ok))
            kind = dr.select(pick_sr, int(BSDFFlags.GlossyReflection),
                             dr.select(pick_st, int(BSDFFlags.GlossyTransmission), kind))
            comp = dr.select(pick_sr, 3, dr.select(pick_st, 2, comp))
        wo = dr.mulsign(wo, cos_i)             # back to the side wi came from
        active &= ok
        pdf = self.pdf(ctx, si, wo, active)
        active &= pdf > 0
        value = self.eval(ctx, si, wo, active)
        bs = BSDFSample(wo, dr.select(active, pdf, 0.0), dr.full(jt.Float, 1.0, n), jt.UInt32(kind), comp)
        return bs, dr.select(active, value / dr.select(active, pdf, 1.0), 0.0)

    def albedo(self, si, active=True):
        return self.mode.Spectrum(self.base_color.eval(si, active))

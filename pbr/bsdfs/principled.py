"""Mitsuba's principled BSDF (`principled`): Burley's Disney BSDF (2012, 2015) with the
lobes, weights and sampling of Mitsuba 3.9's principled.cpp / principledhelpers.h.

================================= ======= ======= ==========================================
Parameter                         Type    Default Meaning
================================= ======= ======= ==========================================
base_color                        texture 0.5     base colour
roughness                         texture 0.5     roughness, in [0, 1]
metallic                          texture 0       metallic weight m, in [0, 1]
spec_trans                        texture 0       specular transmission t, in [0, 1]
anisotropic                       texture 0       anisotropy of the specular lobes, in
                                                  [0, 1]
sheen                             texture 0       sheen weight, in [0, 1]
sheen_tint                        texture 0       tint of the sheen by the base colour, in
                                                  [0, 1]
flatness                          texture 0       blend of the diffuse lobe towards fake
                                                  subsurface, in [0, 1]
spec_tint                         texture 0       tint of the dielectric specular by the
                                                  base colour, in [0, 1]
clearcoat                         texture 0       clearcoat weight, in [0, 1]
clearcoat_gloss                   texture 0       clearcoat gloss, in [0, 1]
eta                               float   --      index of refraction, > 0 (not with
                                                  specular)
specular                          float   0.5     instead of eta: η = 2/(1 − √(0.08 s)) − 1,
                                                  in [0, 12.5)
main_specular_sampling_rate       float   1       relative probability of sampling this
                                                  lobe, >= 0
clearcoat_sampling_rate           float   1       relative probability of sampling this
                                                  lobe, >= 0
diffuse_reflectance_sampling_rate float   1       relative probability of sampling this
                                                  lobe, >= 0
================================= ======= ======= ==========================================

Per lane, with metallic m and specular transmission t, the lobe weights are
brdf = (1 − m)(1 − t) and bsdf = (1 − m) t. The value f·|cos θo| sums

* main specular reflection (GGX, α from roughness and anisotropic; both sides):
      F_p D G / (4 |cos θi|), F_p the principled Fresnel (principled_fresnel);
* specular transmission (same GGX; rough dielectric of relative IOR η):
      √base · bsdf · |(1 − F) D G η_p² (wi·h)(wo·h) / (cos θi (wi·h + η_p wo·h)²)| / η_p²
  (the last factor in radiance transport only; η_p = η from outside, 1/η from inside);
* clearcoat (GTR1 normals, α = lerp(0.1, 0.001, clearcoat_gloss), Schlick F of 0.04,
  separable Smith GGX G of α = 0.25):  ¼ clearcoat · F D G |cos θo|;
* diffuse with retro-reflection, optionally flattened towards the Hanrahan–Krueger fake
  subsurface term, and sheen (front side only), see diffuse_terms.

Sampling chooses a lobe with probabilities ∝ (brdf·r_d, ¼ clearcoat·r_c, bsdf(1 − F)·r_s,
(1 − bsdf(1 − F))·r_s) on the front side, (0, 0, 1 − F, F) on the back (r_*: the
*_sampling_rate parameters, F the dielectric Fresnel at the sampled GGX normal), then
returns the full mixture pdf and f·cos/pdf. GGX normals are sampled visible from wi.

A lobe is switched on when its parameter is given and is not the constant 0 (Mitsuba's
get_flag); eta/specular are mutually exclusive, specular s meaning η = 2/(1 − √(0.08 s)) − 1.

In spectral and mono mode, as Mitsuba's variants: base_color is a reflectance spectrum and
the tints divide it by its luminance (1/4) Σₖ ȳ(λₖ) base(λₖ) at the path's wavelengths
(mono: the value itself; principledhelpers.spectrum_luminance).
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample, TransportMode
from .fresnel import fresnel, reflect_about, refract_about
from .principledhelpers import (GTR1, diffuse_terms, f32, ggx, lobe_enabled, microfacet_compatible,
                                sampling_rate, schlick_fresnel, schlick_r0, schlick_weight, sheen_color,
                                smith_ggx1, spectrum_luminance, tint, weight_texture)


@dataclass
class _Lanes:
    """Texture values at the interaction (per lane)."""
    base_color: object
    roughness: object
    anisotropic: object
    spec_trans: object
    metallic: object
    clearcoat: object
    clearcoat_gloss: object
    sheen: object
    sheen_tint: object
    spec_tint: object
    flatness: object
    wavelengths: object = None     # the path's (spectral mode)


# ------------------------------------------------------------------------ the BSDF

@register("bsdf", "principled")
class Principled(BSDF):
    OPTIONAL = ("anisotropic", "spec_trans", "sheen", "sheen_tint", "flatness", "spec_tint",
                "metallic", "clearcoat")
    kind_params = ("eta", "spec_srate", "clearcoat_srate", "diffuse_srate")
    kind_ignore = ("id", "specular")       # only the host reads it (eta is derived from it)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.base_color = props.get_texture("base_color", 0.5)
        self.roughness = weight_texture(props, "roughness", 0.5)
        self.has = {name: lobe_enabled(props, name) for name in self.OPTIONAL}
        self.tex = {name: weight_texture(props, name, 0.0) for name in self.OPTIONAL}
        self.tex["clearcoat_gloss"] = weight_texture(props, "clearcoat_gloss", 0.0)
        self.spec_srate = sampling_rate(props, "main_specular_sampling_rate")
        self.clearcoat_srate = sampling_rate(props, "clearcoat_sampling_rate")
        self.diffuse_srate = sampling_rate(props, "diffuse_reflectance_sampling_rate")
        if props.has("eta") and props.has("specular"):
            props.error("give either 'eta' or 'specular' (they set the same index of refraction)")
        if props.has("eta"):
            eta = props.get_float("eta", min=0.0, min_exclusive=True)
            if self.has["spec_trans"] and eta == 1.0:
                eta = 1.001                      # an index-matched interface cannot refract
            self.eta = f32(eta)
            self.specular = None
        else:
            specular = props.get_float("specular", 0.5, min=0.0)
            if specular >= 12.5:
                props.error(f"'specular' = {specular} must be < 12.5 (it maps to eta = 2/(1 - sqrt(0.08 s)) - 1)")
            self.set_specular(specular)
        self.flags = self._lobe_flags()

    def set_specular(self, specular: float) -> None:
        """eta = 2 / (1 - sqrt(0.08 s)) - 1 of the specular weight s, in float32 as Mitsuba."""
        if self.has["spec_trans"] and specular == 0.0:
            specular = 1e-3                  # specular 0 means eta 1: cannot refract
        s = np.float32(specular)
        self.specular = float(s)
        self.eta = float(np.float32(2.0) / (np.float32(1.0) - np.sqrt(np.float32(0.08) * s)) - np.float32(1.0))

    def _lobe_flags(self) -> int:
        F = BSDFFlags
        aniso = int(F.Anisotropic) if self.has["anisotropic"] else 0
        flags = int(F.DiffuseReflection | F.FrontSide)
        if self.has["clearcoat"]:
            flags |= int(F.GlossyReflection | F.FrontSide)
        if self.has["spec_trans"]:
            flags |= int(F.GlossyTransmission | F.FrontSide | F.BackSide | F.NonSymmetric) | aniso
        flags |= int(F.GlossyReflection | F.FrontSide | F.BackSide) | aniso
        if not all(t.is_constant for t in [self.base_color, self.roughness, *self.tex.values()]):
            flags |= int(F.SpatiallyVarying)
        return flags

    # -- per-lane parameters -------------------------------------------------------------

    def _lanes(self, si, active) -> _Lanes:
        def value(name):
            if name != "clearcoat_gloss" and not self.has[name]:
                return 0.0
            return self.tex[name].eval_1(si, active)
        return _Lanes(self.base_color.eval(si, active), self.roughness.eval_1(si, active),
                      *(value(n) for n in ("anisotropic", "spec_trans", "metallic", "clearcoat",
                                           "clearcoat_gloss", "sheen", "sheen_tint", "spec_tint",
                                           "flatness")), getattr(si, "wavelengths", None))

    def _lobe_probabilities(self, p: _Lanes, F, front):
        """(diffuse, clearcoat, transmission) sampling probabilities; reflection takes the rest."""
        brdf = (1.0 - p.metallic) * (1.0 - p.spec_trans)
        bsdf = (1.0 - p.metallic) * p.spec_trans
        reflect = dr.select(front, self.spec_srate * (1.0 - bsdf * (1.0 - F)), F)
        trans = dr.select(front, self.spec_srate * bsdf * (1.0 - F), 1.0 - F) if self.has["spec_trans"] else 0.0
        clearcoat = dr.select(front, 0.25 * self.clearcoat_srate * p.clearcoat, 0.0) if self.has["clearcoat"] else 0.0
        diffuse = dr.select(front, self.diffuse_srate * brdf, 0.0)
        norm = dr.rcp(reflect + trans + clearcoat + diffuse)
        return diffuse * norm, clearcoat * norm, trans * norm, reflect * norm

    def _principled_fresnel(self, F, p: _Lanes, cos_theta_i, front):
        """Front side: (1 − m)(1 − spec_tint) F + m·Schlick(base) + (1 − m) spec_tint·Schlick(tint·R0(η));
        back side: bsdf·F (no tint, no metal inside)."""
        eta = self.eta
        schlick = self.mode.Spectrum(0.0)
        if self.has["metallic"]:
            schlick += p.metallic * schlick_fresnel(p.base_color, cos_theta_i, eta)
        if self.has["spec_tint"]:
            eta_it = dr.select(cos_theta_i >= 0, eta, 1.0 / eta)
            r0 = tint(p.base_color, spectrum_luminance(self.mode, p.base_color, p.wavelengths)) * schlick_r0(eta_it)
            schlick += (1.0 - p.metallic) * p.spec_tint * schlick_fresnel(r0, cos_theta_i, eta)
        front_F = (1.0 - p.metallic) * (1.0 - p.spec_tint) * F + schlick
        bsdf = (1.0 - p.metallic) * p.spec_trans
        return dr.select(front, front_F, self.mode.Spectrum(bsdf * F))

    def _half_vector(self, wi, wo, eta_path, reflect):
        """h ∝ wi + wo (reflection) or wi + η_path wo (refraction), turned to +z."""
        h = dr.normalize(wi + wo * dr.select(reflect, 1.0, eta_path))
        return dr.mulsign(h, h.z)

    def _clearcoat(self, p: _Lanes) -> GTR1:
        return GTR1(dr.lerp(0.1, 0.001, p.clearcoat_gloss))

    # -- BSDF interface ------------------------------------------------------------------

    def eval(self, ctx, si, wo, active=True):
        wi = si.wi
        cos_i, cos_o = wi.z, wo.z
        active = active & (cos_i != 0)
        p = self._lanes(si, active)
        brdf = (1.0 - p.metallic) * (1.0 - p.spec_trans)
        bsdf = (1.0 - p.metallic) * p.spec_trans
        reflect = cos_i * cos_o > 0
        refract = cos_i * cos_o < 0
        front = cos_i > 0
        eta_path = dr.select(front, self.eta, 1.0 / self.eta)
        h = self._half_vector(wi, wo, eta_path, reflect)
        F, _, _, _ = fresnel(dr.dot(wi, h), self.eta)
        refl_ok = microfacet_compatible(h, wi, wo, cos_i, True)
        distr = ggx(p.anisotropic, p.roughness, self.has["anisotropic"])
        D = distr.eval(h)
        G = distr.G(wi, wo, h)
        value = self.mode.Spectrum(0.0)

        spec_reflect = active & reflect & refl_ok & (F > 0)
        F_p = self._principled_fresnel(F, p, dr.dot(wi, h), front)
        value += dr.select(spec_reflect, F_p * (D * G / (4.0 * dr.abs(cos_i))), 0.0)

        if self.has["spec_trans"]:
            spec_trans = active & (bsdf > 0) & refract & microfacet_compatible(h, wi, wo, cos_i, False) & (F < 1)
            wi_h, wo_h = dr.dot(wi, h), dr.dot(wo, h)
            scale = dr.square(1.0 / eta_path) if ctx.mode == TransportMode.Radiance else 1.0
            t = dr.abs(scale * (1.0 - F) * D * G * dr.square(eta_path) * wi_h * wo_h
                       / (cos_i * dr.square(wi_h + eta_path * wo_h)))
            value += dr.select(spec_trans, dr.sqrt(p.base_color) * (bsdf * t), 0.0)

        if self.has["clearcoat"]:
            clearcoat = active & (p.clearcoat > 0) & reflect & refl_ok & front
            F_cc = schlick_fresnel(0.04, dr.dot(wi, h), self.eta)
            D_cc = self._clearcoat(p).eval(h)
            G_cc = smith_ggx1(wi, h, 0.25) * smith_ggx1(wo, h, 0.25)
            value += dr.select(clearcoat, 0.25 * p.clearcoat * F_cc * D_cc * G_cc * dr.abs(cos_o), 0.0)

        diffuse = active & (brdf > 0) & reflect & front
        cos_d = dr.dot(h, wo)
        f_d = diffuse_terms(cos_i, cos_o, cos_d, p.roughness, p.flatness, self.has["flatness"])
        value += dr.select(diffuse, p.base_color * (brdf * dr.abs(cos_o) * dr.inv_pi * f_d), 0.0)

        if self.has["sheen"]:
            sheen = active & (p.sheen > 0) & reflect & (1.0 - p.metallic > 0) & front
            c = sheen_color(p.base_color, p.sheen_tint, self.has["sheen_tint"], self.mode, p.wavelengths)
            value += dr.select(sheen, c * (p.sheen * (1.0 - p.metallic) * schlick_weight(dr.abs(cos_d))
                                           * dr.abs(cos_o)), 0.0)
        return dr.select(active, value, 0.0)

    def pdf(self, ctx, si, wo, active=True):
        wi = si.wi
        cos_i, cos_o = wi.z, wo.z
        active = active & (cos_i != 0)
        p = self._lanes(si, active)
        reflect = cos_i * cos_o > 0
        refract = cos_i * cos_o < 0
        front = cos_i > 0
        eta_path = dr.select(front, self.eta, 1.0 / self.eta)
        h = self._half_vector(wi, wo, eta_path, reflect)
        F, _, _, _ = fresnel(dr.dot(wi, h), self.eta)
        p_diffuse, p_clearcoat, p_trans, p_reflect = self._lobe_probabilities(p, F, front)

        # |dh/dwo|: 1/(4 |wo·h|) for reflection, η_p² |wo·h| / (wi·h + η_p wo·h)² for refraction
        wi_h, wo_h = dr.dot(wi, h), dr.dot(wo, h)
        dh_dwo = dr.abs(1.0 / (4.0 * wo_h))
        if self.has["spec_trans"]:
            dh_dwo = dr.select(reflect, dh_dwo, dr.abs(dr.square(eta_path) * wo_h / dr.square(wi_h + eta_path * wo_h)))

        distr = ggx(p.anisotropic, p.roughness, self.has["anisotropic"])
        pdf_h = distr.pdf(dr.mulsign(wi, cos_i), h)
        refl_ok = microfacet_compatible(h, wi, wo, cos_i, True) & reflect
        pdf = dr.select(refl_ok, p_reflect * pdf_h * dh_dwo, 0.0)
        pdf += dr.select(reflect, p_diffuse * warp.square_to_cosine_hemisphere_pdf(wo), 0.0)
        if self.has["spec_trans"]:
            trans_ok = microfacet_compatible(h, wi, wo, cos_i, False) & refract
            pdf += dr.select(trans_ok, p_trans * pdf_h * dh_dwo, 0.0)
        if self.has["clearcoat"]:
            pdf += dr.select(refl_ok, p_clearcoat * self._clearcoat(p).pdf(h) * dh_dwo, 0.0)
        return dr.select(active, pdf, 0.0)

    def sample(self, ctx, si, sample1, sample2, active=True):
        wi = si.wi
        cos_i = wi.z
        n = dr.width(cos_i)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (cos_i != 0)
        p = self._lanes(si, active)
        bsdf = (1.0 - p.metallic) * p.spec_trans
        front = cos_i > 0
        active &= front | (bsdf > 0)

        m = ggx(p.anisotropic, p.roughness, self.has["anisotropic"]).sample(dr.mulsign(wi, cos_i), sample2)[0]
        F, cos_t, eta_it, eta_ti = fresnel(dr.dot(wi, m), self.eta)
        p_diffuse, p_clearcoat, p_trans, _ = self._lobe_probabilities(p, F, front)
        pick_diffuse = sample1 < p_diffuse
        pick_clearcoat = ~pick_diffuse & (sample1 < p_diffuse + p_clearcoat) if self.has["clearcoat"] else False
        pick_trans = (~pick_diffuse & ~jt.Bool(pick_clearcoat) & (sample1 < p_diffuse + p_clearcoat + p_trans)
                      if self.has["spec_trans"] else False)
        pick_reflect = sample1 >= p_diffuse + p_clearcoat + p_trans

        # Main specular reflection (component 3)
        wo = reflect_about(wi, m)
        ok = pick_reflect & microfacet_compatible(m, wi, wo, cos_i, True) & (cos_i * wo.z > 0)
        kind, comp = dr.full(jt.UInt32, int(BSDFFlags.GlossyReflection), n), dr.full(jt.UInt32, 3, n)
        eta = dr.full(jt.Float, 1.0, n)
        if self.has["spec_trans"]:   # specular transmission (component 2)
            wo_t = refract_about(wi, m, cos_t, eta_ti)
            ok_t = microfacet_compatible(m, wi, wo_t, cos_i, False) & (cos_i * wo_t.z < 0)
            wo = dr.select(pick_trans, wo_t, wo)
            ok = dr.select(pick_trans, ok_t, ok)
            kind = dr.select(pick_trans, int(BSDFFlags.GlossyTransmission), kind)
            comp = dr.select(pick_trans, 2, comp)
            eta = dr.select(pick_trans, eta_it, eta)
        if self.has["clearcoat"]:    # clearcoat (component 1)
            m_cc = self._clearcoat(p).sample(sample2)
            wo_c = reflect_about(wi, m_cc)
            ok_c = microfacet_compatible(m_cc, wi, wo_c, cos_i, True) & (cos_i * wo_c.z > 0)
            wo = dr.select(pick_clearcoat, wo_c, wo)
            ok = dr.select(pick_clearcoat, ok_c, ok)
            comp = dr.select(pick_clearcoat, 1, comp)
        # Diffuse (component 0)
        wo_d = warp.square_to_cosine_hemisphere(sample2)
        wo = dr.select(pick_diffuse, wo_d, wo)
        ok = dr.select(pick_diffuse, cos_i * wo_d.z > 0, ok)
        kind = dr.select(pick_diffuse, int(BSDFFlags.DiffuseReflection), kind)
        comp = dr.select(pick_diffuse, 0, comp)

        active &= ok
        pdf = self.pdf(ctx, si, wo, active)
        active &= pdf > 0
        value = self.eval(ctx, si, wo, active)
        bs = BSDFSample(wo, dr.select(active, pdf, 0.0), eta, kind, comp)
        return bs, dr.select(active, value / dr.select(active, pdf, 1.0), 0.0)

    def albedo(self, si, active=True):
        return self.mode.Spectrum(self.base_color.eval(si, active))

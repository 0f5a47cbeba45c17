"""The interfaces of a layered BSDF, as pbrt-v4's DielectricBxDF, DiffuseBxDF and
ConductorBxDF, in pbrt's convention (not pbr's BSDF interface): ``wo`` points to the
viewer, ``wi`` is the sampled (light) direction, both in the local frame (n = +z), and
``f`` excludes the cosine. The random walk of pbr.bsdfs.layered calls these from either
side of an interface.

Microfacet lobes use pbr's GGX distribution (pbr.bsdfs.microfacet: visible-normal
sampling, Mitsuba's separable Smith G1(wo)·G1(wi)) where pbrt uses the height-correlated
G = 1/(1 + Λ(wo) + Λ(wi)); a lobe is specular where pbrt's is (α < 1e-3, or η = 1 for a
dielectric).

    dielectric reflection    f = D G F / (4 |cos θo cos θi|)
    dielectric transmission  f = D G (1 − F) |wi·m wo·m| / (|cos θo cos θi| (wi·m + wo·m/η')²) / η'²
                             (the 1/η'² in radiance mode only; η' = η_t/η_i along wo → wi)
    diffuse                  f = R/π on wo's side
    conductor                f = D G F_c(|wo·m|) / (4 |cos θo cos θi|)
"""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from .. import jit as jt
from .. import warp
from .base import TransportMode
from .fresnel import fresnel, fresnel_conductor, reflect, reflect_about, refract, refract_about


@dataclass
class LobeSample:
    wi: object           # jt.Array3f
    f: object            # jt.Spectrum, without the cosine
    pdf: object          # jt.Float (for a specular lobe the discrete probability)
    reflection: object   # jt.Bool
    valid: object        # jt.Bool: pbrt's "bs && bs->f && bs->pdf > 0 && bs->wi.z != 0"


def lobe_sample(wi, f, pdf, reflection, valid) -> LobeSample:
    """A sample, invalid where f vanishes, the pdf is not positive or wi is tangent."""
    valid = valid & (pdf > 0) & (wi.z != 0) & (channel_max(f) > 0)
    return LobeSample(wi, dr.select(valid, f, 0.0), dr.select(valid, pdf, 0.0), reflection, valid)


def larger(a, b):
    """max(a, b) as a select: LLVM 23 cannot select llvm.maximum in some of these kernels
    ("Cannot select: fmaximum", as pbr.emitters.sunsky)."""
    return dr.select(a > b, a, b)


def channel_max(s):
    """The largest channel of a spectrum, per lane."""
    m = s[0]
    for i in range(1, len(s)):
        m = larger(s[i], m)
    return m


def same_hemisphere(a, b):
    return a.z * b.z > 0


class DielectricLobe:
    """A dielectric interface of relative IOR η (inside over outside), smooth (distr None)
    or rough."""

    def __init__(self, eta: float, distr):
        self.eta = float(eta)
        self.distr = distr
        self.specular = distr is None or self.eta == 1.0

    def delta_reflectance(self, cos_theta):
        """Fresnel reflectance F(cos θ) of the smooth interface (cos θ < 0: from inside)."""
        return fresnel(cos_theta, self.eta)[0]

    def _choice(self, F, reflection: bool, transmission: bool):
        pr = F if reflection else dr.zeros(jt.Float, dr.width(F))
        pt = 1.0 - F if transmission else dr.zeros(jt.Float, dr.width(F))
        return pr, pt, pr + pt

    def sample(self, wo, uc, u, mode, reflection=True, transmission=True) -> LobeSample:
        if self.specular:
            return self._sample_specular(wo, uc, mode, reflection, transmission)
        wo_up = dr.mulsign(wo, wo.z)
        wm, _ = self.distr.sample(wo_up, u)
        pdf_wm = self.distr.pdf(wo_up, wm)
        wo_m = dr.dot(wo, wm)
        F, cos_t, eta_it, eta_ti = fresnel(wo_m, self.eta)
        pr, pt, total = self._choice(F, reflection, transmission)
        refl = uc * total < pr
        wi = dr.select(refl, reflect_about(wo, wm), refract_about(wo, wm, cos_t, eta_ti))
        valid = (total > 0) & dr.select(refl, same_hemisphere(wo, wi), (wo.z * wi.z < 0) & (cos_t != 0))
        wi_m = dr.dot(wi, wm)
        cos_io = dr.abs(wi.z * wo.z)
        D, G = self.distr.eval(wm), self.distr.G(wo, wi, wm)
        safe_total = dr.select(total > 0, total, 1.0)
        # reflection: Jacobian 1/(4|wo·m|); transmission: |wi·m| / (wi·m + wo·m/η')²
        denom = dr.square(wi_m + wo_m / eta_it)
        pdf_r = pdf_wm / (4.0 * dr.abs(wo_m)) * pr / safe_total
        pdf_t = pdf_wm * dr.abs(wi_m) / denom * pt / safe_total
        f_r = D * G * F / (4.0 * cos_io)
        f_t = D * G * (1.0 - F) * dr.abs(wi_m * wo_m / (cos_io * denom))
        if mode == TransportMode.Radiance:
            f_t = f_t / dr.square(eta_it)
        return lobe_sample(wi, jt.Spectrum(dr.select(refl, f_r, f_t)), dr.select(refl, pdf_r, pdf_t), refl, valid)

    def _sample_specular(self, wo, uc, mode, reflection, transmission) -> LobeSample:
        F, cos_t, eta_it, eta_ti = fresnel(wo.z, self.eta)
        pr, pt, total = self._choice(F, reflection, transmission)
        refl = uc * total < pr
        wi = dr.select(refl, reflect(wo), refract(wo, cos_t, eta_ti))
        valid = (total > 0) & (refl | (cos_t != 0))
        f_t = 1.0 - F
        if mode == TransportMode.Radiance:
            f_t = f_t / dr.square(eta_it)
        f = dr.select(refl, F, f_t) / dr.abs(wi.z)
        pdf = dr.select(refl, pr, pt) / dr.select(total > 0, total, 1.0)
        return lobe_sample(wi, jt.Spectrum(f), pdf, refl, valid)

    def _half_vector(self, wo, wi):
        """(m, η', reflect, valid): the generalised half vector m = ±(η' wi + wo) on the +z
        side, wo and wi each on the front of it."""
        reflect_ = wo.z * wi.z > 0
        etap = dr.select(reflect_, 1.0, dr.select(wo.z > 0, self.eta, 1.0 / self.eta))
        wm = wi * etap + wo
        valid = (wi.z != 0) & (wo.z != 0) & (dr.squared_norm(wm) > 0)
        wm = dr.normalize(wm)
        wm = dr.mulsign(wm, wm.z)
        valid = valid & ((dr.dot(wm, wi) * wi.z >= 0) & (dr.dot(wm, wo) * wo.z >= 0))
        return wm, etap, reflect_, valid

    def f(self, wo, wi, mode):
        n = dr.width(wo)
        if self.specular:
            return dr.zeros(jt.Spectrum, n)
        wm, etap, refl, valid = self._half_vector(wo, wi)
        F = fresnel(dr.dot(wo, wm), self.eta)[0]
        D, G = self.distr.eval(wm), self.distr.G(wo, wi, wm)
        cos_io = dr.abs(wi.z * wo.z)
        f_r = D * G * F / (4.0 * cos_io)
        denom = dr.square(dr.dot(wi, wm) + dr.dot(wo, wm) / etap)
        f_t = D * G * (1.0 - F) * dr.abs(dr.dot(wi, wm) * dr.dot(wo, wm) / (cos_io * denom))
        if mode == TransportMode.Radiance:
            f_t = f_t / dr.square(etap)
        return jt.Spectrum(dr.select(valid, dr.select(refl, f_r, f_t), 0.0))

    def pdf(self, wo, wi, mode, reflection=True, transmission=True):
        n = dr.width(wo)
        if self.specular:
            return dr.zeros(jt.Float, n)
        wm, etap, refl, valid = self._half_vector(wo, wi)
        wo_m = dr.dot(wo, wm)
        F = fresnel(wo_m, self.eta)[0]
        pr, pt, total = self._choice(F, reflection, transmission)
        valid = valid & ((total > 0) & (refl | transmission) & (~refl | reflection))
        pdf_wm = self.distr.pdf(dr.mulsign(wo, wo.z), wm)
        safe_total = dr.select(total > 0, total, 1.0)
        pdf_r = pdf_wm / (4.0 * dr.abs(wo_m)) * pr / safe_total
        wi_m = dr.dot(wi, wm)
        pdf_t = pdf_wm * dr.abs(wi_m) / dr.square(wi_m + wo_m / etap) * pt / safe_total
        return dr.select(valid, dr.select(refl, pdf_r, pdf_t), 0.0)


class DiffuseLobe:
    """Lambertian reflection R/π on the side of wo, sampled by cos θ."""
    specular = False

    def __init__(self, reflectance):
        self.reflectance = jt.Spectrum(reflectance)

    def sample(self, wo, uc, u, mode, reflection=True, transmission=True) -> LobeSample:
        wi = warp.square_to_cosine_hemisphere(u)
        wi = jt.Array3f(wi.x, wi.y, dr.mulsign(wi.z, wo.z))
        n = dr.width(wi)
        valid = dr.full(jt.Bool, reflection, n) & (wo.z != 0)
        return lobe_sample(wi, self.reflectance * dr.inv_pi, dr.abs(wi.z) * dr.inv_pi,
                           dr.full(jt.Bool, True, n), valid)

    def f(self, wo, wi, mode):
        return dr.select(same_hemisphere(wo, wi), self.reflectance * dr.inv_pi, 0.0)

    def pdf(self, wo, wi, mode, reflection=True, transmission=True):
        if not reflection:
            return dr.zeros(jt.Float, dr.width(wo))
        return dr.select(same_hemisphere(wo, wi), dr.abs(wi.z) * dr.inv_pi, 0.0)


class ConductorLobe:
    """A conductor of complex relative IOR η + ik (jt.Spectrum), smooth (distr None) or
    rough, reflecting on the side of wo."""

    def __init__(self, eta, k, distr):
        self.eta, self.k = jt.Spectrum(eta), jt.Spectrum(k)
        self.distr = distr
        self.specular = distr is None

    def fresnel(self, cos_theta):
        return fresnel_conductor(jt.Spectrum(dr.abs(cos_theta)), self.eta, self.k)

    def delta_reflectance(self, cos_theta):
        """Reflectance of the smooth conductor at |cos θ|."""
        return self.fresnel(cos_theta)

    def sample(self, wo, uc, u, mode, reflection=True, transmission=True) -> LobeSample:
        n = dr.width(wo)
        valid = dr.full(jt.Bool, reflection, n) & (wo.z != 0)
        refl = dr.full(jt.Bool, True, n)
        if self.specular:
            wi = reflect(wo)
            return lobe_sample(wi, self.fresnel(wo.z) / dr.abs(wi.z), dr.full(jt.Float, 1.0, n), refl, valid)
        wo_up = dr.mulsign(wo, wo.z)
        wm, pdf_wm = self.distr.sample(wo_up, u)
        wi_up = reflect_about(wo_up, wm)
        valid = valid & (wi_up.z > 0)
        wo_m = dr.dot(wo_up, wm)
        f = self.fresnel(wo_m) * (self.distr.eval(wm) * self.distr.G(wo_up, wi_up, wm)
                                  / (4.0 * wo_up.z * wi_up.z))
        return lobe_sample(dr.mulsign(wi_up, wo.z), f, pdf_wm / (4.0 * dr.abs(wo_m)), refl, valid)

    def _half_vector(self, wo, wi):
        wo_up, wi_up = dr.mulsign(wo, wo.z), dr.mulsign(wi, wo.z)
        wm = wo_up + wi_up
        valid = same_hemisphere(wo, wi) & (dr.squared_norm(wm) > 0)
        return wo_up, wi_up, dr.normalize(wm), valid

    def f(self, wo, wi, mode):
        if self.specular:
            return dr.zeros(jt.Spectrum, dr.width(wo))
        wo_up, wi_up, wm, valid = self._half_vector(wo, wi)
        f = self.fresnel(dr.dot(wo_up, wm)) * (self.distr.eval(wm) * self.distr.G(wo_up, wi_up, wm)
                                               / (4.0 * wo_up.z * wi_up.z))
        return dr.select(valid, f, 0.0)

    def pdf(self, wo, wi, mode, reflection=True, transmission=True):
        if self.specular or not reflection:
            return dr.zeros(jt.Float, dr.width(wo))
        wo_up, wi_up, wm, valid = self._half_vector(wo, wi)
        pdf = self.distr.pdf(wo_up, wm) / (4.0 * dr.abs(dr.dot(wo_up, wm)))
        return dr.select(valid, pdf, 0.0)

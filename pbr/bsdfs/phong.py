"""Lambert + normalised Blinn–Phong (`phong`; Mitsuba 3 has no such plugin). One-sided.

==================== ======= ======= =======================================================
Parameter            Type    Default Meaning
==================== ======= ======= =======================================================
diffuse_reflectance  texture 0.5     k_d, >= 0
specular_reflectance texture 0.2     k_s, >= 0; constant k_d + k_s must not exceed 1
exponent             texture 30      Blinn–Phong exponent n, >= 0
==================== ======= ======= =======================================================

    f(wi, wo) = k_d/π + k_s·c(n)·(n·h)ⁿ,   h = normalize(wi + wo),  n = `exponent`

The normalisation makes the specular lobe's albedo exactly 1 at normal incidence:
with wi = z, n·h = cos(θo/2) and

    ∫ (n·h)ⁿ cos θo dωo = 2π ∫_{1/√2}^{1} xⁿ (2x² − 1) 4x dx = 8π (n + 2^{−n/2}) / ((n + 2)(n + 4)),

so c(n) = (n + 2)(n + 4) / (8π (n + 2^{−n/2})): the exact form of the familiar
(n + 8)/(8π) approximation, which overshoots by up to 7.5 % (n ≈ 10). Normal incidence
is where the albedo peaks (tilting wi pushes the lobe under the horizon; tests check it
down to grazing), so k_d + k_s ≤ 1 per channel keeps the BSDF energy-conserving; larger
sums are rejected. n = 0 gives c = 1/π, a second Lambertian lobe. f depends on wi and wo
only through h: it is reciprocal.

Sampling mixes the two lobes: the specular one with probability
p_s = mean(k_s)/(mean(k_d) + mean(k_s)) (each lobe's normal-incidence albedo), drawing h
with density (n + 1)/(2π)·cosⁿθh and reflecting wi about it (dωh/dωo = 1/(4 wo·h); samples
with wi·h ≤ 0 or wo below the horizon fail); otherwise wo is cosine-distributed:

    pdf(wo) = (1 − p_s) cos θo/π + p_s (n + 1)/(2π) (n·h)ⁿ / (4 wo·h).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from .. import warp
from ..registry import register
from .base import BSDF, BSDFFlags, BSDFSample
from .fresnel import reflect_about


def lobe_normalization(n):
    """c(n) = (n + 2)(n + 4) / (8π (n + 2^{−n/2})) (module docstring)."""
    return (n + 2.0) * (n + 4.0) / (8.0 * dr.pi * (n + dr.exp2(-0.5 * n)))


def sample_power_cosine(u, n):
    """A direction with density (n + 1)/(2π)·cosⁿθ: cos θ = u.x^{1/(n+1)}, φ = 2π u.y."""
    cos_theta = dr.power(u.x, 1.0 / (n + 1.0))
    sin_theta = dr.safe_sqrt(1.0 - dr.square(cos_theta))
    sin_phi, cos_phi = dr.sincos(2.0 * dr.pi * u.y)
    return jt.Array3f(cos_phi * sin_theta, sin_phi * sin_theta, cos_theta)


@register("bsdf", "phong")
class Phong(BSDF):
    flags = int(BSDFFlags.DiffuseReflection | BSDFFlags.GlossyReflection | BSDFFlags.FrontSide)

    def __init__(self, props):
        self.id = props.id
        self.kd = props.get_texture("diffuse_reflectance", 0.5)
        self.ks = props.get_texture("specular_reflectance", 0.2)
        self.exponent = props.get_texture("exponent", 30.0, unbounded=True)
        if self.exponent.is_constant and (self.exponent.value < 0).any():
            props.error(f"'exponent' = {self.exponent.value[0]:g} must be >= 0")
        for name, tex in (("diffuse_reflectance", self.kd), ("specular_reflectance", self.ks)):
            if tex.is_constant and (tex.value < 0).any():
                props.error(f"'{name}' = {tex.value.tolist()} must be >= 0")
        if self.kd.is_constant and self.ks.is_constant and (self.kd.value + self.ks.value > 1).any():
            props.error(f"diffuse_reflectance + specular_reflectance = "
                        f"{(self.kd.value + self.ks.value).tolist()} exceeds 1: the BSDF would "
                        f"reflect more energy than it receives")
        if not (self.kd.is_constant and self.ks.is_constant and self.exponent.is_constant):
            self.flags |= int(BSDFFlags.SpatiallyVarying)

    def _lanes(self, si, active):
        kd = self.kd.eval(si, active)
        ks = self.ks.eval(si, active)
        n = self.exponent.eval_1(si, active)
        mean_d, mean_s = (kd.x + kd.y + kd.z) / 3.0, (ks.x + ks.y + ks.z) / 3.0
        total = mean_d + mean_s
        p_spec = dr.select(total > 0, mean_s / dr.select(total > 0, total, 1.0), 0.0)
        return kd, ks, n, p_spec

    def _eval_pdf(self, si, wo, active):
        kd, ks, n, p_spec = self._lanes(si, active)
        active = active & (si.wi.z > 0) & (wo.z > 0)
        h = dr.normalize(si.wi + wo)
        lobe = dr.power(dr.maximum(h.z, 0.0), n)
        value = (kd * dr.inv_pi + ks * (lobe_normalization(n) * lobe)) * wo.z
        pdf_spec = (n + 1.0) * (0.5 * dr.inv_pi) * lobe / (4.0 * dr.dot(wo, h))
        pdf = dr.lerp(warp.square_to_cosine_hemisphere_pdf(wo), pdf_spec, p_spec)
        return dr.select(active, value, 0.0), dr.select(active, pdf, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return self._eval_pdf(si, wo, active)[0]

    def pdf(self, ctx, si, wo, active=True):
        return self._eval_pdf(si, wo, active)[1]

    def eval_pdf(self, ctx, si, wo, active=True):
        return self._eval_pdf(si, wo, active)

    def sample(self, ctx, si, sample1, sample2, active=True):
        n_lanes = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n_lanes)) & (si.wi.z > 0)
        _, _, n, p_spec = self._lanes(si, active)
        specular = sample1 < p_spec
        h = sample_power_cosine(sample2, n)
        wo = dr.select(specular, reflect_about(si.wi, h), warp.square_to_cosine_hemisphere(sample2))
        active &= (wo.z > 0) & (~specular | (dr.dot(si.wi, h) > 0))
        value, pdf = self._eval_pdf(si, wo, active)
        active &= pdf > 0
        kind = dr.select(specular, int(BSDFFlags.GlossyReflection), int(BSDFFlags.DiffuseReflection))
        bs = BSDFSample(wo, dr.select(active, pdf, 0.0), dr.full(jt.Float, 1.0, n_lanes),
                        jt.UInt32(kind), dr.select(specular, 1, dr.zeros(jt.UInt32, n_lanes)))
        return bs, dr.select(active, value / dr.select(active, pdf, 1.0), 0.0)

    def albedo(self, si, active=True):
        return jt.Spectrum(self.kd.eval(si, active))

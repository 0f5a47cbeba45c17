"""Thin dielectric sheet (a window pane), as Mitsuba's `thindielectric`: light reflects
off it or passes straight through, summed over all internal bounces.

====================== =============== ======= =============================================
Parameter              Type            Default Meaning
====================== =============== ======= =============================================
int_ior                float or string bk7     interior index of refraction: a number > 0, a
                                               preset name (Mitsuba's table) or a dispersive
                                               glass: glass-bk7, glass-sf11,
                                               glass-fused-silica
ext_ior                float or string air     exterior index of refraction: a number or preset
cauchy_a, cauchy_b,    float           --      instead of int_ior, a dispersive interior
cauchy_c                                       n(λ) = A + B/λ² + C/λ⁴, λ in µm (B, C default 0)
sellmeier_b1..b3,      float           --      instead of int_ior, a dispersive interior
sellmeier_c1..c3                               n² = 1 + Σ Bᵢλ²/(λ² − Cᵢ), Cᵢ in µm² (default 0)
specular_reflectance   texture         1       factor on the reflected part (physically 1)
specular_transmittance texture         1       factor on the transmitted part
====================== =============== ======= =============================================

With the single-interface reflectance R, the sheet reflects R' = R + (1−R)²R/(1−R²)
= 2R/(1 + R) and transmits 1 − R' along the unchanged direction (a Null lobe, so the
integrator continues the ray as if nothing were there). Two-sided.

A dispersive interior (pbr.spectral.dispersion) is its n_d (587.56 nm) in RGB and mono mode.
In spectral mode R'(λ) is evaluated at each of the path's wavelengths: neither lobe's
direction depends on λ, so no wavelength terminates. The lobe is chosen with the mean
p = R̄' over the wavelengths and weighted R'(λ)/p or (1 − R'(λ))/(1 − p), an unbiased
estimate at every wavelength.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import (BSDF, BSDFContext, BSDFFlags, BSDFSample, choose_lobe, has_flag,
                   optional_texture, scale_by)
from .fresnel import fresnel, reflect
from .ior import dielectric_ior

REFLECTION = BSDFFlags.DeltaReflection | BSDFFlags.FrontSide | BSDFFlags.BackSide
TRANSMISSION = BSDFFlags.Null | BSDFFlags.FrontSide | BSDFFlags.BackSide


@register("bsdf", "thindielectric")
class ThinDielectric(BSDF):
    modes = ALL_MODES
    flags = int(REFLECTION | TRANSMISSION)
    kind_params = ("eta",)      # read only through fresnel(): gathered in a kind

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.eta, self.dispersion = dielectric_ior(props, "bk7", "air")
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        self.specular_transmittance = optional_texture(props, "specular_transmittance")

    def reflectance(self, si):
        """R' = 2R/(1 + R) of the sheet, for the incidence angle of si.wi: a jt.Float, or
        with a dispersive IOR the mode's Spectrum at the path's wavelengths."""
        if self.dispersive(si):
            return self.mode.Spectrum(*[sheet_reflectance(si, self.dispersion.eta(w)) for w in si.wavelengths])
        return sheet_reflectance(si, self.eta)

    def dispersive(self, si) -> bool:
        return self.dispersion is not None and si.wavelengths is not None

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_r = has_flag(ctx.type_mask, BSDFFlags.DeltaReflection)
        has_t = has_flag(ctx.type_mask, BSDFFlags.Null)
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        r = self.reflectance(si)
        p = dr.mean(r) if self.dispersive(si) else r

        active, selected_r, selected_t, pdf, weight = choose_lobe(self, si, p, has_r, has_t, sample1, active)
        if self.dispersive(si):       # weight p or 1 − p (one lobe), else 1: times R'(λ)/p or (1 − R'(λ))/(1 − p)
            ratio = dr.select(selected_r, r / dr.select(p > 0, p, 1.0), (1.0 - r) / dr.select(p < 1, 1.0 - p, 1.0))
            weight = weight * ratio
        bs = BSDFSample(
            wo=dr.select(selected_r, reflect(si.wi), -si.wi),
            pdf=pdf,
            eta=dr.full(jt.Float, 1.0, n),
            sampled_type=dr.select(selected_r, jt.UInt32(int(BSDFFlags.DeltaReflection)),
                                   jt.UInt32(int(BSDFFlags.Null))),
            sampled_component=dr.select(selected_r, jt.UInt32(0), jt.UInt32(1)))
        return bs, dr.select(active, weight, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(wo))      # delta lobes only

    def pdf(self, ctx, si, wo, active=True):
        return dr.zeros(jt.Float, dr.width(wo))

    def eval_null_transmission(self, si, active=True):
        """Fraction passing straight through: (1 − R')·specular_transmittance."""
        t = self.mode.Spectrum(1.0 - self.reflectance(si))
        return scale_by(t, self.specular_transmittance, si, active)


def sheet_reflectance(si, eta):
    """R' = 2R/(1 + R) of a sheet of relative IOR ``eta``, for the incidence angle of si.wi."""
    r = fresnel(dr.abs(si.wi.z), eta)[0]
    return r * 2.0 / (1.0 + r)

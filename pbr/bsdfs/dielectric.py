"""Smooth dielectric interface (glass, water): a delta reflection and a delta refraction,
chosen with the Fresnel probability, as Mitsuba's `dielectric`.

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

Two-sided: a ray from inside (cos θi < 0) sees the relative IOR 1/η. Radiance carried
across the interface is scaled by η_ti² = (η_i/η_t)², the compression of solid angle.

A dispersive interior (pbr.spectral.dispersion) is its n_d (587.56 nm) in RGB and mono mode;
in spectral mode both lobes are chosen and weighted at the primary wavelength λ₀ with
η(λ₀), and the BSDF is flagged Dispersive: the integrator keeps λ₀ alone from here on
(pbrt-v4's TerminateSecondary).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import (BSDF, BSDFContext, BSDFFlags, BSDFSample, TransportMode, choose_lobe, has_flag,
                   optional_texture)
from .fresnel import fresnel, reflect, refract
from .ior import dielectric_ior, eta_at

REFLECTION = BSDFFlags.DeltaReflection | BSDFFlags.FrontSide | BSDFFlags.BackSide
TRANSMISSION = (BSDFFlags.DeltaTransmission | BSDFFlags.FrontSide | BSDFFlags.BackSide
                | BSDFFlags.NonSymmetric)


@register("bsdf", "dielectric")
class Dielectric(BSDF):
    modes = ALL_MODES
    flags = int(REFLECTION | TRANSMISSION)
    kind_params = ("eta",)      # read only through fresnel(): gathered in a kind

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.eta, self.dispersion = dielectric_ior(props, "bk7", "air")
        if self.dispersion is not None:
            self.flags = self.flags | int(BSDFFlags.Dispersive)
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        self.specular_transmittance = optional_texture(props, "specular_transmittance")

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_r = has_flag(ctx.type_mask, BSDFFlags.DeltaReflection)
        has_t = has_flag(ctx.type_mask, BSDFFlags.DeltaTransmission)
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        F, cos_theta_t, eta_it, eta_ti = fresnel(si.wi.z, eta_at(self, si))

        active, selected_r, selected_t, pdf, weight = choose_lobe(self, si, F, has_r, has_t, sample1, active)
        if ctx.mode == TransportMode.Radiance:
            weight = dr.select(selected_t, weight * dr.square(eta_ti), weight)

        bs = BSDFSample(
            wo=dr.select(selected_r, reflect(si.wi), refract(si.wi, cos_theta_t, eta_ti)),
            pdf=pdf,
            eta=dr.select(selected_t, eta_it, 1.0),
            sampled_type=dr.select(selected_r, jt.UInt32(int(BSDFFlags.DeltaReflection)),
                                   jt.UInt32(int(BSDFFlags.DeltaTransmission))),
            sampled_component=dr.select(selected_r, jt.UInt32(0), jt.UInt32(1)))
        return bs, dr.select(active, weight, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(wo))      # delta lobes only

    def pdf(self, ctx, si, wo, active=True):
        return dr.zeros(jt.Float, dr.width(wo))

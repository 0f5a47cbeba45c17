"""Thin dielectric sheet (a window pane), as Mitsuba's `thindielectric`: light reflects
off it or passes straight through, summed over all internal bounces.

====================== =============== ======= =============================================
Parameter              Type            Default Meaning
====================== =============== ======= =============================================
int_ior                float or string bk7     interior index of refraction: a number > 0 or
                                               a preset name (Mitsuba's table)
ext_ior                float or string air     exterior index of refraction, likewise
specular_reflectance   texture         1       factor on the reflected part (physically 1)
specular_transmittance texture         1       factor on the transmitted part
====================== =============== ======= =============================================

With the single-interface reflectance R, the sheet reflects R' = R + (1−R)²R/(1−R²)
= 2R/(1 + R) and transmits 1 − R' along the unchanged direction (a Null lobe, so the
integrator continues the ray as if nothing were there). Two-sided.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import (BSDF, BSDFContext, BSDFFlags, BSDFSample, choose_lobe, has_flag,
                   optional_texture, scale_by)
from .fresnel import fresnel, reflect
from .ior import relative_ior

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
        self.eta = relative_ior(props, "bk7", "air")
        self.specular_reflectance = optional_texture(props, "specular_reflectance")
        self.specular_transmittance = optional_texture(props, "specular_transmittance")

    def reflectance(self, si):
        """R' = 2R/(1 + R) of the sheet, for the incidence angle of si.wi."""
        r = fresnel(dr.abs(si.wi.z), self.eta)[0]
        return r * 2.0 / (1.0 + r)

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        has_r = has_flag(ctx.type_mask, BSDFFlags.DeltaReflection)
        has_t = has_flag(ctx.type_mask, BSDFFlags.Null)
        n = dr.width(si.wi)
        active = jt.Bool(active) | dr.zeros(jt.Bool, n)
        r = self.reflectance(si)

        active, selected_r, selected_t, pdf, weight = choose_lobe(self, si, r, has_r, has_t, sample1, active)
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

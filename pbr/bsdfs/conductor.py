"""Smooth conductor (polished metal), as Mitsuba's `conductor`: a delta reflection with
the conductor Fresnel reflectance of the complex IOR η + ik. One-sided (front only).

==================== ======= ======= =======================================================
Parameter            Type    Default Meaning
==================== ======= ======= =======================================================
material             string  none    a measured conductor of Mitsuba's data/ior folder (e.g.
                                     Au, Cu), or none (not with eta)
eta                  texture 0       real part η of the complex index of refraction (with
                                     material none)
k                    texture 1       imaginary part k (absorption); η = 0, k = 1 is a
                                     perfect mirror
specular_reflectance texture 1       factor on the Fresnel reflectance
==================== ======= ======= =======================================================

The default η = 0, k = 1 reflects everything (a perfect mirror); ``material`` names a
measured metal of Mitsuba's data/ior folder (pbr.bsdfs.ior).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..registry import register
from .base import BSDF, BSDFContext, BSDFFlags, BSDFSample, has_flag
from .fresnel import fresnel_conductor, reflect
from .ior import read_conductor_ior


@register("bsdf", "conductor")
class Conductor(BSDF):
    flags = int(BSDFFlags.DeltaReflection | BSDFFlags.FrontSide)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.specular_reflectance = props.get_texture("specular_reflectance", 1.0)
        self.eta, self.k = read_conductor_ior(props)

    def sample(self, ctx: BSDFContext, si, sample1, sample2, active=True):
        n = dr.width(si.wi)
        active = (jt.Bool(active) | dr.zeros(jt.Bool, n)) & (si.wi.z > 0)
        if not has_flag(ctx.type_mask, BSDFFlags.DeltaReflection):
            active = dr.zeros(jt.Bool, n)
        F = fresnel_conductor(self.mode.Spectrum(si.wi.z), self.eta.eval(si, active), self.k.eval(si, active))
        weight = self.specular_reflectance.eval(si, active) * F       # pdf 1: weight = F
        bs = BSDFSample(
            wo=reflect(si.wi),
            pdf=dr.select(active, 1.0, 0.0),
            eta=dr.full(jt.Float, 1.0, n),
            sampled_type=dr.full(jt.UInt32, int(BSDFFlags.DeltaReflection), n),
            sampled_component=dr.zeros(jt.UInt32, n))
        return bs, dr.select(active, weight, 0.0)

    def eval(self, ctx, si, wo, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(wo))      # delta lobe only

    def pdf(self, ctx, si, wo, active=True):
        return dr.zeros(jt.Float, dr.width(wo))

"""A conductor under a dielectric coat, as pbrt-v4's `coatedconductor`
(CoatedConductorBxDF: a stochastic random walk between the interfaces, pbr.bsdfs.layered).
Two-sided. pbrt's dotted names become underscores (Mitsuba style).

===================== ======= ======= ========================================================
Parameter             Type    Default Meaning (pbrt-v4's name)
===================== ======= ======= ========================================================
interface_roughness   texture 0       GGX roughness of the coat (interface.roughness), >= 0
interface_uroughness, texture --      anisotropic coat roughness (interface.uroughness /
interface_vroughness                  .vroughness), each defaulting to interface_roughness
interface_eta         float   1.5     relative IOR of the coat (interface.eta), > 0; 0 is 1
material              string  Cu      a measured conductor of Mitsuba's data/ior folder (pbrt:
                                      conductor.eta = "metal-Cu-eta" ...), or none
conductor_eta         texture --      real part η of the conductor's IOR (conductor.eta),
                                      with conductor_k; not with material or reflectance
conductor_k           texture --      its imaginary part k (conductor.k)
reflectance           texture --      the conductor's normal-incidence reflectance r instead
                                      (reflectance): η = 1, k = 2√r/√(1 − r), r ≤ 0.9999
conductor_roughness   texture 0       GGX roughness of the conductor (conductor.roughness)
conductor_uroughness, texture --      anisotropic conductor roughness (conductor.uroughness /
conductor_vroughness                  .vroughness), each defaulting to conductor_roughness
remaproughness        boolean true    α = √roughness for both interfaces; false: α = roughness
thickness             texture 0.01    optical thickness of the slab (unit extinction), >= 0
albedo                texture 0       single-scattering albedo of the slab's medium, [0, 1]
g                     float   0       Henyey–Greenstein asymmetry of the medium, in (−1, 1)
maxdepth              integer 10      events per random walk, >= 1
nsamples              integer 1       random walks per eval/pdf estimate, >= 1
===================== ======= ======= ========================================================

The conductor's IOR is taken relative to the coat (η/η_coat, k/η_coat, as pbrt). With
interface_eta = 1 the coat is a pass-through and the BSDF is the conductor attenuated by
exp(−2 thickness/|cos θ|) (at thickness 0: pbr's roughconductor with distribution ggx).

The walk is pbrt-v4's LayeredBxDF (Guo et al. 2018) between the dielectric coat and the
base, through an optional HG medium: eval() and pdf() are Monte-Carlo estimates seeded by
the directions; sample() weights the walk's own f/p and reports pdf()'s estimate for MIS.
Its reference scenes are pbr's own (``"renderer": "pbr"``): Mitsuba has no such plugin.

Differences from pbrt-v4 (each found by a test, tests/test_bsdf_layered.py):

- GGX with Mitsuba's separable Smith G (pbrt: height-correlated).
- The exit refraction's MIS weight uses the competing strategy's density (pbrt's is the
  reverse direction's: biased, not reciprocal).
- Between a smooth coat and a smooth conductor the slab's next-event
  estimate also follows the light's specular chains (pbrt's eval loses them: a white
  furnace read 0.85).
- The walk keeps f/p as one ratio (float32 products underflow).
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..registry import register
from .ior import read_conductor_ior
from .layered import (Layers, LayeredBSDF, layered_flags, read_interface_eta, read_medium, read_roughness,
                      read_walk)
from .layerlobes import ConductorLobe, DielectricLobe


@register("bsdf", "coatedconductor")
class CoatedConductor(LayeredBSDF):
    def __init__(self, props):
        self.id = props.id
        remap = props.get_bool("remaproughness", True)
        self.interface = read_roughness(props, "interface_", remap)
        self.conductor = read_roughness(props, "conductor_", remap)
        self.eta = read_interface_eta(props, "interface_eta")
        self.reflectance = None
        if props.has("reflectance"):
            if props.has("conductor_eta") or props.has("conductor_k") or props.has("material"):
                props.error("give either 'reflectance' or 'conductor_eta'/'conductor_k'/'material', not both")
            self.reflectance = props.get_texture("reflectance")
        else:
            self.c_eta, self.c_k = read_conductor_ior(props, "conductor_eta", "conductor_k", default_material="Cu")
        self.medium = read_medium(props)
        read_walk(props, self)
        anisotropic = not (self.interface.isotropic and self.conductor.isotropic)
        self.flags = layered_flags(self.interface.smooth or self.eta == 1.0, False, self.medium.present,
                                   anisotropic)

    def conductor_ior(self, si, active):
        """(η, k) of the conductor relative to the coat."""
        if self.reflectance is None:
            eta, k = self.c_eta.eval(si, active), self.c_k.eval(si, active)
        else:
            r = dr.clip(self.reflectance.eval(si, active), 0.0, 0.9999)
            eta, k = dr.full(jt.Spectrum, 1.0, dr.width(r)), 2.0 * dr.sqrt(r) / dr.sqrt(1.0 - r)
        return jt.Spectrum(eta) / self.eta, jt.Spectrum(k) / self.eta

    def layers(self, si, active) -> Layers:
        thickness, albedo, g = self.medium.at(si, active)
        top = DielectricLobe(self.eta, self.interface.distribution(si, active))
        eta, k = self.conductor_ior(si, active)
        bottom = ConductorLobe(eta, k, self.conductor.distribution(si, active))
        return Layers(top, bottom, thickness, albedo, g, self.medium.present)

"""A Lambertian base under a dielectric coat, as pbrt-v4's `coateddiffuse`
(CoatedDiffuseBxDF: a stochastic random walk between the interfaces, pbr.bsdfs.layered).
Two-sided. pbrt's parameter names are kept.

============== ======= ======= ==============================================================
Parameter      Type    Default Meaning
============== ======= ======= ==============================================================
reflectance    texture 0.5     albedo R of the Lambertian base, in [0, 1]
roughness      texture 0       GGX roughness of the coat (0: smooth), >= 0
uroughness,    texture --      anisotropic coat roughness along the tangent / bitangent, each
vroughness                     defaulting to roughness
remaproughness boolean true    α = √roughness (pbrt's RoughnessToAlpha); false: α = roughness
eta            float   1.5     relative IOR of the coat, > 0 (0 is taken as 1, as pbrt)
thickness      texture 0.01    optical thickness of the slab (unit extinction), >= 0
albedo         texture 0       single-scattering albedo of the slab's medium, in [0, 1] (0: no
                               medium, only the transmittance exp(−thickness/|cos θ|))
g              float   0       Henyey–Greenstein asymmetry of the medium, in (−1, 1)
maxdepth       integer 10      events per random walk, >= 1
nsamples       integer 1       random walks per eval/pdf estimate, >= 1
============== ======= ======= ==============================================================

A smooth coat (α < 1e-3 everywhere, a constant roughness) has a delta reflection lobe;
a roughness texture makes the coat rough everywhere (α clamped to 1e-4). eval() and
pdf() are unbiased / consistent Monte-Carlo estimates; see pbr.bsdfs.layered.

The walk is pbrt-v4's LayeredBxDF (Guo et al. 2018) between the dielectric coat and the
base, through an optional HG medium: eval() and pdf() are Monte-Carlo estimates seeded by
the directions; sample() weights the walk's own f/p and reports pdf()'s estimate for MIS.
Its reference scenes are pbr's own (``"renderer": "pbr"``): Mitsuba has no such plugin.

Differences from pbrt-v4 (each found by a test, tests/test_bsdf_layered.py):

- GGX with Mitsuba's separable Smith G (pbrt: height-correlated).
- The exit refraction's MIS weight uses the competing strategy's density (pbrt's is the
  reverse direction's: biased, not reciprocal).
- The walk keeps f/p as one ratio (float32 products underflow).
"""
from __future__ import annotations

from ..registry import register
from .layered import (Layers, LayeredBSDF, layered_flags, read_interface_eta, read_medium, read_roughness,
                      read_walk)
from .layerlobes import DielectricLobe, DiffuseLobe


@register("bsdf", "coateddiffuse")
class CoatedDiffuse(LayeredBSDF):
    def __init__(self, props):
        self.id = props.id
        self.reflectance = props.get_texture("reflectance", 0.5)
        self.roughness = read_roughness(props, "", props.get_bool("remaproughness", True))
        self.eta = read_interface_eta(props, "eta")
        self.medium = read_medium(props)
        read_walk(props, self)
        self.flags = layered_flags(self.roughness.smooth or self.eta == 1.0, True, self.medium.present,
                                   not self.roughness.isotropic)

    def layers(self, si, active) -> Layers:
        thickness, albedo, g = self.medium.at(si, active)
        top = DielectricLobe(self.eta, self.roughness.distribution(si, active))
        return Layers(top, DiffuseLobe(self.reflectance.eval(si, active)), thickness, albedo, g,
                      self.medium.present)

    def albedo(self, si, active=True):
        return self.reflectance.eval(si, active)

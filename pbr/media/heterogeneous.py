"""Heterogeneous medium (Mitsuba's ``heterogeneous``).

===============  ========================  =========  ============================================
Parameter        Type                      Default    Meaning
===============  ========================  =========  ============================================
sigma_t          float, rgb, spectrum or   1          extinction coefficient (1 / scene units), >= 0:
                 volume                               usually a gridvolume of densities
albedo           float, rgb, spectrum or   0.75       single-scattering albedo, in [0, 1]
                 volume
scale            float                     1          factor on sigma_t
sample_emitters  boolean                   true       cast shadow rays from inside the medium
(child)          phase                     isotropic  the phase function
===============  ========================  =========  ============================================

As Mitsuba 3.9.1: the majorant is one number, scale x sigma_t.max() (the grid's largest
value, or its ``max_value``), for every channel and point; sigma_n = majorant - sigma_t.
The medium's extent is the bounding box of the sigma_t volume, so a constvolume
sigma_t gives a medium that fills only to_world([0, 1]^3) (the unit cube by default).
With a microflake phase function sigma_t is scaled by the projected area (the
majorant is not, as in Mitsuba).

In spectral and mono mode the volumes give the mode's spectra (pbr.volumes.grid,
pbr.volumes.const), and max() is theirs: a 3-channel grid's in spectral mode is twice its
largest value (the upsampling's scale), as Mitsuba's.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..kinds import Batchable
from ..registry import register
from .base import Medium, check_volume


@register("medium", "heterogeneous")
class HeterogeneousMedium(Medium, Batchable):
    is_homogeneous = False
    kind_params = ("index", "scale", "max_density")     # (kernel inputs under pbr.traverse)
    kind_ignore = ("id", "location")

    def __init__(self, props):
        super().__init__(props)
        self.albedo = props.get_volume("albedo", 0.75, unbounded=False)
        self.sigma_t = props.get_volume("sigma_t", 1.0)
        check_volume(props, "sigma_t", self.sigma_t)
        check_volume(props, "albedo", self.albedo, at_most_one=True)
        self.scale = props.get_float("scale", 1.0, min=0.0)
        self.has_spectral_extinction = props.get_bool("has_spectral_extinction", True)
        self.max_density = float(np.float32(self.scale) * np.float32(self.sigma_t.max()))

    def get_majorant(self, mei, active=True):
        # max_density: gathered in a kind (a jt.Float), so broadcast rather than dr.full
        return self.mode.Spectrum(self.max_density) + dr.zeros(self.mode.Spectrum, dr.width(mei.p))

    def get_scattering_coefficients(self, mei, active=True):
        sigmat = self.scale * self.sigma_t.eval(mei, active)
        if self._microflake:
            sigmat *= self.phase.projected_area(mei, active)
        sigmas = sigmat * self.albedo.eval(mei, active)
        sigman = self.max_density - sigmat
        return sigmas, sigman, sigmat

    def intersect_aabb(self, ray):
        return self.sigma_t.ray_intersect(ray)

    def __repr__(self):
        return (f"HeterogeneousMedium(sigma_t={self.sigma_t!r}, albedo={self.albedo!r}, "
                f"scale={self.scale}, majorant={self.max_density:g})")

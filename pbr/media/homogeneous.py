"""Homogeneous medium (Mitsuba's ``homogeneous``).

===============  ========================  =======  =============================================
Parameter        Type                      Default  Meaning
===============  ========================  =======  =============================================
sigma_t          float, rgb or spectrum    1        extinction coefficient (1 / scene units), >= 0
albedo           float, rgb, spectrum or   0.75     single-scattering albedo sigma_s / sigma_t, in
                 volume                             [0, 1]; may vary in space (a gridvolume)
sigma_a,         float, rgb or spectrum    --       absorption and scattering coefficients, instead
sigma_s                                             of sigma_t and albedo (pbr; Mitsuba 0.6's form):
                                                    sigma_t = sigma_a + sigma_s, albedo = sigma_s /
                                                    sigma_t
scale            float                     1        factor on sigma_t (unit conversion, density)
sample_emitters  boolean                   true     cast shadow rays from inside the medium
(child)          phase                     isotropic  the phase function
===============  ========================  =======  =============================================

sigma_t is the same everywhere (pbr refuses a spatially varying one: use
``heterogeneous``), so the majorant is sigma_t itself and there are no null
collisions; the extent is all of space. With a microflake phase function (sggx)
sigma_t is scaled by its projected area seen from mei.wi, as Mitsuba does.

In spectral mode sigma_t and albedo are spectra as Mitsuba's ``Properties::get_volume``
makes them (pbr.textures.modal): an rgb is an upsampled reflectance, which must lie in
[0, 1] (Mitsuba's ``srgb`` refuses more), a float a uniform spectrum; in mono mode an rgb is
its luminance. sigma_a/sigma_s (not Mitsuba's) are RGB only.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..kinds import Batchable
from ..registry import register
from ..textures.constant import ConstantTexture
from ..volumes.const import ConstVolume
from .base import Medium, check_volume


@register("medium", "homogeneous")
class HomogeneousMedium(Medium, Batchable):
    is_homogeneous = True
    # media of one kind (same phase function kind, constant albedo or the same volume)
    # gather these, and sigma_t's and albedo's values
    kind_params = ("index", "scale")
    kind_ignore = ("id", "location")

    def __init__(self, props):
        super().__init__(props)
        if (props.has("sigma_a") or props.has("sigma_s")) and not props.mode.is_rgb:
            props.error(f"'sigma_a'/'sigma_s' are not supported in {props.mode.name} mode (Mitsuba's "
                        f"homogeneous medium takes 'sigma_t' and 'albedo')")
        if props.has("sigma_a") or props.has("sigma_s"):
            given = [k for k in ("sigma_t", "albedo") if props.has(k)]
            if given:
                props.error(f"give 'sigma_t' and 'albedo', or 'sigma_a' and 'sigma_s', not both "
                            f"('{given[0]}' given with sigma_a/sigma_s)")
            sigma_a = props.get_color("sigma_a", unbounded=True)
            sigma_s = props.get_color("sigma_s", unbounded=True)
            for name, v in (("sigma_a", sigma_a), ("sigma_s", sigma_s)):
                if np.any(v < 0):
                    props.error(f"'{name}' must be >= 0, got {v.tolist()}")
            sigma_t = sigma_a + sigma_s
            albedo = np.divide(sigma_s, sigma_t, out=np.zeros(3), where=sigma_t > 0)
            self.sigma_t = ConstVolume.of(ConstantTexture(sigma_t), props.location)
            self.albedo = ConstVolume.of(ConstantTexture(albedo), props.location)
        else:
            self.albedo = props.get_volume("albedo", 0.75, unbounded=False)
            self.sigma_t = props.get_volume("sigma_t", 1.0)
        if not self.sigma_t.is_constant:
            props.error(f"'sigma_t' of a homogeneous medium must be constant (a float, rgb or "
                        f"spectrum), got {self.sigma_t!r}: use a heterogeneous medium")
        check_volume(props, "sigma_t", self.sigma_t)
        check_volume(props, "albedo", self.albedo, at_most_one=True)
        self.scale = props.get_float("scale", 1.0, min=0.0)
        self.has_spectral_extinction = props.get_bool("has_spectral_extinction", True)

    def eval_sigmat(self, mei, active=True):
        sigmat = self.sigma_t.eval(mei, active) * self.scale
        if self._microflake:
            sigmat *= self.phase.projected_area(mei, active)
        return sigmat

    def get_majorant(self, mei, active=True):
        active = jt.Bool(active)
        return dr.select(active, self.eval_sigmat(mei, active), 0.0)

    def get_scattering_coefficients(self, mei, active=True):
        active = jt.Bool(active)
        sigmat = self.eval_sigmat(mei, active)
        sigmas = sigmat * self.albedo.eval(mei, active)
        n = dr.width(mei.p)
        return (dr.select(active, sigmas, 0.0), dr.zeros(self.mode.Spectrum, n),
                dr.select(active, sigmat, 0.0))

    def intersect_aabb(self, ray):
        n = max(dr.width(ray.o), dr.width(ray.d))
        return dr.full(jt.Bool, True, n), dr.zeros(jt.Float, n), dr.full(jt.Float, dr.inf, n)

    def __repr__(self):
        return f"HomogeneousMedium(sigma_t={self.sigma_t!r}, albedo={self.albedo!r}, scale={self.scale})"

"""Directional area light: a shape that emits only along its normal, as Mitsuba's
``directionalarea`` (src/emitters/directionalarea.cpp).

=============== ======= ======= ============================================================
Parameter       Type    Default Meaning
=============== ======= ======= ============================================================
radiance        texture 1       irradiance E in W/m² on a surface facing the normal, emitted
                                along the normal
power           float   --      instead of the amount: Φ = E A in W, >= 0 (A: the shape's
                                area)
lumens          float   --      instead of the amount: the luminous flux in lm, >= 0
lux             float   --      instead of the amount: the illuminance in lx, >= 0
temperature     float   --      instead of the colour: a blackbody's colour, T in K, > 0
sampling_weight float   1       relative probability of choosing this emitter in emitter
                                sampling, >= 0
(medium)        medium  none    the medium the emitter sits in (at most one)
=============== ======= ======= ============================================================

Each point emits ``radiance`` E (W/m² through a surface facing the normal) in exactly
one direction, its normal: a delta direction, so a ray almost surely never sees it
(``eval`` is 0) and a reference point almost surely does not lie on the emitted ray
(``sample_direction`` fails, pdf 0). In a path tracer it therefore contributes nothing;
Mitsuba lights the scene with it only in light tracing (sample_ray, weight E·A). Its
power is Φ = E A, so ``radiance`` may be given as ``power``, ``lumens`` or ``lux``.

In spectral and mono mode the radiance is the mode's spectrum, an emitter's colour, as
Mitsuba's (its amounts and temperature are RGB only); the light still adds nothing to a
path tracer's image.
"""
from __future__ import annotations

import drjit as dr

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..errors import SceneError
from ..interaction import zero_direction_sample
from ..ray import spawn_ray
from ..registry import register
from .base import Emitter, EmitterFlags, lookup_interaction, refuse_amounts
from .light_bounds import LightBounds
from .units import read_emission


@register("emitter", "directionalarea")
class DirectionalAreaLight(Emitter):
    is_area = True
    flags = int(EmitterFlags.Surface | EmitterFlags.DeltaDirection)
    modes = ALL_MODES

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        refuse_amounts(props, ("power", "lumens", "lux", "temperature"), "irradiance")
        if props.has("to_world"):
            props.error("a directionalarea light takes its transform from its shape: "
                        "'to_world' is not allowed")
        self._emission = read_emission(props, "radiance", quantity="irradiance")
        self._location = props.location
        self.shape = None
        self.area = None
        self.radiance = None

    def set_shape(self, shape) -> None:
        if self.shape is not None and self.shape is not shape:
            raise SceneError("a directionalarea emitter can be attached to one shape only", self._location)
        self.shape = shape

    def set_scene(self, scene) -> None:
        """The shape's area is known once the scene has built it: resolve the radiance."""
        self.area = self.shape.surface_area()
        if self.radiance is None:           # (once: pbr.traverse may have set it since)
            self.radiance = self._emission.resolve(self.area)
        if self.radiance.is_constant and (self.radiance.value < 0).any():
            raise SceneError(f"radiance {self.radiance.value.tolist()} is negative", self._location)
        if not self.radiance.is_constant:
            self.flags = int(self.flags | EmitterFlags.SpatiallyVarying)

    def sample_direction(self, it, sample, active=True):
        n = dr.width(sample)
        return zero_direction_sample(n), dr.zeros(self.mode.Spectrum, n)

    def pdf_direction(self, it, ds, active=True):
        return dr.zeros(jt.Float, dr.width(ds.pdf))

    def light_bounds(self):
        """Power 0: emitter sampling never reaches a delta direction, so the power and BVH
        light samplers never choose it."""
        lo, hi = self.shape.bbox()
        return LightBounds.of(lo, hi, (0, 0, 1), 0.0, -1.0, 0.0)

    def eval(self, si, active=True):
        return dr.zeros(self.mode.Spectrum, dr.width(si.t))

    def sample_position(self, sample, active=True):
        """A point by the shape's area density p_A; weight 1/p_A."""
        ps = self.shape.sample_position(sample, active)
        ok = active & (ps.pdf > 0)
        return ps, dr.select(ok, dr.rcp(dr.select(ok, ps.pdf, 1.0)), 0.0)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """Mitsuba's: a point by area (sample2), the ray along its normal, weight E(p)·A."""
        ps = self.shape.sample_position(sample2, active)
        if self.radiance.is_constant:
            e = self.radiance.eval(None, active)
        else:
            e = self.radiance.eval(lookup_interaction(ps.p, ps.uv), active)
        return spawn_ray(ps.p, ps.n, ps.n, time), jt.Spectrum(dr.select(active, e * self.area, 0.0))

    def __repr__(self):
        return f"DirectionalAreaLight(radiance={self.radiance!r})"

"""Point light: radiant intensity I (W/sr) from one point, equal in all directions.

=============== ========= ======== =========================================================
Parameter       Type      Default  Meaning
=============== ========= ======== =========================================================
intensity       texture   1        radiant intensity I in W/sr; a constant
position        point     --       where the light is (not with to_world)
to_world        transform identity instead of position: its translation is the position
power           float     --       instead of intensity's amount: Φ = 4π I in W, >= 0
lumens          float     --       instead of the amount: the luminous flux in lm, >= 0
candela         float     --       instead of the amount: the luminous intensity in cd, >= 0
temperature     float     --       instead of the colour: a blackbody's colour, T in K, > 0
sampling_weight float     1        relative probability of choosing this emitter in emitter
                                   sampling, >= 0
(medium)        medium    none     the medium the emitter sits in (at most one)
=============== ========= ======== =========================================================

As Mitsuba's ``point``: a delta position, never hit by rays, reached by emitter sampling
only. Seen from x, the light at p is sampled with weight I / |p − x|² (radiance/pdf) along
d = (p − x)/|p − x| with pdf 1. ``intensity`` may instead be given as ``power``
(Φ = 4π I), ``lumens`` or ``candela`` (pbr.emitters.units).
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..interaction import DirectionSample
from ..kinds import components
from ..ray import Ray
from ..registry import register
from .base import (DeltaEmitter, Emitter, EmitterFlags, broadcast,
                   constant_rgb, spectral_strength)
from .light_bounds import LightBounds
from .units import ISOTROPIC, read_emission


@register("emitter", "point")
class PointLight(DeltaEmitter):
    flags = int(EmitterFlags.DeltaPosition)
    kind_params = Emitter.kind_params + ("position", "intensity", "_intensity_4pi")
    modes = ALL_MODES

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        if props.has("position") and props.has("to_world"):
            props.error("give either 'position' or 'to_world', not both")
        if props.has("position"):
            self.position = props.get_point("position")
        else:
            self.position = props.get_transform("to_world").translation
        emission = read_emission(props, "intensity").resolve(ISOTROPIC)
        #: spectral and mono mode: I as the mode's spectrum (pbr.textures.modal), at it.wavelengths
        self.spectrum, self.intensity = spectral_strength(props, emission, constant_rgb(props, emission, "intensity"))
        self._intensity_4pi = self.intensity * 4.0 * dr.pi      # float64, as the literals were

    def sample_direction(self, it, sample, active=True):
        n = dr.width(it.p)
        p = broadcast(self.position, n)
        d = p - it.p
        dist2 = dr.squared_norm(d)
        inv_dist = dr.rsqrt(dist2)
        ds = DirectionSample(p, dr.zeros(jt.Array3f, n), d * inv_dist, dr.sqrt(dist2),
                             dr.full(jt.Float, 1.0, n), dr.full(jt.Bool, True, n),
                             self.index_lanes(n))
        if self.spectrum is None:
            weight = jt.Spectrum(*components(self.intensity)) * dr.square(inv_dist)
        else:
            weight = self.spectrum.eval(it, active) * dr.square(inv_dist)
        # a reference point at the light itself: no direction (Mitsuba: weight inf, d NaN)
        return ds, self.mode.Spectrum(dr.select(active & (dist2 > 0), weight, 0.0))

    def light_bounds(self):
        """pbrt's PointLight::Bounds: the point, Φ = 4π Ī, emitting into the whole sphere."""
        p = np.asarray(self.position, np.float64)
        return LightBounds.of(p, p, (0, 0, 1), 4 * np.pi * float(np.mean(self.intensity)), -1.0, 0.0)

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """From the light's position along d uniform on S² (from sample3), weight I·4π."""
        d = warp.square_to_uniform_sphere(sample3)
        n = dr.width(d)
        ray = Ray(broadcast(self.position, n), d, dr.full(jt.Float, dr.largest(jt.Float), n), time)
        weight = jt.Spectrum(*components(self._intensity_4pi))
        return ray, jt.Spectrum(dr.select(active, weight, 0.0))

    def __repr__(self):
        return f"PointLight(position={self.position.tolist()}, intensity={self.intensity.tolist()})"

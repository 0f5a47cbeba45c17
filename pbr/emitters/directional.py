"""Directional light: irradiance E (W/m², on a surface facing the light) arriving from one
direction, as from an infinitely distant source.

=============== ========= ======== =========================================================
Parameter       Type      Default  Meaning
=============== ========= ======== =========================================================
irradiance      texture   1        irradiance E in W/m² on a surface facing the light; a
                                   constant
direction       vector    --       the direction the light travels, not zero (not with
                                   to_world)
to_world        transform identity instead of direction: light travels along its +z (no
                                   scale)
lux             float     --       instead of irradiance's amount: the illuminance in lx,
                                   >= 0
temperature     float     --       instead of the colour: a blackbody's colour, T in K, > 0
sampling_weight float     1        relative probability of choosing this emitter in emitter
                                   sampling, >= 0
(medium)        medium    none     the medium the emitter sits in (at most one)
=============== ========= ======== =========================================================

As Mitsuba's ``directional`` (src/emitters/directional.cpp): light travels along
``direction`` (or the +z axis of ``to_world``); seen from any point x it is sampled with
pdf 1 and weight E, from the point x − 2r d outside the scene's bounding sphere (radius
r, at least |x − centre|). A delta direction: never hit by rays. ``irradiance`` may be
given as ``lux``; a directional light has no finite total power, so ``power`` and
``lumens`` are rejected.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..frame import coordinate_system
from ..interaction import DirectionSample
from ..kinds import components
from ..ray import RAY_EPSILON, Ray
from ..registry import register
from .base import (DeltaEmitter, EmitterFlags, broadcast, constant_rgb,
                   spectral_strength)
from .units import read_emission

NO_POWER = ("a directional light sends irradiance through all of space and has no finite "
            "power: give 'irradiance' (W/m²) or 'lux'")


@register("emitter", "directional")
class DirectionalLight(DeltaEmitter):
    flags = int(EmitterFlags.Infinite | EmitterFlags.DeltaDirection)
    modes = ALL_MODES
    kind_params = DeltaEmitter.kind_params + ("direction", "irradiance", "_disk_x", "_disk_y")

    def __init__(self, props):
        self._read_common(props)
        self.mode = props.mode
        if props.has("direction") and props.has("to_world"):
            props.error("give either 'direction' or 'to_world', not both")
        if props.has("direction"):
            d = props.get_vector("direction")
            if not np.any(d):
                props.error("'direction' must not be the zero vector")
            d = d / np.linalg.norm(d)
        else:
            d = props.get_transform("to_world").apply_vector([0.0, 0.0, 1.0])
            if abs(np.linalg.norm(d) - 1.0) > 1e-3:
                props.error(f"to_world maps +z to {d.tolist()}, not a unit vector: "
                            "a directional light's to_world must not scale")
        self.direction = d
        # The frame whose +z is the direction: to_world's, or (for 'direction') Mitsuba's
        # look_at(0, d, up) with up from coordinate_system(d)
        if props.has("direction"):
            up = _up_vector(d)
            x = np.cross(up, d)
            x = x / np.linalg.norm(x)
            self._disk_x, self._disk_y = x, np.cross(d, x)
        else:
            m = props.get_transform("to_world")
            self._disk_x, self._disk_y = m.apply_vector([1.0, 0.0, 0.0]), m.apply_vector([0.0, 1.0, 0.0])
        emission = read_emission(props, "irradiance").resolve(None, no_flux=NO_POWER)
        self.spectrum, self.irradiance = spectral_strength(props, emission, constant_rgb(props, emission, "irradiance"))
        self.bsphere = (np.zeros(3), 1.0)   # Mitsuba's default until set_scene

    def set_scene(self, scene) -> None:
        center, radius = scene.bounding_sphere()
        self.bsphere = (np.asarray(center, dtype=np.float64),
                        max(RAY_EPSILON, radius * (1.0 + RAY_EPSILON)))

    def sample_direction(self, it, sample, active=True):
        n = dr.width(it.p)
        d = broadcast(self.direction, n)
        center, radius = self.bsphere
        # Reference points outside the scene (the sensor) need the larger distance.
        dist = 2.0 * dr.maximum(radius, dr.norm(it.p - broadcast(center, n)))
        ds = DirectionSample(dr.fma(d, -dist, it.p), d, -d, dist, dr.full(jt.Float, 1.0, n),
                             dr.full(jt.Bool, True, n), self.index_lanes(n))
        weight = (jt.Spectrum(*components(self.irradiance)) if self.spectrum is None
                  else self.spectrum.eval(it, active))
        return ds, self.mode.Spectrum(dr.select(active, weight, 0.0))

    def sample_ray(self, sample1, sample2, sample3, active=True, time=None):
        """From a point uniform on the disk of the bounding sphere's radius r facing the light
        (from sample2; the disk's centre is c − r d), along d; weight E·π r²."""
        offset = warp.square_to_uniform_disk_concentric(sample2)
        n = dr.width(offset)
        (ax, ay), (center, radius) = (self._disk_x, self._disk_y), self.bsphere
        d = broadcast(self.direction, n)
        perp = broadcast(ax, n) * offset.x + broadcast(ay, n) * offset.y
        origin = broadcast(center, n) + (perp - d) * radius
        weight = jt.Spectrum(*(c * dr.pi * radius * radius for c in components(self.irradiance)))
        ray = Ray(origin, d, dr.full(jt.Float, dr.largest(jt.Float), n), time)
        return ray, jt.Spectrum(dr.select(active, weight, 0.0))

    def __repr__(self):
        return f"DirectionalLight(direction={self.direction.tolist()}, irradiance={self.irradiance.tolist()})"


def _up_vector(d):
    """Mitsuba's directional: to_world = look_at(0, d, up) with up = coordinate_system(d).s."""
    s, _ = coordinate_system(jt.Array3f(*(float(c) for c in d)))
    return np.array([s.x[0], s.y[0], s.z[0]], dtype=np.float64)

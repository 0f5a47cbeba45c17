"""Irradiance meter: the irradiance E averaged over the surface of the shape it is nested in
(Mitsuba's `irradiancemeter`).

============= ======= =========== ==========================================================
Parameter     Type    Default     Meaning
============= ======= =========== ==========================================================
film          film    hdrfilm     must be 1 × 1 pixels; a filter radius over 0.5 is warned
                                  about
sampler       sampler independent the sampler (default: independent, 4 samples per pixel)
shutter_open  float   0           shutter opening time: camera rays' time is uniform in
                                  [open, close] (only timed_sunsky reads it)
shutter_close float   0           shutter closing time, >= shutter_open
(medium)      medium  none        the medium the sensor sits in (at most one)
============= ======= =========== ==========================================================

It takes no to_world (an error): it is nested in the <shape> it measures.

A sample is a point p uniform by area on the shape (the film sample) and a direction ω
cosine-distributed about the normal there (the aperture sample), pdf cos θ / π, so

    weight · L(p, ω) = π L(p, ω)  has expectation  (1/A) ∫_A ∫_H² L(p, ω) cos θ dω dA = Ē.

The film is a single pixel holding Ē in W/m² (per RGB channel).
"""
from __future__ import annotations

import math

import drjit as dr

from .. import jit as jt
from .. import warp
from ..frame import Frame
from ..ray import RAY_EPSILON, Ray
from ..registry import register
from .base import Sensor
from .radiancemeter import require_single_pixel


@register("sensor", "irradiancemeter")
class IrradianceMeter(Sensor):

    def __init__(self, props):
        if props.has("to_world"):
            props.error("irradiancemeter takes no 'to_world': it measures the shape it is nested in")
        super().__init__(props)
        require_single_pixel(props, self)
        self.shape = None
        self._location = props.location

    def set_shape(self, shape) -> None:
        """Called by the shape this meter is nested in."""
        if self.shape is not None and self.shape is not shape:
            raise ValueError(f"{self._location}: an irradiancemeter measures one shape only")
        self.shape = shape

    def surface_area(self) -> float:
        return self._shape().surface_area()

    def _shape(self):
        if self.shape is None:
            raise ValueError(f"{self._location}: irradiancemeter must be nested in a <shape>")
        return self.shape

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        if aperture_sample is None:
            raise ValueError("irradiancemeter samples directions: it needs an aperture sample")
        ps = self._shape().sample_position(film_pos, active)
        d = Frame.from_normal(ps.n).to_world(warp.square_to_cosine_hemisphere(aperture_sample))
        o = dr.fma(d, RAY_EPSILON, ps.p)
        maxt = dr.full(jt.Float, dr.largest(jt.Float), dr.width(d))
        return Ray(o, d, maxt), jt.Spectrum(math.pi)

    def __repr__(self):
        area = f"{self.shape.surface_area():.6g}" if self.shape is not None else "<no shape>"
        return f"IrradianceMeter(surface_area={area}, film={self.film!r})"

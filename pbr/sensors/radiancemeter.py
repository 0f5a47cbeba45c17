"""Radiance meter: the radiance L arriving along one ray (Mitsuba's `radiancemeter`).

============= ========= =========== ========================================================
Parameter     Type      Default     Meaning
============= ========= =========== ========================================================
to_world      transform identity    the ray starts at to_world·(0, 0, 0) and runs along
                                    to_world·(0, 0, 1)
origin        point     --          instead of to_world (with direction): where the ray
                                    starts
direction     vector    --          instead of to_world (with origin): the ray's direction,
                                    not zero
film          film      hdrfilm     must be 1 × 1 pixels; a filter radius over 0.5 is warned
                                    about
sampler       sampler   independent the sampler (default: independent, 4 samples per pixel)
shutter_open  float     0           shutter opening time: camera rays' time is uniform in
                                    [open, close] (only timed_sunsky reads it)
shutter_close float     0           shutter closing time, >= shutter_open
(medium)      medium    none        the medium the sensor sits in (at most one)
============= ========= =========== ========================================================

The ray starts at to_world·(0,0,0) and runs along to_world·(0,0,1); ``origin`` and
``direction`` are the alternative to ``to_world``. The pixel value is L itself (weight 1),
so the film must be a single pixel. It is the limit of a perspective camera whose field
of view tends to zero.
"""
from __future__ import annotations

import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from ..ray import RAY_EPSILON, Ray
from ..registry import register
from ..core.transform import Transform
from .base import Sensor


def require_single_pixel(props, sensor: Sensor) -> None:
    """A meter measures one value: its film must be 1×1, its filter no wider than a pixel."""
    w, h = sensor.film.full_size
    if (w, h) != (1, 1):
        props.error(f"{sensor.plugin_name} needs a film of 1×1 pixels, got {w}×{h}")
    radius = sensor.film.rfilter.radius
    if radius > 0.5 + RAY_EPSILON:
        warnings.warn(f"{props.location}: {sensor.plugin_name} should use a reconstruction filter "
                      f"of radius ≤ 0.5 (e.g. box), got radius {radius}", stacklevel=3)


@register("sensor", "radiancemeter")
class RadianceMeter(Sensor):

    def __init__(self, props):
        has_pose = props.has("origin"), props.has("direction")
        if props.has("to_world") and any(has_pose):
            props.error("give either 'to_world' or 'origin' and 'direction', not both")
        if has_pose[0] != has_pose[1]:
            props.error("'origin' and 'direction' must be given together")
        super().__init__(props)
        if all(has_pose):
            origin = props.get_point("origin")
            direction = props.get_vector("direction")
            if not np.any(direction):
                props.error("'direction' must not be the zero vector")
            self.to_world = Transform.lookat(origin, origin + direction)   # up: any perpendicular
        require_single_pixel(props, self)

        m = self.to_world_matrix
        self._origin = m[:3, 3].tolist()
        self._direction = m[:3, 2].tolist()   # to_world·(0,0,1): not renormalised, as Mitsuba

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        n = dr.width(film_pos)
        d = jt.Array3f(*(dr.full(jt.Float, c, n) for c in self._direction))
        o = dr.fma(d, RAY_EPSILON, jt.Array3f(*self._origin))
        return Ray(o, d, dr.full(jt.Float, dr.largest(jt.Float), n)), jt.Spectrum(1.0)

    def __repr__(self):
        return f"RadianceMeter(origin={self._origin}, direction={self._direction}, film={self.film!r})"

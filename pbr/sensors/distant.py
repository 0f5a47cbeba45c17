"""Distant radiance meter (Mitsuba's ``distant``): the radiance leaving the scene along one
direction, averaged over a target; the adjoint of the ``directional`` emitter.

========= ================ ========= ===================================================
Parameter Type             Default   Meaning
========= ================ ========= ===================================================
to_world  transform        identity  rays travel along to_world·(0, 0, 1)
direction vector           --        instead of to_world: the rays' direction
target    point or shape   none      where rays aim: a point, points sampled by area on a
                                     shape, or (none) the cross section of the scene's
                                     bounding sphere
========= ================ ========= ===================================================

Rays start 2 r before their target point (r: the radius of the scene's bounding sphere,
grown by 1 + ε) and run along d, unbounded; with no target the origin is the bounding
sphere's centre plus a point of the disk of radius r across d, moved back by r. The weight
is 1 for a point or no target, and 1 / (p_A · A) for a shape (1 for uniform area sampling).
As in Mitsuba, the film must not be wider and taller than one pixel (a 1 × N film passes,
every pixel measuring the same thing), and a filter wider than half a pixel is warned
about.
"""
from __future__ import annotations

import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..ray import RAY_EPSILON, Ray
from ..registry import register
from ..core.transform import Transform, coordinate_system
from .base import Sensor

NO_TARGET, POINT, SHAPE = "none", "point", "shape"


@register("sensor", "distant")
class DistantSensor(Sensor):

    def __init__(self, props):
        if props.has("direction") and props.has("to_world"):
            props.error("Only one of the parameters 'direction' and 'to_world' can be specified at the same time!")
        super().__init__(props)
        w, h = self.film.full_size
        if w != 1 and h != 1:
            props.error(f"this sensor only supports films of size 1x1 pixels, got {w}x{h}")
        if self.film.rfilter.radius > 0.5 + RAY_EPSILON:
            warnings.warn(f"{props.location}: this sensor should be used with a reconstruction filter "
                          f"with a radius of 0.5 or lower (e.g. default box)", stacklevel=2)
        if props.has("direction"):
            d = props.get_vector("direction")
            if not np.any(d):
                props.error("'direction' must not be the zero vector")
            d = d / np.linalg.norm(d)
            self.to_world = Transform.lookat([0.0, 0.0, 0.0], d, coordinate_system(d)[1])
        kind = props.kind("target")
        if kind is None:
            self.target_type, self.target = NO_TARGET, None
        elif kind == "vector":
            self.target_type, self.target = POINT, props.get_point("target")
        elif kind == "object":
            self.target_type, self.target = SHAPE, props.get_object("target", "shape")
            if not self.target.surface_area() > 0:
                props.error("the target shape has no area to sample rays from")
        else:
            props.error(f"unsupported 'target' parameter type: {kind} (a point or a shape)")
        m = self.to_world_matrix
        self._direction = m[:3, 2].tolist()      # to_world·(0,0,1), not renormalised (Mitsuba)
        self._axes = (m[:3, 0].tolist(), m[:3, 1].tolist())
        self._center, self._radius = np.zeros(3), RAY_EPSILON

    def set_scene(self, scene) -> None:
        """The scene's bounding sphere, grown by 1 + ε (at least ε)."""
        c, r = scene.bounding_sphere()
        self._center = np.asarray(c, np.float64)
        self._radius = max(RAY_EPSILON, r * (1.0 + RAY_EPSILON))

    def sample_ray(self, film_pos, aperture_sample=None, active=True):
        n = dr.width(film_pos)
        if aperture_sample is None:
            aperture_sample = jt.Array2f(dr.full(jt.Float, 0.5, n), dr.full(jt.Float, 0.5, n))
        d = jt.Array3f(*(dr.full(jt.Float, c, n) for c in self._direction))
        weight = dr.full(jt.Float, 1.0, n)
        r = self._radius
        if self.target_type == POINT:
            o = jt.Array3f(*(float(c) for c in self.target)) - d * (2.0 * r)
        elif self.target_type == SHAPE:
            ps = self.target.sample_position(aperture_sample, active)
            o = ps.p - d * (2.0 * r)
            weight = 1.0 / (ps.pdf * self.target.surface_area())
        else:
            q = warp.square_to_uniform_disk_concentric(aperture_sample)
            ax, ay = self._axes
            perp = jt.Array3f(*(ax[k] * q.x + ay[k] * q.y for k in range(3)))
            o = jt.Array3f(*(float(c) for c in self._center)) + perp * r - d * r
        return Ray(o, d, dr.full(jt.Float, dr.inf, n)), jt.Spectrum(weight)

    def __repr__(self):
        return f"DistantSensor(direction={self._direction}, target={self.target_type}, film={self.film!r})"

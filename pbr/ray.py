"""Rays, and the offsets that keep spawned rays off the surface they leave."""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from . import jit as jt

# Relative offset for spawned rays, as Mitsuba's math::RayEpsilon (1500 ulp of 1.0f).
RAY_EPSILON = 1500 * 2.0 ** -24
SHADOW_EPSILON = 10 * RAY_EPSILON


@dataclass
class Ray:
    """o + t d for t in (0, maxt). ``d`` is unit length for camera and scattered rays."""
    o: object   # jt.Array3f
    d: object   # jt.Array3f
    maxt: object  # jt.Float
    time: object = None  # jt.Float: time in the sensor's shutter interval (None: the scene is static)
    wavelengths: object = None  # jt.Array4f: a camera ray's wavelengths in nm (spectral mode; else None)

    def __call__(self, t):
        return dr.fma(self.d, t, self.o)


def offset_origin(p, n, d):
    """p pushed along the geometric normal n to the side that d points into."""
    mag = (1.0 + dr.max(dr.abs(p))) * RAY_EPSILON
    mag = dr.select(dr.dot(n, d) >= 0, mag, -mag)
    return dr.fma(n, mag, p)


def spawn_ray(p, n, d, time=None) -> Ray:
    """Ray leaving surface point p (geometric normal n) in direction d."""
    return Ray(offset_origin(p, n, d), jt.Array3f(d), jt.Float(dr.largest(jt.Float)), time)


def spawn_ray_to(p, n, target, time=None) -> Ray:
    """Shadow ray from surface point p towards point ``target``, stopping just short of it."""
    o = offset_origin(p, n, target - p)
    d = target - o
    dist = dr.norm(d)
    return Ray(o, d / dist, dist * (1.0 - SHADOW_EPSILON), time)

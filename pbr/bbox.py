"""Axis-aligned bounding boxes: the ray-box slab test media use for their extent."""
from __future__ import annotations

import drjit as dr
import numpy as np

from . import jit as jt


def unit_cube_bounds(to_world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(min, max) of the eight corners of [0, 1]^3 mapped by the 4x4 ``to_world``."""
    corners = np.array([[x, y, z, 1.0] for x in (0, 1) for y in (0, 1) for z in (0, 1)])
    p = corners @ np.asarray(to_world, dtype=np.float64).T
    p = p[:, :3] / p[:, 3:]
    return p.min(axis=0), p.max(axis=0)


def ray_intersect(bmin, bmax, o, d):
    """(hit, t_near, t_far) of the ray o + t d with the box [bmin, bmax], for all t
    (the ray's maxt and t < 0 are not excluded): Williams et al. 2004, as Mitsuba's
    BoundingBox::ray_intersect, with its NaN-safe minimum and maximum (a slab the ray
    is parallel to gives t = nan or inf, which the other slabs override)."""
    bmin = jt.Array3f(*(float(v) for v in bmin))
    bmax = jt.Array3f(*(float(v) for v in bmax))
    hit = (d.x != 0) | (d.y != 0) | (d.z != 0)
    d_rcp = dr.rcp(d)
    forward = d_rcp >= 0
    t_min = (dr.select(forward, bmin, bmax) - o) * d_rcp
    t_max = (dr.select(forward, bmax, bmin) - o) * d_rcp

    def maximum_safe(a, b):
        return dr.select((a > b) | ~dr.isfinite(b), a, b)

    def minimum_safe(a, b):
        return dr.select((a < b) | ~dr.isfinite(b), a, b)

    hit &= ~((t_min.x > t_max.y) | (t_min.y > t_max.x))
    near = maximum_safe(t_min.x, t_min.y)
    far = minimum_safe(t_max.x, t_max.y)
    hit &= ~((near > t_max.z) | (t_min.z > far))
    near = maximum_safe(near, t_min.z)
    far = minimum_safe(far, t_max.z)
    return hit, near, far

"""Analytic disk: Mitsuba's unit disk (z = 0, radius 1, normal +z) mapped by to_world."""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..registry import register
from .base import PositionSample, Shape


@register("shape", "disk")
class Disk(Shape):
    kind = "disk"

    def __init__(self, props):
        self._read_common(props)
        to_world = props.get_transform("to_world")
        self.to_world = to_world
        m = to_world.matrix
        du, dv = m[:3, 0], m[:3, 1]
        normal = np.cross(du, dv)
        if np.linalg.norm(normal) == 0:
            props.error("to_world collapses the disk to a line or a point")
        self.area = float(math.pi * np.linalg.norm(normal))   # ellipse area π|du × dv|
        self.normal = to_world.apply_normal(np.array([0.0, 0.0, 1.0]))
        self.normal /= np.linalg.norm(self.normal)

    def surface_area(self) -> float:
        return self.area

    def bbox(self):
        m = self.to_world.matrix
        c = m[:3, 3]
        ext = np.sqrt(m[:3, 0] ** 2 + m[:3, 1] ** 2)   # extent of c + cosφ du + sinφ dv per axis
        return c - ext, c + ext

    def sample_position(self, sample, active=True) -> PositionSample:
        q = warp.square_to_uniform_disk_concentric(sample)
        m = self.to_world.matrix
        p = jt.Array3f(*[float(m[k, 0]) * q.x + float(m[k, 1]) * q.y + float(m[k, 3]) for k in range(3)])
        n_np = -self.normal if self.flip_normals else self.normal
        w = dr.width(p)
        n = jt.Array3f(*[dr.full(jt.Float, float(x), w) for x in n_np])
        # uv: (radius, angle / 2π) as Mitsuba's disk
        r = dr.norm(q)
        phi = dr.atan2(q.y, q.x)
        phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
        return PositionSample(p, n, jt.Array2f(r, phi * (0.5 / math.pi)), dr.full(jt.Float, 1.0 / self.area, w))

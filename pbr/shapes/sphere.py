"""Analytic sphere: |p − c| = r. Sampled by the cone of directions it subtends (Mitsuba's strategy)."""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..frame import Frame
from ..interaction import DirectionSample
from ..ray import RAY_EPSILON
from ..registry import register
from .base import PositionSample, Shape


@register("shape", "sphere")
class Sphere(Shape):
    kind = "sphere"

    def __init__(self, props):
        self._read_common(props)
        center = props.get_point("center", (0.0, 0.0, 0.0))
        radius = props.get_float("radius", 1.0, min=0.0, min_exclusive=True)
        to_world = props.get_transform("to_world")
        m = to_world.matrix[:3, :3]
        scales = np.linalg.norm(m, axis=0)
        if not np.allclose(scales, scales[0], rtol=1e-4) or not np.allclose(m.T @ m, np.diag(scales ** 2),
                                                                            atol=1e-4 * scales[0] ** 2):
            props.error(f"to_world must be a similarity transform (uniform scale, no shear); columns scale by {scales.tolist()}")
        self.center = to_world.apply_point(np.asarray(center, np.float64))
        self.radius = float(radius * scales[0])
        self.rotation = m / scales[0]           # local frame, for uv
        self.area = 4.0 * math.pi * self.radius ** 2

    def surface_area(self) -> float:
        return self.area

    def bbox(self):
        return self.center - self.radius, self.center + self.radius

    def _c(self):
        return jt.Array3f(*[float(x) for x in self.center])

    def sample_position(self, sample, active=True) -> PositionSample:
        d = warp.square_to_uniform_sphere(sample)
        n = -d if self.flip_normals else d
        return PositionSample(dr.fma(d, self.radius, self._c()), n, jt.Array2f(sample),
                              dr.full(jt.Float, 1.0 / self.area, dr.width(d)))

    def sample_direction(self, it, sample, active=True) -> DirectionSample:
        """Outside: uniform in the cone of half-angle θmax, sin θmax = r/|c − p|. Inside: by area."""
        c, r = self._c(), self.radius
        dc = c - it.p
        dc2 = dr.squared_norm(dc)
        r_adj = r * ((1.0 + RAY_EPSILON) if self.flip_normals else (1.0 - RAY_EPSILON))
        outside = dc2 > r_adj * r_adj
        inv_dc = dr.rsqrt(dc2)
        sin_max = r * inv_dc
        sin_max2 = dr.square(sin_max)
        cos_max = dr.safe_sqrt(1.0 - sin_max2)
        # sin²θ of the sampled cone direction; Taylor form for tiny cones avoids cancellation
        sin2 = dr.select(sin_max2 > 0.00068523,
                         1.0 - dr.square(dr.fma(cos_max - 1.0, sample.x, 1.0)), sin_max2 * sample.x)
        cos_t = dr.safe_sqrt(1.0 - sin2)
        # angle α at the centre between -dc and the surface point seen at θ (law of sines)
        inv_sin_max = 1.0 / sin_max
        cos_a = sin2 * inv_sin_max + cos_t * dr.safe_sqrt(dr.fma(-sin2, dr.square(inv_sin_max), 1.0))
        sin_a = dr.safe_sqrt(dr.fma(-cos_a, cos_a, 1.0))
        s_phi, c_phi = dr.sincos(sample.y * (2.0 * math.pi))
        d_cone = Frame.from_normal(-dc * inv_dc).to_world(jt.Array3f(c_phi * sin_a, s_phi * sin_a, cos_a))
        d_area = warp.square_to_uniform_sphere(sample)
        nrm = dr.select(outside, d_cone, d_area)
        p = dr.fma(nrm, r, c)
        d = p - it.p
        dist2 = dr.squared_norm(d)
        dist = dr.sqrt(dist2)
        d = d / dist
        pdf_cone = warp.square_to_uniform_cone_pdf(jt.Array3f(0, 0, 1), cos_max)
        pdf_area = dist2 / (self.area * dr.abs(dr.dot(d, nrm)))
        pdf = dr.select(outside, pdf_cone, pdf_area)
        pdf = dr.select(dist == 0, 0.0, pdf)
        n_out = -nrm if self.flip_normals else nrm
        w = dr.width(pdf)
        return DirectionSample(p, n_out, d, dist, pdf, dr.zeros(jt.Bool, w), dr.zeros(jt.UInt32, w))

    def pdf_direction(self, it, ds, active=True):
        sin_a = self.radius / dr.norm(self._c() - it.p)
        cos_a = dr.safe_sqrt(1.0 - sin_a * sin_a)
        return dr.select(sin_a < dr.one_minus_epsilon(jt.Float),
                         warp.square_to_uniform_cone_pdf(jt.Array3f(0, 0, 1), cos_a),
                         dr.square(ds.dist) / (self.area * dr.abs(dr.dot(ds.d, ds.n))))

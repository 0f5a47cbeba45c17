"""Orthonormal frames: the local shading coordinate system (s, t, n), with n = +z."""
from __future__ import annotations

from dataclasses import dataclass

import drjit as dr

from . import jit as jt


def coordinate_system(n):
    """Two unit vectors (s, t) completing the unit vector n to a right-handed frame.

    Duff et al. 2017, "Building an orthonormal basis, revisited": branch-free in the sign of n.z.
    """
    sign = dr.copysign(1.0, n.z)     # -0 gives -1, as Mitsuba's C++ sign()
    a = -1.0 / (sign + n.z)
    b = n.x * n.y * a
    s = jt.Array3f(dr.fma(n.x * n.x * a, sign, 1.0), sign * b, -sign * n.x)
    t = jt.Array3f(b, dr.fma(n.y * n.y, a, sign), -n.y)
    return s, t


@dataclass
class Frame:
    s: object
    t: object
    n: object

    @staticmethod
    def from_normal(n) -> "Frame":
        s, t = coordinate_system(n)
        return Frame(s, t, jt.Array3f(n))

    @staticmethod
    def from_normal_tangent(n, dp_du) -> "Frame":
        """Frame whose s is dp_du made orthogonal to n (Gram–Schmidt); falls back to any s."""
        s = dp_du - n * dr.dot(n, dp_du)
        len2 = dr.squared_norm(s)
        s_any, _ = coordinate_system(n)
        s = dr.select(len2 > 1e-12, s * dr.rsqrt(dr.select(len2 > 1e-12, len2, 1.0)), s_any)
        return Frame(s, dr.cross(n, s), jt.Array3f(n))

    def to_local(self, v):
        return jt.Array3f(dr.dot(v, self.s), dr.dot(v, self.t), dr.dot(v, self.n))

    def to_world(self, v):
        return dr.fma(self.s, v.x, dr.fma(self.t, v.y, self.n * v.z))


# Trigonometry of a local direction v (unit, frame n = +z).
def cos_theta(v):
    return v.z

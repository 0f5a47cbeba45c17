"""Linear curves, as Mitsuba's ``linearcurve``: tubes through a polyline with per-point radius,
rounded at the joints and closed by spheres at both ends.

========= ========= ========= ========================================================
Parameter Type      Default   Meaning
========= ========= ========= ========================================================
filename  string    required  the curve file (pbr.shapes.curve: ``x y z r`` per line,
                              an empty line between curves; at least 2 points a curve)
to_world  transform identity  object-to-world map of the positions; radii are kept
========= ========= ========= ========================================================

Geometry is Embree's round linear curve (RTC_GEOMETRY_TYPE_ROUND_LINEAR_CURVE, which
Mitsuba's CPU variants trace; Embree 3.13 built as Mitsuba builds it, with
EMBREE_BACKFACE_CULLING_CURVES). A segment from sphere (p0, r0) to sphere (p1, r1) is the cone
touching both spheres tangentially, between its planes of contact, together with the sphere at
p1 and, when no segment precedes it, the sphere at p0. With L = p1 - p0, Δr = r1 - r0 and
g = |L|² - Δr², a point h lies on the cone where

    (|L|² - Δr²) |h - p0|² - ((h - p0)·L)² = |L|² r0² + 2 r0 Δr (h - p0)·L,

and its contact coordinate y = (h - p0)·L + r0 Δr runs from 0 to g between the planes; h is
then on the sphere of centre p0 + (y / g) L (Embree: "Ray Tracing Generalized Tube
Primitives", Han et al. 2019). The end sphere counts beyond the plane y = g only, and not
past the next segment's first contact plane. Only front faces are hit: each piece gives
its nearer root, and the nearest of those is the hit if it lies ahead of the origin (a ray
from inside the tube sees nothing). Segments follow each other when their first points
are consecutive in the file, which is how Embree derives its neighbour flags.

Surface interaction (Mitsuba's compute_surface_interaction): with v the contact fraction
y / g (0 and 1 on the start and end spheres) and c = (1 - v) p0 + v p1, the normal is
(p - c) / |p - c|; u is the angle of that normal about the segment from v_rad towards v_rot
(pbr.shapes.curve.local_frame), over 2π; the uv's v is (v + segment) / segment count.
Mitsuba leaves ∂p/∂u and ∂p/∂v zero, so the shading frame is built around n alone. Curves
have no area sampling in Mitsuba 3.9.1 and cannot be area emitters.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..registry import register
from .base import Shape, ShapeGroup, SurfaceHit, outward
from .curve import around, load_curves, local_frame, refuse_emitter

#: Embree's constants: float epsilon (``ulp``) and the smallest |A| it divides by.
ULP = float(np.finfo(np.float32).eps)
MIN_RCP_INPUT = 1e-18


def _xyz(v):
    return jt.Array3f(v.x, v.y, v.z)


def _front_sphere_root(org, d, rcp_dd, center, r):
    """(h² >= 0, nearer root) of the ray org + t d against the sphere (center, r)."""
    o_c = org - center
    b = dr.dot(o_c, d)
    h2 = b * b - dr.dot(d, d) * (dr.squared_norm(o_c) - r * r)
    return h2 >= 0, (-b - dr.sqrt(dr.select(h2 >= 0, h2, 0.0))) * rcp_dd


def ray_round_line(o, d, v0, v1, v_right, has_right, has_left):
    """Front hit (found, t, v) of the ray o + t d (t >= 0) on one round linear segment, as
    Embree 3.13 with backface culling intersects it (roundline_intersector.h).

    v0, v1: Array4f (point, radius) of the segment; v_right: the following control point
    (used where has_right); has_left: whether a segment precedes (else the start sphere is
    part of this one). v is Embree's u: the contact fraction y / g, 0 or 1 on the spheres.
    """
    p0, p1, r0, r1 = _xyz(v0), _xyz(v1), v0.w, v1.w
    dd = dr.dot(d, d)
    rcp_dd = 1.0 / dd
    # Origin moved to the ray's point nearest the segment's centre, for stable roots.
    dt = dr.dot(0.5 * (p0 + p1) - o, d) * rcp_dd
    org = dr.fma(d, dt, o)

    dP = p1 - p0
    dPdP = dr.dot(dP, dP)
    dr_ = r1 - r0
    r0dr = r0 * dr_
    g = dPdP - dr_ * dr_
    O = org - p0
    OdP, dOdP = dr.dot(dP, O), dr.dot(dP, d)
    yp = OdP + r0dr
    A = g * dd - dOdP * dOdP
    B = 2.0 * (g * dr.dot(d, O) - dOdP * yp)
    C = g * dr.dot(O, O) - OdP * OdP - r0 * r0 * dPdP - 2.0 * r0dr * OdP
    D = B * B - 4.0 * A * C
    valid_cone = (D >= 0) & (g > 0) & (dr.abs(A) > MIN_RCP_INPUT)
    t_front = (-B - dr.sqrt(dr.select(D >= 0, D, 0.0))) / (2.0 * A)
    y_front = dr.fma(t_front, dOdP, yp)
    t_cone = dr.select(valid_cone & (y_front > -ULP) & (y_front <= g), t_front, dr.inf)
    valid = valid_cone | (g <= 0)      # g <= 0: the cone lies inside an end sphere

    # End sphere: beyond the cone's end plane, and not past the next segment's start plane.
    ok1, t1 = _front_sphere_root(org, d, rcp_dd, p1, r1)
    h1 = dr.fma(d, t1, org)
    pR, rR = _xyz(v_right), v_right.w
    clipped = has_right & (dr.dot(h1 - p1, pR - p1) > -r1 * (rR - r1))
    t_sph1 = dr.select(valid & ok1 & (dr.fma(t1, dOdP, yp) > g) & ~clipped, t1, dr.inf)

    # Start sphere, before the cone's start plane, when no segment precedes.
    ok0, t0 = _front_sphere_root(org, d, rcp_dd, p0, r0)
    t_sph0 = dr.select(valid & ~has_left & ok0 & (dr.fma(t0, dOdP, yp) < 0), t0, dr.inf)

    t_sph = dr.minimum(t_sph0, t_sph1)
    t_low = dr.minimum(t_cone, t_sph)
    found = valid & (t_low != dr.inf) & (dt + t_low >= 0)
    v = dr.select(t_low == t_cone, dr.clip(y_front / g, 0.0, 1.0),
                  dr.select(t_low == t_sph0, 0.0, 1.0))
    return found, dt + t_low, v


class LinearCurveGroup(ShapeGroup):
    """Segments of all linear curves; rows: (p0, r0), (p1, r1), (p_next, r_next),
    (has_right, has_left, 0, 0)."""
    name = "linear curves"
    n_rows = 4

    def __init__(self, shapes):
        self.shapes = list(shapes)
        v0, v1, vr, flags, shape_id, local, count = [], [], [], [], [], [], []
        for s in self.shapes:
            cp = np.concatenate([s.points, s.radius[:, None]], axis=1).astype(np.float32)
            seg = s.segments
            right = np.append(seg[1:] == seg[:-1] + 1, False)     # Embree's neighbour flags
            left = np.insert(right[:-1], 0, False)
            nxt = np.where(right[:, None], cp[np.minimum(seg + 2, len(cp) - 1)], np.inf)
            v0.append(cp[seg]), v1.append(cp[seg + 1]), vr.append(nxt)
            flags.append(np.stack([right, left], 1).astype(np.float32))
            shape_id.append(np.full(len(seg), s.index)), local.append(np.arange(len(seg)))
            count.append(np.full(len(seg), len(seg)))
        self._v0, self._v1, self._vr = (np.concatenate(a).astype(np.float32) for a in (v0, v1, vr))
        self._flags = np.concatenate(flags)
        self.size = len(self._v0)
        self._p0, self._p1 = jt.vec3(self._v0[:, :3]), jt.vec3(self._v1[:, :3])
        self._shape = jt.uints(np.concatenate(shape_id))
        self._local = jt.uints(np.concatenate(local))
        self._count = jt.floats(np.concatenate(count))

    @staticmethod
    def of(shapes):
        return LinearCurveGroup(shapes)

    def bounds(self):
        """The box of both end spheres, which holds the segment's cone and spheres."""
        lo = np.minimum(self._v0[:, :3] - self._v0[:, 3:], self._v1[:, :3] - self._v1[:, 3:])
        hi = np.maximum(self._v0[:, :3] + self._v0[:, 3:], self._v1[:, :3] + self._v1[:, 3:])
        lo, hi = lo.astype(np.float64), hi.astype(np.float64)
        pad = 1e-6 * np.abs(np.concatenate([lo, hi], 1)).max(axis=1, keepdims=True)
        return outward(lo - pad, hi + pad)

    def rows(self):
        rows = np.zeros((self.size, 4, 4), np.float32)
        rows[:, 0], rows[:, 1], rows[:, 2] = self._v0, self._v1, self._vr
        rows[:, 3, :2] = self._flags
        return rows

    @staticmethod
    def ray_test(rows, o, d):
        found, t, v = ray_round_line(o, d, rows[0], rows[1], rows[2], rows[3].x > 0, rows[3].y > 0)
        return found & (t > 0), t, v, 0.0

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        p0 = dr.gather(jt.Array3f, self._p0, prim, active)
        p1 = dr.gather(jt.Array3f, self._p1, prim, active)
        c = dr.fma(p1 - p0, u, p0)
        n = dr.normalize(p - c)
        v_rot, v_rad = local_frame(dr.normalize(p1 - p0))
        local = dr.gather(jt.UInt32, self._local, prim, active)
        uv = jt.Array2f(around(p - c, v_rot, v_rad),
                        (u + jt.Float(local)) / dr.gather(jt.Float, self._count, prim, active))
        z3 = dr.zeros(jt.Array3f, dr.width(p))
        return SurfaceHit(jt.Array3f(p), n, jt.Array3f(n), uv, z3, jt.Array3f(z3),
                          dr.gather(jt.UInt32, self._shape, prim, active), local,
                          dr.zeros(jt.Array2f, dr.width(p)))


@register("shape", "linearcurve")
class LinearCurve(Shape):
    kind = "linearcurve"
    group = LinearCurveGroup

    def __init__(self, props):
        self._read_common(props)
        refuse_emitter(self, props, "linearcurve")
        curves, self.to_world = load_curves(props, 2, "linear curve")
        self.points, self.radius = curves.points, curves.radius
        #: First control point of each segment: every point but the last of each curve.
        self.segments = np.concatenate([np.arange(a, b - 1) for a, b in
                                        zip(curves.first[:-1], curves.first[1:])]).astype(np.int64)

    def surface_area(self) -> float:
        raise NotImplementedError("linear curves have no surface area (as in Mitsuba 3.9.1)")

    def bbox(self):
        """Mitsuba's: the box of the spheres at all control points."""
        r = self.radius[:, None].astype(np.float64)
        p = self.points.astype(np.float64)
        return (p - r).min(axis=0), (p + r).max(axis=0)

    def sample_position(self, sample, active=True):
        raise NotImplementedError("linear curves have no area sampling (as in Mitsuba 3.9.1)")

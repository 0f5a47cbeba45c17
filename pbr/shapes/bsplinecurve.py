"""Cubic B-spline curves, as Mitsuba's ``bsplinecurve``: open tubes of varying radius around
uniform cubic B-splines.

========= ========= ========= ========================================================
Parameter Type      Default   Meaning
========= ========= ========= ========================================================
filename  string    required  the curve file (pbr.shapes.curve: ``x y z r`` per line,
                              an empty line between curves; at least 4 points a curve)
to_world  transform identity  object-to-world map of the positions; radii are kept
========= ========= ========= ========================================================

A curve of control points q_0 .. q_{n-1} (each a position and a radius) has n - 3 segments;
segment i is the uniform cubic B-spline of q_i .. q_{i+3}, for v in [0, 1]:

    c(v) = ((1-v)³ q_i + (3v³ - 6v² + 4) q_{i+1} + (-3v³ + 3v² + 3v + 1) q_{i+2} + v³ q_{i+3}) / 6,

the radius r(v) likewise. Neighbouring segments share three control points and join with
continuous first and second derivatives. As a cubic Bézier curve (Bernstein basis, the seed's
chapter on Bézier curves) the same segment has the control points

    b0 = (q_i + 4 q_{i+1} + q_{i+2}) / 6,   b1 = (2 q_{i+1} + q_{i+2}) / 3,
    b2 = (q_{i+1} + 2 q_{i+2}) / 3,          b3 = (q_{i+1} + 4 q_{i+2} + q_{i+3}) / 6,

which follows from equating the two cubics' values and first two derivatives at v = 0 and
v = 1 (c(0) = b0, c'(0) = 3 (b1 - b0) = (q_{i+2} - q_i) / 2, ...). The Bézier form gives the
bounds: the curve lies in the convex hull of b0..b3 and the radius below max(b_k.r); pbr
splits each segment into SUBDIVISIONS pieces by de Casteljau's algorithm, each a primitive
of the accelerator with the box of its control hull grown by its largest radius.

The surface is Embree's round B-spline (RTC_GEOMETRY_TYPE_ROUND_BSPLINE_CURVE, which
Mitsuba's CPU variants trace): the sweep of the circle of radius r(v) centred on c(v) in the
plane normal to c'(v). A ray point Q lies on it where, for some v,

    f(v, t) = (Q(t) - c(v)) · T(v) = 0   and   g(v, t) = sqrt(|Q - c|² - f²) - r(v) = 0,

T = c' / |c'|. pbr solves this 2 x 2 system by Newton's method, as Embree does (Embree seeds
it from a recursive subdivision into bounding cylinders; pbr runs it twice for each piece,
from the ray's entry into the cylinder of the piece's largest radius around its chord and
from the ray's closest approach to the chord, and keeps the nearer root). Only front faces count (the normal below against
the ray), as in Mitsuba, whose Embree is built with backface culling for curves; rays from
inside a tube see nothing. The swept surface is well defined while the radius stays below
the radius of curvature of the centre line (Embree's condition as well). With Embree as the
accelerator, Embree's round B-spline finds the hit (one primitive per segment, as Mitsuba
builds it) and pbr refines it by the same Newton steps from Embree's (t, v); Embree 4.4 as
pbr loads it does not cull back faces, so a hit that fails the front-face test is passed and
Embree asked again beyond it (pbr.accel).

Surface interaction (Mitsuba's compute_surface_interaction and partials): with R = p - c(v),
the normal is n ∝ (|c'|² - R·c'') R - r r' c'; u is the angle of R about the curve from v_rad
towards v_rot (pbr.shapes.curve.local_frame), over 2π; the uv's v is (v + segment) / segment
count; ∂p/∂u and ∂p/∂v come from the Frenet frame (curvature κ, torsion τ) as Mitsuba derives
them. Curves have no area sampling in Mitsuba 3.9.1 and cannot be area emitters.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..frame import coordinate_system
from ..registry import register
from .base import NativeGeometry, PrimitiveHit, Shape, ShapeGroup, SurfaceHit, outward
from .curve import around, load_curves, local_frame, refuse_emitter

#: Accelerator primitives per segment (sub-intervals of v, each with its own box and seed).
SUBDIVISIONS = 4
#: Newton steps on (f, g).
NEWTON_STEPS = 8
#: Newton steps from Embree's hit, already a root to float precision (3 and 8 give the same hits
#: on 60000 rays at tests/test_curves.py's three B-spline sets; 3 about 8 % more rays/s).
REFINE_STEPS = 3


_TO_BEZIER = np.array([[1, 4, 1, 0], [0, 4, 2, 0], [0, 2, 4, 0], [0, 1, 4, 1]], np.float64) / 6.0


def bspline_to_bezier(q):
    """(..., 4, k) B-spline control points -> the (..., 4, k) Bézier control points of the
    same cubic segment."""
    return np.einsum("ij,...jk->...ik", _TO_BEZIER, q)


def bezier_piece(b, a, z):
    """Control points of the Bézier curve b (..., 4, k) restricted to [a, z] and reparametrised
    to [0, 1]: the blossoms b(a,a,a), b(a,a,z), b(a,z,z), b(z,z,z) (de Casteljau)."""
    def blossom(x, y, w):
        p = b
        for s in (x, y, w):
            p = p[..., :-1, :] * (1 - s) + p[..., 1:, :] * s
        return p[..., 0, :]
    return np.stack([blossom(a, a, a), blossom(a, a, z), blossom(a, z, z), blossom(z, z, z)], -2)


def _bezier(b, s):
    """Value, first and second derivative of the cubic Bézier with control points b[0..3]
    (Array4f: position and radius) at s."""
    s1 = 1.0 - s
    value = b[0] * (s1 * s1 * s1) + b[1] * (3.0 * s1 * s1 * s) + b[2] * (3.0 * s1 * s * s) + b[3] * (s * s * s)
    d1 = ((b[1] - b[0]) * (s1 * s1) + (b[2] - b[1]) * (2.0 * s1 * s) + (b[3] - b[2]) * (s * s)) * 3.0
    d2 = ((b[2] - b[1] * 2.0 + b[0]) * s1 + (b[3] - b[2] * 2.0 + b[1]) * s) * 6.0
    return value, d1, d2


def _xyz(v):
    return jt.Array3f(v.x, v.y, v.z)


def _newton(rel, d, s, t, tol, s_lo=0.0, s_hi=1.0, steps=NEWTON_STEPS):
    """(found, t, s) after ``steps`` Newton steps on (f, g) from (s, t): found where both
    residuals end below tol, s lies in [s_lo, s_hi] (margin 1e-4) and the normal faces the ray."""
    for _ in range(steps):
        P4, dP4, ddP4 = _bezier(rel, s)
        P, dP, ddP = _xyz(P4), _xyz(dP4), _xyz(ddP4)
        R = d * t - P
        len_dP2 = dr.squared_norm(dP)
        inv_len = dr.rsqrt(len_dP2)
        T = dP * inv_len
        dT = (ddP * len_dP2 - dP * dr.dot(dP, ddP)) * (inv_len * inv_len * inv_len)
        f = dr.dot(R, T)
        df_ds = dr.dot(R, dT) - dr.dot(dP, T)
        df_dt = dr.dot(d, T)
        K = dr.squared_norm(R) - f * f
        rsqrt_K = dr.rsqrt(dr.select(K > 0, K, 1e-30))
        g = K * rsqrt_K - P4.w
        dg_ds = (-dr.dot(R, dP) - f * df_ds) * rsqrt_K - dP4.w
        dg_dt = (dr.dot(R, d) - f * df_dt) * rsqrt_K
        inv_det = 1.0 / (df_ds * dg_dt - df_dt * dg_ds)
        s = s - (dg_dt * f - df_dt * g) * inv_det
        t = t - (df_ds * g - dg_ds * f) * inv_det
    P4, dP4, ddP4 = _bezier(rel, s)
    P, dP, ddP = _xyz(P4), _xyz(dP4), _xyz(ddP4)
    R = d * t - P
    f = dr.dot(R, dr.normalize(dP))
    g = dr.sqrt(dr.maximum(dr.squared_norm(R) - f * f, 0.0)) - P4.w
    n = (dr.squared_norm(dP) - dr.dot(R, ddP)) * R - (P4.w * dP4.w) * dP
    found = (dr.abs(f) < tol) & (dr.abs(g) < tol) & (s >= s_lo - 1e-4) & (s <= s_hi + 1e-4) & (dr.dot(n, d) < 0)
    return found, t, s


def _relative(o, d, b):
    """(dt, control points relative to o + dt d, residual tolerance) of the piece b: work
    relative to the ray's point nearest the piece's centre (small coordinates); the tolerance
    is 2^-17 of the piece's extent there."""
    p0, p3 = _xyz(b[0]), _xyz(b[3])
    dt = dr.dot(0.5 * (p0 + p3) - o, d) / dr.dot(d, d)
    ref = dr.fma(d, dt, o)
    rel = [jt.Array4f(c.x - ref.x, c.y - ref.y, c.z - ref.z, c.w) for c in b]
    a0, a3 = _xyz(rel[0]), _xyz(rel[3])
    r_max = dr.maximum(dr.maximum(rel[0].w, rel[1].w), dr.maximum(rel[2].w, rel[3].w))
    scale = dr.maximum(dr.norm(a0), dr.norm(a3)) + dr.norm(_xyz(rel[1]) - a0) + dr.norm(_xyz(rel[2]) - a3) + r_max
    return dt, rel, scale * 2.0 ** -17


def refine_swept_circle(o, d, b, t, s, s_lo, s_hi):
    """Front hit (found, t, s) of the ray on the swept circle of the cubic whose Bézier piece
    is b, by Newton's method from (s, t) (an approximate root, e.g. Embree's); s may lie in
    [s_lo, s_hi] (the piece's parameters of its whole segment: the piece's cubic is the
    segment's)."""
    dt, rel, tol = _relative(o, d, b)
    found, t, s = _newton(rel, d, s, t - dt, tol, s_lo, s_hi, REFINE_STEPS)
    return found & (dt + t > 0), dt + t, s


def ray_swept_circle(o, d, b):
    """Front hit (found, t, s) of the ray o + t d (t > 0) on the swept circle surface of the
    Bézier piece b (4 Array4f control points: position, radius), s in [0, 1] its parameter.

    Newton's method on f = (Q - P)·T, g = sqrt(|Q - P|² - f²) - r in (s, t) from two seeds:
    the ray's entry into the cylinder of the piece's largest control radius around its chord,
    and its closest approach to the chord line (s from the projection onto the chord). A root
    counts when both residuals are below 2^-17 of the piece's extent; the nearest one ahead
    is the hit."""
    dt, rel, tol = _relative(o, d, b)
    a0, a3 = _xyz(rel[0]), _xyz(rel[3])
    r_max = dr.maximum(dr.maximum(rel[0].w, rel[1].w), dr.maximum(rel[2].w, rel[3].w))

    # Seeds on the chord line a0 -> a3: where the ray enters the cylinder of radius r around
    # it (r_max), its closest approach (r = 0, or no entry); s from the projection.
    axis = a3 - a0
    length = dr.norm(axis)
    inv_length = 1.0 / dr.select(length > 0, length, 1.0)
    e = axis * inv_length
    w = -a0                                          # ray origin (0 after the shift) - a0
    d_perp = d - e * dr.dot(d, e)
    w_perp = w - e * dr.dot(w, e)
    A = dr.squared_norm(d_perp)
    inv_A = 1.0 / dr.select(A > 0, A, 1.0)
    B = dr.dot(w_perp, d_perp)
    t_close = -B * inv_A
    best_t = dr.zeros(jt.Float, dr.width(t_close)) + dr.inf
    best_s = dr.zeros(jt.Float, dr.width(t_close))
    for r in (r_max, 0.0):
        disc = B * B - A * (dr.squared_norm(w_perp) - r * r)
        t = dr.select(disc > 0, t_close - dr.sqrt(dr.select(disc > 0, disc, 0.0)) * inv_A, t_close)
        s = dr.clip(dr.dot(d * t + w, e) * inv_length, 0.0, 1.0)
        found, t, s = _newton(rel, d, s, t, tol)
        better = found & (dt + t > 0) & (t < best_t)
        best_t, best_s = dr.select(better, t, best_t), dr.select(better, s, best_s)
    return best_t != dr.inf, dt + best_t, dr.clip(best_s, 0.0, 1.0)


def cubic_interpolation(q, v):
    """Mitsuba's cubic_interpolation of the B-spline segment q[0..3] (Array4f: position,
    radius) at v: c, c', c'', c''', r, r', r''."""
    v2 = v * v
    v3 = v2 * v
    w = [-v3 + 3 * v2 - 3 * v + 1, 3 * v3 - 6 * v2 + 4, -3 * v3 + 3 * v2 + 3 * v + 1, v3]
    w1 = [-3 * v2 + 6 * v - 3, 9 * v2 - 12 * v, -9 * v2 + 6 * v + 3, 3 * v2]
    w2 = [1 - v, 3 * v - 2, 1 - 3 * v, v]
    pts = [_xyz(c) for c in q]
    c = (pts[0] * w[0] + pts[1] * w[1] + pts[2] * w[2] + pts[3] * w[3]) * (1.0 / 6.0)
    dc = (pts[0] * w1[0] + pts[1] * w1[1] + pts[2] * w1[2] + pts[3] * w1[3]) * (1.0 / 6.0)
    ddc = pts[0] * w2[0] + pts[1] * w2[1] + pts[2] * w2[2] + pts[3] * w2[3]
    dddc = -pts[0] + pts[1] * 3.0 - pts[2] * 3.0 + pts[3]
    r = (q[0].w * w[0] + q[1].w * w[1] + q[2].w * w[2] + q[3].w * w[3]) * (1.0 / 6.0)
    dr_ = (q[0].w * w1[0] + q[1].w * w1[1] + q[2].w * w1[2] + q[3].w * w1[3]) * (1.0 / 6.0)
    ddr = q[0].w * w2[0] + q[1].w * w2[1] + q[2].w * w2[2] + q[3].w * w2[3]
    return c, dc, ddc, dddc, r, dr_, ddr


def partials(q, v, u, n_segments):
    """(∂p/∂u, ∂p/∂v) at (u, v) of a segment, global v scaled by n_segments (Mitsuba's
    BSplineCurve::partials): from the Frenet frame (T, N, B) with curvature κ and torsion τ,
    rad = cos(2πu) v_rad + sin(2πu) v_rot, θ its angle from N,
    ∂p/∂u = 2π r (-sin θ N + cos θ B),
    ∂p/∂v = n_segments (c' + r' rad + r |c'| (cos θ (-κ T + τ B) - sin θ τ N))."""
    c, dc, ddc, dddc, r, dr_, _ = cubic_interpolation(q, v)
    norm_dc = dr.norm(dc)
    cross = dr.cross(dc, ddc)
    norm_cross = dr.norm(cross)
    kappa = norm_cross / (norm_dc * norm_dc * norm_dc)
    tau = dr.dot(dddc, cross) / (norm_cross * norm_cross)
    tau = dr.select((norm_cross < 1e-6) | (dr.norm(dddc) < 1e-6), 0.0, tau)
    frame_t = dc / norm_dc
    frame_n = dr.normalize(dr.cross(cross, dc))
    frame_b = dr.normalize(dr.cross(frame_t, frame_n))
    degenerate = kappa < float(np.finfo(np.float32).eps)
    tau = dr.select(degenerate, 0.0, tau)
    kappa = dr.select(degenerate, 0.0, kappa)
    s_any, t_any = coordinate_system(frame_t)
    frame_n = dr.select(degenerate, s_any, frame_n)
    frame_b = dr.select(degenerate, t_any, frame_b)
    v_rot, v_rad = local_frame(frame_t)
    sin_u, cos_u = dr.sincos(u * (2 * math.pi))
    rad = v_rad * cos_u + v_rot * sin_u
    cos_th, sin_th = dr.dot(frame_n, rad), dr.dot(frame_b, rad)
    radu = frame_b * cos_th - frame_n * sin_th
    radv = (frame_b * tau - frame_t * kappa) * (norm_dc * cos_th) - frame_n * (norm_dc * sin_th * tau)
    dp_du = radu * (r * 2 * math.pi)
    dp_dv = (dc + rad * dr_ + radv * r) * n_segments
    return dp_du, dp_dv


class BSplineCurveGroup(ShapeGroup):
    """Pieces of the segments of all B-spline curves (SUBDIVISIONS per segment); rows: the
    piece's four Bézier control points (position, radius) and (v at its start, v at its end,
    0, 0)."""
    name = "B-spline curves"
    n_rows = 5

    def __init__(self, shapes):
        self.shapes = list(shapes)
        q, shape_id, local, count = [], [], [], []
        for s in self.shapes:
            cp = np.concatenate([s.points, s.radius[:, None]], axis=1).astype(np.float64)
            seg = s.segments
            q.append(np.stack([cp[seg + k] for k in range(4)], 1))
            shape_id.append(np.full(len(seg), s.index)), local.append(np.arange(len(seg)))
            count.append(np.full(len(seg), len(seg)))
        self._q = np.concatenate(q).astype(np.float32)           # (S, 4, 4) B-spline points
        self.n_segments = len(self._q)
        bez = bspline_to_bezier(self._q.astype(np.float64))
        edges = np.linspace(0.0, 1.0, SUBDIVISIONS + 1)
        self._pieces = np.stack([bezier_piece(bez, edges[k], edges[k + 1])
                                 for k in range(SUBDIVISIONS)], 1).reshape(-1, 4, 4)
        self._range = np.tile(np.stack([edges[:-1], edges[1:]], 1), (self.n_segments, 1))
        self.size = len(self._pieces)
        self._q_jt = [jt.Array4f(*[jt.floats(self._q[:, k, j]) for j in range(4)]) for k in range(4)]
        self._shape = jt.uints(np.concatenate(shape_id))
        self._local = jt.uints(np.concatenate(local))
        self._count = jt.floats(np.concatenate(count))

    @staticmethod
    def of(shapes):
        return BSplineCurveGroup(shapes)

    def bounds(self):
        """The box of each piece's control hull, grown by its largest control radius."""
        xyz, r = self._pieces[:, :, :3], self._pieces[:, :, 3].max(axis=1, keepdims=True)
        lo, hi = xyz.min(axis=1) - r, xyz.max(axis=1) + r
        pad = 1e-6 * (np.abs(np.concatenate([lo, hi], 1)).max(axis=1, keepdims=True) + r)
        return outward(lo - pad, hi + pad)

    def rows(self):
        rows = np.zeros((self.size, 5, 4), np.float32)
        rows[:, :4] = self._pieces
        rows[:, 4, :2] = self._range
        return rows

    @staticmethod
    def ray_test(rows, o, d):
        found, t, s = ray_swept_circle(o, d, rows[:4])
        v = dr.clip(dr.fma(rows[4].y - rows[4].x, s, rows[4].x), 0.0, 1.0)
        return found, t, v, 0.0

    def native(self):
        """Embree's round B-spline curves, one per segment (SUBDIVISIONS pieces of the group);
        their hits are refined by Newton's method from Embree's (t, u) and back faces passed."""
        points, first, offset = [], [], 0
        for sh in self.shapes:
            points.append(np.concatenate([sh.points, sh.radius[:, None]], axis=1))
            first.append(sh.segments + offset)
            offset += len(sh.points)
        return NativeGeometry("bspline_curves", (np.concatenate(points).astype(np.float32),
                                                 np.concatenate(first).astype(np.uint32)),
                              exact=False, pieces=SUBDIVISIONS, front_only=True)

    def refine(self, rows, o, d, t, u, v, t_max, active):
        """Newton's method on the piece from Embree's t and segment parameter u; u of the hit
        is the segment's v (any piece of the segment gives the same interaction)."""
        a, z = rows[4].x, rows[4].y
        inv = 1.0 / (z - a)
        found, t, s = refine_swept_circle(o, d, rows[:4], t, (u - a) * inv, -a * inv, (1.0 - a) * inv)
        return PrimitiveHit(found, t, dr.clip(dr.fma(z - a, s, a), 0.0, 1.0), 0.0, 0)

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        seg = prim // SUBDIVISIONS
        count = dr.gather(jt.Float, self._count, seg, active)
        local = dr.gather(jt.UInt32, self._local, seg, active)
        q = [dr.gather(jt.Array4f, a, seg, active) for a in self._q_jt]
        c, dc, ddc, _, r, dr_, _ = cubic_interpolation(q, u)
        rad = p - c
        n = dr.normalize((dr.squared_norm(dc) - dr.dot(rad, ddc)) * rad - (r * dr_) * dc)
        v_rot, v_rad = local_frame(dr.normalize(dc))
        uv = jt.Array2f(around(rad, v_rot, v_rad), (u + jt.Float(local)) / count)
        # Mitsuba's partials take the segment and v back from the global v.
        seg_uv = dr.minimum(jt.UInt32(dr.floor(uv.y * count)), jt.UInt32(count) - 1)
        first = seg - local
        q2 = [dr.gather(jt.Array4f, a, first + seg_uv, active) for a in self._q_jt]
        dp_du, dp_dv = partials(q2, uv.y * count - jt.Float(seg_uv), uv.x, count)
        return SurfaceHit(jt.Array3f(p), n, jt.Array3f(n), uv, dp_du, dp_dv,
                          dr.gather(jt.UInt32, self._shape, seg, active), local,
                          dr.zeros(jt.Array2f, dr.width(p)))


@register("shape", "bsplinecurve")
class BSplineCurve(Shape):
    kind = "bsplinecurve"
    group = BSplineCurveGroup
    modes = ALL_MODES          # geometry only: the same in every colour mode

    def __init__(self, props):
        self._read_common(props)
        refuse_emitter(self, props, "bsplinecurve")
        curves, self.to_world = load_curves(props, 4, "B-spline curve")
        self.points, self.radius = curves.points, curves.radius
        #: First control point of each segment: all but the last three of each curve.
        self.segments = np.concatenate([np.arange(a, b - 3) for a, b in
                                        zip(curves.first[:-1], curves.first[1:])]).astype(np.int64)

    def surface_area(self) -> float:
        raise NotImplementedError("B-spline curves have no surface area (as in Mitsuba 3.9.1)")

    def bbox(self):
        """Mitsuba's: the box of the spheres at all control points."""
        r = self.radius[:, None].astype(np.float64)
        p = self.points.astype(np.float64)
        return (p - r).min(axis=0), (p + r).max(axis=0)

    def sample_position(self, sample, active=True):
        raise NotImplementedError("B-spline curves have no area sampling (as in Mitsuba 3.9.1)")

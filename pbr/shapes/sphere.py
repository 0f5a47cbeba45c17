"""Analytic sphere: |p − c| = r. Sampled by the cone of directions it subtends (Mitsuba's strategy).

========== ========= ========= ===================================================
Parameter  Type      Default   Meaning
========== ========= ========= ===================================================
center     point     (0, 0, 0) centre, before to_world
radius     float     1         radius (> 0), before to_world
to_world   transform identity  a similarity transform (uniform scale, no shear; else a
                               warning, and the radius of its first axis, as Mitsuba)
flip_normals boolean false     normals point inwards
========== ========= ========= ===================================================
"""
from __future__ import annotations

import math
import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..core.transform import Transform
from ..kinds import components
from ..frame import Frame
from ..interaction import DirectionSample
from ..ray import RAY_EPSILON
from ..registry import register
from .base import NativeGeometry, PositionSample, Shape, ShapeGroup, SurfaceHit, Tessellation, outward


def ray_sphere(o, d, center, radius):
    """Nearest t > 0 where the ray meets the sphere; rays from inside hit the far side.

    Roots of a t^2 + 2 b t + c = 0 with a = d.d, b = f.d, c = f.f - r^2, f = o - center.
    The discriminant b^2 - a c is evaluated as a (r^2 - |l|^2), with l = f - (b / a) d the
    offset of the line's closest point from the center (no cancellation for distant
    origins), and the roots as q / a and c / q with q = -(b + sign(b) sqrt(b^2 - a c)).
    Masked-out or missing roots may be NaN: every acceptance test compares NaN false.
    """
    f = o - center
    a = dr.dot(d, d)
    b = dr.dot(f, d)
    l = f - (b / a) * d
    r2 = radius * radius
    disc = a * (r2 - dr.dot(l, l))
    c = dr.dot(f, f) - r2
    root = dr.sqrt(dr.select(disc > 0.0, disc, 0.0))
    q = -(b + dr.select(b < 0, -root, root))
    t0 = q / a
    t1 = c / q
    t_near = dr.select(t0 < t1, t0, t1)
    t_far = dr.select(t0 > t1, t0, t1)
    t = dr.select(t_near > 0, t_near, t_far)
    return (disc >= 0) & (t > 0), t


class SphereGroup(ShapeGroup):
    """Spheres as primitives; rows: (center, radius)."""
    name = "spheres"
    n_rows = 1
    closed_form = True

    def __init__(self, centers, radii, rotations=None, shape_ids=None):
        """centers (S, 3), radii (S,), rotations (S, 3, 3) columns = local axes (for uv),
        shape_ids (S,) indices in scene.shapes."""
        centers, radii = np.asarray(centers, np.float64), np.asarray(radii, np.float64)
        if centers.ndim != 2 or centers.shape[1] != 3 or radii.shape != (centers.shape[0],):
            raise ValueError(f"Accel: spheres need centers (S, 3) and radii (S,), got "
                             f"{centers.shape} and {radii.shape}")
        bad = np.flatnonzero(~np.isfinite(centers).all(axis=1))
        if bad.size:
            raise ValueError(f"Accel: sphere {bad[0]} has a non-finite center {centers[bad[0]].tolist()}")
        bad = np.flatnonzero(~(np.isfinite(radii) & (radii > 0)))
        if bad.size:
            raise ValueError(f"Accel: sphere {bad[0]} has radius {radii[bad[0]]} (must be finite and > 0)")
        self.size = len(radii)
        self.centers, self.radii = centers, radii
        rot = np.tile(np.eye(3), (self.size, 1, 1)) if rotations is None else np.asarray(rotations)
        ids = np.zeros(self.size) if shape_ids is None else shape_ids
        self._c, self._r = jt.vec3(centers), jt.floats(radii)
        self._rot = [jt.vec3(rot[:, :, k]) for k in range(3)]
        self._shape = jt.uints(ids)

    @staticmethod
    def of(shapes):
        return SphereGroup([s.center for s in shapes], [s.radius for s in shapes],
                           [s.rotation for s in shapes], [s.index for s in shapes])

    def bounds(self):
        r = self.radii[:, None]
        return outward(self.centers - r, self.centers + r)

    def rows(self):
        return np.concatenate([self.centers, self.radii[:, None]], axis=1).astype(np.float32)[:, None, :]

    def native(self):
        """Embree's sphere points; each hit re-solved by ``ray_sphere`` (float32 roots without
        cancellation, as the BVH's)."""
        return NativeGeometry("spheres", (self.rows()[:, 0, :],), exact=False)

    @staticmethod
    def ray_test(rows, o, d):
        s = rows[0]
        hit, t = ray_sphere(o, d, jt.Array3f(s.x, s.y, s.z), s.w)
        return hit, t, 0.0, 0.0

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        """n = (p − c)/r, uv = (φ/2π, θ/π) in the sphere's local frame."""
        c = dr.gather(jt.Array3f, self._c, prim, active)
        r = dr.gather(jt.Float, self._r, prim, active)
        n = dr.normalize(p - c)
        p = dr.fma(n, r, c)                       # re-project onto the sphere
        ax = [dr.gather(jt.Array3f, a, prim, active) for a in self._rot]
        loc = jt.Array3f(dr.dot(n, ax[0]), dr.dot(n, ax[1]), dr.dot(n, ax[2]))
        dp_du = (ax[1] * loc.x - ax[0] * loc.y) * (2 * math.pi * r)
        # ∂p/∂v = π r (cos θ cos φ, cos θ sin φ, −sin θ) locally; (π r, 0, 0) at the poles (Mitsuba)
        rd = dr.sqrt(dr.fma(loc.x, loc.x, loc.y * loc.y))
        pole = rd == 0
        inv_rd = 1.0 / dr.select(pole, 1.0, rd)
        dp_dv = dr.select(pole, ax[0], (ax[0] * (loc.x * inv_rd) + ax[1] * (loc.y * inv_rd)) * loc.z
                          - ax[2] * rd) * (math.pi * r)
        uv = sphere_uv(loc)
        shape = dr.gather(jt.UInt32, self._shape, prim, active)
        n_lanes = dr.width(p)
        return SurfaceHit(p, n, jt.Array3f(n), uv, dp_du, dp_dv, shape, dr.zeros(jt.UInt32, n_lanes),
                          dr.zeros(jt.Array2f, n_lanes))


def sphere_uv(loc):
    """uv = (φ/2π, θ/π) of a unit direction in the sphere's local frame (Mitsuba's)."""
    phi = dr.atan2(loc.y, loc.x)
    phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
    theta = dr.acos(dr.clip(loc.z, -1.0, 1.0))
    return jt.Array2f(phi * (0.5 / math.pi), theta / math.pi)


def _close(a, b, rtol: float = 1e-5, atol: float = 1e-8) -> bool:
    """np.allclose(a, b, rtol, atol) of an array and an array of its shape or a number:
    |a − b| <= atol + rtol |b| everywhere (its test for finite values, in float64), without
    its general handling (~30 us a call, which a scene of many spheres pays twice a sphere)."""
    x = np.asarray(a, dtype=np.float64).ravel().tolist()
    y = [float(b)] * len(x) if np.ndim(b) == 0 else np.asarray(b, dtype=np.float64).ravel().tolist()
    if not all(map(math.isfinite, x + y)):
        return bool(np.allclose(a, b, rtol=rtol, atol=atol))
    return all(abs(p - q) <= atol + rtol * abs(q) for p, q in zip(x, y))


def _rotation(m: np.ndarray) -> np.ndarray:
    """The rotation (or rotation-reflection) part Q of m = Q S (polar decomposition, S
    symmetric positive definite): m / scale for a similarity transform."""
    u, _, vt = np.linalg.svd(m)
    return u @ vt


def tessellate_sphere(center, radius, rotation, n_theta: int = 32, n_phi: int = 64):
    """(positions, normals, uvs, faces) of a UV sphere with the sphere shape's uv map."""
    theta = np.linspace(0.0, math.pi, n_theta + 1)
    phi = np.linspace(0.0, 2.0 * math.pi, n_phi + 1)
    T, P = np.meshgrid(theta, phi, indexing="ij")
    local = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    n = local @ np.asarray(rotation, np.float64).T
    p = np.asarray(center, np.float64) + radius * n
    uv = np.stack([P / (2.0 * math.pi), T / math.pi], -1).reshape(-1, 2)
    i = np.arange(n_theta)[:, None] * (n_phi + 1) + np.arange(n_phi)[None, :]
    a, b, c, d = i, i + 1, i + n_phi + 1, i + n_phi + 2      # (θ, φ), (θ, φ+), (θ+, φ), (θ+, φ+)
    faces = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3)[:-n_phi],     # no slivers at the poles
                            np.stack([a, d, b], -1).reshape(-1, 3)[n_phi:]])
    return p, n, uv, faces


@register("shape", "sphere")
class Sphere(Shape):
    modes = ALL_MODES
    kind = "sphere"
    group = SphereGroup
    # Sampling reads these (and flip_normals): spheres of one kind (area lights) gather them;
    # the local axes give a sampled point's uv (the rotation itself, the hit's).
    kind_params = ("center", "radius", "area", "inv_area", "outside_r2", "axis_x", "axis_y",
                   "axis_z")
    kind_ignore = Shape.kind_ignore + ("rotation", "to_world")

    def __init__(self, props):
        self._read_common(props)
        center = props.get_point("center", (0.0, 0.0, 0.0))
        radius = props.get_float("radius", 1.0, min=0.0, min_exclusive=True)
        problem = self.place(props.get_transform("to_world"), center, radius)
        if problem:
            warnings.warn(f"{props.location}: {problem}", stacklevel=2)

    def place(self, to_world, center=(0.0, 0.0, 0.0), radius: float = 1.0) -> str | None:
        """Centre, radius and frame of the sphere (center, radius) mapped by to_world; what is
        wrong with to_world (a warning), or None. ``self.to_world`` becomes Mitsuba's
        to_world · translate(center) · scale(radius) (pbr.traverse's 'to_world')."""
        m = to_world.matrix[:3, :3]
        scales = np.linalg.norm(m, axis=0)
        problem = None
        if not _close(scales, scales[0], rtol=1e-4) or not _close(m.T @ m, np.diag(scales ** 2),
                                                                   atol=1e-4 * scales[0] ** 2):
            problem = (f"'to_world' shouldn't contain non-uniform scaling or shearing (columns "
                       f"scale by {scales.tolist()}); the sphere keeps the radius of its first "
                       f"axis, as Mitsuba's does")
        self.to_world = to_world @ Transform.translate(center) @ Transform.scale([radius] * 3)
        self.center = to_world.apply_point(np.asarray(center, np.float64))
        self.radius = float(radius * scales[0])     # Mitsuba: |to_world · (1, 0, 0)|
        self.rotation = _rotation(m)                # local frame, for uv
        self.axis_x, self.axis_y, self.axis_z = (np.ascontiguousarray(a) for a in self.rotation.T)
        self.area = 4.0 * math.pi * self.radius ** 2
        self.inv_area = 1.0 / self.area
        # beyond this squared distance from the centre a point is outside (cone sampling)
        r_adj = self.radius * ((1.0 + RAY_EPSILON) if self.flip_normals else (1.0 - RAY_EPSILON))
        self.outside_r2 = r_adj * r_adj
        return problem

    def surface_area(self) -> float:
        return self.area

    def pdf_position(self, active=True):
        return jt.Float(self.inv_area)

    def bbox(self):
        return self.center - self.radius, self.center + self.radius

    def _c(self):
        return jt.Array3f(*components(self.center))

    def sample_position(self, sample, active=True) -> PositionSample:
        d = warp.square_to_uniform_sphere(sample)
        n = -d if self.flip_normals else d
        loc = jt.Array3f(*(dr.dot(d, jt.Array3f(*components(a)))
                           for a in (self.axis_x, self.axis_y, self.axis_z)))
        return PositionSample(dr.fma(d, self.radius, self._c()), n, sphere_uv(loc),
                              jt.Float(self.inv_area) + dr.zeros(jt.Float, dr.width(d)))

    def sample_direction(self, it, sample, active=True) -> DirectionSample:
        """Outside: uniform in the cone of half-angle θmax, sin θmax = r/|c − p|. Inside: by area."""
        c, r = self._c(), self.radius
        dc = c - it.p
        dc2 = dr.squared_norm(dc)
        outside = dc2 > self.outside_r2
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
        # cone or area as sample_direction decides (Mitsuba's sin α < 1 − ε disagrees with
        # it within RayEpsilon·r inside the surface, by a factor up to ~1e15 there)
        r = self.radius
        dc2 = dr.squared_norm(self._c() - it.p)
        sin_a = r * dr.rsqrt(dc2)
        cos_a = dr.safe_sqrt(1.0 - sin_a * sin_a)
        return dr.select(dc2 > self.outside_r2,
                         warp.square_to_uniform_cone_pdf(jt.Array3f(0, 0, 1), cos_a),
                         dr.square(ds.dist) / (self.area * dr.abs(dr.dot(ds.d, ds.n))))

    def tessellation(self) -> Tessellation:
        """A UV sphere with the sphere's uv map (uv = (φ/2π, θ/π) in its local frame)."""
        p, n, uv, faces = tessellate_sphere(self.center, self.radius, self.rotation)
        return Tessellation(p, n, uv, faces, np.zeros(len(faces), np.int64))

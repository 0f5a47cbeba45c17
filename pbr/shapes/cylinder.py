"""Open cylinder (no end caps), intersected analytically, as Mitsuba's ``cylinder``.

============ ========= ========= ===================================================
Parameter    Type      Default   Meaning
============ ========= ========= ===================================================
p0           point     (0, 0, 0) start of the centre line, in object space
p1           point     (0, 0, 1) end of the centre line, in object space
radius       float     1         radius, in object space
flip_normals boolean   false     normals point inwards
to_world     transform identity  object-to-world; scales must be uniform across the axis
============ ========= ========= ===================================================

As Mitsuba, the object-to-world map M = to_world · T(p0) · F(p1 - p0) · S(r, r, |p1 - p0|)
(F: the frame whose z is the axis) is split by polar decomposition M = Q S into a rigid
part Q (with the translation) and a stretch S; the cylinder is then the local surface
x² + y² = r², 0 <= z <= L with r = S₀₀ and L = S₂₂, placed by Q alone. Shear or unequal
scales across the axis are warned about and dropped, as Mitsuba does.

Mitsuba 3.9.1's ``sample_position`` returns the object-space normal; here the normal is in
world space (they agree when the axis is not rotated).
"""
from __future__ import annotations

import math
import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from ..core.spectrum import ALL_MODES
from ..kinds import components
from ..registry import register
from ..core.transform import Transform, coordinate_system
from .base import PositionSample, Shape, ShapeGroup, SurfaceHit, Tessellation, outward
from .roots import solve_quadratic


def ray_cylinder(o, d, to_local, radius, length):
    """Nearest t > 0 where the ray meets the open cylinder x² + y² = r², 0 <= z <= L of a
    rigid local frame (to_local: its three Array4f rows); the near root unless its z is
    outside [0, L] or it lies behind the origin, then the far one (Mitsuba's cylinder)."""
    def local_line(row):
        return (dr.fma(row.x, o.x, dr.fma(row.y, o.y, dr.fma(row.z, o.z, row.w))),
                dr.fma(row.x, d.x, dr.fma(row.y, d.y, row.z * d.z)))
    ox, dx = local_line(to_local[0])
    oy, dy = local_line(to_local[1])
    oz, dz = local_line(to_local[2])
    A = dx * dx + dy * dy
    B = 2.0 * (dx * ox + dy * oy)
    C = ox * ox + oy * oy - radius * radius
    found, t_near, t_far = solve_quadratic(A, B, C)
    z_near, z_far = dr.fma(dz, t_near, oz), dr.fma(dz, t_far, oz)
    near_ok = (z_near >= 0) & (z_near <= length) & (t_near > 0)
    far_ok = (z_far >= 0) & (z_far <= length) & (t_far > 0)
    t = dr.select(near_ok, t_near, t_far)
    return found & (near_ok | far_ok), t


class CylinderGroup(ShapeGroup):
    """Cylinders as primitives; rows: the world-to-local rigid map (3 rows), (r, L, 0, 0)."""
    name = "cylinders"
    n_rows = 4

    def __init__(self, to_world, radius, length, shape_ids=None):
        """to_world: (C, 4, 4) rigid maps of the local cylinders; radius, length: (C,)."""
        self.to_world = np.asarray(to_world, np.float64).reshape(-1, 4, 4)
        self.radius, self.length = np.asarray(radius, np.float64), np.asarray(length, np.float64)
        self.size = len(self.radius)
        self.to_local = np.linalg.inv(self.to_world)
        ids = np.zeros(self.size) if shape_ids is None else shape_ids
        self._inv = [jt.vec3(self.to_local[:, k, :3]) for k in range(3)]
        self._inv_t = jt.vec3(self.to_local[:, :3, 3])
        self._axes = [jt.vec3(self.to_world[:, :3, k]) for k in range(3)]
        self._r, self._len = jt.floats(self.radius), jt.floats(self.length)
        self._shape = jt.uints(ids)

    @staticmethod
    def of(shapes):
        return CylinderGroup([s.to_world.matrix for s in shapes], [s.radius for s in shapes],
                             [s.length for s in shapes], [s.index for s in shapes])

    def bounds(self):
        """The box of the two end circles (Mitsuba's bbox), padded for float32 arithmetic."""
        m, r = self.to_world, self.radius[:, None]
        half = r * np.sqrt(m[:, :3, 0] ** 2 + m[:, :3, 1] ** 2)
        p0 = m[:, :3, 3]
        p1 = p0 + m[:, :3, 2] * self.length[:, None]
        lo, hi = np.minimum(p0, p1) - half, np.maximum(p0, p1) + half
        pad = 1e-6 * (np.abs(np.concatenate([lo, hi], 1)).max(axis=1, keepdims=True) + half)
        return outward(lo - pad, hi + pad)

    def rows(self):
        rows = np.zeros((self.size, 4, 4), np.float32)
        rows[:, :3] = self.to_local[:, :3, :]
        rows[:, 3, 0], rows[:, 3, 1] = self.radius, self.length
        return rows

    @staticmethod
    def ray_test(rows, o, d):
        hit, t = ray_cylinder(o, d, rows[:3], rows[3].x, rows[3].y)
        return hit, t, 0.0, 0.0

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        """uv = (φ/2π, z/L); ∂p/∂u = 2π (-y, x, 0), ∂p/∂v = (0, 0, L) in the local frame;
        n = ∂p/∂u × ∂p/∂v normalised, outwards; p moved along n onto the surface."""
        inv = [dr.gather(jt.Array3f, a, prim, active) for a in self._inv]
        q = jt.Array3f(dr.dot(inv[0], p), dr.dot(inv[1], p), dr.dot(inv[2], p)) + \
            dr.gather(jt.Array3f, self._inv_t, prim, active)
        ax = [dr.gather(jt.Array3f, a, prim, active) for a in self._axes]
        r = dr.gather(jt.Float, self._r, prim, active)
        length = dr.gather(jt.Float, self._len, prim, active)
        phi = dr.atan2(q.y, q.x)
        phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
        dp_du = (ax[1] * q.x - ax[0] * q.y) * (2 * math.pi)
        dp_dv = ax[2] * length
        n = dr.normalize(dr.cross(dp_du, dp_dv))
        p = dr.fma(n, r - dr.sqrt(dr.fma(q.x, q.x, q.y * q.y)), p)
        shape = dr.gather(jt.UInt32, self._shape, prim, active)
        n_lanes = dr.width(p)
        return SurfaceHit(p, n, jt.Array3f(n), jt.Array2f(phi * (0.5 / math.pi), q.z / length),
                          dp_du, dp_dv, shape, dr.zeros(jt.UInt32, n_lanes), dr.zeros(jt.Array2f, n_lanes))


def _polar(m3):
    """M = Q S with Q orthogonal and S symmetric positive semi-definite (from the SVD)."""
    u, sigma, vt = np.linalg.svd(m3)
    return u @ vt, vt.T @ np.diag(sigma) @ vt


def tessellate_cylinder(to_world: np.ndarray, radius: float, length: float, n_z: int = 4, n_phi: int = 64):
    """(positions, normals, uvs, faces) of the open cylinder of the cylinder shape."""
    z = np.linspace(0.0, 1.0, n_z + 1)
    phi = np.linspace(0.0, 2.0 * math.pi, n_phi + 1)
    Z, P = np.meshgrid(z, phi, indexing="ij")
    local = np.stack([radius * np.cos(P), radius * np.sin(P), length * Z], -1).reshape(-1, 3)
    m = np.asarray(to_world, np.float64)
    p = local @ m[:3, :3].T + m[:3, 3]
    n = np.stack([np.cos(P), np.sin(P), np.zeros_like(P)], -1).reshape(-1, 3) @ m[:3, :3].T
    uv = np.stack([P / (2.0 * math.pi), Z], -1).reshape(-1, 2)
    i = np.arange(n_z)[:, None] * (n_phi + 1) + np.arange(n_phi)[None, :]
    a, b, c, d = i, i + 1, i + n_phi + 1, i + n_phi + 2
    faces = np.concatenate([np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)])
    return p, n, uv, faces


@register("shape", "cylinder")
class Cylinder(Shape):
    modes = ALL_MODES
    kind = "cylinder"
    group = CylinderGroup
    # Sampling reads these (and flip_normals): cylinders of one kind (area lights) gather them;
    # _m0 .. _m3 are the columns of the rigid to_world
    kind_params = ("_m0", "_m1", "_m2", "_m3", "radius", "length", "inv_area")
    kind_ignore = Shape.kind_ignore + ("to_world", "area")

    def __init__(self, props):
        self._read_common(props)
        radius = props.get_float("radius", 1.0)
        p0 = props.get_point("p0", (0.0, 0.0, 0.0))
        p1 = props.get_point("p1", (0.0, 0.0, 1.0))
        axis = p1 - p0
        length = float(np.linalg.norm(axis))
        if length == 0:
            props.error(f"p0 and p1 coincide ({p0.tolist()}): the cylinder has no axis")
        if radius == 0:
            props.error("radius 0 gives a degenerate cylinder")
        s, t = coordinate_system(axis / length)
        frame = np.eye(4)
        frame[:3, 0], frame[:3, 1], frame[:3, 2] = s, t, axis / length
        m = (props.get_transform("to_world") @ Transform.translate(p0) @ Transform(frame)
             @ Transform.scale([radius, radius, length])).matrix
        if not np.all(np.isfinite(m)) or np.linalg.det(m[:3, :3]) == 0:
            props.error(f"to_world, p0, p1 and radius {radius} give a degenerate cylinder")
        self.place(m, props.location)

    def place(self, m: np.ndarray, where) -> None:
        """Radius, length and the rigid frame of the full to_world m (the unit cylinder's,
        as Mitsuba's m_to_world; also pbr.traverse's)."""
        q, stretch = _polar(m[:3, :3])
        off = stretch - np.diag(np.diag(stretch))
        if np.abs(off).max() > 1e-6:
            warnings.warn(f"{where}: 'to_world' transform shouldn't contain any shearing!")
        if not abs(stretch[0, 0] - stretch[1, 1]) < 1e-6:
            warnings.warn(f"{where}: 'to_world' transform shouldn't contain non-uniform "
                          f"scaling along the X and Y axes!")
        self.radius, self.length = float(stretch[0, 0]), float(stretch[2, 2])
        rigid = np.eye(4)
        rigid[:3, :3], rigid[:3, 3] = q, m[:3, 3]
        self.to_world = Transform(rigid)
        self.area = 2.0 * math.pi * self.radius * self.length
        self.inv_area = 1.0 / self.area
        self._m0, self._m1, self._m2, self._m3 = (rigid[:3, k].copy() for k in range(4))

    def surface_area(self) -> float:
        return self.area

    def pdf_position(self, active=True):
        return jt.Float(self.inv_area)

    def bbox(self):
        lo, hi = CylinderGroup(self.to_world.matrix[None], [self.radius], [self.length]).bounds()
        return lo[0].astype(np.float64), hi[0].astype(np.float64)

    def sample_position(self, sample, active=True) -> PositionSample:
        """Uniform by area: z = L ξ₀, φ = 2π ξ₁; p_A = 1 / (2π r L)."""
        m0, m1, m2, m3 = (components(c) for c in (self._m0, self._m1, self._m2, self._m3))
        s_phi, c_phi = dr.sincos(sample.y * (2 * math.pi))
        local = [c_phi * self.radius, s_phi * self.radius, sample.x * self.length]
        p = jt.Array3f(*[m0[k] * local[0] + m1[k] * local[1] + m2[k] * local[2] + m3[k] for k in range(3)])
        n = jt.Array3f(*[m0[k] * c_phi + m1[k] * s_phi for k in range(3)])
        if self.flip_normals:
            n = -n
        w = dr.width(p)
        return PositionSample(p, n, jt.Array2f(sample.y, sample.x), jt.Float(self.inv_area) + dr.zeros(jt.Float, w))

    def tessellation(self) -> Tessellation:
        """The open cylinder's (φ, z) grid mapped by to_world, uv = (φ/2π, z)."""
        p, n, uv, faces = tessellate_cylinder(self.to_world.matrix, self.radius, self.length)
        return Tessellation(p, n, uv, faces, np.zeros(len(faces), np.int64))

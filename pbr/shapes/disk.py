"""Analytic disk: Mitsuba's unit disk (z = 0, radius 1, normal +z) mapped by to_world.

============ ========= ======== =============================================
Parameter    Type      Default  Meaning
============ ========= ======== =============================================
to_world     transform identity any affine map that keeps the disk a surface
flip_normals boolean   false    normal along -z
============ ========= ======== =============================================
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..core.spectrum import ALL_MODES
from ..kinds import components
from ..registry import register
from .base import NativeGeometry, PositionSample, Shape, ShapeGroup, SurfaceHit, Tessellation, outward


def ray_disk(o, d, row0, row1, row2):
    """Unit disk (z = 0, x^2 + y^2 <= 1) of a local frame; row0..2 (Array4f) are the top rows
    of its world-to-local affine matrix. The ray parameter is the same in both frames."""
    def local_line(row):            # the ray's coordinate along one local axis: o' + t d'
        return (dr.fma(row.x, o.x, dr.fma(row.y, o.y, dr.fma(row.z, o.z, row.w))),
                dr.fma(row.x, d.x, dr.fma(row.y, d.y, row.z * d.z)))
    ox, dx = local_line(row0)
    oy, dy = local_line(row1)
    oz, dz = local_line(row2)
    t = -oz / dz
    x = dr.fma(dx, t, ox)
    y = dr.fma(dy, t, oy)
    return (dz != 0) & (t > 0) & (dr.fma(x, x, y * y) <= 1), t


class DiskGroup(ShapeGroup):
    """Disks as primitives; rows: the top three rows of the world-to-local matrix."""
    name = "disks"
    n_rows = 3
    closed_form = True

    def __init__(self, to_world, shape_ids=None, to_local=None):
        """to_world: (D, 4, 4) affine matrices of the unit disk; shape_ids (D,) in scene.shapes;
        to_local: their inverses, if known more precisely than numpy's inv gives them."""
        m = np.asarray(to_world, np.float64)
        if m.ndim != 3 or m.shape[1:] != (4, 4):
            raise ValueError(f"Accel: disks must be (D, 4, 4) to_world matrices, got {m.shape}")
        affine = np.isfinite(m).all(axis=(1, 2)) & (m[:, 3] == [0, 0, 0, 1]).all(axis=1)
        bad = np.flatnonzero(~affine)
        if bad.size:
            raise ValueError(f"Accel: disk {bad[0]} to_world must be a finite affine matrix "
                             f"(last row 0 0 0 1), got {m[bad[0]].tolist()}")
        bad = np.flatnonzero(np.linalg.det(m[:, :3, :3]) == 0)
        if bad.size:
            raise ValueError(f"Accel: disk {bad[0]} to_world is singular: {m[bad[0]].tolist()}")
        self.size = len(m)
        self.to_world = m
        self.to_local = np.linalg.inv(m)
        inv = self.to_local if to_local is None else np.asarray(to_local, np.float64)
        normal = inv[:, 2, :3].copy()                 # (M⁻¹)ᵀ (0, 0, 1)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        ids = np.zeros(self.size) if shape_ids is None else shape_ids
        self._n = jt.vec3(normal)
        self._inv = [jt.vec3(inv[:, k, :3]) for k in range(3)]
        self._inv_t = jt.vec3(inv[:, :3, 3])
        self._m = [jt.vec3(m[:, :3, k]) for k in range(2)]
        self._shape = jt.uints(ids)

    @staticmethod
    def of(shapes):
        return DiskGroup([s.to_world.matrix for s in shapes], [s.index for s in shapes],
                         [s.to_world.inverse for s in shapes])

    def bounds(self):
        m = self.to_world
        # The ellipse center + cos(a) X + sin(a) Y spans center_i +- sqrt(X_i^2 + Y_i^2).
        center = m[:, :3, 3]
        half = np.sqrt(m[:, :3, 0] ** 2 + m[:, :3, 1] ** 2)
        # Padding for the float32 world-to-local matrix that the test actually uses.
        half += 1e-6 * (np.abs(center).max(axis=1, keepdims=True) + half)
        return outward(center - half, center + half)

    def rows(self):
        return self.to_local[:, :3, :].astype(np.float32)

    def native(self):
        """Embree's oriented discs, if every disk is circular (to_world's x and y columns
        orthogonal and of equal length, to 1e-6); each hit re-solved by ``ray_disk``."""
        x, y = self.to_world[:, :3, 0], self.to_world[:, :3, 1]
        rx, ry = np.linalg.norm(x, axis=1), np.linalg.norm(y, axis=1)
        circular = (np.abs(rx - ry) <= 1e-6 * rx) & \
            (np.abs(np.einsum("ij,ij->i", x, y)) <= 1e-6 * rx * ry)
        if not circular.all():
            return None
        n = np.cross(x, y)
        points = np.concatenate([self.to_world[:, :3, 3], rx[:, None]], axis=1)
        return NativeGeometry("discs", (points, n / np.linalg.norm(n, axis=1, keepdims=True)),
                              exact=False)

    @staticmethod
    def ray_test(rows, o, d):
        hit, t = ray_disk(o, d, *rows)
        return hit, t, 0.0, 0.0

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        """uv = (r, φ/2π) of the local hit point; ∂p/∂u radial, ∂p/∂v tangential."""
        inv = [dr.gather(jt.Array3f, a, prim, active) for a in self._inv]
        q = jt.Array3f(dr.dot(inv[0], p), dr.dot(inv[1], p), dr.dot(inv[2], p)) + \
            dr.gather(jt.Array3f, self._inv_t, prim, active)
        r = dr.sqrt(q.x * q.x + q.y * q.y)
        phi = dr.atan2(q.y, q.x)
        phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
        n = dr.gather(jt.Array3f, self._n, prim, active)
        cu = [dr.gather(jt.Array3f, a, prim, active) for a in self._m]
        dp_du = cu[0] * dr.cos(phi) + cu[1] * dr.sin(phi)
        dp_dv = (cu[1] * dr.cos(phi) - cu[0] * dr.sin(phi)) * (2 * math.pi * r)
        shape = dr.gather(jt.UInt32, self._shape, prim, active)
        n_lanes = dr.width(p)
        return SurfaceHit(jt.Array3f(p), n, jt.Array3f(n), jt.Array2f(r, phi * (0.5 / math.pi)),
                          dp_du, dp_dv, shape, dr.zeros(jt.UInt32, n_lanes), dr.zeros(jt.Array2f, n_lanes))


def tessellate_disk(to_world: np.ndarray, normal, n_rings: int = 8, n_phi: int = 64):
    """(positions, normals, uvs, faces) of the unit disk mapped by ``to_world`` (4×4)."""
    rho = np.linspace(0.0, 1.0, n_rings + 1)[1:]
    phi = np.linspace(0.0, 2.0 * math.pi, n_phi + 1)
    R, P = np.meshgrid(rho, phi, indexing="ij")
    local = np.stack([R * np.cos(P), R * np.sin(P)], -1).reshape(-1, 2)
    local = np.concatenate([[[0.0, 0.0]], local])
    m = np.asarray(to_world, np.float64)
    p = local @ m[:3, :2].T + m[:3, 3]
    uv = np.concatenate([[[0.0, 0.0]], np.stack([R, P / (2.0 * math.pi)], -1).reshape(-1, 2)])
    n = np.tile(np.asarray(normal, np.float64), (len(p), 1))
    ring = 1 + np.arange(n_rings)[:, None] * (n_phi + 1) + np.arange(n_phi)[None, :]
    fan = np.stack([np.zeros(n_phi, np.int64), ring[0], ring[0] + 1], -1)
    a, b = ring[:-1], ring[:-1] + 1
    c, d = a + n_phi + 1, b + n_phi + 1
    quads = np.concatenate([np.stack([a, c, d], -1).reshape(-1, 3), np.stack([a, d, b], -1).reshape(-1, 3)])
    return p, n, uv, np.concatenate([fan, quads])


@register("shape", "disk")
class Disk(Shape):
    modes = ALL_MODES
    kind = "disk"
    group = DiskGroup
    # Sampling reads these (and flip_normals): disks of one kind (area lights) gather them
    kind_params = ("_du", "_dv", "_center", "_n_out", "inv_area")
    kind_ignore = Shape.kind_ignore + ("to_world", "normal", "area")

    def __init__(self, props):
        self._read_common(props)
        problem = self.place(props.get_transform("to_world"))
        if problem:
            props.error(problem)

    def place(self, to_world) -> str | None:
        """The disk's terms from to_world (also pbr.traverse's); what is wrong with it."""
        m = to_world.matrix
        du, dv = m[:3, 0], m[:3, 1]
        normal = np.cross(du, dv)
        if np.linalg.norm(normal) == 0:
            return "to_world collapses the disk to a line or a point"
        self.to_world = to_world
        self.area = float(math.pi * np.linalg.norm(normal))   # ellipse area π|du × dv|
        self.normal = to_world.apply_normal(np.array([0.0, 0.0, 1.0]))
        self.normal /= np.linalg.norm(self.normal)
        self._du, self._dv, self._center = m[:3, 0].copy(), m[:3, 1].copy(), m[:3, 3].copy()
        self._n_out = -self.normal if self.flip_normals else self.normal
        self.inv_area = 1.0 / self.area
        return None

    def surface_area(self) -> float:
        return self.area

    def pdf_position(self, active=True):
        return jt.Float(self.inv_area)

    def bbox(self):
        m = self.to_world.matrix
        c = m[:3, 3]
        ext = np.sqrt(m[:3, 0] ** 2 + m[:3, 1] ** 2)   # extent of c + cosφ du + sinφ dv per axis
        return c - ext, c + ext

    def sample_position(self, sample, active=True) -> PositionSample:
        q = warp.square_to_uniform_disk_concentric(sample)
        du, dv, c = components(self._du), components(self._dv), components(self._center)
        p = jt.Array3f(*[du[k] * q.x + dv[k] * q.y + c[k] for k in range(3)])
        w = dr.width(p)
        n = jt.Array3f(*[x + dr.zeros(jt.Float, w) for x in components(self._n_out)])
        # uv: (radius, angle / 2π) as Mitsuba's disk
        r = dr.norm(q)
        phi = dr.atan2(q.y, q.x)
        phi = dr.select(phi < 0, phi + 2 * math.pi, phi)
        return PositionSample(p, n, jt.Array2f(r, phi * (0.5 / math.pi)),
                              jt.Float(self.inv_area) + dr.zeros(jt.Float, w))

    def tessellation(self) -> Tessellation:
        """Rings of the unit disk mapped by to_world, uv = (ρ, φ/2π), the analytic normal."""
        p, n, uv, faces = tessellate_disk(self.to_world.matrix, self.normal)
        return Tessellation(p, n, uv, faces, np.zeros(len(faces), np.int64))

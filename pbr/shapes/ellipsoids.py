"""Analytic ellipsoids, as Mitsuba's ``ellipsoids``: a point cloud of anisotropic ellipsoids
(Gaussian-splatting primitives), intersected in closed form with back faces culled.

========================= ========= ======== ================================================
Parameter                 Type      Default  Meaning
========================= ========= ======== ================================================
filename                  string    --       PLY file of the ellipsoids (see ellipsoid_data)
data                      tensor    --       (N, 10) or (N·10,): center, scale, quaternion
                                             (x, y, z, w) per ellipsoid
centers                   tensor    --       (N, 3), with scales (N, 3) and quaternions (N, 4)
scales                    tensor    --       (N, 3) semi-axes (> 0) before the extent
quaternions               tensor    --       (N, 4) unit rotations (x, y, z, w)
scale_factor              float     1        factor on the scales read from a PLY file
to_world                  transform identity applied to a PLY file's ellipsoids (no mirroring)
extent                    float     3        factor on all scales (> 0): the support of a
                                             kernel whose scales are its standard deviations
extent_adaptive_clamping  boolean   false    extent · sqrt(2 log(opacity / 0.01)) / 3 per
                                             ellipsoid, from the ``opacities`` attribute
(other tensors)           tensor    --       per-ellipsoid attributes (N, D); ``face_*`` ones
                                             are read by mesh_attribute textures
flip_normals              boolean   false    normals point inwards
========================= ========= ======== ================================================

Exactly one of filename, data and centers is given. A ray meets ellipsoid i where
|S⁻¹ Rᵀ (o + t d − c)| = 1 (S = diag(s e), R = R(q)): in those coordinates a unit sphere,
solved as Mitsuba does from the point of the ray at t₀ = −o'·d'/|d'| (o', d' the ray there)
for robustness. A ray that starts inside (nearer root < 0) does not hit it: back faces are
culled, as for Mitsuba's volumetric-primitive integrators. At a hit the normal is the
gradient, n ∝ R S⁻² Rᵀ (p − c); uv, ∂p/∂u and ∂p/∂v are zero (the shading frame is then
any frame about n), and the primitive index is the ellipsoid's. The shape has no area
sampling (it cannot be an emitter) and reports no surface area, as Mitsuba's.

The ellipsoids come from the tensors (scene dicts) or a PLY file, 3D Gaussian splatting's or
generic (pbr.shapes.ellipsoid_data); per-ellipsoid attributes are read by ``mesh_attribute``
textures (``face_*``) through eval_1/eval_3, as Mitsuba.

Differences from Mitsuba:

- pbr refuses non-positive (or non-finite) scales and non-unit quaternions (norm off by more
  than 1e-3), which Mitsuba takes as they are.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..registry import register
from .base import ShapeGroup, SurfaceHit
from .ellipsoid_data import EllipsoidSet, EllipsoidsShape, quat_to_matrix
from .roots import solve_quadratic


def _rotate_back(rot, v):
    """Rᵀ v for R given by its rows."""
    return jt.Array3f(*(rot[0][j] * v.x + rot[1][j] * v.y + rot[2][j] * v.z for j in range(3)))


def _rotate(rot, v):
    """R v for R given by its rows."""
    return jt.Array3f(*(r[0] * v.x + r[1] * v.y + r[2] * v.z for r in rot))


def ray_ellipsoid(o, d, center, radii, quat):
    """(hit, t) of the ray against the ellipsoid: hit only where the nearer root t > 0."""
    rot = quat_to_matrix(quat.x, quat.y, quat.z, quat.w)
    inv_r = dr.rcp(radii)
    o_l = _rotate_back(rot, o - center) * inv_r
    d_l = _rotate_back(rot, d) * inv_r
    plane_t = dr.dot(-o_l, d_l) / dr.norm(d_l)
    plane_p = dr.fma(d_l, plane_t, o_l)
    found, near, far = solve_quadratic(dr.squared_norm(d_l), 2.0 * dr.dot(plane_p, d_l),
                                       dr.squared_norm(plane_p) - 1.0)
    near = near + plane_t
    return found & (near > 0), near


def ellipsoid_normal(p, center, radii, quat):
    """Unit outward normal R S⁻² Rᵀ (p − c) / |·| at p."""
    rot = quat_to_matrix(quat.x, quat.y, quat.z, quat.w)
    local = _rotate_back(rot, p - center)
    return dr.normalize(_rotate(rot, local / dr.square(radii)))


class EllipsoidGroup(ShapeGroup):
    """The ellipsoids of all ellipsoids shapes; rows: (c, 0), (s e, 0), q."""
    name = "ellipsoids"
    n_rows = 3

    def __init__(self, sets: list[EllipsoidSet], shape_ids):
        self.size = sum(e.count for e in sets)
        self._valid = np.concatenate([e.valid() for e in sets]) if sets else np.zeros(0, bool)
        self._rows = np.zeros((self.size, 3, 4), np.float32)
        boxes = [e.boxes() for e in sets]
        self._lo = np.concatenate([b[0] for b in boxes])
        self._hi = np.concatenate([b[1] for b in boxes])
        first = np.cumsum([0] + [e.count for e in sets])[:-1]
        for e, f in zip(sets, first):
            self._rows[f:f + e.count, 0, :3] = e.centers
            self._rows[f:f + e.count, 1, :3] = e.radii()
            self._rows[f:f + e.count, 2, :] = e.quats
        n_shapes = max(shape_ids) + 1
        offset = np.zeros(n_shapes, np.int64)
        offset[np.asarray(shape_ids)] = first
        self._shape = jt.uints(np.repeat(np.asarray(shape_ids), [e.count for e in sets]))
        self._offset = jt.uints(offset)
        self._data = jt.Float(self._rows.ravel())

    @staticmethod
    def of(shapes):
        return EllipsoidGroup([s.ellipsoids for s in shapes], [s.index for s in shapes])

    def hittable(self):
        return np.flatnonzero(self._valid)

    def bounds(self):
        return self._lo, self._hi

    def rows(self):
        return self._rows

    @staticmethod
    def ray_test(rows, o, d):
        c, r = (jt.Array3f(q.x, q.y, q.z) for q in rows[:2])
        hit, t = ray_ellipsoid(o, d, c, r, rows[2])
        return hit, t, 0.0, 0.0

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        rows = [dr.gather(jt.Array4f, self._data, 3 * prim + k, active) for k in range(3)]
        c, r = (jt.Array3f(q.x, q.y, q.z) for q in rows[:2])
        n = ellipsoid_normal(p, c, r, rows[2])
        shape = dr.gather(jt.UInt32, self._shape, prim, active)
        local = prim - dr.gather(jt.UInt32, self._offset, shape, active)
        lanes = dr.width(p)
        z3 = dr.zeros(jt.Array3f, lanes)
        return SurfaceHit(p, n, jt.Array3f(n), dr.zeros(jt.Array2f, lanes), z3, jt.Array3f(z3),
                          shape, local, dr.zeros(jt.Array2f, lanes))


@register("shape", "ellipsoids")
class Ellipsoids(EllipsoidsShape):
    kind = "ellipsoids"
    group = EllipsoidGroup

    def __init__(self, props):
        self._read_ellipsoids(props)

    def bbox(self):
        lo, hi = self.ellipsoids.boxes()
        ok = self.ellipsoids.valid()
        if not ok.any():
            return np.zeros(3), np.zeros(3)
        return lo[ok].min(axis=0).astype(np.float64), hi[ok].max(axis=0).astype(np.float64)

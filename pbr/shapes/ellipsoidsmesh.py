"""Tessellated ellipsoids, as Mitsuba's ``ellipsoidsmesh``: each ellipsoid of a point cloud
(Gaussian-splatting primitives) is a copy of one shell mesh, traced as triangles with back
faces culled.

========================= ========= ========== ==============================================
Parameter                 Type      Default    Meaning
========================= ========= ========== ==============================================
filename                  string    --         PLY file of the ellipsoids (see ellipsoid_data)
data                      tensor    --         (N, 10) or (N·10,): center, scale, quaternion
                                               (x, y, z, w) per ellipsoid
centers                   tensor    --         (N, 3), with scales (N, 3) and quaternions (N, 4)
scales                    tensor    --         (N, 3) semi-axes (> 0) before the extent
quaternions               tensor    --         (N, 4) unit rotations (x, y, z, w)
scale_factor              float     1          factor on the scales read from a PLY file
to_world                  transform identity   applied to a PLY file's ellipsoids (no mirroring)
extent                    float     3          factor on all scales (> 0)
extent_adaptive_clamping  boolean   false      extent · sqrt(2 log(opacity / 0.01)) / 3 per
                                               ellipsoid, from the ``opacities`` attribute
shell                     string or ico_sphere the template: ``box`` (12 triangles),
                          mesh                 ``ico_sphere`` = ``default`` (20), ``uv_sphere``
                                               (72), or a nested mesh (its world positions)
(other tensors)           tensor    --         per-ellipsoid attributes (N, D); ``face_*`` ones
                                               are read by mesh_attribute textures
flip_normals              boolean   false      normals point the other way
========================= ========= ========== ==============================================

The shell is scaled by 1 / (the least norm of its vertices and face centroids), which puts
those on or outside the unit sphere (the icosphere, whose faces are nearest the center at
their centroids, then encloses it; the box's faces, nearest on an edge, cut 9 % into it, as
in Mitsuba), and placed as p = c + R(q) diag(s e) v. A triangle is hit only
from the side its normal (v1 − v0) × (v2 − v0) faces (d · n < 0; Mitsuba's Embree filter).
The surface interaction is a mesh's without normals or uvs (face normal, uv = barycentrics
(b1, b2), ∂p/∂u = v1 − v0, ∂p/∂v = v2 − v0); the primitive index is the ellipsoid's
(the triangle's divided by the shell's triangle count). Vertex positions of the built-in
shells are computed (the icosahedron, and the 9 × 4 ring UV sphere), where Mitsuba lists
Blender's to six digits (a difference of up to 1e-5 of an ellipsoid's size); their
triangles are Mitsuba's.
"""
from __future__ import annotations

import math

import drjit as dr
import numpy as np

from .. import jit as jt
from ..registry import register
from .base import ShapeGroup, SurfaceHit
from .ellipsoid_data import EllipsoidsShape
from .mesh import MeshGroup, ray_triangle

SHELLS = ("default", "box", "ico_sphere", "uv_sphere")

_ICO_FACES = ((0, 1, 2), (1, 0, 5), (0, 2, 3), (0, 3, 4), (0, 4, 5), (1, 5, 10), (2, 1, 6),
              (3, 2, 7), (4, 3, 8), (5, 4, 9), (1, 10, 6), (2, 6, 7), (3, 7, 8), (4, 8, 9),
              (5, 9, 10), (6, 10, 11), (7, 6, 11), (8, 7, 11), (9, 8, 11), (10, 9, 11))

_UV_FACES = ((35, 3, 36), (34, 0, 1), (37, 36, 3), (34, 2, 35), (33, 20, 0), (37, 3, 7), (1, 6, 2),
             (0, 20, 4), (2, 7, 3), (1, 4, 5), (37, 7, 11), (5, 10, 6), (4, 20, 8), (6, 11, 7),
             (4, 9, 5), (37, 11, 15), (9, 14, 10), (8, 20, 12), (11, 14, 15), (8, 13, 9),
             (37, 15, 19), (13, 18, 14), (12, 20, 16), (14, 19, 15), (13, 16, 17), (37, 19, 24),
             (17, 23, 18), (16, 20, 21), (18, 24, 19), (17, 21, 22), (37, 24, 28), (22, 27, 23),
             (21, 20, 25), (23, 28, 24), (22, 25, 26), (37, 28, 32), (26, 31, 27), (25, 20, 29),
             (27, 32, 28), (26, 29, 30), (37, 32, 36), (30, 35, 31), (29, 20, 33), (32, 35, 36),
             (29, 34, 30), (35, 2, 3), (34, 33, 0), (34, 1, 2), (1, 5, 6), (2, 6, 7), (1, 0, 4),
             (5, 9, 10), (6, 10, 11), (4, 8, 9), (9, 13, 14), (11, 10, 14), (8, 12, 13),
             (13, 17, 18), (14, 18, 19), (13, 12, 16), (17, 22, 23), (18, 23, 24), (17, 16, 21),
             (22, 26, 27), (23, 27, 28), (22, 21, 25), (26, 30, 31), (27, 31, 32), (26, 25, 29),
             (30, 34, 35), (32, 31, 35), (29, 33, 34))

#: The cube's six faces, each as its four corners; a face (a, b, c, d) is triangles (a, b, c), (d, a, c).
_BOX_QUADS = (((1, -1, -1), (1, -1, 1), (-1, -1, 1), (-1, -1, -1)),
              ((1, 1, -1), (-1, 1, -1), (-1, 1, 1), (1, 1, 1)),
              ((1, -1, -1), (1, 1, -1), (1, 1, 1), (1, -1, 1)),
              ((1, -1, 1), (1, 1, 1), (-1, 1, 1), (-1, -1, 1)),
              ((-1, -1, 1), (-1, 1, 1), (-1, 1, -1), (-1, -1, -1)),
              ((1, 1, -1), (1, -1, -1), (-1, -1, -1), (-1, 1, -1)))


def _ring(y: float, radius: float, phi_deg) -> np.ndarray:
    phi = np.radians(np.asarray(phi_deg, np.float64))
    return np.stack([radius * np.cos(phi), np.full(phi.shape, y), radius * np.sin(phi)], axis=1)


def ico_sphere():
    """The icosahedron with poles on y: vertex 0 = −y, 1-5 the lower ring at φ = 36° + 72° k,
    6-10 the upper ring at φ = 72° (k + 1), 11 = +y (rings at y = ±1/√5, radius 2/√5)."""
    y, r = 1.0 / math.sqrt(5.0), 2.0 / math.sqrt(5.0)
    v = np.concatenate([[[0.0, -1.0, 0.0]], _ring(-y, r, 36.0 + 72.0 * np.arange(5)),
                        _ring(y, r, 72.0 * (np.arange(5) + 1)), [[0.0, 1.0, 0.0]]])
    return v, np.array(_ICO_FACES, np.int64)


def uv_sphere():
    """9 segments at φ = −50° + 40° k, 4 rings at polar angles 36°, 72°, 108°, 144° (from +y);
    segments 0-4 are vertices 4k + ring, then the +y pole (20), segments 5-8 from 21, the
    −y pole last (37)."""
    theta = np.radians(36.0 * (np.arange(4) + 1))
    seg = [np.stack([np.sin(theta) * math.cos(math.radians(-50.0 + 40.0 * k)), np.cos(theta),
                     np.sin(theta) * math.sin(math.radians(-50.0 + 40.0 * k))], axis=1) for k in range(9)]
    v = np.concatenate(seg[:5] + [[[0.0, 1.0, 0.0]]] + seg[5:] + [[[0.0, -1.0, 0.0]]])
    return v, np.array(_UV_FACES, np.int64)


def box():
    v = np.array(_BOX_QUADS, np.float64).reshape(-1, 3)
    q = 4 * np.arange(6)[:, None]
    return v, np.concatenate([q + [0, 1, 2], q + [3, 0, 2]]).reshape(2, 6, 3).transpose(1, 0, 2).reshape(-1, 3)


def enclosing(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """v scaled so that every vertex and face centroid lies on or outside the unit sphere."""
    centroids = v[f].mean(axis=1)
    return v / min(np.linalg.norm(v, axis=1).min(), np.linalg.norm(centroids, axis=1).min())


class EllipsoidShellGroup(ShapeGroup):
    """The shell triangles of all ellipsoidsmesh shapes: a MeshGroup's, tested one-sided."""
    name = "ellipsoid shells"
    n_rows = 3

    def __init__(self, shapes):
        positions, faces, tri_shape, tri_prim = [], [], [], []
        n_shapes = max(s.index for s in shapes) + 1
        tri_offset = np.zeros(n_shapes, np.int64)
        v_off = t_off = 0
        for s in shapes:
            positions.append(s.positions)
            faces.append(s.faces.astype(np.int64) + v_off)
            tri_shape.append(np.full(len(s.faces), s.index, np.uint32))
            tri_prim.append(np.arange(len(s.faces)) // len(s.shell_faces))
            tri_offset[s.index] = t_off
            v_off += len(s.positions)
            t_off += len(s.faces)
        self.mesh = MeshGroup(np.concatenate(positions), np.concatenate(faces), tri_shape=np.concatenate(tri_shape),
                              tri_offset=tri_offset)
        self.size = self.mesh.size
        self._tri_prim = jt.uints(np.concatenate(tri_prim))

    @staticmethod
    def of(shapes):
        return EllipsoidShellGroup(shapes)

    def hittable(self):
        return self.mesh.hittable()

    def bounds(self):
        return self.mesh.bounds()

    def rows(self):
        return self.mesh.rows()

    @staticmethod
    def ray_test(rows, o, d):
        """Möller–Trumbore; its det = −d · (e1 × e2) > 0 only for front faces."""
        v0, e1, e2 = (jt.Array3f(r.x, r.y, r.z) for r in rows)
        hit, t, u, v = ray_triangle(o, d, v0, e1, e2)
        return hit & (dr.dot(e1, dr.cross(d, e2)) > 0), t, u, v

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        h = self.mesh.interaction(ray, p, prim, u, v, active)
        h.prim = dr.gather(jt.UInt32, self._tri_prim, prim, active)
        return h


@register("shape", "ellipsoidsmesh")
class EllipsoidsMesh(EllipsoidsShape):
    kind = "ellipsoidsmesh"
    group = EllipsoidShellGroup
    kind_ignore = EllipsoidsShape.kind_ignore + ("positions", "faces", "shell_faces")

    def __init__(self, props):
        self._read_ellipsoids(props, skip=("shell",))
        shell_v, shell_f = self._shell(props)
        v = enclosing(shell_v, shell_f)
        e = self.ellipsoids
        ok = e.valid()
        rot = e.rotations()
        # p = c + R diag(s e) v per ellipsoid and template vertex
        world = e.centers[:, None, :].astype(np.float64) + np.einsum(
            "nij,nj,vj->nvi", rot, e.radii().astype(np.float64), v)
        world[~ok] = e.centers[~ok, None, :]          # invalid ellipsoids: degenerate, never hit
        self.positions = world.reshape(-1, 3).astype(np.float32)
        n = e.count
        self.shell_faces = shell_f
        self.faces = (shell_f[None, :, :] + len(v) * np.arange(n)[:, None, None]).reshape(-1, 3).astype(np.uint32)

    @staticmethod
    def _shell(props):
        if props.kind("shell") == "object":
            mesh = props.get_object("shell", "shape")
            if not hasattr(mesh, "faces") or not hasattr(mesh, "positions"):
                props.error(f"'shell' must be a mesh, got shape {mesh.plugin_name!r}")
            if len(mesh.faces) == 0:
                props.error("the 'shell' mesh has no triangles")
            return mesh.positions.astype(np.float64), mesh.faces.astype(np.int64)
        name = props.get_string("shell", "default", choices=SHELLS)
        return {"default": ico_sphere, "ico_sphere": ico_sphere, "uv_sphere": uv_sphere, "box": box}[name]()

    def bbox(self):
        if not len(self.positions):
            return np.zeros(3), np.zeros(3)
        return self.positions.min(0).astype(np.float64), self.positions.max(0).astype(np.float64)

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
(the triangle's divided by the shell's triangle count). The built-in shells are built by
rule (the icosahedron, the 9 × 4 ring UV sphere, the cube), where Mitsuba lists Blender's
vertices to six digits (a difference of up to 1e-5 of an ellipsoid's size): the same surfaces,
so t, p, n and the ellipsoid index are Mitsuba's, but pbr's own triangle order and windings,
so the barycentric uv of a hit on them is not. Like ``ellipsoids``, it has no
area sampling (it cannot be an emitter), as Mitsuba's.

The ellipsoids come from the tensors (scene dicts) or a PLY file, 3D Gaussian splatting's or
generic (pbr.shapes.ellipsoid_data); per-ellipsoid attributes are read by ``mesh_attribute``
textures (``face_*``) through eval_1/eval_3, as Mitsuba.

Differences from Mitsuba:

- pbr refuses non-positive (or non-finite) scales and non-unit quaternions (norm off by more
  than 1e-3), which Mitsuba takes as they are.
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

def _ring(y: float, radius: float, phi_deg) -> np.ndarray:
    phi = np.radians(np.asarray(phi_deg, np.float64))
    return np.stack([radius * np.cos(phi), np.full(phi.shape, y), radius * np.sin(phi)], axis=1)


def outward(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The faces of a convex shell around the origin, each wound so that its normal
    (v1 − v0) × (v2 − v0) points away from the origin (the side a one-sided shell is hit from)."""
    n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    inward = np.einsum("ij,ij->i", n, v[f].mean(axis=1)) < 0
    return np.where(inward[:, None], f[:, ::-1], f)


def ico_sphere():
    """The icosahedron with poles on y: vertex 0 = −y, 1-5 the lower ring at φ = 36° + 72° k,
    6-10 the upper ring at φ = 72° (k + 1), 11 = +y (rings at y = ±1/√5, radius 2/√5); faces:
    the caps' fans and the band's two triangles per k."""
    y, r = 1.0 / math.sqrt(5.0), 2.0 / math.sqrt(5.0)
    v = np.concatenate([[[0.0, -1.0, 0.0]], _ring(-y, r, 36.0 + 72.0 * np.arange(5)),
                        _ring(y, r, 72.0 * (np.arange(5) + 1)), [[0.0, 1.0, 0.0]]])
    k = np.arange(5)
    low, up, low_next, up_next = 1 + k, 6 + k, 1 + (k + 1) % 5, 6 + (k + 1) % 5
    f = np.concatenate([np.stack([np.zeros(5, np.int64), low, low_next], 1),
                        np.stack([low, low_next, up], 1), np.stack([up, low_next, up_next], 1),
                        np.stack([np.full(5, 11), up, up_next], 1)])
    return v, outward(v, f)


def uv_sphere():
    """9 segments at φ = −50° + 40° k, 4 rings at polar angles 36°, 72°, 108°, 144° (from +y);
    segments 0-4 are vertices 4k + ring, then the +y pole (20), segments 5-8 from 21, the
    −y pole last (37); faces: the poles' fans and two triangles per quad of the bands (each
    quad is planar, so either diagonal gives the same surface)."""
    theta = np.radians(36.0 * (np.arange(4) + 1))
    seg = [np.stack([np.sin(theta) * math.cos(math.radians(-50.0 + 40.0 * k)), np.cos(theta),
                     np.sin(theta) * math.sin(math.radians(-50.0 + 40.0 * k))], axis=1) for k in range(9)]
    v = np.concatenate(seg[:5] + [[[0.0, 1.0, 0.0]]] + seg[5:] + [[[0.0, -1.0, 0.0]]])
    vid = np.array([4 * k + np.arange(4) if k < 5 else 21 + 4 * (k - 5) + np.arange(4) for k in range(9)])
    faces = []
    for k in range(9):
        a, b = vid[k], vid[(k + 1) % 9]
        faces += [(20, a[0], b[0]), (37, a[3], b[3])]
        faces += [(a[r], b[r], b[r + 1]) for r in range(3)] + [(a[r], b[r + 1], a[r + 1]) for r in range(3)]
    return v, outward(v, np.array(faces, np.int64))


def box():
    """The cube [−1, 1]³: per face (axis a, side s) the corners (±1, ±1) on the other two
    axes, two triangles each."""
    corners = [(-1, -1), (1, -1), (1, 1), (-1, 1)]
    v = []
    for axis in range(3):
        for side in (-1.0, 1.0):
            for b, c in corners:
                p = [0.0, 0.0, 0.0]
                p[axis], p[(axis + 1) % 3], p[(axis + 2) % 3] = side, b, c
                v.append(p)
    v = np.array(v, np.float64)
    q = 4 * np.arange(6)[:, None]
    f = np.concatenate([q + [0, 1, 2], q + [0, 2, 3]])
    return v, outward(v, f)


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

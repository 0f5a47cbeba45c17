"""Bicubic Bézier patches S(u, v) = Σᵢ Σⱼ Pᵢⱼ bᵢ,₃(u) bⱼ,₃(v), tessellated to a flatness bound.

============== ========= ============= ====================================================
Parameter      Type      Default       Meaning
============== ========= ============= ====================================================
filename       string    (see below)   a patch file: 48 numbers per patch, the 16 control
                                       points x y z of P₀₀, P₀₁, .., P₀₃, P₁₀, .., P₃₃
                                       (i along u, j along v); ``#`` starts a comment
control_points string    (see below)   the same numbers inline
p0 .. p15      point     (see below)   one patch inline: p(4i + j) = Pᵢⱼ
max_error      float     diagonal/1000 the largest distance from the triangles to the
                                       patches, in world units (default: 10⁻³ of the
                                       control points' bounding-box diagonal); where
                                       that needs more than 2²⁴ triangles or 512 cells
                                       a side, a warning and the finest grid within them
============== ========= ============= ====================================================

and every mesh's to_world, face_normals, flip_normals (mesh.py). Exactly one of filename,
control_points or p0 .. p15 gives the patches. The front side is the one S_u × S_v points to.
A count of numbers that is not a multiple of 48, a non-finite control point, a patch whose 16
points are all equal and patches that have no area together are errors naming the patch
(and the file and line for a word that is not a number); a patch that is degenerate only
in part (an edge collapsed to a point, as at a sphere's pole) is a surface like any other.

Intersection: each patch is tessellated on load into a uniform grid of n x n cells in (u, v),
two triangles per cell, n the smallest that keeps every triangle within max_error of its
patch (the bound of pbr.io.bezier: (1/(4n²)) (max(|S_uu|, |S_vv|) + |S_uv|), from the control
points); all patches of a shape share n, so patches that share an edge meet without cracks.
The triangles go through the mesh path (BezierGroup holds a MeshGroup of them): both
accelerators (Embree's triangles, pbr's BVH) and the rasterizer take them unchanged, and
emitters sample them by area. Each vertex carries the exact point S(u, v), the exact normal
S_u × S_v / |S_u × S_v| (the limit from inside where the patch is degenerate, as at a
sphere's pole) and uv = (u, v). At a hit, uv is interpolated barycentrically, so it is
exactly the parameter of the triangle point hit, and the patch is evaluated there: the
shading normal is the exact S_u × S_v / |S_u × S_v| at (u, v) and ∂p/∂u, ∂p/∂v are S_u, S_v;
the geometric normal is the triangle's (the surface the ray met, which spawned rays leave
from), and the point is the triangle's, within max_error of S(u, v). Sampled emitter points
carry the interpolated vertex normals (within 0.04° of the exact ones at the default bound).

Why tessellation rather than Newton iteration on the patch: a Newton solve per ray would need
its own accelerator leaf (a bounding box per patch, a few iterations, a fallback where it does
not converge), would not go through Embree's native triangles nor the rasterizer, and its
accuracy would be limited by float32 iteration anyway. Measured (tests/test_bezierpatch.py),
the cubic unit-sphere octant at the default bound (1.7·10⁻³: n = 31, 1922 triangles) has
every hit within 7.5·10⁻⁴ of the patch at the hit's (u, v); at max_error = 10⁻⁵ (n = 397,
315 000 triangles, 0.3 s to build) within 4.7·10⁻⁶. Shading normals at hits are the exact
ones to float32 rounding (within 0.0003°; interpolated vertex normals are off by 0.04° at
the default bound). Rendering costs what any mesh of that size costs, plus the 16 gathers
of the patch evaluation per hit.

Not in Mitsuba: the reference scene (reference_scenes/shape_bezierpatch) is Mitsuba's render
of the same triangles (the tessellation) written to a PLY.
"""
from __future__ import annotations

import warnings

import drjit as dr
import numpy as np

from .. import jit as jt
from ..io import MeshData
from ..io import bezier
from ..io.files import parse_numbers
from ..registry import register
from .base import ShapeGroup, SurfaceHit
from .mesh import Mesh, MeshGroup, unit


def _read_patches(props) -> np.ndarray:
    """The (P, 4, 4, 3) object-space control points, from exactly one of the three sources."""
    given = [name for name in ("filename", "control_points", "p0") if props.has(name)]
    if len(given) != 1:
        props.error("bezierpatch needs exactly one of 'filename', 'control_points' or the points "
                    f"'p0' .. 'p15', got {', '.join(map(repr, given)) or 'none'}")
    if given[0] == "filename":
        path = props.get_path("filename")
        return bezier.read_patches(path)
    where = props.location
    if given[0] == "control_points":
        return bezier.as_patches(parse_numbers(props.get_string("control_points"), where), where)
    missing = [f"p{k}" for k in range(16) if not props.has(f"p{k}")]
    if missing:
        props.error(f"an inline patch needs the 16 points p0 .. p15; missing {', '.join(missing)}")
    return bezier.as_patches([props.get_point(f"p{k}") for k in range(16)], where)


def _bernstein(t):
    """(b₀..b₃, b₀'..b₃') of the cubic Bernstein basis at t, in a kernel."""
    s = 1.0 - t
    b = [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t]
    db = [-3.0 * s * s, 3.0 * s * (s - 2.0 * t), 3.0 * t * (2.0 * s - t), 3.0 * t * t]
    return b, db


class BezierGroup(ShapeGroup):
    """The tessellations of a scene's Bézier patches: a MeshGroup of their triangles, whose
    tests, bounds and Embree geometry it is, and at a hit the patch itself, evaluated at the
    hit's (u, v): shading normal S_u × S_v / |S_u × S_v| (the interpolated vertex normal where
    that is 0, at a collapsed edge), ∂p/∂u = S_u, ∂p/∂v = S_v; the geometric normal stays the
    triangle's, the surface the ray met."""
    name = "bezier patches"
    n_rows = MeshGroup.n_rows
    ray_test = staticmethod(MeshGroup.ray_test)

    def __init__(self, shapes):
        self.mesh = MeshGroup.of(shapes)
        self.size = self.mesh.size
        first = np.cumsum([0] + [len(s.patches) for s in shapes])
        self._tri_patch = jt.uints(np.concatenate([s.face_patch + f for s, f in zip(shapes, first)]))
        self._control = jt.vec3(np.concatenate([s.world_patches.reshape(-1, 3) for s in shapes]))

    @staticmethod
    def of(shapes) -> "BezierGroup":
        return BezierGroup(shapes)

    def bounds(self):
        return self.mesh.bounds()

    def rows(self):
        return self.mesh.rows()

    def hittable(self):
        return self.mesh.hittable()

    def triangles(self):
        return self.mesh.triangles()

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        hit = self.mesh.interaction(ray, p, prim, u, v, active)
        patch = dr.gather(jt.UInt32, self._tri_patch, prim, active)
        bu, dbu = _bernstein(hit.uv.x)
        bv, dbv = _bernstein(hit.uv.y)
        s_u, s_v = dr.zeros(jt.Array3f, dr.width(prim)), dr.zeros(jt.Array3f, dr.width(prim))
        for i in range(4):
            for j in range(4):
                c = dr.gather(jt.Array3f, self._control, patch * 16 + (4 * i + j), active)
                s_u += c * (dbu[i] * bv[j])
                s_v += c * (bu[i] * dbv[j])
        n = dr.cross(s_u, s_v)
        ok = active & (dr.squared_norm(n) > 0)
        hit.sh_n = dr.select(ok, unit(n), hit.sh_n)
        hit.dp_du = dr.select(ok, s_u, hit.dp_du)
        hit.dp_dv = dr.select(ok, s_v, hit.dp_dv)
        return hit


@register("shape", "bezierpatch")
class BezierPatch(Mesh):
    group = BezierGroup

    def __init__(self, props):
        patches = _read_patches(props)
        to_world = props.get_transform("to_world")
        m = np.asarray(to_world.matrix, np.float64)
        if not np.allclose(m[3], (0, 0, 0, 1)):
            props.error(f"to_world must be affine for Bézier patches, its last row is {m[3].tolist()}")
        world = to_world.apply_point(patches.reshape(-1, 3))
        diagonal = float(np.linalg.norm(world.max(0) - world.min(0)))
        max_error = props.get_float("max_error", 1e-3 * diagonal, min=0.0, min_exclusive=True)
        # object-space bound: to_world stretches distances by at most its largest singular value
        stretch = float(np.linalg.svd(m[:3, :3], compute_uv=False)[0])
        self.resolution = bezier.resolution(patches, max_error / stretch)
        self.patches = patches
        self.world_patches = world.reshape(patches.shape)
        self.max_error = stretch * bezier.error_bound(patches, self.resolution)
        if self.max_error > max_error * (1 + 1e-9):
            warnings.warn(f"{props.location}: {len(patches)} Bézier patch(es) within max_error = {max_error:g} "
                          f"would need more than {bezier.MAX_TRIANGLES} triangles (or {bezier.MAX_RESOLUTION} "
                          f"cells a side); tessellated to within {self.max_error:.3g}", stacklevel=2)
        t = bezier.tessellate(patches, self.resolution)
        self.face_patch = t.patch
        data = MeshData(t.positions.astype(np.float32), t.faces.astype(np.uint32),
                        t.normals.astype(np.float32), t.uvs.astype(np.float32), props.location)
        self._init_mesh(props, data)
        if not self.area > 0:
            props.error(f"the {len(patches)} Bézier patch(es) have no area: every control net is "
                        f"collinear or collapsed")

"""The scene's surfaces as one triangle soup for the rasterizer, in world space.

Every shape gives its own triangles (``Shape.tessellation``: a mesh itself; spheres, disks
and cylinders a grid of their uv parameterisation). A shape without a triangle form
(instances, curves, SDF grids) says so (``NotRasterizable``) and is left out with a warning.

Each triangle keeps its shape index (position in ``scene.shapes``) and its primitive index
within the shape (0 for the analytic shapes, as the ray tracer reports them).
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt
from ..shapes.base import NotRasterizable


@dataclass
class Geometry:
    """Vertex arrays (V) and triangles (F) of all shapes; jt arrays, world space."""
    positions: object      # jt.Array3f (V)
    normals: object        # jt.Array3f (V): shading normals (the face normal where a mesh has none)
    uvs: object            # jt.Array2f (V)
    faces: object          # jt.UInt32 (3F): vertex indices, triangle-major
    tri_shape: object      # jt.UInt32 (F): index into scene.shapes
    tri_prim: object       # jt.UInt32 (F): primitive index within the shape
    tri_smooth: object     # jt.Bool (F): the shape has per-vertex normals
    tri_has_uv: object     # jt.Bool (F): the shape has uvs (else uv = barycentrics b1, b2)
    tri_flip: object       # jt.Bool (F): flip_normals (the face normal e1 × e2 is negated)
    n_vertices: int
    n_triangles: int
    faces_np: np.ndarray   # (F, 3) uint32, for tests and tools
    positions_np: np.ndarray


def collect(scene) -> Geometry:
    """All of ``scene.shapes`` as triangles (flip_normals applied to the shading normals)."""
    P, N, UV, Fc, shape, prim, smooth, has_uv, flip = [], [], [], [], [], [], [], [], []
    v_off = 0
    refused = []
    for index, s in enumerate(scene.shapes):
        try:
            tess = s.tessellation()
        except NotRasterizable as e:
            refused.append(f"{s.location}: {e}" if getattr(s, "location", None) else str(e))
            continue
        if len(tess.faces) == 0:
            continue
        p = np.asarray(tess.positions, np.float64)
        # flat: vertex normals unused (tri_smooth False), zeros keep the arrays aligned
        n = np.asarray(tess.normals, np.float64) if tess.normals is not None else np.zeros_like(p)
        uv = np.asarray(tess.uvs, np.float64) if tess.uvs is not None else np.zeros((len(p), 2))
        if s.flip_normals:
            n = -n
        f = np.asarray(tess.faces, np.int64)
        P.append(p), N.append(n), UV.append(uv), Fc.append(f + v_off)
        shape.append(np.full(len(f), index)), prim.append(np.asarray(tess.prims, np.int64))
        smooth.append(np.full(len(f), tess.normals is not None))
        has_uv.append(np.full(len(f), tess.uvs is not None))
        flip.append(np.full(len(f), bool(s.flip_normals)))
        v_off += len(p)
    if refused:
        warnings.warn(f"pbr.raster leaves out {len(refused)} shape(s) it cannot rasterize: "
                      f"{'; '.join(refused)}", stacklevel=3)
    if not Fc:
        P, N, UV, Fc = [np.zeros((1, 3))], [np.zeros((1, 3))], [np.zeros((1, 2))], [np.zeros((0, 3), np.int64)]
        shape, prim = [np.zeros(0)], [np.zeros(0)]
        smooth, has_uv, flip = [np.zeros(0, bool)], [np.zeros(0, bool)], [np.zeros(0, bool)]
    p, n, uv = np.concatenate(P), np.concatenate(N), np.concatenate(UV)
    f = np.concatenate(Fc).astype(np.uint32)

    def f32(a):
        return jt.floats(a)

    g = Geometry(
        positions=jt.Array3f(f32(p[:, 0]), f32(p[:, 1]), f32(p[:, 2])),
        normals=jt.Array3f(f32(n[:, 0]), f32(n[:, 1]), f32(n[:, 2])),
        uvs=jt.Array2f(f32(uv[:, 0]), f32(uv[:, 1])),
        faces=jt.uints(f.reshape(-1)),
        tri_shape=jt.uints(np.concatenate(shape)),
        tri_prim=jt.uints(np.concatenate(prim)),
        tri_smooth=jt.Bool(np.concatenate(smooth).astype(bool)),
        tri_has_uv=jt.Bool(np.concatenate(has_uv).astype(bool)),
        tri_flip=jt.Bool(np.concatenate(flip).astype(bool)),
        n_vertices=len(p), n_triangles=len(f), faces_np=f, positions_np=p.astype(np.float32))
    dr.make_opaque(g.positions, g.normals, g.uvs, g.faces, g.tri_shape, g.tri_prim, g.tri_smooth, g.tri_has_uv,
                   g.tri_flip)
    return g

"""The scene's surfaces as one triangle soup for the rasterizer, in world space.

Meshes are taken as they are (``positions``, ``faces``, ``normals``, ``uvs``); spheres,
disks and cylinders are tessellated here with the uv parameterisation of their analytic shapes:

    sphere:   p = c + r·R·(sin θ cos φ, sin θ sin φ, cos θ),  uv = (φ/2π, θ/π)
    disk:     p = M·(ρ cos φ, ρ sin φ, 0, 1),                  uv = (ρ, φ/2π)
    cylinder: p = M·(r cos φ, r sin φ, ℓ z, 1) (open),         uv = (φ/2π, z)

Other kinds (instances, curves, SDF grids) are not rasterized: they are left out with a warning.

Each triangle keeps its shape index (position in ``scene.shapes``) and its primitive index
within the shape (0 for the analytic shapes, as the ray tracer reports them).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import drjit as dr
import numpy as np

from .. import jit as jt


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


def collect(scene, sphere_tessellation=(32, 64), disk_tessellation=(8, 64)) -> Geometry:
    """All of ``scene.shapes`` as triangles (flip_normals applied to the shading normals)."""
    P, N, UV, Fc, shape, prim, smooth, has_uv, flip = [], [], [], [], [], [], [], [], []
    v_off = 0
    skipped = []
    for index, s in enumerate(scene.shapes):
        if s.kind == "mesh":
            p = np.asarray(s.positions, np.float64)
            f = np.asarray(s.faces, np.int64).reshape(-1, 3)
            if len(f) == 0:
                continue
            if s.normals is not None:
                n = np.asarray(s.normals, np.float64)
            else:        # flat: vertex normals unused (tri_smooth False), zeros keep the arrays aligned
                n = np.zeros_like(p)
            uv = np.asarray(s.uvs, np.float64) if s.uvs is not None else np.zeros((len(p), 2))
            pr = np.arange(len(f))
            sm, hu = s.normals is not None, s.uvs is not None
        elif s.kind == "sphere":
            p, n, uv, f = tessellate_sphere(s.center, s.radius, s.rotation, *sphere_tessellation)
            pr, sm, hu = np.zeros(len(f), np.int64), True, True
        elif s.kind == "disk":
            p, n, uv, f = tessellate_disk(s.to_world.matrix, s.normal, *disk_tessellation)
            pr, sm, hu = np.zeros(len(f), np.int64), True, True   # the analytic normal at every vertex
        elif s.kind == "cylinder":
            p, n, uv, f = tessellate_cylinder(s.to_world.matrix, s.radius, s.length)
            pr, sm, hu = np.zeros(len(f), np.int64), True, True
        else:
            skipped.append(s.kind)
            continue
        if s.flip_normals:
            n = -n
        P.append(p), N.append(n), UV.append(uv), Fc.append(f + v_off)
        shape.append(np.full(len(f), index)), prim.append(pr)
        smooth.append(np.full(len(f), sm)), has_uv.append(np.full(len(f), hu))
        flip.append(np.full(len(f), bool(s.flip_normals)))
        v_off += len(p)
    if skipped:
        import warnings
        warnings.warn(f"pbr.raster leaves out {len(skipped)} shape(s) it cannot rasterize: "
                      f"{', '.join(sorted(set(skipped)))}", stacklevel=3)
    if not Fc:
        P, N, UV, Fc = [np.zeros((1, 3))], [np.zeros((1, 3))], [np.zeros((1, 2))], [np.zeros((0, 3), np.int64)]
        shape, prim = [np.zeros(0)], [np.zeros(0)]
        smooth, has_uv, flip = [np.zeros(0, bool)], [np.zeros(0, bool)], [np.zeros(0, bool)]
    p, n, uv = np.concatenate(P), np.concatenate(N), np.concatenate(UV)
    f = np.concatenate(Fc).astype(np.uint32)

    def f32(a):
        return jt.Float(np.ascontiguousarray(a, np.float32))

    g = Geometry(
        positions=jt.Array3f(f32(p[:, 0]), f32(p[:, 1]), f32(p[:, 2])),
        normals=jt.Array3f(f32(n[:, 0]), f32(n[:, 1]), f32(n[:, 2])),
        uvs=jt.Array2f(f32(uv[:, 0]), f32(uv[:, 1])),
        faces=jt.UInt32(np.ascontiguousarray(f.reshape(-1))),
        tri_shape=jt.UInt32(np.concatenate(shape).astype(np.uint32)),
        tri_prim=jt.UInt32(np.concatenate(prim).astype(np.uint32)),
        tri_smooth=jt.Bool(np.concatenate(smooth).astype(bool)),
        tri_has_uv=jt.Bool(np.concatenate(has_uv).astype(bool)),
        tri_flip=jt.Bool(np.concatenate(flip).astype(bool)),
        n_vertices=len(p), n_triangles=len(f), faces_np=f, positions_np=p.astype(np.float32))
    dr.make_opaque(g.positions, g.normals, g.uvs, g.faces, g.tri_shape, g.tri_prim, g.tri_smooth, g.tri_has_uv,
                   g.tri_flip)
    return g

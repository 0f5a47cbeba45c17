"""Generate this scene's serialized meshes (numpy, and pbr's writer): ``python make_meshes.py``.

``meshes.serialized`` (format version 4, single precision, three meshes and the
end-of-file dictionary):
- mesh 0 ``knot``: a (2, 3) torus knot tube, 96 x 10 grid with seam copies, exact tube
  normals and texture coordinates (u along the knot, v around the tube);
- mesh 1 ``rock``: an icosahedron split twice with radius 1 + 0.15 sin(4x) sin(3y) sin(5z),
  scaled by 0.4, without normals (both renderers compute angle-weighted ones) and with
  vertex colors, which both loaders read past;
- mesh 2 ``panel``: the unit square in the xz plane facing +y, the light (its scene turns
  the emitting side down with flip_normals).

``gem_v3.serialized`` (format version 3: no mesh names, uint32 dictionary; double
precision): an octagonal bipyramid with smooth normals stored in the file, rendered with
face_normals, which discards them.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pbr.io import MeshData
from pbr.io.generate import icosphere
from pbr.io.serialized import write_serialized

HERE = Path(__file__).resolve().parent
f32 = np.float32


def grid_faces(n: int, m: int) -> np.ndarray:
    """Two triangles per cell of an (n + 1) x (m + 1) vertex grid, row-major."""
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    a = i * (m + 1) + j
    b, c, d = a + m + 1, a + m + 2, a + 1
    return np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3).astype(np.uint32)


def knot(n: int = 96, m: int = 10, radius: float = 0.09) -> MeshData:
    t = 2 * np.pi * np.arange(n + 1) / n
    s = 2 * np.pi * np.arange(m + 1) / m

    def curve(t):  # (2, 3) torus knot, scaled to ~0.55
        r = 2 + np.cos(3 * t)
        return 0.2 * np.stack([r * np.cos(2 * t), np.sin(3 * t), r * np.sin(2 * t)], -1)

    c = curve(t)
    tangent = curve(t + 1e-4) - curve(t - 1e-4)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    ref = np.array([0.0, 1.0, 0.0])
    b1 = np.cross(tangent, ref)
    b1 /= np.linalg.norm(b1, axis=1, keepdims=True)
    b2 = np.cross(tangent, b1)
    normal = (np.cos(s)[None, :, None] * b1[:, None] + np.sin(s)[None, :, None] * b2[:, None])
    pos = c[:, None] + radius * normal
    uv = np.stack(np.meshgrid(np.arange(n + 1) / n, np.arange(m + 1) / m, indexing="ij"), -1)
    faces = grid_faces(n, m)
    p, nrm = pos.reshape(-1, 3), normal.reshape(-1, 3)
    e1, e2 = p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]]
    outward = np.einsum("ij,ij->i", np.cross(e1, e2), nrm[faces[:, 0]])
    if np.median(outward) < 0:                 # counter-clockwise seen from outside
        faces = faces[:, [0, 2, 1]]
    return MeshData(p.astype(f32), faces, nrm.astype(f32), uv.reshape(-1, 2).astype(f32), "knot")


def rock() -> MeshData:
    mesh = icosphere(2)
    d = mesh.positions.astype(np.float64)
    x, y, z = d.T
    v = 0.4 * d * (1 + 0.15 * np.sin(4 * x) * np.sin(3 * y) * np.sin(5 * z))[:, None]
    colors = (0.5 + 0.5 * d).astype(f32)
    return MeshData(v.astype(f32), mesh.faces, None, None, "rock", {"vertex_color": colors})


def panel() -> MeshData:
    p = np.array([[-0.5, 0, -0.5], [0.5, 0, -0.5], [0.5, 0, 0.5], [-0.5, 0, 0.5]], f32)
    faces = np.array([[0, 2, 1], [0, 3, 2]], np.uint32)          # normal +y
    return MeshData(p, faces, None, np.array([[0, 0], [1, 0], [1, 1], [0, 1]], f32), "panel")


def gem(k: int = 8) -> MeshData:
    phi = 2 * np.pi * np.arange(k) / k
    ring = np.stack([np.cos(phi), np.zeros(k), np.sin(phi)], -1) * 0.3
    p = np.concatenate([ring, [[0, 0.35, 0], [0, -0.25, 0]]])
    top, bottom = k, k + 1
    faces = [[i, top, (i + 1) % k] for i in range(k)] + [[i, (i + 1) % k, bottom] for i in range(k)]
    n = p / np.linalg.norm(p, axis=1, keepdims=True)
    return MeshData(p.astype(f32), np.array(faces, np.uint32), n.astype(f32), None, "gem")


if __name__ == "__main__":
    write_serialized(HERE / "meshes.serialized", [knot(), rock(), panel()], version=4)
    write_serialized(HERE / "gem_v3.serialized", gem(), version=3, double_precision=True)

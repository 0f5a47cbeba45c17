"""Generate this scene's meshes (numpy, and pbr's binary PLY writer): ``python make_meshes.py``.

``torus.obj``: a torus (major radius 0.42, minor 0.16) around the y axis, 24 x 12 quads (the
loaders fan-triangulate them), positions and normals per grid point but texture coordinates
on a (24 + 1) x (12 + 1) grid with seam copies, so that face corners use different v/vt/vn
indices; analytic unit normals; counter-clockwise (outward) winding.

``blob_ascii.ply``: an icosahedron split twice (320 triangles) with radius
1 + 0.12 sin(3x) sin(2y + 1) sin(2z), scaled by 0.38; area-weighted smooth vertex normals
(nx ny nz); ASCII PLY, int face indices.

``ellipsoid_binary.ply``: a 16 x 32 latitude-longitude sphere scaled to semi-axes
(0.5, 0.28, 0.3), with the exact ellipsoid normals (inverse-transpose scaled, normalized);
binary little-endian PLY written by pbr.io.write_ply.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from pbr.io import MeshData, write_ply
from pbr.io.generate import icosphere, uv_sphere

HERE = Path(__file__).resolve().parent


def torus(n: int = 24, m: int = 12, major: float = 0.42, minor: float = 0.16) -> None:
    phi = 2 * np.pi * np.arange(n) / n            # around the y axis
    theta = 2 * np.pi * np.arange(m) / m          # around the tube
    P, T = np.meshgrid(phi, theta, indexing="ij")  # (n, m)
    normal = np.stack([np.cos(T) * np.cos(P), np.sin(T), np.cos(T) * np.sin(P)], -1)
    ring = np.stack([np.cos(P), np.zeros_like(P), np.sin(P)], -1)
    pos = major * ring + minor * normal
    uv = np.stack(np.meshgrid(np.arange(n + 1) / n, np.arange(m + 1) / m, indexing="ij"), -1)
    vid = lambda i, j: (i % n) * m + (j % m) + 1          # noqa: E731  (1-based, periodic)
    tid = lambda i, j: i * (m + 1) + j + 1                # noqa: E731  (seam copies)
    lines = [f"# torus: {n * m} vertices, {n * m} quads"]
    lines += ["v %.9g %.9g %.9g" % tuple(p) for p in pos.reshape(-1, 3)]
    lines += ["vt %.9g %.9g" % tuple(t) for t in uv.reshape(-1, 2)]
    lines += ["vn %.9g %.9g %.9g" % tuple(v) for v in normal.reshape(-1, 3)]
    # d(phi) x d(theta) points inwards for this parameterisation, so the quad runs
    # (i, j), (i, j+1), (i+1, j+1), (i+1, j): counter-clockwise seen from outside.
    p, nrm = pos.reshape(-1, 3), normal.reshape(-1, 3)
    e1 = p[vid(0, 1) - 1] - p[vid(0, 0) - 1]
    e2 = p[vid(1, 1) - 1] - p[vid(0, 0) - 1]
    assert np.dot(np.cross(e1, e2), nrm[0]) > 0, "torus winding must be outward"
    for i in range(n):
        for j in range(m):
            corners = [(i, j), (i, j + 1), (i + 1, j + 1), (i + 1, j)]
            lines.append("f " + " ".join(f"{vid(a, b)}/{tid(a, b)}/{vid(a, b)}" for a, b in corners))
    (HERE / "torus.obj").write_text("\n".join(lines) + "\n")


def smooth_normals(v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """Per-vertex normals: normalized sum of the adjacent faces' area-weighted normals."""
    face_n = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    n = np.zeros_like(v)
    for k in range(3):
        np.add.at(n, f[:, k], face_n)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def blob() -> None:
    mesh = icosphere(2)
    d = mesh.positions.astype(np.float64)
    x, y, z = d.T
    v = 0.38 * d * (1 + 0.12 * np.sin(3 * x) * np.sin(2 * y + 1) * np.sin(2 * z))[:, None]
    f = mesh.faces.astype(np.int64)
    n = smooth_normals(v, f)
    lines = ["ply", "format ascii 1.0", "comment blob: displaced icosphere, smooth normals",
             f"element vertex {len(v)}", "property float x", "property float y", "property float z",
             "property float nx", "property float ny", "property float nz",
             f"element face {len(f)}", "property list uchar int vertex_indices", "end_header"]
    lines += ["%.7g %.7g %.7g %.7g %.7g %.7g" % (*a, *b) for a, b in zip(v, n)]
    lines += ["3 %d %d %d" % tuple(t) for t in f]
    (HERE / "blob_ascii.ply").write_text("\n".join(lines) + "\n")


def ellipsoid() -> None:
    sphere = uv_sphere(16, 32)
    axes = np.array([0.5, 0.28, 0.3])
    p = sphere.positions.astype(np.float64) * axes
    n = sphere.normals.astype(np.float64) / axes           # inverse transpose of the scale
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    write_ply(HERE / "ellipsoid_binary.ply",
              MeshData(positions=p.astype(np.float32), faces=sphere.faces,
                       normals=n.astype(np.float32), uvs=None, name="ellipsoid"))


if __name__ == "__main__":
    torus()
    blob()
    ellipsoid()

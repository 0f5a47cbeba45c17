"""Procedural triangle meshes as MeshData (float32 attributes, counter-clockwise = outside).

cube() and rectangle() reproduce the vertex data of Mitsuba's `cube` and `rectangle`
shapes; the others are test and reference geometry.
"""
from __future__ import annotations

import functools
import itertools

import numpy as np

from .meshdata import MeshData


def cube() -> MeshData:
    """Mitsuba's `cube` (see _cube), as a new MeshData."""
    return _copy(_cube())


def rectangle() -> MeshData:
    """Mitsuba's `rectangle` (see _rectangle), as a new MeshData."""
    return _copy(_rectangle())


def _copy(m: MeshData) -> MeshData:
    """A MeshData of copies of m's (validated) arrays."""
    def copy(a):
        return None if a is None else a.copy()
    return MeshData(positions=m.positions.copy(), faces=m.faces.copy(), normals=copy(m.normals),
                    uvs=copy(m.uvs), name=m.name, attributes={k: a.copy() for k, a in m.attributes.items()})


# Built once per process: a scene of 1000 cubes or rectangles copies them.
@functools.lru_cache(maxsize=None)
def _cube() -> MeshData:
    """Mitsuba's `cube`: [-1, 1]^3, 4 vertices per face (24), face normals, each face's uv in [0, 1]^2.

    Face f with outward normal n spans p = n + (2u - 1) e_u + (2v - 1) e_v, where
    e_v x e_u = n; the u and v axes below are Mitsuba's. Triangles (0, 1, 2), (3, 0, 2)
    over the corners (u, v) = (0, 1), (1, 1), (1, 0), (0, 0).
    """
    x, y, z = np.eye(3)
    faces_axes = [(-y, z, x), (y, -x, -z), (x, y, -z), (z, y, x), (-x, y, z), (-z, -y, x)]  # (n, e_u, e_v)
    corner_uv = np.array([(0, 1), (1, 1), (1, 0), (0, 0)], dtype=np.float64)
    positions, normals, uvs, tris = [], [], [], []
    for f, (n, e_u, e_v) in enumerate(faces_axes):
        assert np.array_equal(np.cross(e_v, e_u), n)
        for u, v in corner_uv:
            positions.append(n + (2 * u - 1) * e_u + (2 * v - 1) * e_v)
            normals.append(n)
            uvs.append((u, v))
        tris += [(4 * f, 4 * f + 1, 4 * f + 2), (4 * f + 3, 4 * f, 4 * f + 2)]
    return _mesh("cube", positions, tris, normals, uvs)


@functools.lru_cache(maxsize=None)
def _rectangle() -> MeshData:
    """Mitsuba's `rectangle`: [-1, 1]^2 at z = 0, normal +z, uv = ((x + 1) / 2, (y + 1) / 2).

    Vertex i has (u, v) = (i & 1, i >> 1).
    """
    uv = np.array([(i & 1, i >> 1) for i in range(4)], dtype=np.float64)
    positions = np.column_stack([2 * uv - 1, np.zeros(4)])
    return _mesh("rectangle", positions, [(0, 1, 3), (0, 3, 2)], np.tile((0.0, 0.0, 1.0), (4, 1)), uv)


def uv_sphere(n_theta: int = 32, n_phi: int = 64, radius: float = 1.0, center=(0.0, 0.0, 0.0)) -> MeshData:
    """Latitude-longitude sphere with Mitsuba's sphere parameterization.

    p = center + r (sin t cos f, sin t sin f, cos t) for t in [0, pi] (n_theta bands from
    +z) and f in [0, 2 pi] (n_phi segments, seam vertices duplicated); uv = (f / 2pi, t / pi)
    and n = (p - center) / r. Pole vertices are repeated per segment (each with its own u);
    the seam column's copies of the two poles belong to no triangle.
    """
    if n_theta < 2 or n_phi < 3:
        raise ValueError(f"uv_sphere needs n_theta >= 2 and n_phi >= 3, got {n_theta}, {n_phi}")
    if not radius > 0:
        raise ValueError(f"uv_sphere radius must be positive, got {radius}")
    i, j = np.meshgrid(np.arange(n_theta + 1), np.arange(n_phi + 1), indexing="ij")
    theta = np.pi * i / n_theta
    phi = 2 * np.pi * (j % n_phi) / n_phi          # the seam column repeats phi = 0 exactly
    sin_theta = np.where((i == 0) | (i == n_theta), 0.0, np.sin(theta))
    n = np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), np.cos(theta)], axis=-1).reshape(-1, 3)
    uv = np.stack([j / n_phi, i / n_theta], axis=-1).reshape(-1, 2)

    # Quad (a, b, c, d) = (i, j), (i+1, j), (i+1, j+1), (i, j+1): d(theta) x d(phi) points out,
    # so (a, b, c) and (a, c, d) are counter-clockwise seen from outside.
    vid = lambda ii, jj: ii * (n_phi + 1) + jj  # noqa: E731
    bi, bj = np.meshgrid(np.arange(n_theta), np.arange(n_phi), indexing="ij")
    a, b, c, d = vid(bi, bj), vid(bi + 1, bj), vid(bi + 1, bj + 1), vid(bi, bj + 1)
    lower = np.stack([a, b, c], axis=-1)[bi < n_theta - 1]   # (a, b, c) collapses at the south pole
    upper = np.stack([a, c, d], axis=-1)[bi > 0]             # (a, c, d) collapses at the north pole
    tris = np.concatenate([lower, upper])
    return _mesh("uv_sphere", np.asarray(center) + radius * n, tris, n, uv)


def icosphere(subdiv: int = 3, radius: float = 1.0, center=(0.0, 0.0, 0.0)) -> MeshData:
    """Icosahedron split `subdiv` times (each triangle into 4) and projected onto the sphere.

    20 * 4^subdiv triangles, normals (p - center) / r, no uvs (there is no seam).
    """
    if subdiv < 0:
        raise ValueError(f"icosphere subdiv must be >= 0, got {subdiv}")
    g = (1 + 5 ** 0.5) / 2
    # Vertices: cyclic permutations of (0, +-1, +-g). Faces: the vertex triples at mutual
    # distance 2 (the edge length), oriented to face away from the center.
    base = [(0, s1, s2 * g) for s1 in (-1, 1) for s2 in (-1, 1)]
    p = np.array([np.roll(v, k) for k in range(3) for v in base], dtype=np.float64)
    edge = np.isclose(np.linalg.norm(p[:, None] - p[None], axis=-1), 2.0)
    tris = np.array([t for t in itertools.combinations(range(12), 3)
                     if edge[t[0], t[1]] and edge[t[1], t[2]] and edge[t[0], t[2]]])
    flip = np.einsum("ij,ij->i", np.cross(p[tris[:, 1]] - p[tris[:, 0]], p[tris[:, 2]] - p[tris[:, 0]]),
                     p[tris].sum(axis=1)) < 0
    tris[flip] = tris[flip][:, ::-1]
    p /= np.linalg.norm(p, axis=1, keepdims=True)

    for _ in range(subdiv):
        # One new vertex per unique edge, at the normalized midpoint.
        edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
        unique, inverse = np.unique(np.sort(edges, axis=1), axis=0, return_inverse=True)
        mid = p[unique].sum(axis=1)
        p = np.concatenate([p, mid / np.linalg.norm(mid, axis=1, keepdims=True)])
        m01, m12, m20 = (len(p) - len(unique) + inverse.reshape(3, -1))
        v0, v1, v2 = tris.T
        tris = np.concatenate([np.stack(t, axis=1) for t in
                               ((v0, m01, m20), (v1, m12, m01), (v2, m20, m12), (m01, m12, m20))])
    return _mesh("icosphere", np.asarray(center) + radius * p, tris, p, None)


def displaced_grid(n: int = 16, amplitude: float = 0.1, seed: int = 0) -> MeshData:
    """(n+1)^2 vertices over [-1, 1]^2, z uniform in [-amplitude, amplitude] (seeded), 2 n^2 triangles.

    uv = ((x + 1) / 2, (y + 1) / 2) as on `rectangle`, front side +z; no normals (see
    meshdata.angle_weighted_normals for Mitsuba's).
    """
    if n < 1:
        raise ValueError(f"displaced_grid needs n >= 1, got {n}")
    j, i = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")   # row j (y), column i (x)
    uv = np.stack([i / n, j / n], axis=-1).reshape(-1, 2)
    z = amplitude * np.random.default_rng(seed).uniform(-1.0, 1.0, len(uv))
    positions = np.column_stack([2 * uv - 1, z])
    a = (j[:-1, :-1] * (n + 1) + i[:-1, :-1]).reshape(-1)  # lower-left corner of each cell
    tris = np.concatenate([np.stack([a, a + 1, a + n + 2], axis=1), np.stack([a, a + n + 2, a + n + 1], axis=1)])
    return _mesh("displaced_grid", positions, tris, None, uv)


def _mesh(name, positions, tris, normals, uvs) -> MeshData:
    f32 = lambda a: None if a is None else np.ascontiguousarray(a, dtype=np.float32)  # noqa: E731
    return MeshData(positions=f32(positions), faces=np.asarray(tris, dtype=np.uint32).reshape(-1, 3),
                    normals=f32(normals), uvs=f32(uvs), name=name).validate()

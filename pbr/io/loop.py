"""Loop subdivision of triangle meshes (Loop 1987), with the rules of pbrt-v4's loopsubdiv.cpp.

Each level splits every triangle (a, b, c) into (a, m_ab, m_ca), (m_ab, b, m_bc),
(m_ca, m_bc, c), (m_ab, m_bc, m_ca), m the new (odd) vertex of each edge, and moves the old
(even) vertices:

* even, interior, valence n: (1 - nβ) v + β Σ ring, β = 3/16 for n = 3, else 3/(8n);
* even, on the boundary: 3/4 v + 1/8 (b₀ + b₁), b₀, b₁ its two boundary neighbours (a crease:
  the boundary is subdivided as a cubic B-spline curve of the boundary vertices alone);
* odd, interior edge (v₀, v₁) between faces with third vertices w₀, w₁: 3/8 (v₀ + v₁) + 1/8 (w₀ + w₁);
* odd, boundary edge: (v₀ + v₁) / 2.

After the last level the vertices are pushed to the limit surface: interior
(1 - nγ) v + γ Σ ring, γ = 1/(n + 3/(8β)); boundary 2/3 v + 1/6 (b₀ + b₁), the limit mask of
the cubic B-spline that the boundary rules subdivide. (pbrt-v4 uses 3/5, 1/5 there, which
is not the limit of its own boundary rules: after 8 levels an open pyramid's boundary
vertices are within 8·10⁻⁶ of the 1/6 mask's points and 0.1 from the 1/5 mask's.) Limit normals are
S × T of the limit tangents from the ordered one-ring of the last level's control points
(pbrt applies the tangent masks to the limit positions instead, which the masks are not
made for: its normal at a vertex of a subdivided tetrahedron changes by 2.7° between levels 4
and 7, these by less than 10⁻⁶ degrees): interior
S = Σ cos(2πk/n) ring_k, T = Σ sin(2πk/n) ring_k; boundary (ring_0, ring_{n-1} the boundary
neighbours) S = ring_{n-1} - ring_0 and T by valence as in pbrt; oriented along the faces'
normals (the ring's direction of travel only flips S).

The mesh must be an oriented 2-manifold with boundary: each edge in one or two faces, each
vertex's faces one fan. Vertices in no face are dropped.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .files import scene_error
from .meshdata import angle_weighted_normals


@dataclass
class Topology:
    """Edges and vertex rings of one level. Edge e joins edge_v[e] = (v₀, v₁), v₀ < v₁."""
    edge_v: np.ndarray          # (E, 2)
    edge_opposite: np.ndarray   # (E, 2) third vertex of each face of the edge; -1: none (boundary)
    face_edges: np.ndarray      # (F, 3) edge of (a, b), (b, c), (c, a)
    valence: np.ndarray         # (V,) neighbours
    boundary: np.ndarray        # (V,) bool
    ring_sum: np.ndarray        # (V, 3) Σ of the neighbours' positions
    boundary_sum: np.ndarray    # (V, 3) b₀ + b₁ for boundary vertices, 0 elsewhere


def beta(n):
    n = np.asarray(n, np.float64)
    return np.where(n == 3, 3.0 / 16.0, 3.0 / (8.0 * np.maximum(n, 1)))


def gamma(n):
    return 1.0 / (n + 3.0 / (8.0 * beta(n)))


def topology(positions: np.ndarray, faces: np.ndarray, name: str) -> Topology:
    """Edges, rings and boundary flags; SceneError naming the edge or vertex for input that
    is not an oriented manifold."""
    nv = len(positions)
    a, b = faces.reshape(-1), np.roll(faces, -1, axis=1).reshape(-1)    # directed edges a -> b
    third = np.roll(faces, -2, axis=1).reshape(-1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys, edge_of, per_edge = np.unique(lo * nv + hi, return_inverse=True, return_counts=True)
    if np.any(per_edge > 2):
        k = keys[np.argmax(per_edge > 2)]
        raise scene_error(name, f"non-manifold mesh: edge ({k // nv}, {k % nv}) is shared by "
                                f"{per_edge.max()} faces (Loop subdivision needs at most 2)")
    directed = a * nv + b
    uniq, count = np.unique(directed, return_counts=True)
    if np.any(count > 1):
        d = uniq[np.argmax(count > 1)]
        raise scene_error(name, f"edge ({d // nv}, {d % nv}) is used twice in the same direction: "
                                f"the mesh is non-manifold or inconsistently oriented")
    edge_v = np.stack([keys // nv, keys % nv], -1)
    opposite = np.full((len(keys), 2), -1, np.int64)
    slot = (a > b).astype(np.int64)              # the two faces of an edge run it both ways
    opposite[edge_of, slot] = third
    on_boundary = per_edge == 1
    valence = np.bincount(edge_v.reshape(-1), minlength=nv)
    ring_sum = np.zeros((nv, 3))
    np.add.at(ring_sum, edge_v[:, 0], positions[edge_v[:, 1]])
    np.add.at(ring_sum, edge_v[:, 1], positions[edge_v[:, 0]])
    bnd = edge_v[on_boundary]
    boundary_count = np.bincount(bnd.reshape(-1), minlength=nv)
    if np.any(boundary_count > 2):
        v = int(np.argmax(boundary_count > 2))
        raise scene_error(name, f"non-manifold mesh: vertex {v} has {boundary_count[v]} boundary edges "
                                f"(its faces form more than one fan)")
    boundary_sum = np.zeros((nv, 3))
    np.add.at(boundary_sum, bnd[:, 0], positions[bnd[:, 1]])
    np.add.at(boundary_sum, bnd[:, 1], positions[bnd[:, 0]])
    return Topology(edge_v, opposite, edge_of.reshape(-1, 3), valence, boundary_count > 0,
                    ring_sum, boundary_sum)


def subdivide_once(positions: np.ndarray, faces: np.ndarray, name: str):
    """One level: (positions, faces) with the even vertices first, then one odd vertex per edge."""
    t = topology(positions, faces, name)
    n = t.valence[:, None].astype(np.float64)
    bt = beta(n)
    even = np.where(t.boundary[:, None], 0.75 * positions + 0.125 * t.boundary_sum,
                    (1 - n * bt) * positions + bt * t.ring_sum)
    v0, v1 = positions[t.edge_v[:, 0]], positions[t.edge_v[:, 1]]
    interior = np.all(t.edge_opposite >= 0, axis=1)
    w0, w1 = (positions[np.maximum(t.edge_opposite[:, k], 0)] for k in (0, 1))
    odd = np.where(interior[:, None], 0.375 * (v0 + v1) + 0.125 * (w0 + w1), 0.5 * (v0 + v1))
    m = t.face_edges + len(positions)             # odd vertex of edges ab, bc, ca
    fa, fb, fc = faces[:, 0], faces[:, 1], faces[:, 2]
    mab, mbc, mca = m[:, 0], m[:, 1], m[:, 2]
    children = np.stack([np.stack([fa, mab, mca], -1), np.stack([mab, fb, mbc], -1),
                         np.stack([mca, mbc, fc], -1), np.stack([mab, mbc, mca], -1)], 1)
    return np.concatenate([even, odd]), children.reshape(-1, 3)


def limit_positions(positions: np.ndarray, faces: np.ndarray, name: str) -> np.ndarray:
    """The limit-surface point of every vertex (limit masks)."""
    t = topology(positions, faces, name)
    n = t.valence[:, None].astype(np.float64)
    g = gamma(n)
    return np.where(t.boundary[:, None], (2.0 / 3.0) * positions + (1.0 / 6.0) * t.boundary_sum,
                    (1 - n * g) * positions + g * t.ring_sum)


def one_rings(faces: np.ndarray, t: Topology, name: str) -> dict[tuple[int, bool], tuple]:
    """Ordered one-rings, grouped by (valence, on the boundary): (vertices (m,), rings (m, n)),
    each ring in the order of the faces around its vertex, a boundary ring from one boundary
    neighbour to the other. SceneError for a vertex whose faces are not one fan."""
    nv = len(t.valence)
    x, y, z = (np.roll(faces, -k, axis=1).reshape(-1) for k in (0, 1, 2))   # around x: y -> z
    order = np.argsort(x * nv + y)
    keys, nexts = (x * nv + y)[order], z[order]
    has_pred = np.isin(keys, x * nv + z)              # some face around x turns onto y
    first = np.full(nv, -1, np.int64)                  # a neighbour with no predecessor, or any
    starts = np.flatnonzero(~has_pred)
    first[keys[::-1] // nv] = keys[::-1] % nv
    first[keys[starts] // nv] = keys[starts] % nv
    rings = {}
    for (n, bnd) in {(int(n), bool(b)) for n, b in zip(t.valence, t.boundary) if n > 0}:
        verts = np.flatnonzero((t.valence == n) & (t.boundary == bnd))
        ring = np.empty((len(verts), n), np.int64)
        ring[:, 0] = first[verts]
        for k in range(1, n + 1 if not bnd else n):
            key = verts * nv + ring[:, k - 1]
            at = np.minimum(np.searchsorted(keys, key), len(keys) - 1)
            ok = keys[at] == key
            nxt = np.where(ok, nexts[at], -1)
            if k < n:
                ring[:, k] = nxt
            bad = ~ok | ((nxt == ring[:, 0]) != (k == n))
            if np.any(bad):
                v = int(verts[np.argmax(bad)])
                raise scene_error(name, f"non-manifold mesh: the faces around vertex {v} do not form "
                                        f"one fan")
        rings[(n, bnd)] = (verts, ring)
    return rings


def _boundary_t(p: np.ndarray, ring: np.ndarray) -> np.ndarray:
    """pbrt's limit tangent across the boundary at p, ring (m, n, 3) from boundary neighbour
    to boundary neighbour."""
    n = ring.shape[1]
    if n == 2:
        return ring[:, 0] + ring[:, 1] - 2 * p
    if n == 3:
        return ring[:, 1] - p
    if n == 4:
        return -ring[:, 0] + 2 * ring[:, 1] + 2 * ring[:, 2] - ring[:, 3] - 2 * p
    theta = np.pi / (n - 1)
    k = np.arange(1, n - 1)
    t = np.sin(theta) * (ring[:, 0] + ring[:, -1])
    t += np.einsum("k,mkc->mc", (2 * np.cos(theta) - 2) * np.sin(k * theta), ring[:, 1:-1])
    return -t


def limit_normals(positions: np.ndarray, faces: np.ndarray, name: str, limit=None) -> np.ndarray:
    """Unit limit normals S × T, the tangent masks applied to the control points (their
    one-rings are invariant under subdivision, so the masks give the limit tangents), oriented
    along the angle-weighted normals of the limit mesh (``limit``, default the control
    points themselves)."""
    t = topology(positions, faces, name)
    n_out = np.zeros_like(positions)
    for (n, bnd), (verts, ring) in one_rings(faces, t, name).items():
        q = positions[ring]                                     # (m, n, 3)
        p = positions[verts]
        if bnd:
            s, tt = q[:, -1] - q[:, 0], _boundary_t(p, q)
        else:
            angle = 2 * np.pi * np.arange(n) / n
            s, tt = np.einsum("k,mkc->mc", np.cos(angle), q), np.einsum("k,mkc->mc", np.sin(angle), q)
        n_out[verts] = np.cross(s, tt)
    limit = positions if limit is None else limit
    faces_n = angle_weighted_normals(limit.astype(np.float32), faces.astype(np.uint32))
    n_out *= np.where(np.sum(n_out * faces_n, axis=1) < 0, -1.0, 1.0)[:, None]
    length = np.linalg.norm(n_out, axis=1, keepdims=True)
    return np.where(length > 0, n_out / np.where(length > 0, length, 1.0), faces_n)


@dataclass
class LoopMesh:
    positions: np.ndarray   # (V, 3) float64 limit positions
    normals: np.ndarray     # (V, 3) float64 unit limit normals
    faces: np.ndarray       # (4^levels F, 3) int64


def loop_subdivide(positions, faces, levels: int, name: str) -> LoopMesh:
    """``levels`` subdivision steps, then the limit positions and normals."""
    positions = np.asarray(positions, np.float64).reshape(-1, 3)
    faces = np.asarray(faces, np.int64).reshape(-1, 3)
    used = np.unique(faces)                                       # drop vertices in no face
    positions, faces = positions[used], np.searchsorted(used, faces)
    for _ in range(levels):
        positions, faces = subdivide_once(positions, faces, name)
    limit = limit_positions(positions, faces, name)
    return LoopMesh(limit, limit_normals(positions, faces, name, limit), faces)

"""Loop subdivision surfaces, as pbrt-v4's ``loopsubdiv`` shape: a triangle mesh subdivided
``levels`` times and pushed to its limit surface, with limit normals.

========= ======= =========== ==========================================================
Parameter Type    Default     Meaning
========= ======= =========== ==========================================================
levels    integer 3           subdivision steps (0: the control mesh's own limit points)
filename  string  (see below) the control mesh, an .obj or .ply file
P         string  (see below) the control mesh inline: x y z of each vertex
indices   string  (see below) with P: three vertex indices (from 0) per triangle
========= ======= =========== ==========================================================

and to_world, face_normals, flip_normals (mesh.py). Either filename or P and indices gives
the mesh. A file's vertices are welded by position first (a file splits them where texture
coordinates or normals differ; the subdivision needs the connectivity), and its uvs and
normals are not used, as pbrt uses only P and indices. Inline numbers are separated by
spaces or commas.

The rules are pbrt-v4's loopsubdiv.cpp (pbr.io.loop): Warren's β for even vertices, the
3/8, 1/8 edge mask, boundaries kept as creases (subdivided as B-spline curves of their own
vertices), then the limit masks for positions (γ = 1/(n + 3/(8β)); on the boundary the cubic
B-spline's 1/6, 2/3, 1/6, where pbrt's 1/5, 3/5, 1/5 is not the limit of its boundary
rules) and normals (the cross product of the limit tangents). The result is a triangle mesh of
4^levels times the faces (mesh.py: both accelerators, the rasterizer, sampling by area).

The control mesh must be an oriented manifold with boundary: an edge in three or more
faces, an edge used twice in the same direction or a vertex whose faces form more than one
fan is an error naming it. levels < 0 is an error, as are levels that would make more than
2²⁴ triangles.

Not in Mitsuba: the reference scene (reference_scenes/shape_loopsubdiv) is Mitsuba's render
of the same triangles written to a PLY.

Differences from pbrt-v4 (two corrections, pbr.io.loop):

- The boundary limit mask is the cubic B-spline's 1/6, 2/3, 1/6 (pbrt's 1/5, 3/5, 1/5 is not
  its rules' limit).
- The tangent masks take the control points (pbrt's take the limit points, off by up to
  2.7°).
"""
from __future__ import annotations

import numpy as np

from ..io import MeshData, read_mesh
from ..io.files import parse_numbers
from ..io.loop import loop_subdivide
from ..registry import register
from .mesh import Mesh

#: Most triangles a subdivision may make (memory: ~1 GB of float64 work arrays).
MAX_TRIANGLES = 1 << 24


def _control_mesh(props) -> tuple[np.ndarray, np.ndarray, str]:
    """(positions (V, 3), faces (F, 3), name) of the control mesh."""
    if props.has("filename"):
        if props.has("P") or props.has("indices"):
            props.error("loopsubdiv takes either 'filename' or 'P' and 'indices', not both")
        path = props.get_path("filename")
        try:
            data = read_mesh(path)
        except FileNotFoundError as e:
            props.error(f"mesh file not found: {path} ({e})")
        welded, index = np.unique(np.asarray(data.positions, np.float64), axis=0, return_inverse=True)
        return welded, index.reshape(-1)[np.asarray(data.faces, np.int64)], path
    if not (props.has("P") and props.has("indices")):
        props.error("loopsubdiv needs 'filename', or 'P' and 'indices'")
    where = props.location
    p = parse_numbers(props.get_string("P"), where)
    idx = parse_numbers(props.get_string("indices"), where)
    if p.size == 0 or p.size % 3:
        props.error(f"'P' needs 3 numbers per vertex, got {p.size}")
    if not np.all(np.isfinite(p)):
        props.error(f"'P' has a non-finite value: {p[~np.isfinite(p)][0]}")
    if idx.size == 0 or idx.size % 3 or np.any(idx != np.round(idx)):
        props.error(f"'indices' needs 3 integer vertex indices per triangle, got {idx.size} numbers")
    if idx.min() < 0 or idx.max() >= p.size // 3:
        bad = idx[(idx < 0) | (idx >= p.size // 3)][0]
        props.error(f"'indices' has {int(bad)}, out of range for {p.size // 3} vertices")
    return p.reshape(-1, 3), idx.astype(np.int64).reshape(-1, 3), where


@register("shape", "loopsubdiv")
class LoopSubdiv(Mesh):
    def __init__(self, props):
        positions, faces, name = _control_mesh(props)
        self.levels = props.get_int("levels", 3, min=0)
        if len(faces) * 4.0 ** self.levels > MAX_TRIANGLES:
            props.error(f"'levels' = {self.levels} would make {len(faces)}·4^{self.levels} triangles, "
                        f"more than {MAX_TRIANGLES}")
        degenerate = np.flatnonzero((faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2])
                                    | (faces[:, 2] == faces[:, 0]))
        if degenerate.size:
            props.error(f"face {degenerate[0]} of {name} repeats a vertex: {faces[degenerate[0]].tolist()}")
        mesh = loop_subdivide(positions, faces, self.levels, name)
        data = MeshData(mesh.positions.astype(np.float32), mesh.faces.astype(np.uint32),
                        mesh.normals.astype(np.float32), None, name)
        self._init_mesh(props, data)

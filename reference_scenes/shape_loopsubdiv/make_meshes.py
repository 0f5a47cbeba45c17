"""Generate this scene's control meshes and, from them, the meshes Mitsuba renders:
``python make_meshes.py`` (from the repository root or this folder).

``cloth.obj``: a 4 x 4 quad grid over [-1, 1]² with heights 0.35 sin(1.5x) cos(2y), two
triangles per quad, every triangle with its own three vertices and texture coordinates (as
a file with a uv atlas splits them), so that loopsubdiv has to weld them by position; its
boundary is a crease.

``cube.ply``: the cube [-1, 1]³, 8 vertices and 12 outward triangles (binary PLY).

``pbr_scene.xml`` is the scene with these (and an inline tetrahedron and octahedron) as
``loopsubdiv`` shapes, which pbr renders; each one's limit mesh, in world space with its
limit normals, is written to ``<id>_limit.ply`` for ``scene.xml``, the same scene as meshes, which
Mitsuba renders for the reference.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def cloth():
    t = np.linspace(-1, 1, 5)
    x, y = np.meshgrid(t, t, indexing="ij")
    p = np.stack([x, y, 0.35 * np.sin(1.5 * x) * np.cos(2 * y)], -1).reshape(-1, 3)
    faces = []
    for i in range(4):
        for j in range(4):
            a, b, c, d = i * 5 + j, (i + 1) * 5 + j, (i + 1) * 5 + j + 1, i * 5 + j + 1
            faces += [(a, b, c), (a, c, d)]
    corners = np.array(faces).reshape(-1)
    uv = np.tile([[0, 0], [1, 0], [1, 1]], (len(faces), 1))
    return p[corners], np.arange(len(corners)).reshape(-1, 3), uv


def cube():
    p = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], np.float64)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [tri for a, b, c, d in quads for tri in ((a, b, c), (a, c, d))]
    return p, np.array(faces)


def main() -> None:
    sys.path.insert(0, str(HERE.parent.parent))
    import pbr
    from pbr.io import MeshData, write_obj, write_ply
    p, f, uv = cloth()
    write_obj(HERE / "cloth.obj", MeshData(p.astype(np.float32), f.astype(np.uint32), None,
                                           uv.astype(np.float32), "cloth"))
    p, f = cube()
    face_n = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
    assert np.all(np.sum(face_n * p[f].mean(axis=1), axis=1) > 0), "cube winding must be outward"
    write_ply(HERE / "cube.ply", MeshData(p.astype(np.float32), f.astype(np.uint32), None, None, "cube"))
    scene = pbr.load_file(str(HERE / "pbr_scene.xml"))
    for s in scene.shapes:
        if s.plugin_name == "loopsubdiv":
            write_ply(HERE / f"{s.id}_limit.ply", MeshData(s.positions, s.faces, s.normals, None, s.id))
            print(f"{s.id}_limit.ply: {s.levels} levels, {len(s.faces)} triangles")


if __name__ == "__main__":
    main()

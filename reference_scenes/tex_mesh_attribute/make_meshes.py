"""Generate this scene's meshes (numpy only): ``python make_meshes.py``.

``terrain.ply``: a 17 x 17 height field over [-1, 1]^2 in the x-z plane, y = 0.15 sin(3x) cos(2z),
two counter-clockwise (upward) triangles per cell, no normals (both renderers compute the
same angle-weighted ones), vertex colours as uchar ``red green blue`` properties: a smooth
hue field, which the scene scales by 1/255 (Mitsuba 3.9.1 reads uchar properties unscaled).

``gem.ply``: an octahedron of radius 0.35 centred at (0.25, 0.5, 0.1), 8 outward faces,
each with its own float ``r g b`` face colour (-> attribute ``face_color``).

Binary little-endian PLY.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
N = 17


def write_ply(path: Path, vertex: np.ndarray, faces: np.ndarray, face_extra: np.ndarray | None = None) -> None:
    """vertex, face_extra: structured arrays whose field names and dtypes become the properties."""
    kinds = {"f4": "float", "u1": "uchar"}
    header = ["ply", "format binary_little_endian 1.0", f"element vertex {len(vertex)}"]
    header += [f"property {kinds[vertex.dtype[n].str[1:]]} {n}" for n in vertex.dtype.names]
    header += [f"element face {len(faces)}", "property list uchar int vertex_indices"]
    fields = [("n", "u1"), ("i", "<i4", (3,))]
    if face_extra is not None:
        header += [f"property {kinds[face_extra.dtype[n].str[1:]]} {n}" for n in face_extra.dtype.names]
        fields += [(n, face_extra.dtype[n].str) for n in face_extra.dtype.names]
    face = np.zeros(len(faces), np.dtype(fields))
    face["n"], face["i"] = 3, faces
    if face_extra is not None:
        for n in face_extra.dtype.names:
            face[n] = face_extra[n]
    path.write_bytes(("\n".join(header) + "\nend_header\n").encode() + vertex.tobytes() + face.tobytes())


def terrain() -> None:
    x, z = np.meshgrid(np.linspace(-1, 1, N), np.linspace(-1, 1, N), indexing="xy")
    x, z = x.ravel(), z.ravel()
    y = 0.15 * np.sin(3 * x) * np.cos(2 * z)
    hue = np.arctan2(z, x) / (2 * np.pi) + 0.5 + 0.3 * np.hypot(x, z)
    rgb = 0.5 + 0.45 * np.cos(2 * np.pi * (hue[:, None] + np.array([0.0, 1 / 3, 2 / 3])))
    v = np.zeros(len(x), np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
                                   ("red", "u1"), ("green", "u1"), ("blue", "u1")]))
    v["x"], v["y"], v["z"] = x, y, z
    for k, c in enumerate(("red", "green", "blue")):
        v[c] = np.round(255 * rgb[:, k]).astype(np.uint8)
    i = np.arange(N * N).reshape(N, N)        # i[row (z), column (x)]
    a, b, c, d = i[:-1, :-1].ravel(), i[:-1, 1:].ravel(), i[1:, :-1].ravel(), i[1:, 1:].ravel()
    # seen from +y, x to the right and z towards the viewer: (a, c, d) and (a, d, b) wind counter-clockwise
    faces = np.concatenate([np.stack([a, c, d], 1), np.stack([a, d, b], 1)])
    write_ply(HERE / "terrain.ply", v, faces)


def gem() -> None:
    p = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    faces = []
    for sx in (0, 1):
        for sy in (2, 3):
            for sz in (4, 5):
                tri = [sx, sy, sz]
                n = np.cross(p[tri[1]] - p[tri[0]], p[tri[2]] - p[tri[0]])
                if np.dot(n, p[tri].sum(0)) < 0:      # make it outward
                    tri = [sx, sz, sy]
                faces.append(tri)
    v = np.zeros(6, np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4")]))
    q = 0.35 * p + [0.25, 0.5, 0.1]
    v["x"], v["y"], v["z"] = q.T
    colours = np.array([[0.9, 0.2, 0.1], [0.1, 0.7, 0.2], [0.2, 0.3, 0.9], [0.9, 0.8, 0.1],
                        [0.8, 0.2, 0.8], [0.1, 0.8, 0.8], [0.9, 0.9, 0.9], [0.3, 0.3, 0.3]])
    extra = np.zeros(8, np.dtype([("r", "<f4"), ("g", "<f4"), ("b", "<f4")]))
    extra["r"], extra["g"], extra["b"] = colours.T
    write_ply(HERE / "gem.ply", v, np.array(faces), extra)


if __name__ == "__main__":
    terrain()
    gem()

"""Wavefront OBJ meshes: read_obj and write_obj.

Semantics follow Mitsuba's `obj` shape:
- a vertex is a unique (v, vt, vn) index triple of a face corner; vertices are numbered
  in the order their triple first appears;
- polygons are fan-triangulated: (c0, c1, c2), (c0, c2, c3), ...;
- texture coordinates are flipped vertically, (u, v) -> (u, 1 - v) (Mitsuba's default
  flip_tex_coords=true);
- normals are normalized; a zero or non-finite normal is kept as (0, 0, 0), for which
  the shape uses the face normal, with one warning naming the file and the count.
Also supported (Mitsuba is not): negative indices, counting back from the last element
defined before the face. Lines other than v, vt, vn and f (o, g, usemtl, s, #...) are
ignored.
"""
from __future__ import annotations

import os
import re
from dataclasses import dataclass

import numpy as np

from .files import atomic_output, scene_error
from .meshdata import MeshData, fan_triangulate, unit_normals, warn_zero_normals


_KEYWORDS = {"v": 1, "vt": 2, "vn": 3, "f": 4}


def read_obj(path) -> MeshData:
    """Load an OBJ file as a triangle mesh (see the module docstring for the conventions)."""
    name = os.fspath(path)
    try:
        with open(name, "rb") as f:
            text = f.read().decode("utf-8", errors="replace")
    except OSError as e:
        raise scene_error(name, f"cannot read OBJ file: {e.strerror}") from None

    # Sort lines by keyword. Bulk string operations keep a 1 M-face file to a few seconds.
    text = text.replace("\t", " ")
    lines = text.splitlines()
    if re.search(r"^ ", text, re.M):
        lines = [line.lstrip() for line in lines]
    kind = np.array([_KEYWORDS.get(line.partition(" ")[0], 0) for line in lines], dtype=np.int8)
    rows = {}
    for keyword, k in _KEYWORDS.items():
        index = np.flatnonzero(kind == k)
        rows[keyword] = _Lines([lines[i][len(keyword) + 1:] for i in index.tolist()], index + 1)

    positions = _parse_numbers(name, "v", rows["v"], width=3)
    texcoords = _parse_numbers(name, "vt", rows["vt"], width=2)
    normals = _parse_numbers(name, "vn", rows["vn"], width=3)
    for label, a, r in (("vertex position", positions, rows["v"]), ("texture coordinate", texcoords, rows["vt"])):
        bad = ~np.isfinite(a).all(axis=1)
        if bad.any():
            i = int(np.argmax(bad))
            raise scene_error(f"{name}:{r.numbers[i]}", f"non-finite {label} {a[i].tolist()}")

    corners, sizes = _parse_faces(name, rows["f"])
    if not len(sizes):
        raise scene_error(name, "OBJ file has no faces")
    corner_lines = np.repeat(rows["f"].numbers, sizes)

    # Resolve indices to 0-based: i > 0 counts from the start, i < 0 back from the
    # last element defined before the face's line; 0 means absent (-1 after resolving).
    resolved = np.empty_like(corners)
    for k, (label, r, count) in enumerate((("vertex", rows["v"], len(positions)),
                                            ("texture coordinate", rows["vt"], len(texcoords)),
                                            ("normal", rows["vn"], len(normals)))):
        idx = corners[:, k]
        resolved[:, k] = np.where(idx > 0, idx - 1, -1)
        negative = idx < 0
        if negative.any():
            defined_before = np.searchsorted(r.numbers, corner_lines[negative])
            resolved[negative, k] = defined_before + idx[negative]
        bad = (idx != 0) & ((resolved[:, k] < 0) | (resolved[:, k] >= count))
        if bad.any():
            c = int(np.argmax(bad))
            raise scene_error(f"{name}:{corner_lines[c]}", f"reference to invalid {label} {idx[c]} "
                                                           f"(the file defines {count})")

    for k, label in ((1, "texture coordinate"), (2, "normal")):
        has = resolved[:, k] >= 0
        if has.any() and not has.all():
            c = int(np.argmax(~has))
            raise scene_error(f"{name}:{corner_lines[c]}", f"face corner without a {label} index, "
                                                           f"while other corners have one")

    corner_vertex, triples = _number_unique_triples(resolved)
    uvs = vn = None
    if triples[0, 1] >= 0:
        uvs = texcoords[triples[:, 1]]
        uvs[:, 1] = 1.0 - uvs[:, 1]
    if triples[0, 2] >= 0:
        unit, bad = unit_normals(normals)
        used = np.zeros(len(normals), dtype=bool)
        used[triples[:, 2]] = True
        bad &= used
        if bad.any():
            warn_zero_normals(f"{name}:{rows['vn'].numbers[np.argmax(bad)]}", int(bad.sum()),
                              " (the first on this line)")
        vn = unit[triples[:, 2]]
    mesh = MeshData(positions=positions[triples[:, 0]], faces=fan_triangulate(corner_vertex, sizes),
                    normals=vn, uvs=uvs, name=name)
    return mesh.validate()


@dataclass
class _Lines:
    """The lines of one keyword: text after the keyword, and 1-based line numbers."""
    bodies: list[str]
    numbers: np.ndarray


def _number_unique_triples(triples: np.ndarray):
    """Vertex id of each corner's (v, vt, vn) triple, ids in order of first appearance.

    Returns (id per corner, the triple of each id).
    """
    extent = triples.max(axis=0) + 2                      # values are >= -1
    if np.prod(extent.astype(np.float64)) < 2.0 ** 62:    # one int64 key per triple: faster
        shifted = triples + 1
        key = (shifted[:, 0] * extent[1] + shifted[:, 1]) * extent[2] + shifted[:, 2]
        _, first, inverse = np.unique(key, return_index=True, return_inverse=True)
    else:
        _, first, inverse = np.unique(triples, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)                     # unique triples by first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return rank[inverse.reshape(-1)], triples[first[order]]


def _parse_numbers(name: str, keyword: str, rows: _Lines, width: int) -> np.ndarray:
    """The first `width` numbers of each line as (N, width) float32 (extras, e.g. a w, are ignored)."""
    counts = np.array([len(b.split()) for b in rows.bodies], dtype=np.int64)
    if (counts < width).any():
        i = int(np.argmax(counts < width))
        raise scene_error(f"{name}:{rows.numbers[i]}", f"'{keyword}' needs {width} numbers, "
                                                       f"got {rows.bodies[i].strip()!r}")
    bodies = rows.bodies if (counts == width).all() else [" ".join(b.split()[:width]) for b in rows.bodies]
    try:
        return np.fromstring(" ".join(bodies), dtype=np.float64, sep=" ").reshape(-1, width).astype(np.float32)
    except ValueError:
        for body, lineno in zip(bodies, rows.numbers):
            try:
                np.fromstring(body, dtype=np.float64, sep=" ")
            except ValueError:
                raise scene_error(f"{name}:{lineno}",
                                  f"cannot parse '{keyword} {body.strip()}' as numbers") from None
        raise


def _parse_faces(name: str, rows: _Lines):
    """Face corners 'v', 'v/vt', 'v//vn' or 'v/vt/vn' as (C, 3) int64 (0 = absent), and corners per face."""
    sizes = np.array([len(b.split()) for b in rows.bodies], dtype=np.int64)
    if (sizes < 3).any():
        i = int(np.argmax(sizes < 3))
        raise scene_error(f"{name}:{rows.numbers[i]}", f"a face needs at least 3 corners, "
                                                       f"got 'f {rows.bodies[i].strip()}'")
    joined = " ".join(rows.bodies)
    n_corners = int(sizes.sum())
    tokens = joined.split()
    forms = {t.count("/") for t in tokens}     # slashes per corner: 0, 1 or 2
    if len(forms) == 1 and max(forms) <= 2:
        fields = max(forms) + 1                # one form throughout: parse all numbers at once
    else:
        fields, joined = 3, " ".join(_pad_corner(name, t, rows) for t in tokens)
    try:   # 'v//vn' reads as 'v/0/vn'
        numbers = np.fromstring(joined.replace("//", "/0/").replace("/", " "), dtype=np.int64, sep=" ")
    except ValueError:
        numbers = None
    if numbers is None or len(numbers) != fields * n_corners:
        for body, lineno in zip(rows.bodies, rows.numbers):
            for token in body.split():
                _pad_corner(name, token, rows, lineno)
        raise scene_error(name, "cannot parse the faces")
    corners = np.zeros((n_corners, 3), dtype=np.int64)
    corners[:, :fields] = numbers.reshape(-1, fields)
    if (corners[:, 0] == 0).any():
        c = int(np.argmax(corners[:, 0] == 0))
        line = np.repeat(rows.numbers, sizes)[c]
        raise scene_error(f"{name}:{line}", "a face corner has vertex index 0 (OBJ indices start at 1)")
    return corners, sizes


def _pad_corner(name: str, token: str, rows: _Lines, lineno=None) -> str:
    """'v', 'v/vt', 'v//vn', 'v/vt/vn' -> 'v/vt/vn' with 0 for a missing index; errors name the line."""
    fields = token.split("/")
    if 1 <= len(fields) <= 3 and fields[0] and fields[-1] and all(
            f == "" or re.fullmatch(r"-?\d+", f) for f in fields):
        return "/".join(f or "0" for f in fields + ["0"] * (3 - len(fields)))
    if lineno is None:      # locate the line for the message
        lineno = next(n for b, n in zip(rows.bodies, rows.numbers) if token in b.split())
    raise scene_error(f"{name}:{lineno}", f"cannot parse face corner {token!r}")


def write_obj(path, mesh: MeshData) -> None:
    """Write `mesh` as OBJ, with vt flipped so that read_obj returns the same uvs."""
    mesh.validate()
    x = "%.9g"  # 9 significant digits round-trip float32 exactly
    # Attributes are per vertex, so a corner uses the same index for v, vt and vn.
    corner = {(False, False): "%d", (True, False): "%d/%d", (False, True): "%d//%d",
              (True, True): "%d/%d/%d"}[mesh.uvs is not None, mesh.normals is not None]
    with atomic_output(path) as tmp, open(tmp, "w") as f:
        f.write(f"# {mesh.vertex_count} vertices, {mesh.face_count} triangles\n")
        f.writelines(_lines(f"v {x} {x} {x}\n", mesh.positions))
        if mesh.uvs is not None:
            flipped = np.stack([mesh.uvs[:, 0], np.float32(1) - mesh.uvs[:, 1]], axis=1)
            f.writelines(_lines(f"vt {x} {x}\n", flipped))
        if mesh.normals is not None:
            f.writelines(_lines(f"vn {x} {x} {x}\n", mesh.normals))
        indices = np.repeat(mesh.faces.astype(np.int64) + 1, corner.count("%"), axis=1)
        f.writelines(_lines(f"f {corner} {corner} {corner}\n", indices))


def _lines(template: str, rows: np.ndarray, chunk: int = 65536):
    """`template % row` for each row, formatted a chunk of rows at a time."""
    for start in range(0, len(rows), chunk):
        block = rows[start:start + chunk]
        yield (template * len(block)) % tuple(block.ravel().tolist())

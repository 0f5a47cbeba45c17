"""MeshData: an indexed triangle mesh as plain numpy arrays, as mesh readers return it.

Readers (OBJ, PLY) and generators produce MeshData; shapes upload it to Dr.Jit.
Vertex attributes are per vertex: a vertex is one unique (position, uv, normal)
combination, as in Mitsuba.

`attributes` holds a mesh's extra data as Mitsuba's mesh attributes: ``vertex_<name>``
arrays with one row per vertex (interpolated barycentrically) and ``face_<name>`` arrays
with one row per triangle, float32, 1 to 4 columns (e.g. ``vertex_color``: r, g, b).
Their values are not checked here (a file may carry unused non-finite data); the scene
checks the attributes its textures read.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np

from .files import scene_error


@dataclass
class MeshData:
    positions: np.ndarray          # (V, 3) float32
    faces: np.ndarray              # (F, 3) uint32 vertex indices, counter-clockwise = front
    normals: np.ndarray | None     # (V, 3) float32 unit vectors (zero: use the face normal), or None
    uvs: np.ndarray | None         # (V, 2) float32, or None
    name: str                      # where the mesh came from, for messages
    attributes: dict[str, np.ndarray] = field(default_factory=dict)   # 'vertex_*': (V, k), 'face_*': (F, k)

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def face_count(self) -> int:
        return len(self.faces)

    def validate(self) -> MeshData:
        """Check shapes, dtypes, index range and finiteness; raise naming the first bad element."""
        def check_array(label, a, width, dtype, rows):
            if not isinstance(a, np.ndarray) or a.dtype != dtype or a.ndim != 2 or a.shape[1] != width:
                got = f"{a.dtype} array of shape {a.shape}" if isinstance(a, np.ndarray) else type(a).__name__
                raise scene_error(self.name, f"{label} must be a ({rows}, {width}) {np.dtype(dtype)} array, "
                                             f"got {got}")
            if rows == "V" and len(a) != len(self.positions):
                raise scene_error(self.name, f"{label} has {len(a)} rows but there are "
                                             f"{len(self.positions)} vertices")
            if rows == "F" and len(a) != len(self.faces):
                raise scene_error(self.name, f"{label} has {len(a)} rows but there are "
                                             f"{len(self.faces)} faces")

        check_array("positions", self.positions, 3, np.float32, "V")
        check_array("faces", self.faces, 3, np.uint32, "F")
        for label, a, width in (("normals", self.normals, 3), ("uvs", self.uvs, 2)):
            if a is not None:
                check_array(label, a, width, np.float32, "V")
        for label, a in (("position", self.positions), ("normal", self.normals), ("uv", self.uvs)):
            if a is None:
                continue
            bad = ~np.isfinite(a).all(axis=1)
            if bad.any():
                i = int(np.argmax(bad))
                raise scene_error(self.name, f"vertex {i} has a non-finite {label} {a[i].tolist()} "
                                             f"({int(bad.sum())} such vertices)")
        if self.faces.size and self.faces.max() >= len(self.positions):
            f = int(np.argmax((self.faces >= len(self.positions)).any(axis=1)))
            raise scene_error(self.name, f"face {f} refers to vertex {self.faces[f].max()}, but the "
                                         f"mesh has {len(self.positions)} vertices {self.faces[f].tolist()}")
        for key, a in self.attributes.items():
            if not key.startswith(("vertex_", "face_")):
                raise scene_error(self.name, f"invalid attribute name {key!r}: it must start with "
                                             f"'vertex_' or 'face_'")
            rows = "V" if key.startswith("vertex_") else "F"
            width = a.shape[1] if isinstance(a, np.ndarray) and a.ndim == 2 else 1
            check_array(f"attribute {key!r}", a, width, np.float32, rows)
            if not 1 <= a.shape[1] <= 4:
                raise scene_error(self.name, f"attribute {key!r} has {a.shape[1]} components, expected 1 to 4")
        if self.normals is not None:
            length = np.linalg.norm(self.normals.astype(np.float64), axis=1)
            bad = (np.abs(length - 1.0) > 1e-3) & (length != 0.0)
            if bad.any():
                i = int(np.argmax(bad))
                raise scene_error(self.name, f"vertex {i} has normal {self.normals[i].tolist()} "
                                             f"of length {length[i]:.6g}, expected a unit vector "
                                             f"(or zero, for the face normal)")
        return self


def unit_normals(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit rows as float32, mask of the rows that have no direction).

    A row that is zero or not finite becomes (0, 0, 0), which tells the shape to use the
    face normal there. Rows are divided by their largest component before the length is
    taken, so huge (float64) or tiny (subnormal) normals normalize without overflow;
    in float64, so the float32 result is the correctly rounded unit vector.
    """
    n = np.asarray(normals, dtype=np.float64)
    with np.errstate(invalid="ignore", over="ignore"):
        finite = np.isfinite(n).all(axis=1)
        largest = np.where(finite, np.abs(n).max(axis=1, initial=0.0), 0.0)
    bad = ~(largest > 0)
    scaled = n[~bad] / largest[~bad, None]
    out = np.zeros(n.shape, dtype=np.float32)
    out[~bad] = (scaled / np.sqrt(np.einsum("ij,ij->i", scaled, scaled))[:, None]).astype(np.float32)
    return out, bad


def warn_zero_normals(location: str, count: int, first: str = "") -> None:
    """The one warning a reader gives for a file's normals that unit_normals zeroed."""
    if count:
        noun = "vertex normal is" if count == 1 else "vertex normals are"
        warnings.warn(f"{location}: {count} {noun} zero or not finite{first}; the face normal "
                      f"is used there", stacklevel=3)


#: Faces per block in angle_weighted_normals: bounds its float64 temporaries (~0.5 KB a face).
_NORMAL_BLOCK = 1 << 16


def angle_weighted_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Vertex normals as Mitsuba computes them for meshes without normals.

    n_v = normalize(sum over faces f at v of angle_f(v) * n_f) (Thuermer & Wuethrich 1998),
    with n_f the unit face normal; zero-area faces contribute nothing. A vertex with no
    non-degenerate face gets (1, 0, 0), as in Mitsuba: only zero-area triangles (which rays
    never hit) use it, so the value is never shaded.

    Faces are taken in blocks; each corner's sums run over the faces in order (np.add.at), so
    n_v = (S_0 + S_1) + S_2, S_c the corner-c sum, whatever the block size.
    """
    p = positions.astype(np.float64)
    sums = np.zeros((3, 3, len(p)))                                 # corner, axis, vertex
    for start in range(0, len(faces), _NORMAL_BLOCK):
        block = faces[start:start + _NORMAL_BLOCK].astype(np.int64)
        _add_angle_weighted(sums, p, block)
    normals = (sums[0] + sums[1] + sums[2]).T
    del sums
    length = row_norms(normals)
    normals[length > 0] /= length[length > 0, None]
    normals[~(length > 0)] = (1.0, 0.0, 0.0)
    return normals.astype(np.float32)


def row_norms(a: np.ndarray) -> np.ndarray:
    """|a_i| of (n, 3) rows: sqrt((x² + y²) + z²), the sum np.linalg.norm(a, axis=1) forms,
    without numpy's reduction over an axis of 3 (several times slower)."""
    x, y, z = a[:, 0], a[:, 1], a[:, 2]
    return np.sqrt(x * x + y * y + z * z)


def row_cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a_i × b_i of (n, 3) rows, with np.cross's products and differences (the same values)
    but not its axis handling (~30 us a call, which small meshes pay once each)."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


def _add_angle_weighted(sums: np.ndarray, p: np.ndarray, faces: np.ndarray) -> None:
    """sums[c, axis, v] += angle_f(v) n_f[axis] for the faces f whose corner c is v."""
    v = p[faces]                                                    # (F, 3 corners, 3)
    n = row_cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = row_norms(n)
    valid = length > 0
    n[valid] /= length[valid, None]
    n[~valid] = 0.0
    for corner in range(3):
        d0 = v[:, (corner + 1) % 3] - v[:, corner]
        d1 = v[:, (corner + 2) % 3] - v[:, corner]
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.einsum("ij,ij->i", d0, d1) / (row_norms(d0) * row_norms(d1))
        angle = np.arccos(np.clip(np.nan_to_num(cos), -1.0, 1.0))   # only used where valid
        for axis in range(3):
            np.add.at(sums[corner, axis], faces[:, corner], n[:, axis] * angle)


def fan_triangulate(corners: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    """Triangles (c_0, c_k, c_k+1), k = 1 .. n-2, of each polygon, as (F, 3) uint32.

    `corners` holds the polygons' vertex indices back to back, `sizes` their corner
    counts (each >= 3).
    """
    sizes = np.asarray(sizes, dtype=np.int64)
    if (sizes == 3).all():
        return corners.reshape(-1, 3).astype(np.uint32)
    first = np.cumsum(sizes) - sizes                # offset of each polygon's c_0
    n_tris = sizes - 2
    poly = np.repeat(np.arange(len(sizes)), n_tris)
    k = 1 + np.arange(n_tris.sum()) - np.repeat(np.cumsum(n_tris) - n_tris, n_tris)
    c0 = first[poly]
    return np.stack([corners[c0], corners[c0 + k], corners[c0 + k + 1]], axis=1).astype(np.uint32)

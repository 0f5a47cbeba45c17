"""Blender's mesh arrays in this process's memory, read as Mitsuba 3.9.1's ``blender`` shape
reads them (src/shapes/blender.cpp), into one world-space triangle mesh per material.

Mitsuba's Blender add-on passes the addresses of Blender's arrays as integers. Their layout
depends on the Blender version (``version``, "major.minor.patch", compared as Mitsuba does):

========== ================================ ========================================
Array      Blender < 3.6                    Blender >= 3.6
========== ================================ ========================================
loop_tris  MLoopTri {uint tri[3]; uint poly} uint[3] loops of each triangle
polys      MPoly {int loopstart, totloop;   int: the polygon of each triangle
           short mat_nr; char flag, pad}
loops      MLoop {uint v, e}                int: the vertex of each loop
========== ================================ ========================================

``verts``: MVert {float co[3]; short no[3]; char flag, bweight} up to 3.0.0 (whose ``no``
are the vertex normals), MVert {float co[3]; char flag, bweight, pad[2]} from 3.1.0 to 3.4.0,
float[3] otherwise (so 3.0.x and 3.4.x patch releases read float[3], as in Mitsuba).
``normals`` float[3] per vertex (read past 3.0.0); ``uvs`` MLoopUV {float uv[2]; int flag}
per loop up to 3.4.0, float[2] after; ``vertex_*`` MLoopCol {uchar r, g, b, a} per loop;
``mat_indices`` int per polygon (from 3.4.0; else MPoly.mat_nr); ``sharp_face`` bool per
polygon (from 3.6.0; else MPoly.flag & ME_SMOOTH).

The conversion follows Mitsuba's: triangles of other materials are left out; a mesh none of
whose triangles is smooth is flat-shaded (no vertex normals), otherwise flat triangles get
their face normal (to_world applied as to a vector, as Mitsuba does) and degenerate flat
triangles are dropped; texture coordinates are (u, 1 - v); colours are sRGB-decoded;
corners are welded into vertices by Mitsuba's chained hash map (``weld``), whose key
comparisons are reproduced exactly, so vertex order and count match Mitsuba's.

Every address is checked before it is read: zero, negative or unmapped addresses (where
/proc/self/maps tells) raise SceneError naming the parameter and its value. The arrays are
copied: the mesh does not refer to Blender's memory after the load.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np

from ..color import from_srgb
from ..errors import SceneError
from .meshdata import MeshData

#: MPoly.flag bit of a smooth-shaded polygon (Blender < 3.6).
ME_SMOOTH = 1

MLOOP = np.dtype([("v", "=u4"), ("e", "=u4")])
MLOOPTRI = np.dtype([("tri", "=u4", 3), ("poly", "=u4")])
MLOOPUV = np.dtype([("uv", "=f4", 2), ("flag", "=i4")])
MLOOPCOL = np.dtype([("r", "u1"), ("g", "u1"), ("b", "u1"), ("a", "u1")])
MPOLY = np.dtype([("loopstart", "=i4"), ("totloop", "=i4"), ("mat_nr", "=i2"), ("flag", "i1"),
                  ("pad", "i1")])
MVERT_2 = np.dtype([("co", "=f4", 3), ("no", "=i2", 3), ("flag", "i1"), ("bweight", "i1")])
MVERT_3 = np.dtype([("co", "=f4", 3), ("flag", "i1"), ("bweight", "i1"), ("pad", "i1", 2)])
FLOAT3 = np.dtype(("=f4", 3))


def parse_version(text: str, where: str) -> tuple[int, int, int]:
    """Mitsuba's util::Version: three parts separated by '.' or spaces."""
    parts = text.replace(" ", ".").split(".")
    parts = [p for p in parts if p]
    if len(parts) != 3 or not all(p.isascii() and p.isdigit() for p in parts):
        raise SceneError(f"'version' must be three period-separated numbers, got '{text}'", where)
    return tuple(int(p) for p in parts)


@dataclass
class BlenderArrays:
    """The addresses and counts Mitsuba's blender shape takes (0: an optional array absent)."""
    name: str
    version: tuple[int, int, int]
    mat_nr: int                 # as a C short
    vert_count: int
    loop_tri_count: int
    loops: int
    loop_tris: int
    polys: int
    verts: int
    where: str                  # the shape, for messages
    mat_indices: int = 0
    sharp_face: int = 0
    normals: int = 0
    uvs: int | None = None      # None: no 'uvs' given (0 given is an error)
    colors: dict[str, int] = field(default_factory=dict)   # 'vertex_<name>' -> MLoopCol array

    def view(self, param: str, address: int, dtype, count: int) -> np.ndarray:
        """A copy of the ``count`` elements of ``dtype`` at ``address`` (parameter ``param``)."""
        dtype = np.dtype(dtype)
        size = count * dtype.itemsize
        if address <= 0 or address + size > 2 ** 64:
            self.fail(f"'{param}' must be the address of {count} {_describe(dtype)}, got {address}")
        if count == 0:
            return np.zeros(0, dtype)
        if not _readable(address, size):
            self.fail(f"'{param}' = {address:#x}: {size} bytes there are not readable memory")
        buffer = (ctypes.c_char * size).from_address(address)
        return np.frombuffer(buffer, dtype, count).copy()

    def fail(self, detail: str):
        raise SceneError(f"Blender mesh '{self.name}': {detail}", self.where)


def _describe(dtype: np.dtype) -> str:
    return f"{dtype.itemsize}-byte elements" if dtype.names or dtype.shape else np.dtype(dtype).name


def _readable(address: int, size: int) -> bool:
    """[address, address + size) lies in readable mappings (True where /proc/self/maps is absent)."""
    try:
        with open("/proc/self/maps") as f:
            lines = f.readlines()
    except OSError:
        return True
    start, end = address, address + size
    for line in lines:
        span, perms = line.split()[:2]
        lo, hi = (int(x, 16) for x in span.split("-"))
        if lo <= start < hi and perms[0] == "r":
            start = hi
            if start >= end:
                return True
    return False


@dataclass
class Corners:
    """The triangle corners Mitsuba's loop visits, in order, with the vertex key of each."""
    loop: np.ndarray        # (C,) loop index
    vertex: np.ndarray      # (C,) Blender vertex index
    smooth: np.ndarray      # (C,) bool: keyed by its normal, else by its polygon
    normal: np.ndarray      # (C, 3) float32 world normal (0 in a flat-shaded mesh)
    poly: np.ndarray        # (C,) polygon of a flat corner, 0 for a smooth one
    uv: np.ndarray          # (C, 2) float32 (u, 1 - v), 0 without uvs


def _triangles(a: BlenderArrays):
    """Per triangle: its 3 loops (T, 3), its polygon (T,), and the polygon array of < 3.6."""
    t = a.loop_tri_count
    if a.version >= (3, 6, 0):
        tri_loops = a.view("loop_tris", a.loop_tris, np.dtype(("=u4", 3)), t).astype(np.int64)
        faces = a.view("polys", a.polys, "=i4", t).astype(np.int64)
        if t and faces.min() < 0:
            a.fail(f"'polys' gives triangle {int(np.argmin(faces))} the polygon {int(faces.min())}")
        return tri_loops, faces, None
    mloop_tris = a.view("loop_tris", a.loop_tris, MLOOPTRI, t)
    faces = mloop_tris["poly"].astype(np.int64)
    mpolys = a.view("polys", a.polys, MPOLY, int(faces.max()) + 1 if t else 0)
    return mloop_tris["tri"].astype(np.int64), faces, mpolys


def _smooth_and_material(a: BlenderArrays, faces, mpolys):
    """Per triangle: whether its polygon is smooth-shaded, and whether it has material mat_nr."""
    n_polys = int(faces.max()) + 1 if len(faces) else 0
    if a.version >= (3, 6, 0):
        smooth = np.ones(len(faces), bool)            # no 'sharp_face': all smooth
        if a.sharp_face:
            smooth = a.view("sharp_face", a.sharp_face, "u1", n_polys)[faces] == 0
    else:
        smooth = (mpolys["flag"][faces] & ME_SMOOTH) != 0
    if a.version >= (3, 4, 0):
        keep = np.ones(len(faces), bool)
        if a.mat_indices:
            keep = a.view("mat_indices", a.mat_indices, "=i4", n_polys)[faces] == a.mat_nr
    else:
        keep = mpolys["mat_nr"][faces] == a.mat_nr
    return smooth, keep


def _vertex_data(a: BlenderArrays, loop_vertex):
    """Object-space positions (V, 3) and, up to Blender 3.0.0, the MVert normals (V, 3)."""
    bad = np.flatnonzero((loop_vertex < 0) | (loop_vertex >= a.vert_count))
    if bad.size:
        a.fail(f"reference to invalid vertex {int(loop_vertex.flat[bad[0]])} "
               f"(vert_count = {a.vert_count})")
    if a.version <= (3, 0, 0):
        mverts = a.view("verts", a.verts, MVERT_2, a.vert_count)
        return mverts["co"], mverts["no"].astype(np.float32)
    if (3, 1, 0) <= a.version <= (3, 4, 0):
        return a.view("verts", a.verts, MVERT_3, a.vert_count)["co"], None
    return a.view("verts", a.verts, FLOAT3, a.vert_count), None


def _unit(v: np.ndarray) -> np.ndarray:
    return (v / np.linalg.norm(v, axis=-1, keepdims=True)).astype(np.float32)


def _corners(a: BlenderArrays, to_world, tri_loops, faces, smooth, face_normals: bool):
    """The corners of these triangles (Corners), the object-space positions, and the per-loop
    arrays' length."""
    n_loops = int(tri_loops.max()) + 1 if tri_loops.size else 0
    if a.version >= (3, 6, 0):
        loops = a.view("loops", a.loops, "=i4", n_loops).astype(np.int64)
    else:
        loops = a.view("loops", a.loops, MLOOP, n_loops)["v"].astype(np.int64)
    tri_vertex = loops[tri_loops]
    co, mvert_normals = _vertex_data(a, tri_vertex)

    flat_normal = np.zeros((len(faces), 3), np.float32)
    flat = ~smooth & (not face_normals)
    if flat.any():
        p = co[tri_vertex[flat]]                                     # float32, as Mitsuba
        n = to_world.apply_vector(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))
        degenerate = np.all(n == 0, axis=1)
        n[degenerate] = 1.0                                          # dropped below
        flat_normal[flat] = _unit(n)
        drop = np.zeros(len(faces), bool)
        drop[np.flatnonzero(flat)[degenerate]] = True                # Mitsuba skips them
        tri_loops, tri_vertex, faces = tri_loops[~drop], tri_vertex[~drop], faces[~drop]
        smooth, flat_normal = smooth[~drop], flat_normal[~drop]

    corner_smooth = np.repeat(smooth & (not face_normals), 3)
    normal = np.repeat(flat_normal, 3, axis=0)
    vertex = tri_vertex.reshape(-1)
    if corner_smooth.any():
        normal[corner_smooth] = _smooth_normals(a, to_world, vertex[corner_smooth], mvert_normals)
    loop = tri_loops.reshape(-1)
    uv = np.zeros((len(loop), 2), np.float32)
    if a.uvs is not None:
        if a.version <= (3, 4, 0):
            raw = a.view("uvs", a.uvs, MLOOPUV, n_loops)["uv"]
        else:
            raw = a.view("uvs", a.uvs, np.dtype(("=f4", 2)), n_loops)
        uv = np.column_stack([raw[loop, 0], np.float32(1) - raw[loop, 1]]).astype(np.float32)
    poly = np.where(corner_smooth, 0, np.repeat(faces, 3))
    return Corners(loop, vertex, corner_smooth, normal, poly, uv), co, n_loops


def _smooth_normals(a: BlenderArrays, to_world, vertex, mvert_normals):
    """Unit world normals of the smooth corners at these vertices."""
    if mvert_normals is not None:
        n = mvert_normals[vertex]
    else:
        if not a.normals:
            a.fail("smooth-shaded faces need 'normals', the vertex normal array, got 0")
        n = a.view("normals", a.normals, FLOAT3, a.vert_count)[vertex]
    n = to_world.apply_normal(n.astype(np.float64))
    zero = np.flatnonzero(np.all(n == 0, axis=1))
    if zero.size:
        a.fail(f"invalid normals! (vertex {int(vertex[zero[0]])} has a zero normal)")
    return _unit(n)


def read_blender_mesh(a: BlenderArrays, to_world) -> MeshData:
    """The world-space mesh of material mat_nr: without normals where no triangle of the
    whole Blender mesh is smooth (Mitsuba's face_normals)."""
    tri_loops, faces, mpolys = _triangles(a)
    smooth, keep = _smooth_and_material(a, faces, mpolys)
    # Mitsuba's m_face_normals: no triangle of any material is smooth ('sharp_face' absent
    # from 3.6 on: none is flat)
    face_normals = not smooth.any() and not (a.version >= (3, 6, 0) and not a.sharp_face)
    corners, co, n_loops = _corners(a, to_world, tri_loops[keep], faces[keep], smooth[keep],
                                    face_normals)
    creator, corner_vertex = weld(corners)
    if not len(creator):                     # Mitsuba returns before storing any buffer
        empty = np.zeros((0, 3), np.float32)
        return MeshData(empty, np.zeros((0, 3), np.uint32), None, None, a.name)
    positions = to_world.apply_point(co[corners.vertex[creator]].astype(np.float64)).astype(np.float32)
    normals = None if face_normals else corners.normal[creator]
    uvs = corners.uv[creator] if a.uvs is not None else None
    attributes = {}
    for name, address in a.colors.items():
        rgb = a.view(name, address, MLOOPCOL, n_loops)[corners.loop[creator]]
        srgb = np.column_stack([rgb["r"], rgb["g"], rgb["b"]]) / 255.0
        attributes[name] = from_srgb(srgb).astype(np.float32)
    faces = corner_vertex.reshape(-1, 3).astype(np.uint32)
    return MeshData(positions, faces, normals, uvs, a.name, attributes)


def weld(c: Corners) -> tuple[np.ndarray, np.ndarray]:
    """Corners welded into vertices as Mitsuba's per-vertex chained hash map does: returns the
    corners that create a vertex (in order: vertex i is creator[i]) and each corner's vertex.

    Mitsuba's key comparisons are not each other's negation and a miss drops the rest of
    the chain, but at a vertex where every two distinct keys differ in what '!=' tests, the
    map is a plain set and each corner takes the first corner of its key (``_set_like``).
    The corners of the other vertices are replayed entry by entry (``_replay``)."""
    n = len(c.vertex)
    _, group = np.unique(c.vertex, return_inverse=True)
    group = group.reshape(-1)
    # Float equality as bit equality: -0 read as +0; NaN and inf corners are replayed.
    u, v = ((c.uv[:, k] + np.float32(0)).view(np.int32).astype(np.int64) for k in range(2))
    key = (c.poly.astype(np.int64), u, v)
    order = np.lexsort((np.arange(n), *key[::-1], group))        # by group, key, corner
    ranked = np.column_stack([group, *key])[order]
    run_start = np.r_[True, np.any(ranked[1:] != ranked[:-1], axis=1)] if n else np.zeros(0, bool)
    first = order[np.flatnonzero(run_start)][np.cumsum(run_start) - 1]
    maker = np.empty(n, np.int64)
    maker[order] = first                                         # first corner of its key
    replayed = ~_set_like(c, group, u, v)[group]
    if replayed.any():
        corners = np.flatnonzero(replayed)
        maker[corners] = _replay(c, corners, group[corners])
    creator = np.flatnonzero(maker == np.arange(n))
    vertex_id = np.full(n, -1, np.int64)
    vertex_id[creator] = np.arange(len(creator))
    return creator, vertex_id[maker]


def _distinct(group, n_groups, *columns) -> np.ndarray:
    """Per group, the number of distinct rows of ``columns``."""
    rows = np.column_stack([group, *columns])
    rows = rows[np.lexsort(rows.T[::-1])]
    new = np.r_[True, np.any(rows[1:] != rows[:-1], axis=1)] if len(rows) else np.zeros(0, bool)
    return np.bincount(rows[new, 0], minlength=n_groups)


def _set_like(c: Corners, group, u, v) -> np.ndarray:
    """Per vertex: Mitsuba's map behaves as a set of (polygon, uv) keys. True where no key
    has NaN or inf, and either every corner is flat and a polygon has one uv there (flat
    keys then differ in their polygon), or every corner is smooth (one normal) and two
    distinct uvs differ in both components ('!=' needs both)."""
    n_groups = int(group.max()) + 1 if len(group) else 0
    count = np.bincount(group, minlength=n_groups)
    finite = np.isfinite(c.normal).all(axis=1) & np.isfinite(c.uv).all(axis=1)
    clean = np.bincount(group, finite, n_groups) == count
    smooth = np.bincount(group, c.smooth, n_groups)
    poly = c.poly.astype(np.int64)
    uvs = _distinct(group, n_groups, u, v)
    flat_ok = (smooth == 0) & (_distinct(group, n_groups, poly) == _distinct(group, n_groups, poly, u, v))
    smooth_ok = ((smooth == count) & (_distinct(group, n_groups, u) == uvs)
                 & (_distinct(group, n_groups, v) == uvs))
    return clean & (flat_ok | smooth_ok)


def _replay(c: Corners, corners: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """Mitsuba's lookup for these corners (ascending within each group): walk the chain
    while the key ``!=`` the entry (all normal components differ, or the polygons do; or
    both uv components differ) and there is a next; reuse the entry it stops at if that
    entry's key ``==`` (normal or polygon, and uv, all equal); else append after it,
    dropping the rest of the chain. Returns each corner's creating corner."""
    smooth = c.smooth[corners].tolist()                  # indexed by position in ``corners``
    normal = c.normal[corners].astype(np.float64).tolist()
    poly = c.poly[corners].tolist()
    uv = c.uv[corners].astype(np.float64).tolist()
    chains: dict[int, list[int]] = {}
    made = []
    for q, g in enumerate(groups.tolist()):
        chain = chains.setdefault(g, [])
        (qn0, qn1, qn2), (qu, qv), qp, qs = normal[q], uv[q], poly[q], smooth[q]
        k = 0
        while k + 1 < len(chain):
            e = chain[k]
            (en0, en1, en2), (eu, ev) = normal[e], uv[e]
            key_differs = (qn0 != en0 and qn1 != en1 and qn2 != en2) if qs else qp != poly[e]
            if not (key_differs or (qu != eu and qv != ev)):
                break
            k += 1
        if chain:
            e = chain[k]
            en, (eu, ev) = normal[e], uv[e]
            key_same = (en[0] == qn0 and en[1] == qn1 and en[2] == qn2) if smooth[e] else poly[e] == qp
            if key_same and eu == qu and ev == qv:
                made.append(e)
                continue
            del chain[k + 1:]
        chain.append(q)
        made.append(q)
    return corners[np.asarray(made, np.int64)]

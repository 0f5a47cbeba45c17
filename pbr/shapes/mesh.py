"""Triangle meshes: the base of the obj, ply, serialized, rectangle and cube plugins, and the
triangles of all of a scene's meshes as one ShapeGroup.

Meshes hold world-space positions and normals; their MeshData attributes (``vertex_*``/
``face_*``) are not transformed by to_world, as in Mitsuba (``attributes.py`` packs the
ones a scene's textures read).

Parameters every mesh plugin reads:

============ ========= ======== ==================================================
Parameter    Type      Default  Meaning
============ ========= ======== ==================================================
to_world     transform identity object-to-world transform
face_normals boolean   false    ignore vertex normals: flat shading
flip_normals boolean   false    normals point the other way
============ ========= ======== ==================================================
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import kinds, warp
from ..distribution import DiscreteDistribution
from ..emitters.light_bounds import LightBounds
from ..frame import coordinate_system
from ..io import angle_weighted_normals
from ..io.meshdata import row_cross, row_norms
from .base import PositionSample, Shape, ShapeGroup, SurfaceHit, Tessellation, native_array, readable_in_place

#: Triangles per block of the host computations over a mesh's faces (areas): bounds their
#: temporaries (about 200 bytes a triangle) whatever the mesh's size.
FACE_BLOCK = 1 << 16

#: Most triangles whose unit normals a MeshGroup keeps in a table (12 bytes a triangle, 768 KiB
#: here) for hits to gather; a larger group's hits compute them (the same 27 operations on the
#: same operands: the same values), so that its one copy of the mesh stays the only one.
FACE_NORMAL_TABLE_MAX = 1 << 16


def ray_triangle(o, d, v0, e1, e2):
    """Moeller-Trumbore test against triangle (v0, v0 + e1, v0 + e2), both sides.

    Returns (hit, t, u, v) with p = (1 - u - v) v0 + u v1 + v v2. Degenerate triangles
    (det = 0) never hit; their NaN u, v, t compare false.
    """
    p = dr.cross(d, e2)
    det = dr.dot(e1, p)
    inv_det = 1.0 / det
    s = o - v0
    u = dr.dot(s, p) * inv_det
    q = dr.cross(s, e1)
    v = dr.dot(d, q) * inv_det
    t = dr.dot(e2, q) * inv_det
    hit = (det != 0) & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return hit, t, u, v


def unit(v):
    """normalize(v), scaled by its largest component first: a vector whose squared norm is
    below float32's normal range (a sliver's e1 × e2, normals that nearly cancel) would
    otherwise normalize to inf or NaN. Zero stays zero."""
    big = dr.maximum(dr.maximum(dr.abs(v.x), dr.abs(v.y)), dr.abs(v.z))
    return dr.normalize(v * dr.rcp(dr.select(big > 0, big, 1.0)))


def face_normal(e1, e2):
    """The unit normal e1 × e2 / |e1 × e2| of a triangle with edges e1, e2."""
    return unit(dr.cross(e1, e2))


def face_normals(positions, faces, count: int):
    """jt.Array3f of face_normal(e1, e2) of each of ``count`` triangles (``faces``: their vertex
    indices into ``positions``, three a triangle), evaluated now by the operations a kernel
    would run on the same operands, so that kernels gather the same float32 values."""
    if not count:
        return dr.zeros(jt.Array3f, 1)
    f = dr.arange(jt.UInt32, count)
    p0, p1, p2 = (dr.gather(jt.Array3f, positions, dr.gather(jt.UInt32, faces, f * 3 + k))
                  for k in range(3))
    n = face_normal(p1 - p0, p2 - p0)
    dr.eval(n)
    return n


def _interpolate(values, i0, i1, i2, b0, b1, b2, active, T=None):
    """b0 values[i0] + b1 values[i1] + b2 values[i2] of a per-vertex jt array (or atlas part);
    T: the type of one value, where values is a flat array of them (default: values' type)."""
    T = T or type(kinds.atlas_offset(values)[0])
    return (kinds.gather(T, values, i0, active) * b0 + kinds.gather(T, values, i1, active) * b1
            + kinds.gather(T, values, i2, active) * b2)


def _native(a, dtype, width: int) -> np.ndarray:
    """a as an (n, width) array of dtype that Embree reads in place (base.readable_in_place):
    a itself where it is one, else a copy."""
    a = np.asarray(a)
    if a.dtype == dtype and a.ndim == 2 and a.shape[1] == width and readable_in_place(a):
        return a
    out = native_array((a.size // width, width), dtype)
    out[...] = a.reshape(-1, width)
    return out


def _share(mesh, name: str, view: np.ndarray) -> None:
    """mesh.name := view (the same values in the group's buffer), so that only the group's copy
    stays; where the mesh's array has another dtype it keeps its own."""
    if getattr(mesh, name).dtype == view.dtype:
        setattr(mesh, name, view)


def _zeroed(shape) -> np.ndarray:
    """float32 zeros in a buffer that jt.aligned (Dr.Jit's mapping) takes as it is."""
    out = native_array(shape, np.float32)
    out.fill(0)
    return out


def _triangle_areas(positions, faces) -> np.ndarray:
    """float64 |e1 × e2| / 2 of each face, in blocks of FACE_BLOCK faces."""
    if len(faces) <= FACE_BLOCK:            # one block: one gather of the corners
        v = positions[faces].astype(np.float64)
        return 0.5 * row_norms(row_cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]))
    areas = np.empty(len(faces))
    for start in range(0, len(faces), FACE_BLOCK):
        p0, p1, p2 = (positions[faces[start:start + FACE_BLOCK, k]].astype(np.float64) for k in range(3))
        areas[start:start + FACE_BLOCK] = 0.5 * row_norms(row_cross(p1 - p0, p2 - p0))
    return areas


def _per_shape_flag(flags, n_shapes: int):
    """A per-shape flag table (jt.Bool), or True where every shape has the flag (None: all)."""
    if flags is None or np.all(flags):
        return True
    return jt.bools(flags)


def _shape_flag(table, shape, active):
    """The flag of each lane's shape from a _per_shape_flag table."""
    return table if table is True else dr.gather(jt.Bool, table, shape, active)


class MeshGroup(ShapeGroup):
    """The triangles of all meshes, concatenated; rows: (v0, 0), (e1 = v1 - v0, 0), (e2 = v2 - v0, 0).

    Faces hold global vertex indices; triangle f of the group is face f - tri_offset[shape]
    of its mesh. Each triangle's unit normal is computed once, at construction (face_normals):
    a hit gathers it instead of 27 operations; not in groups of more than
    FACE_NORMAL_TABLE_MAX triangles, whose hits compute it.

    One copy of the vertices and faces: ``positions`` (V, 3) float32 and ``faces`` (F, 3)
    uint32 lie in buffers that Embree reads in place (base.native_array); the kernels' arrays
    map the same memory (Dr.Jit maps a contiguous numpy array rather than copying it) and
    gather vertex i's position as the Array3f at 3i; ``of`` points each mesh's own arrays at
    its part of the group's (a mesh keeps its own faces only where its vertices do not come
    first: the group's indices are offset). Normals and uvs likewise.
    """
    name = "triangles"
    n_rows = 3
    closed_form = True

    def __init__(self, positions, faces, normals=None, uvs=None, tri_shape=None,
                 shape_has_n=None, shape_has_uv=None, tri_offset=None):
        """positions (V, 3), faces (F, 3) global vertex indices, normals/uvs (V, 3)/(V, 2) or
        None, tri_shape (F,) scene shape index per triangle; per scene shape: shape_has_n/uv,
        whether its mesh has normals/uvs, and tri_offset, its first triangle."""
        self.positions = _native(positions, np.float32, 3)
        faces = np.asarray(faces).reshape(-1, 3)
        self.size = len(faces)
        if self.size and (faces.min() < 0 or faces.max() >= len(self.positions)):
            raise ValueError(f"Accel: face index out of range for {len(self.positions)} vertices")
        self.faces = _native(faces, np.uint32, 3)
        self.tri_offset = np.zeros(1, np.int64) if tri_offset is None else np.asarray(tri_offset)
        self._vtx_p = jt.Float(self.positions.reshape(-1))     # maps the buffer: no copy
        self._tri_v = jt.UInt32(self.faces.reshape(-1))
        self._tri_shape = jt.uints(np.zeros(self.size) if tri_shape is None else tri_shape)
        self._tri_offset = jt.uints(self.tri_offset)
        self._tri_n = face_normals(self._vtx_p, self._tri_v, self.size) \
            if self.size <= FACE_NORMAL_TABLE_MAX else None
        self.has_normals, self.has_uvs = normals is not None, uvs is not None
        n_shapes = len(self.tri_offset)
        if self.has_normals:
            self._vtx_n = jt.floats(normals)                   # flat (V, 3): mapped as well
            self._shape_has_n = _per_shape_flag(shape_has_n, n_shapes)
        if self.has_uvs:
            self._vtx_uv = jt.floats(uvs)
            self._shape_has_uv = _per_shape_flag(shape_has_uv, n_shapes)

    @staticmethod
    def from_triangles(triangles):
        """A group of unconnected triangles (F, 3, 3), e.g. for tests and benchmarks."""
        tris = np.asarray(triangles)
        if tris.ndim != 3 or tris.shape[1:] != (3, 3):
            raise ValueError(f"Accel: triangles must have shape (F, 3, 3), got {tris.shape}")
        bad = np.flatnonzero(~np.isfinite(tris).all(axis=(1, 2)))
        if bad.size:
            raise ValueError(f"Accel: triangle {bad[0]} has a non-finite vertex: {tris[bad[0]].tolist()}")
        return MeshGroup(tris.reshape(-1, 3), np.arange(3 * len(tris)).reshape(-1, 3))

    @staticmethod
    def of(meshes):
        """The group of a scene's meshes (each with ``index``, its position in scene.shapes);
        sets each mesh's ``vertex_offset`` and ``triangle_offset`` in the group."""
        n_shapes = max(m.index for m in meshes) + 1
        tri_offset = np.zeros(n_shapes, np.int64)
        has_n, has_uv = np.zeros(n_shapes, bool), np.zeros(n_shapes, bool)
        n_v = sum(len(m.positions) for m in meshes)
        n_f = sum(len(m.faces) for m in meshes)
        pos, faces = native_array((n_v, 3), np.float32), native_array((n_f, 3), np.uint32)
        # aligned as jt.aligned wants them, so that the kernels' arrays map these, not copies
        tri_shape = native_array((n_f,), np.uint32)
        any_n = any(m.normals is not None for m in meshes)
        any_uv = any(m.uvs is not None for m in meshes)
        nrm = _zeroed((n_v, 3)) if any_n else None
        uvs = _zeroed((n_v, 2)) if any_uv else None
        v_off = t_off = 0
        for m in meshes:
            vs, fs = slice(v_off, v_off + len(m.positions)), slice(t_off, t_off + len(m.faces))
            pos[vs] = m.positions
            faces[fs] = m.faces
            faces[fs] += np.uint32(v_off)
            tri_shape[fs] = m.index
            _share(m, "positions", pos[vs])
            if v_off == 0:
                _share(m, "faces", faces[fs])
            if m.normals is not None:
                nrm[vs] = m.normals
                _share(m, "normals", nrm[vs])
            if m.uvs is not None:
                uvs[vs] = m.uvs
                _share(m, "uvs", uvs[vs])
            tri_offset[m.index] = t_off
            has_n[m.index], has_uv[m.index] = m.normals is not None, m.uvs is not None
            m.vertex_offset, m.triangle_offset = v_off, t_off
            v_off, t_off = vs.stop, fs.stop
        return MeshGroup(pos, faces, nrm, uvs, tri_shape, has_n, has_uv, tri_offset)

    def _vertices(self):
        return self.positions[self.faces]                    # (F, 3, 3)

    def hittable(self):
        # Zero-area triangles (e1 x e2 = 0, in float64) are left out: they can never be hit.
        v = self._vertices().astype(np.float32)
        e1, e2 = (v[:, 1] - v[:, 0]).astype(np.float64), (v[:, 2] - v[:, 0]).astype(np.float64)
        return np.flatnonzero(np.any(np.cross(e1, e2) != 0, axis=1))

    def bounds(self):
        v = self._vertices()
        # corner by corner: numpy's min over a length-3 axis is ~6x slower
        return (np.minimum(np.minimum(v[:, 0], v[:, 1]), v[:, 2]),
                np.maximum(np.maximum(v[:, 0], v[:, 1]), v[:, 2]))

    def bbox(self):
        # min/max over the vertices that faces use: those of bounds(), without (F, 3, 3) temporaries
        used = np.zeros(len(self.positions), bool)
        used[self.faces.reshape(-1)] = True
        p = self.positions[used]
        return p.min(axis=0), p.max(axis=0)

    def rows(self):
        v = self._vertices()
        data = np.zeros((self.size, 3, 4), np.float32)
        data[:, 0, :3], data[:, 1, :3], data[:, 2, :3] = v[:, 0], v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
        return data

    @staticmethod
    def ray_test(rows, o, d):
        v0, e1, e2 = (jt.Array3f(r.x, r.y, r.z) for r in rows)
        return ray_triangle(o, d, v0, e1, e2)

    def triangles(self):
        return self.positions, self.faces

    def interaction(self, ray, p, prim, u, v, active) -> SurfaceHit:
        """As Mitsuba's mesh: p from barycentrics, n = e1 × e2, the interpolated shading
        normal (the face normal where that is zero), uv from vertex uvs or else the
        barycentrics, and ∂p/∂u, ∂p/∂v from [e1 e2] = [∂p/∂u ∂p/∂v]·[Δuv1 Δuv2]."""
        f = prim
        i0, i1, i2 = (dr.gather(jt.UInt32, self._tri_v, f * 3 + k, active) for k in range(3))
        p0, p1, p2 = (dr.gather(jt.Array3f, self._vtx_p, i, active) for i in (i0, i1, i2))
        b1, b2 = u, v
        b0 = 1.0 - b1 - b2
        e1, e2 = p1 - p0, p2 - p0
        shape = dr.gather(jt.UInt32, self._tri_shape, f, active)
        p = dr.fma(p0, b0, dr.fma(p1, b1, p2 * b2))
        n = face_normal(e1, e2) if self._tri_n is None else dr.gather(jt.Array3f, self._tri_n, f, active)
        sh_n = jt.Array3f(n)
        if self.has_normals:
            has_n = active & _shape_flag(self._shape_has_n, shape, active)
            n_interp = _interpolate(self._vtx_n, i0, i1, i2, b0, b1, b2, has_n, jt.Array3f)
            has_n &= dr.squared_norm(n_interp) > 0
            sh_n = dr.select(has_n, unit(n_interp), n)
        uv = jt.Array2f(b1, b2)
        dp_du, dp_dv = jt.Array3f(e1), jt.Array3f(e2)         # barycentric parameterisation
        if self.has_uvs:
            has_uv = active & _shape_flag(self._shape_has_uv, shape, active)
            t0, t1, t2 = (dr.gather(jt.Array2f, self._vtx_uv, i, has_uv) for i in (i0, i1, i2))
            uv = dr.select(has_uv, dr.fma(t0, b0, dr.fma(t1, b1, t2 * b2)), uv)
            # a degenerate uv map gets a frame of n (Mitsuba)
            d1, d2 = t1 - t0, t2 - t0
            det = d1.x * d2.y - d1.y * d2.x
            ok = has_uv & (det != 0)
            inv_det = 1.0 / dr.select(ok, det, 1.0)
            s_n, t_n = coordinate_system(n)
            dp_du = dr.select(ok, (e1 * d2.y - e2 * d1.y) * inv_det, dr.select(has_uv, s_n, dp_du))
            dp_dv = dr.select(ok, (e2 * d1.x - e1 * d2.x) * inv_det, dr.select(has_uv, t_n, dp_dv))
        local = f - dr.gather(jt.UInt32, self._tri_offset, shape, active)     # within the mesh
        return SurfaceHit(p, n, sh_n, uv, dp_du, dp_dv, shape, local, jt.Array2f(b1, b2))



class Mesh(Shape):
    """World-space triangle mesh. Subclasses provide the MeshData; the scene intersects the triangles."""
    kind = "mesh"
    group = MeshGroup
    # Area sampling reads the device arrays and 1/A: meshes of one kind (area lights) keep
    # theirs in atlases; the host arrays take no part.
    kind_params = ("inv_area", "_jt_pos", "_jt_faces", "_jt_n", "_jt_uv", "_jt_tri_area")
    kind_ignore = Shape.kind_ignore + ("positions", "faces", "normals", "uvs", "attributes",
                                       "_tri_area", "area")

    def _init_mesh(self, props, data, allow_face_normals=True):
        self._read_common(props)
        to_world = props.get_transform("to_world")
        face_normals = props.get_bool("face_normals", False) if allow_face_normals else False
        pos = np.asarray(data.positions, dtype=np.float64)
        faces = np.asarray(data.faces, dtype=np.uint32).reshape(-1, 3)
        if faces.size and faces.max() >= len(pos):
            props.error(f"face index {int(faces.max())} out of range for {len(pos)} vertices")
        if not np.all(np.isfinite(pos)):
            props.error("mesh has non-finite vertex positions")
        self.positions = to_world.apply_point(pos).astype(np.float32) if len(pos) else pos.astype(np.float32)
        self.faces = faces
        normals = None
        if not face_normals:
            if data.normals is not None:
                normals = to_world.apply_normal(np.asarray(data.normals, np.float64))
                length = row_norms(normals)[:, None]         # np.linalg.norm's sum, in its order
                normals = (normals / np.where(length > 0, length, 1.0)).astype(np.float32)
            elif len(faces):
                normals = angle_weighted_normals(self.positions, faces)   # as Mitsuba does
        self.normals = normals
        self.uvs = None if data.uvs is None else np.asarray(data.uvs, dtype=np.float32)
        self.attributes = dict(getattr(data, "attributes", {}))   # name -> (V or F, k) float32
        self.name = getattr(data, "name", props.location)
        self._build_sampling()

    def _build_sampling(self):
        """The area A and 1/A. A mesh that a light or a sensor samples gets them now, and keeps
        its triangles' areas; any other at first use (__getattr__): nothing may ever ask, and a
        scene of a thousand such meshes would sum a thousand meshes' areas at load."""
        f = self.faces
        self._tri_area = None
        self.__dict__.pop("area", None)          # vertices moved (pbr.traverse): A is stale
        self.__dict__.pop("inv_area", None)
        if len(f) == 0:
            self.area = self.inv_area = 0.0
            return
        self._area_distr = None
        # kept where a light or a sensor will sample the mesh; else computed again if asked for
        if self.emitter is not None or self.sensor is not None:
            self._tri_area = _triangle_areas(self.positions, f)
            self._set_area(self._tri_area)

    def _set_area(self, tri_area: np.ndarray) -> None:
        self.area = float(tri_area.sum())
        self.inv_area = 1.0 / self.area if self.area > 0 else 0.0

    def __getattr__(self, name: str):
        """area and inv_area of a mesh that _build_sampling left them to (only attributes not
        found otherwise come here)."""
        d = self.__dict__
        if name in ("area", "inv_area") and "faces" in d and "positions" in d:
            self._set_area(self._areas() if d.get("_tri_area") is not None
                           else _triangle_areas(d["positions"], d["faces"]))
            return d[name]
        raise AttributeError(f"'{type(self).__name__}' object has no attribute '{name}'")

    def _areas(self) -> np.ndarray:
        """float64 area of each triangle."""
        if self._tri_area is None:
            self._tri_area = _triangle_areas(self.positions, self.faces)
        return self._tri_area

    def _host_arrays(self):
        """The area-sampling parameters as kinds.HostArrays (a kind of several meshes puts
        them in its atlases); built on first use."""
        if getattr(self, "_jt_pos", None) is None:
            self._jt_pos = kinds.HostArray(jt.vec3, jt.Array3f, self.positions)
            self._jt_faces = kinds.HostArray(jt.uints, jt.UInt32, self.faces)
            self._jt_n = self._jt_uv = None
            if self.normals is not None:
                self._jt_n = kinds.HostArray(jt.vec3, jt.Array3f, self.normals)
            if self.uvs is not None:
                self._jt_uv = kinds.HostArray(jt.vec2, jt.Array2f, self.uvs)
            self._area_distr = DiscreteDistribution(self._areas(), f"triangle areas of {self.name}",
                                                    device=False)
            self._jt_tri_area = kinds.HostArray(jt.floats, jt.Float, self._areas())

    def _device_arrays(self):
        """The area-sampling parameters as Dr.Jit arrays, where this mesh samples itself (in a
        kind's proxy they are already atlas views)."""
        self._host_arrays()
        kinds.realize(self)

    def prepare_kind(self) -> None:
        if len(self.faces):
            if "inv_area" not in self.__dict__:   # a kind parameter: in the instance, as when eager
                self._set_area(self._areas())
            self._host_arrays()

    def tessellation(self) -> Tessellation:
        """The mesh itself."""
        f = np.asarray(self.faces, np.int64).reshape(-1, 3)
        return Tessellation(np.asarray(self.positions, np.float64), self.normals, self.uvs, f,
                            np.arange(len(f)))

    def surface_area(self) -> float:
        return self.area

    def pdf_position(self, active=True):
        return jt.Float(self.inv_area)

    def bbox(self):
        return self.positions.min(0).astype(np.float64), self.positions.max(0).astype(np.float64)

    def sample_position(self, sample, active=True) -> PositionSample:
        """Triangle by area (reusing sample.y), then uniform on the triangle: p_A = 1/A."""
        self._device_arrays()
        face, sy, _ = self._area_distr.sample_reuse(sample.y, active)
        ps = self.sample_position_prim(face, jt.Array2f(sample.x, sy), active)
        ps.pdf = jt.Float(self.inv_area) + dr.zeros(jt.Float, dr.width(ps.p))
        return ps

    # -- one triangle as a light of its own (pbr.emitters.light_sampler) --
    per_primitive = True

    def emission_bounds(self):
        """Per triangle: its box, phi = its area, and the cone of the normals its points emit
        about (the face normal, or the cone bounding its three vertex normals, which holds
        their interpolations), θ_e = π/2."""
        p = self.positions.astype(np.float64)[self.faces]                   # F × 3 vertices × 3
        sign = -1.0 if self.flip_normals else 1.0
        if self.normals is None:
            n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            w, cos_o = sign * n, 1.0
        else:
            vn = sign * self.normals.astype(np.float64)[self.faces]
            axis = vn.sum(1)
            length = np.linalg.norm(axis, axis=1, keepdims=True)
            w = np.where(length > 1e-9, axis / np.maximum(length, 1e-30), np.array([0.0, 0.0, 1.0]))
            cos_k = np.einsum("fkc,fc->fk", vn, w) / np.maximum(np.linalg.norm(vn, axis=2), 1e-30)
            cos_o = np.where(length[:, 0] > 1e-9, np.clip(cos_k.min(1), -1.0, 1.0), -1.0)
            cos_o = np.where(cos_o < 1.0, np.cos(np.arccos(cos_o) + 1e-6), 1.0)  # round-off margin
        return LightBounds.of(p.min(1), p.max(1), w, self._areas(), cos_o, 0.0)

    def sample_position_prim(self, face, sample, active=True) -> PositionSample:
        """Uniform on triangle ``face``: p_A = 1/A_face."""
        self._device_arrays()
        i0 = kinds.gather(jt.UInt32, self._jt_faces, face * 3 + 0, active)
        i1 = kinds.gather(jt.UInt32, self._jt_faces, face * 3 + 1, active)
        i2 = kinds.gather(jt.UInt32, self._jt_faces, face * 3 + 2, active)
        p0 = kinds.gather(jt.Array3f, self._jt_pos, i0, active)
        p1 = kinds.gather(jt.Array3f, self._jt_pos, i1, active)
        p2 = kinds.gather(jt.Array3f, self._jt_pos, i2, active)
        b = warp.square_to_uniform_triangle(sample)
        e0, e1 = p1 - p0, p2 - p0
        p = dr.fma(e0, b.x, dr.fma(e1, b.y, p0))
        b0 = 1.0 - b.x - b.y
        if self._jt_uv is not None:
            uv = (kinds.gather(jt.Array2f, self._jt_uv, i0, active) * b0
                  + kinds.gather(jt.Array2f, self._jt_uv, i1, active) * b.x
                  + kinds.gather(jt.Array2f, self._jt_uv, i2, active) * b.y)
        else:
            uv = jt.Array2f(b)
        n = face_normal(e0, e1)
        if self._jt_n is not None:
            n_interp = _interpolate(self._jt_n, i0, i1, i2, b0, b.x, b.y, active)
            n = dr.select(dr.squared_norm(n_interp) > 0, unit(n_interp), n)   # zero normals: the face's
        if self.flip_normals:
            n = -n
        return PositionSample(p, n, uv, dr.rcp(kinds.gather(jt.Float, self._jt_tri_area, face, active)))

    def sample_direction_prim(self, it, sample, prim, active=True):
        return self.direction_to(it, self.sample_position_prim(prim, sample, active))

    def pdf_direction_prim(self, it, ds, prim, active=True):
        self._device_arrays()
        cos = dr.abs(dr.dot(ds.d, ds.n))
        area = kinds.gather(jt.Float, self._jt_tri_area, prim, active)
        return dr.select(active & (cos != 0), dr.square(ds.dist) / (area * cos), 0.0)


def read_mesh_file(props, reader):
    """The MeshData that ``reader`` reads from the shape's ``filename`` (a missing file: the
    scene's error)."""
    path = props.get_path("filename")
    try:
        return reader(path)
    except FileNotFoundError as e:
        props.error(f"mesh file not found: {path} ({e})")

"""Triangle meshes: obj, ply, and Mitsuba's rectangle and cube, all as world-space triangle lists.

Meshes keep their MeshData attributes (``vertex_*``/``face_*``, not transformed by
to_world, as in Mitsuba); MeshAttributes packs the ones a scene's textures read.
"""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from .. import warp
from ..distribution import DiscreteDistribution
from ..interaction import INVALID
from ..io import angle_weighted_normals
from ..registry import register
from .base import PositionSample, Shape


class Mesh(Shape):
    """World-space triangle mesh. Subclasses provide the MeshData; the scene intersects the triangles."""
    kind = "mesh"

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
                length = np.linalg.norm(normals, axis=1, keepdims=True)
                normals = (normals / np.where(length > 0, length, 1.0)).astype(np.float32)
            elif len(faces):
                normals = angle_weighted_normals(self.positions, faces)   # as Mitsuba does
        self.normals = normals
        self.uvs = None if data.uvs is None else np.asarray(data.uvs, dtype=np.float32)
        self.attributes = dict(getattr(data, "attributes", {}))   # name -> (V or F, k) float32
        self.name = getattr(data, "name", props.location)
        self._build_sampling()

    def _build_sampling(self):
        p = self.positions.astype(np.float64)
        f = self.faces
        if len(f) == 0:
            self.area = 0.0
            return
        cross = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
        tri_area = 0.5 * np.linalg.norm(cross, axis=1)
        self.area = float(tri_area.sum())
        self._area_distr = None
        self._tri_area = tri_area

    def _device_arrays(self):
        """Per-mesh jt arrays used by area sampling (built on first use)."""
        if getattr(self, "_jt_pos", None) is None:
            self._jt_pos = jt.Array3f(*[jt.Float(self.positions[:, k].copy()) for k in range(3)])
            self._jt_faces = jt.UInt32(self.faces.reshape(-1).astype(np.uint32))
            if self.normals is not None:
                self._jt_n = jt.Array3f(*[jt.Float(self.normals[:, k].copy()) for k in range(3)])
            if self.uvs is not None:
                self._jt_uv = jt.Array2f(jt.Float(self.uvs[:, 0].copy()), jt.Float(self.uvs[:, 1].copy()))
            self._area_distr = DiscreteDistribution(self._tri_area, f"triangle areas of {self.name}")

    def surface_area(self) -> float:
        return self.area

    def bbox(self):
        return self.positions.min(0).astype(np.float64), self.positions.max(0).astype(np.float64)

    def sample_position(self, sample, active=True) -> PositionSample:
        """Triangle by area (reusing sample.y), then uniform on the triangle: p_A = 1/A."""
        self._device_arrays()
        face, sy, _ = self._area_distr.sample_reuse(sample.y, active)
        i0 = dr.gather(jt.UInt32, self._jt_faces, face * 3 + 0, active)
        i1 = dr.gather(jt.UInt32, self._jt_faces, face * 3 + 1, active)
        i2 = dr.gather(jt.UInt32, self._jt_faces, face * 3 + 2, active)
        p0 = dr.gather(jt.Array3f, self._jt_pos, i0, active)
        p1 = dr.gather(jt.Array3f, self._jt_pos, i1, active)
        p2 = dr.gather(jt.Array3f, self._jt_pos, i2, active)
        b = warp.square_to_uniform_triangle(jt.Array2f(sample.x, sy))
        e0, e1 = p1 - p0, p2 - p0
        p = dr.fma(e0, b.x, dr.fma(e1, b.y, p0))
        b0 = 1.0 - b.x - b.y
        if self.uvs is not None:
            uv = (dr.gather(jt.Array2f, self._jt_uv, i0, active) * b0
                  + dr.gather(jt.Array2f, self._jt_uv, i1, active) * b.x
                  + dr.gather(jt.Array2f, self._jt_uv, i2, active) * b.y)
        else:
            uv = jt.Array2f(b)
        if self.normals is not None:
            n = (dr.gather(jt.Array3f, self._jt_n, i0, active) * b0
                 + dr.gather(jt.Array3f, self._jt_n, i1, active) * b.x
                 + dr.gather(jt.Array3f, self._jt_n, i2, active) * b.y)
        else:
            n = dr.cross(e0, e1)
        n = dr.normalize(n)
        if self.flip_normals:
            n = -n
        return PositionSample(p, n, uv, dr.full(jt.Float, 1.0 / self.area, dr.width(p)))


class MeshAttributes:
    """The mesh attributes that a scene's textures read, packed for kernels.

    Per attribute name, the values of the shapes that read it lie back to back in one flat
    jt.Float (`dim` floats per vertex or face); `start[shape]` is where a shape's block
    begins (INVALID for other shapes, which read 0). A hit on triangle f (within its mesh) with barycentrics (b1, b2) reads

        face attribute:    a[f]
        vertex attribute:  (1 - b1 - b2) a[v0] + b1 a[v1] + b2 a[v2],  (v0, v1, v2) = f's vertices,

    the vertices coming from the scene's triangle table (global triangle tri_offset[shape] + f,
    global vertex index minus vtx_offset[shape]).

    Built at load time, it checks what Mitsuba's JIT variants leave unchecked (they read 0):
    every shape whose BSDF evaluates a mesh_attribute texture must be a mesh that has the
    attribute, with 1 or 3 finite components, the same count on every such shape.
    """

    def __init__(self, shapes, tri_vertices, tri_offset, vtx_offset, location: str = ""):
        from ..errors import SceneError
        from ..textures.mesh_attribute import mesh_attribute_textures
        self.location = location
        users: dict[str, list] = {}                     # name -> shapes whose BSDF reads it
        for s in shapes:
            for tex in mesh_attribute_textures(s.bsdf):
                have = getattr(s, "attributes", None)
                if have is None or tex.name not in have:
                    what = (f"mesh {s.name!r}" if s.kind == "mesh" else f"a {s.kind}, which has no mesh attributes")
                    listed = ", ".join(sorted(have)) if have else "none"
                    raise SceneError(f"shape {s.id or s.index!r} ({what}) has no attribute {tex.name!r}, which "
                                     f"texture {tex.id or 'mesh_attribute'!r} of its BSDF reads "
                                     f"(its attributes: {listed})", location)
                if s not in users.setdefault(tex.name, []):
                    users[tex.name].append(s)
        self.dim, self.is_vertex, self.start, self.data = {}, {}, {}, {}
        for name, group in users.items():
            dims = {s.attributes[name].shape[1] for s in group}
            if len(dims) > 1 or not dims <= {1, 3}:
                listed = ", ".join(f"{s.name!r}: {s.attributes[name].shape[1]}" for s in group)
                raise SceneError(f"attribute {name!r} must have 1 or 3 components, the same on every mesh "
                                 f"that reads it ({listed})", location)
            start = np.full(len(shapes), INVALID, np.uint32)
            blocks, offset = [], 0
            for s in group:
                a = s.attributes[name]
                bad = ~np.isfinite(a).all(axis=1)
                if bad.any():
                    i = int(np.argmax(bad))
                    element = "vertex" if name.startswith("vertex_") else "face"
                    raise SceneError(f"mesh {s.name!r}: {element} {i} has a non-finite {name!r} "
                                     f"{a[i].tolist()} ({int(bad.sum())} such)", location)
                start[s.index] = offset
                blocks.append(a.reshape(-1))
                offset += a.size
            self.dim[name] = dims.pop()
            self.is_vertex[name] = name.startswith("vertex_")
            self.start[name] = jt.UInt32(start)
            self.data[name] = jt.Float(np.concatenate(blocks))
        if users:
            self._tri_v = tri_vertices
            self._tri_offset = jt.UInt32(np.asarray(tri_offset, np.uint32))
            self._vtx_offset = jt.UInt32(np.asarray(vtx_offset, np.uint32))

    def eval(self, name: str, si, active, dims: tuple[int, ...]):
        """Attribute `name` at si: jt.Float for 1 component in dims == (1,), else jt.Array3f."""
        from ..errors import SceneError
        if name not in self.data:
            raise SceneError(f"attribute {name!r} is read at a hit, but no shape's BSDF declares a "
                             f"mesh_attribute texture for it", self.location)
        dim = self.dim[name]
        if dim not in dims:
            use = {(1, 3): "as a colour", (1,): "as a scalar", (3,): "as an RGB colour"}[dims]
            raise SceneError(f"attribute {name!r} has {dim} component(s) and cannot be evaluated {use}",
                             self.location)
        data = self.data[name]
        active = active & (si.shape != INVALID)
        start = dr.gather(jt.UInt32, self.start[name], si.shape, active)
        active = active & (start != INVALID)
        if self.is_vertex[name]:
            b1, b2 = si.bary.x, si.bary.y
            weights = (1.0 - b1 - b2, b1, b2)
            f = dr.gather(jt.UInt32, self._tri_offset, si.shape, active) + si.prim
            v0 = dr.gather(jt.UInt32, self._vtx_offset, si.shape, active)
            corners = [start + (dr.gather(jt.UInt32, self._tri_v, f * 3 + k, active) - v0) * dim
                       for k in range(3)]
            values = [dr.fma(dr.gather(jt.Float, data, corners[0] + c, active), weights[0],
                             dr.fma(dr.gather(jt.Float, data, corners[1] + c, active), weights[1],
                                    dr.gather(jt.Float, data, corners[2] + c, active) * weights[2]))
                      for c in range(dim)]
        else:
            values = [dr.gather(jt.Float, data, start + si.prim * dim + c, active) for c in range(dim)]
        values = [dr.select(active, v, 0.0) for v in values]
        if dims == (1,):
            return values[0]
        return jt.Array3f(*(values * 3 if dim == 1 else values))


def _load_meshdata(props, reader):
    path = props.get_path("filename")
    try:
        return reader(path)
    except FileNotFoundError as e:
        props.error(f"mesh file not found: {path} ({e})")


@register("shape", "obj")
class OBJ(Mesh):
    def __init__(self, props):
        from ..io.obj import read_obj
        data = _load_meshdata(props, read_obj)
        if not props.get_bool("flip_tex_coords", True) and data.uvs is not None:
            data.uvs = np.column_stack([data.uvs[:, 0], 1.0 - data.uvs[:, 1]]).astype(np.float32)
        self._init_mesh(props, data)


@register("shape", "ply")
class PLY(Mesh):
    def __init__(self, props):
        from ..io.ply import read_ply
        data = _load_meshdata(props, read_ply)
        self._init_mesh(props, data)


@register("shape", "rectangle")
class Rectangle(Mesh):
    """[-1,1]² at z = 0 with normal +z, mapped by to_world (two triangles: exact, and area sampling is uniform)."""
    def __init__(self, props):
        from ..io.generate import rectangle
        self._init_mesh(props, rectangle(), allow_face_normals=False)


@register("shape", "cube")
class Cube(Mesh):
    """[-1,1]³ with per-face normals and uvs, as Mitsuba's cube."""
    def __init__(self, props):
        from ..io.generate import cube
        self._init_mesh(props, cube(), allow_face_normals=False)

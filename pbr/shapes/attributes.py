"""Mesh attributes (``vertex_*``/``face_*``) packed for kernels: what Mitsuba's
Shape::eval_attribute reads at a hit."""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..errors import SceneError
from ..interaction import INVALID
from ..textures.mesh_attribute import mesh_attribute_textures
from .mesh import MeshGroup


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

    @staticmethod
    def of(shapes, groups, location: str = "") -> "MeshAttributes":
        """The attributes of a scene's shapes, with the triangle table of its MeshGroup."""
        meshes = next((g for g in groups if isinstance(g, MeshGroup)), None)
        return MeshAttributes(shapes, meshes._tri_v if meshes is not None else None,
                              [getattr(s, "triangle_offset", 0) for s in shapes],
                              [getattr(s, "vertex_offset", 0) for s in shapes], location)

    def __init__(self, shapes, tri_vertices, tri_offset, vtx_offset, location: str = ""):
        self.location = location
        users: dict[str, list] = {}                     # name -> shapes whose BSDF reads it
        textures: dict[int, list] = {}                  # id(BSDF) -> its mesh_attribute textures
        for s in shapes:
            if id(s.bsdf) not in textures:              # shapes share BSDFs: walk each once
                textures[id(s.bsdf)] = mesh_attribute_textures(s.bsdf)
            for tex in textures[id(s.bsdf)]:
                have = getattr(s, "attributes", None)
                if have is None or tex.name not in have:
                    what = (f"mesh {s.name!r}" if have is not None else f"a {s.kind}, which has no mesh attributes")
                    listed = ", ".join(sorted(have)) if have else "none"
                    raise SceneError(f"shape {s.id or s.index!r} ({what}) has no attribute {tex.name!r}, which "
                                     f"texture {tex.id or 'mesh_attribute'!r} of its BSDF reads "
                                     f"(its attributes: {listed})", location)
                if s not in users.setdefault(tex.name, []):
                    users[tex.name].append(s)
        self.dim, self.is_vertex, self.start, self.data = {}, {}, {}, {}
        # shapes whose Mitsuba plugin has eval_attribute_1/_3 only: as a colour it reads 0
        self.no_colour = {name: s for name, group in users.items() for s in group
                          if not getattr(s, "colour_attributes", True)}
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
            self.start[name] = jt.uints(start)      # (an aligned buffer: the kernel's IR does not vary)
            self.data[name] = jt.floats(np.concatenate(blocks))
        if users:
            self._tri_v = tri_vertices
            self._tri_offset = jt.uints(tri_offset)
            self._vtx_offset = jt.uints(vtx_offset)

    def eval(self, name: str, si, active, dims: tuple[int, ...]):
        """Attribute `name` at si: jt.Float for 1 component in dims == (1,), else jt.Array3f."""
        if name not in self.data:
            raise SceneError(f"attribute {name!r} is read at a hit, but no shape's BSDF declares a "
                             f"mesh_attribute texture for it", self.location)
        dim = self.dim[name]
        if dims == (1, 3) and name in self.no_colour:
            s = self.no_colour[name]
            raise SceneError(f"attribute {name!r} is evaluated as a colour (texture eval) on shape "
                             f"{s.id or s.index!r}, a {s.kind}, for which Mitsuba gives 0 (its "
                             f"{s.kind} implement eval_attribute_1 and _3 only): read it through a "
                             f"scalar parameter (eval_1) or an RGB one (eval_3)", self.location)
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

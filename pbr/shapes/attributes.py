"""Mesh attributes (``vertex_*``/``face_*``) packed for kernels: what Mitsuba's
Shape::eval_attribute reads at a hit."""
from __future__ import annotations

import drjit as dr
import numpy as np

from .. import jit as jt
from ..color import luminance_jit
from ..errors import SceneError
from ..interaction import INVALID
from ..spectral.srgb_model import srgb_model_eval_jit, srgb_model_fetch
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
    def of(shapes, groups, location: str = "", mode=None) -> "MeshAttributes":
        """The attributes of a scene's shapes, with the triangle table of its MeshGroup."""
        meshes = next((g for g in groups if isinstance(g, MeshGroup)), None)
        return MeshAttributes(shapes, meshes._tri_v if meshes is not None else None,
                              [getattr(s, "triangle_offset", 0) for s in shapes],
                              [getattr(s, "vertex_offset", 0) for s in shapes], location, mode)

    def __init__(self, shapes, tri_vertices, tri_offset, vtx_offset, location: str = "", mode=None):
        self.location = location
        #: spectral mode: name -> Jakob–Hanika coefficients of a 3-component ``*color*``
        #: attribute's values (Mitsuba's holds_rgb2spec_coeffs, converted at load)
        self.coefficients = {}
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
            if mode is not None and mode.is_spectral and self.dim[name] == 3 and "color" in name:
                rgb = np.concatenate(blocks).reshape(-1, 3).astype(np.float32)
                self.coefficients[name] = jt.floats(srgb_model_fetch(rgb).astype(np.float32).reshape(-1))
        if users:
            self._tri_v = tri_vertices
            self._tri_offset = jt.uints(tri_offset)
            self._vtx_offset = jt.uints(vtx_offset)

    def eval(self, name: str, si, active, dims: tuple[int, ...]):
        """Attribute `name` at si: jt.Float for 1 component in dims == (1,), else jt.Array3f."""
        dim = self._check(name, dims)
        corners, weights, active = self._corners(name, si, active, self.data[name])
        values = [self._blend([c[k] for c in corners], weights) for k in range(dim)]
        values = [dr.select(active, v, 0.0) for v in values]
        if dims == (1,):
            return values[0]
        return jt.Array3f(*(values * 3 if dim == 1 else values))

    def eval_spectrum(self, name: str, si, active, mode):
        """Attribute `name` at si as a Spectrum of ``mode`` (spectral or mono), as Mitsuba's
        Mesh::eval_attribute there: 1 component, its value at every wavelength; 3 components
        named ``*color*`` in spectral mode, the Jakob–Hanika spectra of the corners' colours
        (coefficients made at load, ``coefficients``) blended after evaluation (the model is
        not linear); any other 3 components, the luminance of the blended colour."""
        dim = self._check(name, (1, 3))
        if dim == 1:
            return mode.Spectrum(self.eval(name, si, active, (1,)))
        if not (mode.is_spectral and name in self.coefficients):
            return mode.Spectrum(luminance_jit(self.eval(name, si, active, (3,))))
        corners, weights, active = self._corners(name, si, active, self.coefficients[name])
        spectra = [srgb_model_eval_jit(jt.Array3f(*c), si.wavelengths) for c in corners]
        return dr.select(active, self._blend(spectra, weights), 0.0)

    def _check(self, name: str, dims: tuple[int, ...]) -> int:
        """The component count of `name`, which must be one of dims (SceneError otherwise)."""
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
        return dim

    def _corners(self, name: str, si, active, data):
        """(the values in ``data`` at the hit triangle's corners, one list of components each;
        the barycentric weights (1 − b1 − b2, b1, b2), or None for a face attribute's one
        "corner"; the lanes on a shape that has the attribute)."""
        dim = self.dim[name]
        active = active & (si.shape != INVALID)
        start = dr.gather(jt.UInt32, self.start[name], si.shape, active)
        active = active & (start != INVALID)
        if not self.is_vertex[name]:
            return [[dr.gather(jt.Float, data, start + si.prim * dim + c, active) for c in range(dim)]], None, active
        b1, b2 = si.bary.x, si.bary.y
        f = dr.gather(jt.UInt32, self._tri_offset, si.shape, active) + si.prim
        v0 = dr.gather(jt.UInt32, self._vtx_offset, si.shape, active)
        bases = [start + (dr.gather(jt.UInt32, self._tri_v, f * 3 + k, active) - v0) * dim for k in range(3)]
        corners = [[dr.gather(jt.Float, data, b + c, active) for c in range(dim)] for b in bases]
        return corners, (1.0 - b1 - b2, b1, b2), active

    @staticmethod
    def _blend(values, weights):
        """fma(v0, w0, fma(v1, w1, v2 w2)), Mitsuba's order; a face attribute's one value."""
        if weights is None:
            return values[0]
        return dr.fma(values[0], weights[0], dr.fma(values[1], weights[1], values[2] * weights[2]))

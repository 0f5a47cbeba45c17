"""Mitsuba 3.9.1's blender shape: a mesh read from Blender's own arrays in memory, whose
addresses Mitsuba's Blender add-on passes (one shape per material of a Blender mesh).

============== ========= ======== ================================================
Parameter      Type      Default  Meaning
============== ========= ======== ================================================
name           string    required the mesh's name (messages)
version        string    required Blender's version, "major.minor.patch": the
                                  arrays' layout (pbr.io.blender)
mat_nr         integer   required the material index whose triangles this shape
                                  holds (as a C short, as Mitsuba casts it)
vert_count     integer   required vertices in ``verts`` (and ``normals``)
loop_tri_count integer   required triangles in ``loop_tris``
loops          integer   required address of the loops (vertex of each loop)
loop_tris      integer   required address of the loop triangles
polys          integer   required address of the polygons (< 3.6) or of each
                                  triangle's polygon (>= 3.6)
verts          integer   required address of the vertex positions
mat_indices    integer   0        address of the polygons' material indices
                                  (>= 3.4; 0: every triangle is of mat_nr)
sharp_face     integer   0        address of the polygons' flat flags (>= 3.6;
                                  0: all smooth)
normals        integer   0        address of the vertex normals (> 3.0.0; needed
                                  where a face is smooth)
uvs            integer   --       address of the loops' texture coordinates
                                  (absent: no uvs)
vertex_<name>  integer   --       address of a loop colour layer: the vertex
                                  attribute ``vertex_<name>`` (linear RGB)
to_world       transform identity object-to-world transform
flip_normals   boolean   false    normals point the other way
face_normals   boolean   false    read and ignored, as by Mitsuba: shading
                                  follows the polygons' smooth flags
============== ========= ======== ================================================

The mesh is Mitsuba's, vertex for vertex: pbr.io.blender reads and welds it as Mitsuba's
loader does and copies everything, so the arrays may be freed after the load. Addresses
are checked (zero, negative, unmapped: SceneError naming the parameter and value), but
the loops' and polygons' arrays have no counts: like Mitsuba, the shape trusts their
lengths to cover the indices the triangles give. Every struct layout Mitsuba tells apart
(Blender 2.9x to 4.x) is read; the weld keeps Mitsuba's quirks (a seam vertex whose uvs share
one coordinate gets extra copies; a smooth corner is keyed as polygon 0).

Differences from Mitsuba:

- Addresses are checked against the process's readable memory (``/proc/self/maps``), and
  zero, negative or unmapped ones are refused with the parameter and value, where Mitsuba
  dereferences them.
- A part with no triangles renders as absent; Mitsuba's LLVM variants fail to render it
  ("gather from an empty array").
"""
from __future__ import annotations

import numpy as np

from ..io.blender import BlenderArrays, parse_version, read_blender_mesh
from ..registry import register
from .mesh import Mesh

#: int, as Mitsuba's Properties::get<int> takes the counts.
INT_MAX = 2 ** 31 - 1


def _as_short(v: int) -> int:
    """(short) v, two's complement, as Mitsuba casts mat_nr."""
    return (v + 2 ** 15) % 2 ** 16 - 2 ** 15


def _blender_arrays(props) -> BlenderArrays:
    """The shape's addresses and counts (Mitsuba's names)."""
    name = props.get_string("name")
    address = {key: props.get_int(key) for key in ("loops", "loop_tris", "polys", "verts")}
    optional = {key: props.get_int(key, 0) for key in ("mat_indices", "sharp_face", "normals")}
    colors = {key: props.get_int(key) for key in props.names() if key.startswith("vertex_")}
    return BlenderArrays(
        name=name, version=parse_version(props.get_string("version"), props.location),
        mat_nr=_as_short(props.get_int("mat_nr", min=-INT_MAX - 1, max=INT_MAX)),
        vert_count=props.get_int("vert_count", min=0, max=INT_MAX),
        loop_tri_count=props.get_int("loop_tri_count", min=0, max=INT_MAX),
        where=props.location, uvs=props.get_int("uvs") if props.has("uvs") else None,
        colors=colors, **address, **optional)


@register("shape", "blender")
class BlenderMesh(Mesh):
    def __init__(self, props):
        self._read_common(props)
        props.get_bool("face_normals", False)       # read by Mitsuba's Mesh, then overridden
        to_world = props.get_transform("to_world")
        data = read_blender_mesh(_blender_arrays(props), to_world)
        self.positions, self.faces = data.positions, data.faces
        self.normals, self.uvs = data.normals, data.uvs
        self.attributes = data.attributes
        self.name = data.name
        self._build_sampling()

    def bbox(self):
        if not len(self.positions):                  # no triangle of mat_nr (Mitsuba: empty)
            return np.zeros(3), np.zeros(3)
        return super().bbox()

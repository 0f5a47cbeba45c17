"""Mitsuba's serialized mesh shape: one mesh of a zlib-compressed .serialized file.

========================  =========  =======  ==================================================
Parameter                 Type       Default  Meaning
========================  =========  =======  ==================================================
filename                  string     --       the .serialized file (format versions 3 and 4)
shape_index               integer    0        which mesh of the file to load (0 .. count - 1)
face_normals              boolean    false    discard the vertex normals (the file's or the
                                              computed ones) and shade with face normals
flip_normals              boolean    false    flip the normals (and the emitting side)
to_world                  transform  identity object-to-world transformation
========================  =========  =======  ==================================================

As in Mitsuba 3.9.1: file normals are transformed by the inverse transpose of to_world
and normalized; a mesh without normals gets Mitsuba's angle-weighted vertex normals unless
face_normals is set; texture coordinates are used as stored; the file's vertex colors are
discarded (no ``vertex_color`` attribute), and its "face normals" flag is ignored (only
the parameter counts). pbr.io.serialized describes the format and the checks.
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..io.serialized import read_serialized
from ..registry import register
from .mesh import Mesh


@register("shape", "serialized")
class Serialized(Mesh):
    modes = ALL_MODES

    def __init__(self, props):
        path = props.get_path("filename")
        shape_index = props.get_int("shape_index", 0, min=0)
        self._init_mesh(props, read_serialized(path, shape_index))

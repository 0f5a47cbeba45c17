"""Stanford PLY meshes, ASCII and binary, with Mitsuba's vertex and face attributes.

=============== ======== ======== ==============================================
Parameter       Type     Default  Meaning
=============== ======== ======== ==============================================
filename        string   required the .ply file
=============== ======== ======== ==============================================

and every mesh's to_world, face_normals, flip_normals (mesh.py).
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..io.ply import read_ply
from ..registry import register
from .mesh import Mesh, read_mesh_file


@register("shape", "ply")
class PLY(Mesh):
    modes = ALL_MODES

    def __init__(self, props):
        data = read_mesh_file(props, read_ply)
        self._init_mesh(props, data)

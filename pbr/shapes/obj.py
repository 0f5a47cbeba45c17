"""Wavefront OBJ meshes (polygons fan-triangulated; v, vt, vn with separate indices).

=============== ======== ======== ==============================================
Parameter       Type     Default  Meaning
=============== ======== ======== ==============================================
filename        string   required the .obj file
flip_tex_coords boolean  true     v -> 1 - v of the texture coordinates
=============== ======== ======== ==============================================

and every mesh's to_world, face_normals, flip_normals (mesh.py).
"""
from __future__ import annotations

import numpy as np

from ..core.spectrum import ALL_MODES
from ..io.obj import read_obj
from ..registry import register
from .mesh import Mesh, read_mesh_file


@register("shape", "obj")
class OBJ(Mesh):
    modes = ALL_MODES

    def __init__(self, props):
        data = read_mesh_file(props, read_obj)
        if not props.get_bool("flip_tex_coords", True) and data.uvs is not None:
            data.uvs = np.column_stack([data.uvs[:, 0], 1.0 - data.uvs[:, 1]]).astype(np.float32)
        self._init_mesh(props, data)

"""Mitsuba's cube: [-1, 1]³ with per-face normals and uvs, mapped by to_world.

Parameters: to_world and flip_normals (mesh.py); face_normals does not apply.
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..io.generate import cube
from ..registry import register
from .mesh import Mesh


@register("shape", "cube")
class Cube(Mesh):
    modes = ALL_MODES

    def __init__(self, props):
        self._init_mesh(props, cube(), allow_face_normals=False)

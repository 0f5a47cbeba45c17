"""Mitsuba's rectangle: [-1, 1]² at z = 0 with normal +z, mapped by to_world.

Two triangles: exact, and area sampling by triangle area is uniform on the rectangle.
Parameters: to_world and flip_normals (mesh.py); face_normals does not apply.
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..io.generate import rectangle
from ..registry import register
from .mesh import Mesh


@register("shape", "rectangle")
class Rectangle(Mesh):
    modes = ALL_MODES

    def __init__(self, props):
        self._init_mesh(props, rectangle(), allow_face_normals=False)

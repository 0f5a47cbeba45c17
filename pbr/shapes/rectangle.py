"""Mitsuba's rectangle: [-1, 1]² at z = 0 with normal +z, mapped by to_world.

Two triangles: exact, and area sampling by triangle area is uniform on the rectangle.
Parameters: to_world and flip_normals (mesh.py); face_normals does not apply. pbr.traverse
shows to_world (as Mitsuba, whose rectangle is no mesh), not the vertices.
"""
from __future__ import annotations

import numpy as np

from ..core.spectrum import ALL_MODES
from ..io.generate import rectangle
from ..registry import register
from .mesh import Mesh


@register("shape", "rectangle")
class Rectangle(Mesh):
    kind_ignore = Mesh.kind_ignore + ("to_world",)
    modes = ALL_MODES

    def __init__(self, props):
        self._init_mesh(props, rectangle(), allow_face_normals=False)
        self.to_world = props.get_transform("to_world")

    def set_to_world(self, to_world) -> None:
        """The rectangle placed by to_world (pbr.traverse's 'to_world'): positions and unit
        normals as _init_mesh computes them; the caller rebuilds areas and sampling."""
        data = rectangle()
        self.to_world = to_world
        self.positions = to_world.apply_point(np.asarray(data.positions, np.float64)).astype(np.float32)
        normals = to_world.apply_normal(np.asarray(data.normals, np.float64))
        length = np.linalg.norm(normals, axis=1, keepdims=True)
        self.normals = (normals / np.where(length > 0, length, 1.0)).astype(np.float32)

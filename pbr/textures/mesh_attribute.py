"""Per-vertex or per-face mesh data as a texture (Mitsuba's `mesh_attribute`), times `scale`.

`name` is `vertex_<attr>` (barycentric interpolation of per-vertex values, e.g. the
`vertex_color` of a PLY file's r, g, b properties) or `face_<attr>` (constant per
triangle). The values come from the hit shape, through SurfaceInteraction's
``eval_attribute(name, active) -> jt.Spectrum`` and ``eval_attribute_1(name, active) -> jt.Float``.

pbr's mesh readers do not keep such attributes yet (MeshData has no attribute field and the
scene's interactions carry no attribute lookup), so loading this texture reports that
instead of shading with made-up values.
"""
from __future__ import annotations

from ..interaction import SurfaceInteraction
from ..registry import register
from .base import Texture


@register("texture", "mesh_attribute")
class MeshAttribute(Texture):
    def __init__(self, props):
        self.id = props.id
        self.name = props.get_string("name")
        if not self.name.startswith(("vertex_", "face_")):
            props.error(f"invalid mesh attribute name '{self.name}': it must start with 'vertex_' or 'face_'")
        self.scale = props.get_float("scale", 1.0)
        if not hasattr(SurfaceInteraction, "eval_attribute"):
            props.error(f"mesh attribute '{self.name}': pbr's meshes do not load per-vertex or per-face "
                        f"attributes yet, so this texture cannot be evaluated")

    def eval(self, si, active=True):
        return si.eval_attribute(self.name, active) * self.scale

    def eval_1(self, si, active=True):
        return si.eval_attribute_1(self.name, active) * self.scale

    def mean(self) -> float:
        raise NotImplementedError("the mean of a mesh attribute depends on the mesh it is evaluated on")

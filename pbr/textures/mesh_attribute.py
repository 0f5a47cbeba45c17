"""Per-vertex or per-face mesh data as a texture (Mitsuba's `mesh_attribute`), times `scale`.

========= ====== ========== ================================================================
Parameter Type   Default    Meaning
========= ====== ========== ================================================================
name      string (required) the attribute: vertex_<attr> or face_<attr>
scale     float  1          factor on the attribute's values
========= ====== ========== ================================================================

`name` is `vertex_<attr>` (barycentric interpolation of per-vertex values, e.g. the
`vertex_color` of a PLY file's r, g, b properties) or `face_<attr>` (constant per
triangle). The values come from the hit shape, through SurfaceInteraction's
``eval_attribute`` (1 component: grey, 3: RGB), ``eval_attribute_1`` (1 component) and
``eval_attribute_3`` (3 components).

Where Mitsuba's JIT variants return 0 for a shape without the attribute, or for the wrong
number of components, pbr reports it: the scene checks at load time that every shape whose
BSDF reads this texture is a mesh with the attribute (`mesh_attribute_textures` finds the
textures), and a lookup with the wrong component count fails when the kernel is traced.

In spectral mode, as Mitsuba's spectral variants: a 3-component attribute whose name contains
``color`` holds Jakob–Hanika coefficients (made at load from the values clamped to [0, 1]),
and eval blends the spectra of the triangle's corners at the path's wavelengths; any other
3-component attribute is the luminance of its blended colour, a 1-component one its value at
every wavelength (then times ``scale``). In mono mode eval is the blended colour's luminance.
eval_1 and eval_3 read the stored values in every mode.
"""
from __future__ import annotations

from ..core.spectrum import ALL_MODES
from ..registry import register
from ..kinds import Batchable
from .base import Texture


@register("texture", "mesh_attribute")
class MeshAttribute(Texture, Batchable):
    kind_params = ("scale",)        # gathered in a kind (a kernel input under pbr.traverse)
    modes = ALL_MODES

    def __init__(self, props):
        self.id = props.id
        self.mode = props.mode
        self.name = props.get_string("name")
        if not self.name.startswith(("vertex_", "face_")):
            props.error(f"invalid mesh attribute name '{self.name}': it must start with 'vertex_' or 'face_'")
        self.scale = props.get_float("scale", 1.0)

    def eval(self, si, active=True):
        if not self.mode.is_rgb:
            return si.eval_attribute_spectrum(self.name, self.mode, active) * self.scale
        return si.eval_attribute(self.name, active) * self.scale

    def eval_1(self, si, active=True):
        return si.eval_attribute_1(self.name, active) * self.scale

    def eval_3(self, si, active=True):
        return si.eval_attribute_3(self.name, active) * self.scale

    def mean(self) -> float:
        raise NotImplementedError("the mean of a mesh attribute depends on the mesh it is evaluated on")

    def __repr__(self):
        return f"MeshAttribute(name={self.name!r}, scale={self.scale})"


def mesh_attribute_textures(root) -> list[MeshAttribute]:
    """The mesh_attribute textures that `root` (a BSDF or texture) evaluates.

    Follows the attributes of BSDF and texture objects, and of helper objects defined
    in those packages (microfacet distributions, IOR specifications), through lists,
    tuples and dicts; it stops at anything else (shapes, emitters, the scene).
    """
    found, seen = [], set()

    def visit(obj):
        if isinstance(obj, (list, tuple)):
            for x in obj:
                visit(x)
        elif isinstance(obj, dict):
            for x in obj.values():
                visit(x)
        elif (type(obj).__module__.startswith(("pbr.bsdfs.", "pbr.textures."))
              and hasattr(obj, "__dict__") and id(obj) not in seen):
            seen.add(id(obj))
            if isinstance(obj, MeshAttribute):
                found.append(obj)
            for x in vars(obj).values():
                visit(x)

    visit(root)
    return found
